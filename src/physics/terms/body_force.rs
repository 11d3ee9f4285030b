//! Body force: a constant acceleration `g` per phase (the scene's plus the phase's own).

use crate::math::Vector;

/// The acceleration.
#[inline(always)]
pub fn acceleration<V: Vector>(g: V) -> V {
    g
}

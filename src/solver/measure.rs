//! Measurements of a running simulation against its references: relative L2 and max error of the
//! flow velocity against a channel solution, evaluated at the particle positions.

use super::Simulation;
use crate::lang::scene::ReferenceKind;
use crate::lower::particles::Kind;
use crate::math::Vector;
use crate::physics::reference;
use serde::Serialize;

/// Error of the flow velocity against an exact profile at one time.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProfileError {
    /// Simulated time, s.
    pub t: f64,
    /// `sqrt(Σ (u_i - u(y_i,t))²) / sqrt(Σ u(y_i,t)²)`; `None` while the exact flow is zero.
    pub l2_rel: Option<f64>,
    /// `max |u_i - u(y_i,t)|` relative to the reference's peak speed.
    pub max_rel: f64,
}

/// Error of `u.x` against a channel reference (`y` from the space's lower edge). `None` for
/// references that are not a velocity profile.
pub fn profile_error<V: Vector>(sim: &Simulation<V>, kind: &ReferenceKind) -> Option<ProfileError> {
    let peak = reference::peak_speed(kind)?;
    let s = &sim.state;
    let y0 = sim.domain_min.get(1);
    let (mut num, mut den, mut max, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for i in 0..s.len() {
        if s.particles.kind[i] != Kind::Fluid {
            continue;
        }
        let exact = reference::velocity(kind, s.particles.pos[i].get(1) - y0, sim.time)?;
        let e = s.particles.vel[i].get(0) - exact;
        num += e * e;
        den += exact * exact;
        max = max.max(e.abs());
        n += 1;
    }
    // While the exact flow is (numerically) still at rest, a relative error has no meaning.
    let at_rest = den <= (1e-9 * peak).powi(2) * n as f64;
    Some(ProfileError {
        t: sim.time,
        l2_rel: if at_rest { None } else { Some((num / den).sqrt()) },
        max_rel: max / peak,
    })
}

//! Generalized wall boundary condition (Adami, Hu & Adams 2012). For a wall particle `w` with fluid
//! neighbours `f`:
//! `p_w = (Σ p_f W_wf + (g - a_w) · Σ ρ_f r_wf W_wf) / Σ W_wf`, `ρ_w` from `p_w` by the inverse EOS
//! of the neighbouring fluid, and the no-slip velocity `ṽ_w = 2 v_w - Σ v_f W_wf / Σ W_wf`, used in
//! place of `v_w` in the viscous term. A wall particle with no fluid neighbour is inactive. The
//! wall pressure is floored at zero: without a wetting model a wall pushes but never pulls.

use crate::math::Vector;

/// The no-slip velocity `ṽ_w = 2 v_wall - Σ v_f W / Σ W` from the sums `Σ W > 0` and `Σ v_f W`.
#[inline(always)]
pub fn no_slip_velocity<V: Vector>(v_wall: V, sum_w: f64, sum_vw: V) -> V {
    v_wall * 2.0 - sum_vw / sum_w
}

/// Sums over one wall particle's fluid neighbours.
#[derive(Copy, Clone, Debug, Default)]
pub struct WallSums<V: Vector> {
    /// Σ W
    pub w: f64,
    /// Σ p W
    pub pw: f64,
    /// Σ ρ r_wf W
    pub rho_r_w: V,
    /// Σ v W
    pub vw: V,
}

impl<V: Vector> WallSums<V> {
    /// Adds one fluid neighbour at `r_wf = r_w - r_f`.
    #[inline(always)]
    pub fn add(&mut self, w: f64, p: f64, rho: f64, r_wf: V, v: V) {
        self.w += w;
        self.pw += p * w;
        self.rho_r_w += r_wf * (rho * w);
        self.vw += v * w;
    }

    /// `(p_w, ṽ_w)` for a wall moving at `v_wall` with acceleration `a_wall`, under body force `g`;
    /// `None` when the particle has no fluid neighbour.
    #[inline]
    pub fn finish(&self, g: V, a_wall: V, v_wall: V) -> Option<(f64, V)> {
        if self.w <= 0.0 {
            return None;
        }
        // A wall has no adhesion: it pushes but never pulls, so its pressure does not go below
        // zero. (A fluid in tension next to a free surface, p < 0 with Tait's p_b = 0, would
        // otherwise draw particles into the wall.)
        let p = ((self.pw + (g - a_wall).dot(self.rho_r_w)) / self.w).max(0.0);
        Some((p, no_slip_velocity(v_wall, self.w, self.vw)))
    }
}

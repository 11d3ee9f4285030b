//! Generalized wall boundary condition (Adami, Hu & Adams 2012). For a wall particle `w` with fluid
//! neighbours `f`:
//! `p_w = (Σ p_f W_wf + (g - a_w) · Σ ρ_f r_wf W_wf) / Σ W_wf`, `ρ_w` from `p_w` by the inverse EOS
//! of the neighbouring fluid, and the no-slip velocity `ṽ_w = 2 v_w - Σ v_f W_wf / Σ W_wf`, used in
//! place of `v_w` in the viscous term (with `no_slip linear`, the reflection scaled by `β`, see
//! [`no_slip_velocity`]). A wall particle with no fluid neighbour is inactive. The
//! wall pressure is floored at zero: without a wetting model a wall pushes but never pulls.

use crate::math::Vector;

/// The no-slip velocity `ṽ_w = v_wall - β (Σ v_f W / Σ W - v_wall)` from the sums `Σ W > 0` and
/// `Σ v_f W`: the fluid's mean velocity reflected through the wall surface and scaled by `β`, the
/// wall particle's depth over the fluid's mean distance from the surface (`β = 1`: Adami 2012). With `β = d_w / d̄_f` it is the linear extrapolation of the
/// fluid's velocity to the wall particle's depth, exact for a linear (Couette) profile.
#[inline(always)]
pub fn no_slip_velocity<V: Vector>(v_wall: V, sum_w: f64, sum_vw: V, beta: f64) -> V {
    v_wall * (1.0 + beta) - sum_vw / sum_w * beta
}

/// Wall particle `w`'s `β` from the scales of a run: 1 (Adami) where the run has none.
#[inline(always)]
pub fn scale_of(scales: &[f64], w: usize) -> f64 {
    scales.get(w).copied().unwrap_or(1.0)
}

/// The largest `β` of the linear no-slip extrapolation: a wall particle deep under fluid that has
/// moved close to the surface would otherwise see its velocity amplified without bound.
pub const MAX_NO_SLIP_SCALE: f64 = 4.0;

/// `β = d_w / d̄_f` from the wall particle's depth `d_w > 0` and its fluid neighbours' mean
/// distance from the surface `d̄_f = Σ W d_f / Σ W`, floored at `floor`, `β` capped at [`MAX_NO_SLIP_SCALE`].
#[inline]
pub fn no_slip_scale(depth: f64, mean_fluid_distance: f64, floor: f64) -> f64 {
    (depth / mean_fluid_distance.max(floor)).min(MAX_NO_SLIP_SCALE)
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

    /// `(p_w, ṽ_w)` for a wall moving at `v_wall` with acceleration `a_wall`, under body force `g`,
    /// the no-slip reflection scaled by `beta` (1: Adami); `None` when the particle has no fluid
    /// neighbour.
    #[inline]
    pub fn finish(&self, g: V, a_wall: V, v_wall: V, beta: f64) -> Option<(f64, V)> {
        if self.w <= 0.0 {
            return None;
        }
        // A wall has no adhesion: it pushes but never pulls, so its pressure does not go below
        // zero. (A fluid in tension next to a free surface, p < 0 with Tait's p_b = 0, would
        // otherwise draw particles into the wall.)
        let p = ((self.pw + (g - a_wall).dot(self.rho_r_w)) / self.w).max(0.0);
        Some((p, no_slip_velocity(v_wall, self.w, self.vw, beta)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    /// A wall particle `d_w` below the plane `y = 0` under fluid in a linear shear `u = γ y` past a
    /// wall moving at `v_wall`: the scaled reflection gives the profile's own value at its depth,
    /// Adami's (β = 1) only where the fluid's mean distance equals the depth.
    #[test]
    fn the_linear_scale_extrapolates_a_shear_profile_exactly() {
        let (gamma, v_wall, depth) = (3.0, DVec2::new(0.5, 0.0), 2.5);
        let fluid = [(0.4, 0.5), (0.3, 1.5), (0.2, 2.5), (0.1, 3.5)];
        let (mut sw, mut sv, mut sd) = (0.0, DVec2::ZERO, 0.0);
        for &(w, y) in &fluid {
            sw += w;
            sv += (v_wall + DVec2::new(gamma * y, 0.0)) * w;
            sd += w * y;
        }
        let beta = no_slip_scale(depth, sd / sw, 0.1);
        let v = no_slip_velocity(v_wall, sw, sv, beta);
        assert!((v - (v_wall - DVec2::new(gamma * depth, 0.0))).length() < 1e-12, "{v:?}");
        let adami = no_slip_velocity(v_wall, sw, sv, 1.0);
        assert!((adami - v).length() > 0.1, "{adami:?}");
        assert_eq!(adami, v_wall * 2.0 - sv / sw, "β = 1 is Adami's 2 v_wall - Σ v_f W / Σ W");
        assert_eq!(no_slip_scale(3.0, 0.01, 0.25), MAX_NO_SLIP_SCALE);
    }
}

//! Continuity equation for the density (physics.md; Monaghan 1992, Adami et al. 2012):
//! `dρ_i/dt = ρ_i Σ_j V_j v_ij · ∇_i W_ij`, `∇_i W_ij = W'_ij e_ij`. Unlike the number-density sum
//! it does not starve at a free surface, so a drop in empty space keeps its rest density. Wall
//! neighbours enter with their own velocity and extrapolated volume.

use crate::math::Vector;

/// One neighbour's contribution to `Σ_j V_j v_ij · ∇W_ij`, with `dr = r_i - r_j`, `dv = v_i - v_j`
/// and `dw_over_r = W'/r`.
#[inline(always)]
pub fn term<V: Vector>(vol_j: f64, dw_over_r: f64, dr: V, dv: V) -> f64 {
    vol_j * dw_over_r * dr.dot(dv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn approaching_particles_compress() {
        // i moves towards j (dv opposite to dr): density rises (W' < 0).
        assert!(term(1.0, -1.0, DVec2::new(1.0, 0.0), DVec2::new(-1.0, 0.0)) > 0.0);
        // A rigid translation changes nothing.
        assert_eq!(term(1.0, -1.0, DVec2::new(1.0, 0.0), DVec2::ZERO), 0.0);
    }
}

//! Continuity equation for the density (physics.md; Monaghan 1992, Adami et al. 2012):
//! `dρ_i/dt = ρ_i Σ_j V_j v_ij · ∇_i W_ij`, `∇_i W_ij = W'_ij e_ij`. Unlike the number-density sum
//! it does not starve at a free surface, so a drop in empty space keeps its rest density. Wall
//! neighbours enter with their own velocity and extrapolated volume.
//!
//! Integrated on its own the equation lets particle-scale density noise accumulate (nothing ties
//! the density back to the particle positions), and at a low Mach number that noise is a large
//! pressure noise. The δ-SPH density diffusion damps it (Molteni & Colagrossi 2009, with the
//! correction of Antuono et al. 2010):
//! `D_i = δ h c Σ_j ψ_ij · ∇_i W_ij V_j`, `ψ_ij = 2 (ρ_j - ρ_i) r_ji / r² - (∇ρ_i^L + ∇ρ_j^L)`,
//! over fluid neighbours, `δ = 0.1`, where `∇ρ^L` is the renormalised density gradient
//! `L_i Σ_j (ρ_j - ρ_i) ∇_i W_ij V_j`, `L_i = (Σ_j V_j ∇_i W_ij ⊗ r_ji)⁻¹`. The correction makes
//! `D` vanish for any linearly varying density, so it does not carry density down a pressure
//! gradient: without it the jump of a drop's Laplace pressure diffuses into its free surface and
//! the pressure creeps up (measured: +20% over 3 ms at R = 30 spacings).

use crate::math::Vector;

/// One neighbour's contribution to `Σ_j V_j v_ij · ∇W_ij`, with `dr = r_i - r_j`, `dv = v_i - v_j`
/// and `dw_over_r = W'/r`.
#[inline(always)]
pub fn term<V: Vector>(vol_j: f64, dw_over_r: f64, dr: V, dv: V) -> f64 {
    vol_j * dw_over_r * dr.dot(dv)
}

/// The δ of the density diffusion.
pub const DELTA: f64 = 0.1;

/// One fluid neighbour's contribution to `Σ_j ψ_ij · ∇W_ij V_j` (to be multiplied by `δ h c`),
/// with `dr = r_i - r_j` and the renormalised density gradients `gi`, `gj`.
#[inline(always)]
pub fn diffusion<V: Vector>(rho_i: f64, rho_j: f64, vol_j: f64, dw_over_r: f64, dr: V, gi: V, gj: V) -> f64 {
    vol_j * dw_over_r * (-2.0 * (rho_j - rho_i) - (gi + gj).dot(dr))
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

    #[test]
    fn diffusion_moves_density_towards_the_neighbours_and_spares_a_linear_field() {
        let z = DVec2::ZERO;
        let d = DVec2::new(1.0, 0.0);
        assert!(diffusion(1000.0, 1001.0, 1.0, -1.0, d, z, z) > 0.0);
        assert_eq!(diffusion(1000.0, 1000.0, 1.0, -1.0, d, z, z), 0.0);
        // Equal volumes: what i gains, j loses.
        assert_eq!(diffusion(1000.0, 1001.0, 1.0, -1.0, d, z, z), -diffusion(1001.0, 1000.0, 1.0, -1.0, -d, z, z));
        // ρ = 1000 + x: j at x = -1 (dr = r_i - r_j = +1), gradient (1, 0) on both: nothing moves.
        let g = DVec2::new(1.0, 0.0);
        assert!(diffusion(1000.0, 999.0, 1.0, -1.0, d, g, g).abs() < 1e-12);
    }
}

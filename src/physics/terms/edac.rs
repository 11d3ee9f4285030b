//! The evolved pressure of entropically damped artificial compressibility (EDAC; Clausen 2013, in
//! SPH Ramachandran & Puri 2019):
//!
//! `dp_i/dt = ρ_i c² Σ_j V_j v_ij · ∇_i W_ij + (ν_e/m_i) Σ_j ρ̄_ij (V_i² + V_j²) (W'_ij/r_ij) p_ij`,
//!
//! `ρ̄_ij = 2 ρ_i ρ_j / (ρ_i + ρ_j)`, `ν_e = α h c / 8`, `α = 0.5`. The first sum is `-ρ c² ∇·v`, the
//! continuity equation's compression in pressure units (its pair term, `continuity::term`); the second is `ν_e ∇²p` in the viscous
//! term's form (Hu & Adams 2006), the entropy the damping adds, which takes acoustic noise out
//! of the pressure.
//!
//! Why: with the pressure read off the summation density, a particle arrangement strained by the
//! flow, rows squeezed together at a hyperbolic stagnation point, raises the density with no
//! compression of the fluid at all, and at a low Mach number that spurious density is a pressure far
//! above the dynamic one (the Taylor-Green vortex stopped at 0.14 L/U). The evolved pressure answers
//! only to the divergence of the velocity, so the density is left to give the particles' volumes.

/// α of `ν_e = α h c / 8` (Ramachandran & Puri 2019 found 0.5 good from Re 0.0125 to 10⁴).
pub const ALPHA: f64 = 0.5;

/// The pressure diffusivity `ν_e = α h c / 8`, m²/s.
pub fn diffusivity(h: f64, sound_speed: f64) -> f64 {
    ALPHA * h * sound_speed / 8.0
}

/// One neighbour's contribution to `m_i ∇²p_i`: `ρ̄_ij (V_i² + V_j²) (W'/r) (p_i - p_j)`.
#[inline(always)]
pub fn damping(rho_i: f64, rho_j: f64, v2_i: f64, v2_j: f64, dw_over_r: f64, p_i: f64, p_j: f64) -> f64 {
    2.0 * rho_i * rho_j / (rho_i + rho_j) * (v2_i + v2_j) * dw_over_r * (p_i - p_j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernels::{Kernel, KernelKind};
    use glam::DVec2;

    #[test]
    fn damping_levels_the_pressure_and_conserves_its_total() {
        // A higher pressure than the neighbour's falls; the pair exchanges equal and opposite
        // amounts (equal masses), so the damping conserves the total.
        let a = damping(1000.0, 1010.0, 1.0, 1.1, -2.0, 5.0, 3.0);
        let b = damping(1010.0, 1000.0, 1.1, 1.0, -2.0, 3.0, 5.0);
        assert!(a < 0.0);
        assert!((a + b).abs() < 1e-12 * a.abs());
    }

    #[test]
    fn the_damping_is_the_laplacian_on_a_lattice() {
        // p = x² on a square lattice, spacing dx, h = dx: ∇²p = 2 everywhere.
        let dx = 0.1;
        let kernel = Kernel::new(KernelKind::Quintic, dx, 2);
        let rho = 1000.0;
        let vol = dx * dx;
        let mass = rho * vol;
        let n = (kernel.support() / dx).ceil() as i64 + 1;
        let xi = DVec2::new(0.3, -0.2);
        let mut lap = 0.0;
        for a in -n..=n {
            for b in -n..=n {
                let xj = xi + DVec2::new(a as f64, b as f64) * dx;
                let r = (xi - xj).length();
                if r == 0.0 || r >= kernel.support() {
                    continue;
                }
                let dwr = kernel.dw(r) / r;
                lap += damping(rho, rho, vol * vol, vol * vol, dwr, xi.x * xi.x, xj.x * xj.x);
            }
        }
        assert!((lap / mass - 2.0).abs() < 0.01 * 2.0, "{}", lap / mass);
    }
}

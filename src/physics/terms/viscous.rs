//! Viscous force (Hu & Adams 2006; seed Eq. 8):
//! `a_i = (1/m_i) Σ_j η̄_ij (V_i² + V_j²) (W'_ij / r_ij) v_ij`, with the harmonic mean
//! `η̄ = 2 η_i η_j / (η_i + η_j)`, which keeps shear stress continuous across an interface.
//! Since `W' <= 0` it slows `i` when it is faster than `j`. Wall particles carry `η = 0` and take
//! their fluid partner's viscosity.

use super::{Inputs, PairTerm};
use crate::math::Vector;

/// Harmonic mean of two viscosities.
#[inline(always)]
pub fn mean_viscosity(eta_i: f64, eta_j: f64) -> f64 {
    2.0 * eta_i * eta_j / (eta_i + eta_j)
}

/// The pair viscosity: the harmonic mean, or the fluid partner's where one side is a wall (η = 0).
#[inline(always)]
pub fn pair_viscosity(a: f64, b: f64) -> f64 {
    // Equal viscosities need no mean.
    if a == b || b == 0.0 {
        a
    } else if a == 0.0 {
        b
    } else {
        mean_viscosity(a, b)
    }
}

/// The contribution of pair (i, j) to `m_i a_i`, with `dw_over_r = W'/r` and `dv = v_i - v_j`.
#[inline(always)]
pub fn pair<V: Vector>(eta: f64, vi2_plus_vj2: f64, dw_over_r: f64, dv: V) -> V {
    dv * (eta * vi2_plus_vj2 * dw_over_r)
}

/// The values of one particle the viscous term reads.
#[derive(Copy, Clone, Debug)]
pub struct ViscousValues<V> {
    vd: V,
    v2: f64,
    eta: f64,
}

/// The viscous term; reads the dissipative velocity, `V²` and `η`.
#[derive(Copy, Clone, Debug, Default)]
pub struct Viscous;

impl<V: Vector> PairTerm<V> for Viscous {
    type Packed = ViscousValues<V>;
    #[inline(always)]
    fn pack(&self, x: &Inputs<V>, i: usize) -> ViscousValues<V> {
        ViscousValues { vd: x.vdis[i], v2: x.v2[i], eta: x.eta[i] }
    }
    #[inline(always)]
    fn pair(&self, a: &ViscousValues<V>, b: &ViscousValues<V>, _dr: V, dw_over_r: f64) -> V {
        pair(pair_viscosity(a.eta, b.eta), a.v2 + b.v2, dw_over_r, a.vd - b.vd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::terms::test_support::assert_antisymmetric;
    use glam::DVec2;

    #[test]
    fn antisymmetric() {
        assert_antisymmetric(Viscous);
    }

    #[test]
    fn slows_the_faster_particle_and_keeps_the_wall_partner_viscosity() {
        let f = pair(pair_viscosity(1e-3, 0.0), 2.0, -1.0, DVec2::new(1.0, 0.0));
        assert!(f.x < 0.0);
        assert_eq!(pair_viscosity(0.0, 2.0), 2.0);
        assert!((pair_viscosity(1.0, 3.0) - 1.5).abs() < 1e-15);
    }

    #[test]
    fn no_force_between_equal_velocities() {
        assert_eq!(pair(1.0, 1.0, -1.0, DVec2::ZERO), DVec2::ZERO);
    }
}

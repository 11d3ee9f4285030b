//! Pressure gradient (Hu & Adams 2006; seed Eq. 7):
//! `a_i = -(1/m_i) Σ_j (p_i V_i² + p_j V_j²) W'_ij e_ij`. Antisymmetric in i and j, so momentum is
//! conserved pair by pair.
//!
//! With the evolved pressure (`pressure edac`) the local mean pressure is taken out first (Basa,
//! Quinlan & Lastiwka 2009, as Ramachandran & Puri 2019 do for internal flows):
//! `a_i = -(1/m_i) Σ_j ((p_i - p̄_i) V_i² + (p_j - p̄_i) V_j²) W'_ij e_ij`, `p̄_i` the mean of `p` over
//! `i` and its neighbours. Where the particles are not a regular lattice `Σ_j (V_i² + V_j²) ∇W_ij`
//! is not zero, and with the pressure level `p̄` in front of it that is a force of the arrangement,
//! not of the flow; without it the Taylor-Green vortex keeps 0.87 of its kinetic energy at 0.13 L/U
//! (0.4 at one decay time), with it 1.000-1.029 over the decay time. The price: the pair force is no
//! longer antisymmetric, so momentum is conserved only to the discretisation's accuracy.

use super::{Inputs, PairTerm};
use crate::math::Vector;

/// The contribution of pair (i, j) to `m_i a_i`: `-(p_i V_i² + p_j V_j²) W' e_ij`, with
/// `dw_over_r = W'/r` and `dr = r_i - r_j`.
#[inline(always)]
pub fn pair<V: Vector>(pi_vi2: f64, pj_vj2: f64, dw_over_r: f64, dr: V) -> V {
    dr * (-(pi_vi2 + pj_vj2) * dw_over_r)
}

/// The pressure term; reads `p V²`.
#[derive(Copy, Clone, Debug, Default)]
pub struct PressureGradient;

impl<V: Vector> PairTerm<V> for PressureGradient {
    const NAME: &'static str = "pressure_gradient";
    type Packed = f64;
    #[inline(always)]
    fn pack(&self, x: &Inputs<V>, i: usize) -> f64 {
        x.pv2[i]
    }
    #[inline(always)]
    fn pair(&self, a: &f64, b: &f64, dr: V, dw_over_r: f64) -> V {
        pair(*a, *b, dw_over_r, dr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::terms::test_support::assert_antisymmetric;
    use glam::DVec2;

    #[test]
    fn antisymmetric() {
        assert_antisymmetric(PressureGradient);
    }

    #[test]
    fn repels_at_positive_pressure() {
        // W' < 0: positive pressure pushes i away from j (along r_i - r_j).
        let f = pair(1.0, 1.0, -1.0, DVec2::new(1.0, 0.0));
        assert!(f.x > 0.0 && f.y == 0.0);
    }
}

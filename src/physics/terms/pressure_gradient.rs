//! Pressure gradient (Hu & Adams 2006; seed Eq. 7):
//! `a_i = -(1/m_i) Σ_j (p_i V_i² + p_j V_j²) W'_ij e_ij`. Antisymmetric in i and j, so momentum is
//! conserved pair by pair.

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

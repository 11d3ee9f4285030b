//! Pressure gradient (Hu & Adams 2006; seed Eq. 7):
//! `a_i = -(1/m_i) Σ_j (p_i V_i² + p_j V_j²) W'_ij e_ij`. Antisymmetric in i and j, so momentum is
//! conserved pair by pair.

use crate::math::Vector;

/// The contribution of pair (i, j) to `m_i a_i`: `-(p_i V_i² + p_j V_j²) W' e_ij`, with
/// `dw_over_r = W'/r` and `dr = r_i - r_j`.
#[inline(always)]
pub fn pair<V: Vector>(pi_vi2: f64, pj_vj2: f64, dw_over_r: f64, dr: V) -> V {
    dr * (-(pi_vi2 + pj_vj2) * dw_over_r)
}

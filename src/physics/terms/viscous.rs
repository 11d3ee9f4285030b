//! Viscous force (Hu & Adams 2006; seed Eq. 8):
//! `a_i = (1/m_i) Σ_j η̄_ij (V_i² + V_j²) (W'_ij / r_ij) v_ij`, with the harmonic mean
//! `η̄ = 2 η_i η_j / (η_i + η_j)`, which keeps shear stress continuous across an interface.
//! Since `W' <= 0` it slows `i` when it is faster than `j`.

use crate::math::Vector;

/// Harmonic mean of two viscosities.
#[inline(always)]
pub fn mean_viscosity(eta_i: f64, eta_j: f64) -> f64 {
    2.0 * eta_i * eta_j / (eta_i + eta_j)
}

/// The contribution of pair (i, j) to `m_i a_i`, with `dw_over_r = W'/r` and `dv = v_i - v_j`.
#[inline(always)]
pub fn pair<V: Vector>(eta: f64, vi2_plus_vj2: f64, dw_over_r: f64, dv: V) -> V {
    dv * (eta * vi2_plus_vj2 * dw_over_r)
}

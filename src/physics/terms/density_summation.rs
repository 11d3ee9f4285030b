//! Number-density summation (Hu & Adams 2006; seed Eq. 6): `σ_i = Σ_j W_ij` over fluid and wall
//! neighbours, self included; `V_i = 1/σ_i`, `ρ_i = m_i σ_i`. Only the neighbours' number enters, so
//! density may jump across a phase interface and mass is exact by construction.

/// Density from number density and mass.
#[inline]
pub fn density(mass: f64, sigma: f64) -> f64 {
    mass * sigma
}

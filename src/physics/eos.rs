//! Equations of state (physics.md, seed Eqs. 2-3) and their inverses, which the wall boundary
//! condition needs to turn an extrapolated pressure back into a density.

/// Equation of state.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum EosKind {
    /// `p = c² (ρ - ρ0) + p_b`
    Linear,
    /// `p = (c² ρ0 / γ) [(ρ/ρ0)^γ - 1] + p_b`
    Tait {
        /// Exponent (default 7).
        gamma: f64,
    },
}

/// Equation of state with its constants (SI).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Eos {
    /// Linear or Tait.
    pub kind: EosKind,
    /// Sound speed c, m/s.
    pub sound_speed: f64,
    /// Background pressure p_b, Pa.
    pub background_pressure: f64,
}

/// Pressure from density.
#[inline]
pub fn pressure(eos: &Eos, rho0: f64, rho: f64) -> f64 {
    let c2 = eos.sound_speed * eos.sound_speed;
    match eos.kind {
        EosKind::Linear => c2 * (rho - rho0) + eos.background_pressure,
        EosKind::Tait { gamma } => c2 * rho0 / gamma * ((rho / rho0).powf(gamma) - 1.0) + eos.background_pressure,
    }
}

/// Density from pressure (the inverse of [`pressure`]). Pressures below the EOS's floor (Tait's
/// `-c²ρ0/γ + p_b`) are clamped to a tiny positive density rather than producing NaN.
#[inline]
pub fn density(eos: &Eos, rho0: f64, p: f64) -> f64 {
    let c2 = eos.sound_speed * eos.sound_speed;
    match eos.kind {
        EosKind::Linear => (rho0 + (p - eos.background_pressure) / c2).max(1e-6 * rho0),
        EosKind::Tait { gamma } => {
            let base = 1.0 + gamma * (p - eos.background_pressure) / (c2 * rho0);
            rho0 * base.max(1e-12).powf(1.0 / gamma)
        }
    }
}

/// Stored compression energy per unit mass, `∫_{ρ0}^{ρ} p(ρ')/ρ'² dρ'` (the work done on the fluid
/// compressing it from ρ0 to ρ): the energy bookkeeping's elastic term.
pub fn compression_energy(eos: &Eos, rho0: f64, rho: f64) -> f64 {
    let c2 = eos.sound_speed * eos.sound_speed;
    let pb = eos.background_pressure;
    match eos.kind {
        // p = c² (ρ' - ρ0) + p_b
        EosKind::Linear => c2 * ((rho / rho0).ln() + rho0 / rho - 1.0) + pb * (1.0 / rho0 - 1.0 / rho),
        // p = B ((ρ'/ρ0)^γ - 1) + p_b, B = c² ρ0 / γ
        EosKind::Tait { gamma } => {
            let b = c2 * rho0 / gamma;
            b / rho0.powf(gamma) * (rho.powf(gamma - 1.0) - rho0.powf(gamma - 1.0)) / (gamma - 1.0)
                + (pb - b) * (1.0 / rho0 - 1.0 / rho)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_round_trips() {
        for kind in [EosKind::Linear, EosKind::Tait { gamma: 7.0 }] {
            let eos = Eos { kind, sound_speed: 2.5e-4, background_pressure: 0.01 };
            for rho in [990.0, 1000.0, 1012.5] {
                let p = pressure(&eos, 1000.0, rho);
                assert!((density(&eos, 1000.0, p) - rho).abs() < 1e-9 * rho);
            }
            assert!((pressure(&eos, 1000.0, 1000.0) - 0.01).abs() < 1e-15);
        }
    }

    #[test]
    fn compression_energy_is_the_integral_of_p_over_rho_squared() {
        for kind in [EosKind::Linear, EosKind::Tait { gamma: 7.0 }] {
            let eos = Eos { kind, sound_speed: 1.0, background_pressure: 3.0 };
            let (rho0, rho) = (1000.0, 1030.0);
            let n = 100_000;
            let h = (rho - rho0) / n as f64;
            let integral: f64 = (0..n)
                .map(|k| {
                    let r = rho0 + (k as f64 + 0.5) * h;
                    pressure(&eos, rho0, r) / (r * r) * h
                })
                .sum();
            let e = compression_energy(&eos, rho0, rho);
            assert!((e - integral).abs() < 1e-9 * integral.abs(), "{kind:?}: {e} vs {integral}");
            assert_eq!(compression_energy(&eos, rho0, rho0), 0.0);
        }
    }
}

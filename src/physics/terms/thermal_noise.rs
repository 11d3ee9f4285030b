//! SDPD random pair forces (Español & Revenga 2003; seed Eqs. 17-19), in the vector form that
//! satisfies fluctuation-dissipation with the viscous term in any dimension:
//! the impulse of pair `(i, j)` over a step `dt` is `sqrt(2 k_B T γ_ij dt) ξ_ij`, with
//! `γ_ij = η̄_ij (V_i² + V_j²) (-W'_ij / r_ij)` the viscous term's pair friction and `ξ_ij` a
//! standard normal `d`-vector; the particle with the smaller id receives `+`, the other `-`, so
//! momentum is conserved exactly. In 2D masses are per unit depth, and `k_B T` is divided by the
//! out-of-plane thickness (physics.md).
//!
//! `ξ_ij` is a pure function of `(seed, step, min id, max id)` (see `physics::rng`), so a run does
//! not depend on the thread count, the neighbour order or the particles' memory slots.

use super::viscous::pair_viscosity;
use crate::math::Vector;
use crate::physics::rng::{pair_gaussians, pair_gaussians_2};

/// The pair friction `γ_ij = η̄ (V_i² + V_j²) (-W'/r)` (kg/s, per unit depth in 2D), `>= 0`; the
/// viscous pair force is `-γ_ij v_ij`.
#[inline(always)]
pub fn friction(eta_i: f64, eta_j: f64, vi2_plus_vj2: f64, dw_over_r: f64) -> f64 {
    pair_viscosity(eta_i, eta_j) * vi2_plus_vj2 * (-dw_over_r)
}

/// The random impulse of one pair over a step, on the particle with id `id_i`: `amplitude ξ_ij`
/// with `amplitude = sqrt(2 k_B T γ_ij dt)`; the partner receives its negative.
#[inline(always)]
pub fn impulse<V: Vector>(seed: u64, step: u64, id_i: u32, id_j: u32, amplitude: f64) -> V {
    let sign = if id_i < id_j { amplitude } else { -amplitude };
    let mut out = V::ZERO;
    // 2D needs one Box-Muller pair of the four (the same numbers, half the transcendental work).
    if V::DIM == 2 {
        let g = pair_gaussians_2(seed, step, id_i, id_j);
        out.set(0, g[0] * sign);
        out.set(1, g[1] * sign);
    } else {
        let g = pair_gaussians(seed, step, id_i, id_j);
        for (a, g) in g.iter().enumerate().take(V::DIM) {
            out.set(a, g * sign);
        }
    }
    out
}

/// `sqrt(2 k_B T γ dt)`, with `kt` the thermal energy per unit depth in 2D.
#[inline(always)]
pub fn amplitude(kt: f64, gamma: f64, dt: f64) -> f64 {
    (2.0 * kt * gamma * dt).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};

    #[test]
    fn the_impulse_is_antisymmetric_and_keyed_by_ids_only() {
        let a: DVec2 = impulse(9, 4, 17, 5, 2.0);
        let b: DVec2 = impulse(9, 4, 5, 17, 2.0);
        assert_eq!(a, -b);
        assert!(a.length() > 0.0);
        let c: DVec2 = impulse(10, 4, 17, 5, 2.0);
        assert_ne!(a, c, "another seed, another impulse");
        let d: DVec3 = impulse(9, 4, 5, 17, 2.0);
        assert!((d.x - b.x).abs() < 1e-15 && (d.y - b.y).abs() < 1e-15 && d.z != 0.0);
    }

    #[test]
    fn friction_is_the_viscous_terms_coefficient() {
        // The viscous pair force is `η̄ (V_i² + V_j²) (W'/r) v_ij = -γ v_ij`.
        let (eta_i, eta_j, v2, dwr) = (1e-3, 3e-3, 2.5e-12, -4e9);
        let dv = DVec2::new(0.3, -0.1);
        let f = super::super::viscous::pair(pair_viscosity(eta_i, eta_j), v2, dwr, dv);
        let g = friction(eta_i, eta_j, v2, dwr);
        assert!(g > 0.0);
        assert!((f + dv * g).length() <= 1e-15 * f.length());
        assert_eq!(friction(1e-3, 0.0, v2, dwr), friction(1e-3, 1e-3, v2, dwr), "a wall takes the fluid's");
    }

    /// The variance of the summed impulse of one particle is `2 k_B T dt Σ γ` per component.
    #[test]
    fn impulse_variance_is_two_kt_gamma_dt() {
        let (kt, gamma, dt) = (4.1e-21, 3e-9, 1e-7);
        let amp = amplitude(kt, gamma, dt);
        let (mut s2, mut n) = (0.0, 0.0);
        for step in 0..40_000u64 {
            let v: DVec3 = impulse(3, step, 1, 2, amp);
            s2 += v.length_squared();
            n += 3.0;
        }
        let var = s2 / n;
        assert!((var / (2.0 * kt * gamma * dt) - 1.0).abs() < 0.02, "{var}");
    }
}

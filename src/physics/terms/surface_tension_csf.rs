//! Surface tension by the continuum surface force in stress form (Hu & Adams 2006; seed Eqs. 14-16).
//!
//! From the colour gradients `∇C_i^{kl}` of particle `i` (phase `k`) towards each other phase `l`
//! (or empty space) with coefficient `α^{kl}`:
//! `Π_i = Σ_l α^{kl} / |∇C^{kl}| ( (1/d) I |∇C^{kl}|² - ∇C^{kl} ⊗ ∇C^{kl} )`, zero where `∇C = 0`,
//! and the pair acceleration `a_i = (1/m_i) Σ_j (Π_i V_i² + Π_j V_j²) · W'_ij e_ij` (the seed prints
//! `v_i²` for the volumes `V_i²`). With `Π = -p I` this is the pressure term: the momentum equation
//! is `ρ dv/dt = -∇p + ∇·Π`. Across a flat interface `Π` is a tension `α |∇C| (1/d)` along it and a
//! compression `α |∇C| (1/d - 1)` across it, whose divergence integrates to the Laplace jump `α κ`.

use super::{Inputs, PairTerm};
use crate::math::Vector;

/// Below this colour-gradient magnitude (times h) a particle is taken to be off the interface.
pub const MIN_GRADIENT_H: f64 = 1e-8;

/// The stress of one phase pair from its colour gradient `g` (Hu & Adams 2006, traceless).
#[inline]
pub fn stress<V: Vector>(alpha: f64, g: V, min_gradient: f64) -> V::Mat {
    stress_with_trace(alpha, g, min_gradient, 1.0 / V::DIM as f64)
}

/// The stress on a free surface: the tangential tension `α |∇C| (I - n n)` alone.
///
/// The traceless form carries an isotropic part `-α |∇C| (1 - 1/d) I` that the pressure has to
/// balance inside the interface layer: between two phases the background pressure absorbs it, but
/// a free surface has zero pressure outside, so the layer would need a negative pressure (about
/// `α |∇C| / 2` in 2D, three times the Laplace jump of a 15-spacing drop) and falls into the
/// tensile instability. An isotropic stress that vanishes on both sides of the interface only
/// shifts the pressure inside the layer, so leaving it out keeps the Laplace jump `α κ`.
#[inline]
pub fn free_surface_stress<V: Vector>(alpha: f64, g: V, min_gradient: f64) -> V::Mat {
    stress_with_trace(alpha, g, min_gradient, 1.0)
}

#[inline]
fn stress_with_trace<V: Vector>(alpha: f64, g: V, min_gradient: f64, trace: f64) -> V::Mat {
    let m2 = g.length_squared();
    let m = m2.sqrt();
    if m <= min_gradient {
        return V::MAT_ZERO;
    }
    (V::MAT_IDENTITY * (m2 * trace) + g.outer(g) * -1.0) * (alpha / m)
}

/// The surface-tension pair term; reads `Π V²`.
#[derive(Copy, Clone, Debug, Default)]
pub struct CsfSurfaceTension;

impl<V: Vector> PairTerm<V> for CsfSurfaceTension {
    const NAME: &'static str = "surface_tension";
    type Packed = V::Mat;
    #[inline(always)]
    fn pack(&self, x: &Inputs<V>, i: usize) -> V::Mat {
        x.stress_v2[i]
    }
    #[inline(always)]
    fn pair(&self, a: &V::Mat, b: &V::Mat, dr: V, dw_over_r: f64) -> V {
        V::mat_mul(*a + *b, dr * dw_over_r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::terms::test_support::assert_antisymmetric;
    use glam::{DVec2, DVec3};

    #[test]
    fn antisymmetric() {
        assert_antisymmetric(CsfSurfaceTension);
    }

    #[test]
    fn traceless_tension_along_the_interface() {
        let g = DVec2::new(3.0, 0.0);
        let s = stress(2.0, g, 1e-12);
        // Along the interface (y): +α|g|/2; across (x): -α|g|/2; trace zero in 2D.
        assert!((DVec2::mat_get(s, 1, 1) - 3.0).abs() < 1e-12);
        assert!((DVec2::mat_get(s, 0, 0) + 3.0).abs() < 1e-12);
        assert!(DVec2::mat_get(s, 0, 1).abs() < 1e-15);
        let s3 = stress(1.0, DVec3::new(0.0, 0.0, 3.0), 1e-12);
        assert!((DVec3::mat_get(s3, 0, 0) - 1.0).abs() < 1e-12);
        assert!((DVec3::mat_get(s3, 2, 2) + 2.0).abs() < 1e-12);
        assert_eq!(stress(1.0, DVec2::ZERO, 1e-12), glam::DMat2::ZERO);
        // The free-surface form: tension along, nothing across.
        let f = free_surface_stress(2.0, g, 1e-12);
        assert!((DVec2::mat_get(f, 1, 1) - 6.0).abs() < 1e-12 && DVec2::mat_get(f, 0, 0).abs() < 1e-12);
    }

    #[test]
    fn a_uniform_stress_exerts_no_net_force_on_a_full_lattice() {
        use crate::physics::kernels::{Kernel, KernelKind};
        let kernel = Kernel::new(KernelKind::Quintic, 1.0, 2);
        let s = stress(1.0, DVec2::new(0.3, 0.4), 1e-12);
        let mut f = DVec2::ZERO;
        for i in -4..=4 {
            for j in -4..=4 {
                let d = DVec2::new(i as f64, j as f64);
                if d == DVec2::ZERO {
                    continue;
                }
                let (_, dwr) = kernel.w_and_dw_over_r(d.length());
                f += CsfSurfaceTension.pair(&s, &s, d, dwr);
            }
        }
        assert!(f.length() < 1e-12, "{f:?}");
    }
}

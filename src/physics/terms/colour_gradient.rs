//! Colour gradient between phases (Hu & Adams 2006; seed Eq. 13) and against empty space.
//!
//! For particle `i` of phase `k` and another phase `l`:
//! `∇C_i^{kl} = σ_i Σ_{j in l} (1/σ_j²) W'_ij e_ij`, pointing from `k` into `l`, of magnitude about
//! one over the interface width. Walls take no part (neutral wetting); a wall with contact angles
//! mirrors the resulting stress instead (`wall_adhesion`).
//!
//! On a free surface there are no particles of the other side to sum over. The gradient towards
//! empty space is taken from the deficit of the fluid's own colour field instead:
//! `∇C_i^{k∅} = -σ_i Σ_{j ≠ i} (1/σ_j²) W'_ij e_ij` over every neighbour, fluid of any phase and
//! wall. In a full support `Σ_j (1/σ_j²) W'_ij e_ij ≈ 0`, so this is exactly the two-phase formula
//! as if the empty side were filled with particles of the same number density: the same interface
//! width and magnitude, and so the same stress and the same Laplace pressure, where a wall or
//! another phase fills the support it vanishes.

use crate::math::Vector;

/// One neighbour's contribution to the sum `Σ_j (1/σ_j²) W'_ij e_ij`, with `dr = r_i - r_j` and
/// `dw_over_r = W'/r` (so `W' e_ij = dw_over_r dr`).
#[inline(always)]
pub fn term<V: Vector>(sigma_j: f64, dw_over_r: f64, dr: V) -> V {
    dr * (dw_over_r / (sigma_j * sigma_j))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernels::{Kernel, KernelKind};
    use glam::DVec2;

    /// A flat interface at x = 0 between phase k (x < 0) and l (x > 0) on a unit lattice: the
    /// gradient at a k particle next to it points into l (+x), has no y component, and its
    /// integral across the interface is one (the colour jumps from 0 to 1).
    #[test]
    fn points_across_a_flat_interface_with_unit_jump() {
        let dx = 1.0;
        let kernel = Kernel::new(KernelKind::Quintic, dx, 2);
        let sigma = {
            let mut s = 0.0;
            for i in -6..=6 {
                for j in -6..=6 {
                    s += kernel.w(DVec2::new(i as f64, j as f64).length() * dx);
                }
            }
            s
        };
        // Column offsets x = (c + 0.5) dx, c in -6..6: k for c < 0.
        let grad_at = |ci: i32, empty: bool| {
            let xi = DVec2::new((ci as f64 + 0.5) * dx, 0.0);
            let mut g = DVec2::ZERO;
            for c in -8..8 {
                for j in -6..=6 {
                    let xj = DVec2::new((c as f64 + 0.5) * dx, j as f64 * dx);
                    let d = xi - xj;
                    let r = d.length();
                    if r == 0.0 {
                        continue;
                    }
                    let (_, dwr) = kernel.w_and_dw_over_r(r);
                    let other = c >= 0;
                    if empty {
                        // Only phase k exists; the empty side has no particles.
                        if !other {
                            g -= term(sigma, dwr, d);
                        }
                    } else if other {
                        g += term(sigma, dwr, d);
                    }
                }
            }
            g * sigma
        };
        let mut integral = 0.0;
        for ci in -4..0 {
            let g = grad_at(ci, false);
            assert!(g.x >= 0.0 && g.y.abs() < 1e-12, "{g:?}");
            integral += g.x * dx;
            // The free-surface form gives the same gradient where the empty side would be l.
            let ge = grad_at(ci, true);
            assert!((ge - g).length() <= 1e-9 / dx, "{ge:?} vs {g:?}");
        }
        assert!(grad_at(-1, false).x > grad_at(-2, false).x);
        // Half the jump lies on the k side.
        assert!((integral - 0.5).abs() < 0.02, "integral {integral}");
    }
}

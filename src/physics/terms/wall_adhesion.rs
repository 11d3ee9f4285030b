//! Wetting: the walls' tensions with the phases as stresses along the walls, and the walls as
//! mirrors of the interface stress (Young's law in the stress form of Hu & Adams 2006).
//!
//! A contact angle `θ` (through phase `a`, against `b`, with surface tension `α`) fixes the wall's
//! tensions with the two phases up to a common constant: `γ_b - γ_a = α cos θ` (Young). Each wall
//! carries `γ_k ≥ 0` per phase (`Wall::adhesion`, the least zero). Two stresses make the contact
//! line feel that balance:
//!
//! - the wall-fluid tension, along the wall only, carried by the fluid: for fluid particle `i` of
//!   phase `k`, `G_i = 2 σ_i Σ_{w wall} γ_k(w) (1/σ_w²) W'_iw e_iw` (its colour gradient towards the
//!   walls, weighted by each wall's tension with `k`; the factor 2 because only the fluid's half of
//!   the transition has particles, as on a free surface) and `Π_i = |G_i| (I - Ĝ ⊗ Ĝ)`. Along a
//!   wall wetted by one phase it is uniform and exerts nothing; where the wetting phase changes its
//!   divergence is a line force `γ_b - γ_a` along the wall;
//! - the interface stress mirrored into the wall: wall particle `w` takes `Π_w = R Π̄ R`, the
//!   Shepard average `Π̄` of its fluid neighbours' interface stress reflected by `R = I - 2 n ⊗ n`
//!   across the wall (`n` towards the fluid, from `Σ_f W'_wf e_wf`). A wall that takes no part
//!   leaves the fluid's stress ending at the wall, and the pairs across the surface then hand part
//!   of the interface's tangential pull to the wall; against its mirror image the interface's
//!   pair sums have no tangential part across the surface, and the fluid keeps the whole pull.
//!
//! Both are read by the CSF pair term `(Π_i V_i² + Π_j V_j²) · W'_ij e_ij`. The tangential balance
//! at the line is then Young's `α cos θ = γ_b - γ_a`; the normal part of the pull is the wall
//! pressure's. Tangential stress only for the wall-fluid tension, because the wall cannot move:
//! the isotropic part of the traceless form would need a pressure jump inside the band.

use crate::math::Vector;
use crate::physics::terms::surface_tension_csf::free_surface_stress;

/// The wall-fluid tension stress `|G| (I - Ĝ ⊗ Ĝ)` of a (tension-weighted) gradient `G`; zero
/// below `min_gradient`.
#[inline]
pub fn stress<V: Vector>(g: V, min_gradient: f64) -> V::Mat {
    free_surface_stress(1.0, g, min_gradient)
}

/// A symmetric stress reflected across the plane of unit normal `n`: `R Π R` with
/// `R = I - 2 n ⊗ n`, that is `Π - 2 (n ⊗ q + q ⊗ n) + 4 (n·q) n ⊗ n` with `q = Π n`.
#[inline]
pub fn mirror<V: Vector>(pi: V::Mat, n: V) -> V::Mat {
    let q = V::mat_mul(pi, n);
    pi + (n.outer(q) + q.outer(n)) * -2.0 + n.outer(n) * (4.0 * n.dot(q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernels::{Kernel, KernelKind};
    use crate::physics::terms::colour_gradient;
    use crate::physics::terms::surface_tension_csf::{self, CsfSurfaceTension};
    use crate::physics::terms::PairTerm;
    use glam::{DMat2, DVec2, DVec3};

    /// The mirror of an interface's stress is the stress of the mirrored interface.
    #[test]
    fn the_mirror_reflects_the_interface() {
        let n = DVec2::new(0.6, 0.8);
        let g = DVec2::new(1.3, -0.4);
        let reflected = g - n * (2.0 * g.dot(n));
        let m = mirror(surface_tension_csf::stress(1.0, g, 1e-12), n);
        let want = surface_tension_csf::stress(1.0, reflected, 1e-12);
        for r in 0..2 {
            for c in 0..2 {
                assert!((DVec2::mat_get(m, r, c) - DVec2::mat_get(want, r, c)).abs() < 1e-12, "{m:?} vs {want:?}");
            }
        }
        let n3 = DVec3::new(0.0, 0.0, 1.0);
        let g3 = DVec3::new(0.2, 0.5, 0.9);
        let m3 = mirror(surface_tension_csf::stress(1.0, g3, 1e-12), n3);
        let w3 = surface_tension_csf::stress(1.0, DVec3::new(0.2, 0.5, -0.9), 1e-12);
        assert!((m3 - w3).abs_diff_eq(glam::DMat3::ZERO, 1e-12), "{m3:?} vs {w3:?}");
    }

    /// Lattice particles at `(c + 1/2, r + 1/2)`; rows below zero are wall.
    fn lattice(nx: i32, ny: i32, nw: i32) -> Vec<DVec2> {
        let mut pts = Vec::new();
        for c in -nx..nx {
            for r in -nw..ny {
                pts.push(DVec2::new(c as f64 + 0.5, r as f64 + 0.5));
            }
        }
        pts
    }

    /// A wall below y = 0 on a unit lattice, fluid above, wetted by `a` (x < 0, tension `γ`) and
    /// `b` (x > 0, none), the fluid carrying the band and the wall its mirror image. The tension
    /// under `a` pulls the contact line into `a`: the fluid near the line feels `-γ x̂` (measured:
    /// 1.0014 γ; without the mirror 0.80 γ, the pairs across the wall's surface seeing half the
    /// band), nothing across the wall, and nothing well away from the line.
    #[test]
    fn the_contact_line_feels_the_jump_of_the_wall_tension() {
        let gamma = 0.7;
        let kernel = Kernel::new(KernelKind::Quintic, 1.0, 2);
        let pts = lattice(40, 8, 4);
        let wall = |p: DVec2| p.y < 0.0;
        let in_a = |p: DVec2| p.x < 0.0;
        // The lattice's number density, at a particle.
        let sigma = pts.iter().map(|p| kernel.w((*p - DVec2::splat(0.5)).length())).sum::<f64>();
        let v2 = 1.0 / (sigma * sigma);
        let near = |p: DVec2| {
            pts.iter().copied().enumerate().filter(move |&(_, q)| q != p && (p - q).length() < kernel.support())
        };
        let fluid: Vec<DMat2> = pts
            .iter()
            .map(|&p| {
                if wall(p) || !in_a(p) {
                    return DMat2::ZERO;
                }
                let mut g = DVec2::ZERO;
                for (_, q) in near(p).filter(|&(_, q)| wall(q)) {
                    let (_, dwr) = kernel.w_and_dw_over_r((p - q).length());
                    g += colour_gradient::term(sigma, dwr, p - q);
                }
                stress(g * (2.0 * gamma * sigma), 1e-12) * v2
            })
            .collect();
        // Wall particles: the mirror of their fluid neighbours' Shepard average.
        let pi: Vec<DMat2> = pts
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                if !wall(p) {
                    return fluid[i];
                }
                let (mut sum, mut weight) = (DMat2::ZERO, 0.0);
                for (j, q) in near(p).filter(|&(_, q)| !wall(q)) {
                    let w = kernel.w((p - q).length());
                    sum += fluid[j] * w;
                    weight += w;
                }
                mirror(sum * (1.0 / weight), DVec2::Y)
            })
            .collect();
        let force_in = |lo: f64, hi: f64| {
            let mut f = DVec2::ZERO;
            for (i, &p) in pts.iter().enumerate().filter(|(_, &p)| !wall(p) && p.x > lo && p.x < hi) {
                for (j, q) in near(p) {
                    let (_, dwr) = kernel.w_and_dw_over_r((p - q).length());
                    f += CsfSurfaceTension.pair(&pi[i], &pi[j], p - q, dwr);
                }
            }
            f
        };
        let line = force_in(-10.0, 10.0);
        assert!((line.x / gamma + 1.0).abs() < 0.01, "line force {line:?}");
        assert!(line.y.abs() < 1e-9 * gamma, "line force {line:?}");
        let far = force_in(-30.0, -15.0);
        assert!(far.length() < 1e-9, "away from the line {far:?}");
    }
}

//! Viscous force (Hu & Adams 2006; seed Eq. 8):
//! `a_i = (1/m_i) Σ_j η̄_ij (V_i² + V_j²) (W'_ij / r_ij) v_ij`, with the harmonic mean
//! `η̄ = 2 η_i η_j / (η_i + η_j)`, which keeps shear stress continuous across an interface.
//! Since `W' <= 0` it slows `i` when it is faster than `j`. Wall particles carry `η = 0` and take
//! their fluid partner's viscosity.
//!
//! Renormalised (`run { viscous_operator renormalised }`): each pair's `W'/r` is scaled by
//! `c_ij = ½ e_ij·(A_i + A_j)·e_ij` (a wall pair takes its fluid particle's `A`), with the
//! symmetric `A_i` that makes the particle's operator exact for every quadratic velocity field:
//! `Σ_j w_ij (W'_ij/r_ij) (e_ij·A_i·e_ij) r_ij ⊗ r_ij = -I`, `w_ij = (V_i² + V_j²)/(2 V_i)`.
//! The pair weight stays symmetric, so momentum is conserved and the noise (which takes the same
//! friction) keeps fluctuation-dissipation. Why: on a lattice whose rows slide past each other
//! (every laminar shear flow), the standard operator's shear viscosity between two rows depends
//! on their offset, by 0.13% peak to peak for the quintic at `h = dx` (rows one spacing apart;
//! 0.05% two apart), and a Poiseuille flow samples those offsets as its rows slide: the flux drifts
//! by ~0.1% over the seconds a row takes to slide a spacing. The per-particle renormalisation
//! removes that to the order of the offset's change from one row to the next.

use super::{Inputs, PairTerm};
use crate::math::Vector;

/// Where the renormalisation would move a particle's operator by more than this (Frobenius norm of
/// `A - I`) it fades out, linearly to none at twice this: a truncated support (a free surface) or a
/// disordered neighbourhood is not what it corrects, and an uncapped `A` would raise the
/// viscous stiffness there. The largest factor it applies is therefore `1 + RENORMALISATION_FULL`.
pub const RENORMALISATION_FULL: f64 = 0.1;

/// The largest pair factor `c_ij` the renormalisation applies: the viscous time-step limit
/// shrinks by it.
pub const RENORMALISATION_MAX_FACTOR: f64 = 1.0 + RENORMALISATION_FULL;

/// The entries `(a, b)`, `a <= b`, of a symmetric tensor in dimension `dim`.
fn voigt(dim: usize) -> &'static [(usize, usize)] {
    if dim == 2 {
        &[(0, 0), (1, 1), (0, 1)]
    } else {
        &[(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    }
}

/// The fourth moment `K_pq = Σ_j w_ij (W'/r) r_a r_b r_c r_d / r²` of one particle's neighbours
/// (`p = (a, b)`, `q = (c, d)`, off-diagonal `q` counted twice), from which its renormalisation
/// tensor is solved.
#[derive(Copy, Clone, Debug)]
pub struct FourthMoment {
    /// The upper triangle of `Σ w (W'/r) q_p q_q / r²`, `q` the Voigt products `r_a r_b`.
    m: [f64; 21],
}

impl Default for FourthMoment {
    fn default() -> Self {
        FourthMoment { m: [0.0; 21] }
    }
}

/// The first `M` entries of a [`FourthMoment`] (6 in 2D, 21 in 3D), for a pass that sums the
/// moments of many particles at once.
#[derive(Copy, Clone, Debug)]
pub struct MomentEntries<const M: usize>(pub [f64; M]);

impl<const M: usize> Default for MomentEntries<M> {
    fn default() -> Self {
        MomentEntries([0.0; M])
    }
}

impl<const M: usize> std::ops::AddAssign for MomentEntries<M> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        for (a, b) in self.0.iter_mut().zip(o.0) {
            *a += b;
        }
    }
}

impl FourthMoment {
    /// The moment whose upper triangle starts with `e`.
    pub fn from_entries(e: &[f64]) -> Self {
        let mut m = [0.0; 21];
        m[..e.len()].copy_from_slice(e);
        FourthMoment { m }
    }

    /// The entries [`FourthMoment::add`] would add for neighbour `d` with `weight` (`M` = 6 in
    /// 2D, 21 in 3D), the same products in the same order.
    #[inline(always)]
    pub fn contribution<V: Vector, const M: usize>(d: V, weight: f64) -> MomentEntries<M> {
        let s = weight / d.length_squared();
        let mut out = [0.0; M];
        let (q, n) = if V::DIM == 2 {
            let (x, y) = (d.get(0), d.get(1));
            ([x * x, y * y, x * y, 0.0, 0.0, 0.0], 3)
        } else {
            let (x, y, z) = (d.get(0), d.get(1), d.get(2));
            ([x * x, y * y, z * z, y * z, x * z, x * y], 6)
        };
        let mut k = 0;
        for a in 0..n {
            let sa = s * q[a];
            for &qb in &q[a..n] {
                if k < M {
                    out[k] = sa * qb;
                }
                k += 1;
            }
        }
        MomentEntries(out)
    }

    /// Adds neighbour `j` at `d = r_i - r_j` with `weight = w_ij W'_ij / r_ij`.
    #[inline(always)]
    pub fn add<V: Vector>(&mut self, d: V, weight: f64) {
        let s = weight / d.length_squared();
        if V::DIM == 2 {
            let (x, y) = (d.get(0), d.get(1));
            self.accumulate::<3>([x * x, y * y, x * y, 0.0, 0.0, 0.0], s);
        } else {
            let (x, y, z) = (d.get(0), d.get(1), d.get(2));
            self.accumulate::<6>([x * x, y * y, z * z, y * z, x * z, x * y], s);
        }
    }

    #[inline(always)]
    fn accumulate<const N: usize>(&mut self, q: [f64; 6], s: f64) {
        let mut k = 0;
        for a in 0..N {
            let sa = s * q[a];
            for &qb in &q[a..N] {
                self.m[k] += sa * qb;
                k += 1;
            }
        }
    }

    /// The system matrix `K_pq = M_pq`, off-diagonal `q` counted twice (they stand for two
    /// entries of `A`).
    #[allow(clippy::needless_range_loop)] // (a, b) index both triangles at once
    fn matrix(&self, n: usize, dim: usize) -> [[f64; 6]; 6] {
        let mut k = [[0.0; 6]; 6];
        let mut at = 0;
        for a in 0..n {
            for b in a..n {
                let m = self.m[at];
                at += 1;
                k[a][b] = m * if b < dim { 1.0 } else { 2.0 };
                k[b][a] = m * if a < dim { 1.0 } else { 2.0 };
            }
        }
        k
    }

    /// The renormalisation tensor `A` (faded towards `I` where far from it, see
    /// [`RENORMALISATION_FULL`]); `I` where the system is singular.
    pub fn tensor<V: Vector>(&self) -> V::Mat {
        let v = voigt(V::DIM);
        let n = v.len();
        let mut k = self.matrix(n, V::DIM);
        let mut rhs = [0.0; 6];
        for (p, &(a, b)) in v.iter().enumerate() {
            rhs[p] = if a == b { -1.0 } else { 0.0 };
        }
        let Some(x) = crate::math::solve_small(&mut k, &mut rhs, n) else { return V::MAT_IDENTITY };
        // `A - I` in Voigt order; its Frobenius norm counts each off-diagonal entry twice.
        let mut e = [0.0; 6];
        for (p, &(a, b)) in v.iter().enumerate() {
            e[p] = x[p] - if a == b { 1.0 } else { 0.0 };
        }
        let deviation =
            v.iter().zip(&e).map(|(&(a, b), e)| if a == b { e * e } else { 2.0 * e * e }).sum::<f64>().sqrt();
        let share = ((2.0 * RENORMALISATION_FULL - deviation) / RENORMALISATION_FULL).clamp(0.0, 1.0);
        let unit = |a: usize| {
            let mut u = V::ZERO;
            u.set(a, 1.0);
            u
        };
        let mut m = V::MAT_IDENTITY;
        for (&(a, b), &e) in v.iter().zip(&e) {
            let t = if a == b { unit(a).outer(unit(a)) } else { unit(a).outer(unit(b)) + unit(b).outer(unit(a)) };
            m = m + t * (e * share);
        }
        m
    }
}

/// The pair factor `c_ij` from the two particles' tensors at `d = r_i - r_j`; a wall (`η = 0`)
/// takes its fluid partner's.
#[inline(always)]
pub fn renormalisation<V: Vector>(eta_i: f64, eta_j: f64, a_i: V::Mat, a_j: V::Mat, d: V) -> f64 {
    let q = |m: V::Mat| d.dot(V::mat_mul(m, d));
    let r2 = d.length_squared();
    if eta_j == 0.0 {
        q(a_i) / r2
    } else if eta_i == 0.0 {
        q(a_j) / r2
    } else {
        0.5 * (q(a_i) + q(a_j)) / r2
    }
}

/// Harmonic mean of two viscosities.
#[inline(always)]
pub fn mean_viscosity(eta_i: f64, eta_j: f64) -> f64 {
    2.0 * eta_i * eta_j / (eta_i + eta_j)
}

/// The pair viscosity: the harmonic mean, or the fluid partner's where one side is a wall (η = 0).
#[inline(always)]
pub fn pair_viscosity(a: f64, b: f64) -> f64 {
    // Equal viscosities need no mean.
    if a == b || b == 0.0 {
        a
    } else if a == 0.0 {
        b
    } else {
        mean_viscosity(a, b)
    }
}

/// The contribution of pair (i, j) to `m_i a_i`, with `dw_over_r = W'/r` and `dv = v_i - v_j`.
#[inline(always)]
pub fn pair<V: Vector>(eta: f64, vi2_plus_vj2: f64, dw_over_r: f64, dv: V) -> V {
    dv * (eta * vi2_plus_vj2 * dw_over_r)
}

/// The values of one particle the viscous term reads.
#[derive(Copy, Clone, Debug)]
pub struct ViscousValues<V> {
    vd: V,
    v2: f64,
    eta: f64,
}

/// The viscous term; reads the dissipative velocity, `V²` and `η`.
#[derive(Copy, Clone, Debug, Default)]
pub struct Viscous;

impl<V: Vector> PairTerm<V> for Viscous {
    const NAME: &'static str = "viscous";
    type Packed = ViscousValues<V>;
    #[inline(always)]
    fn pack(&self, x: &Inputs<V>, i: usize) -> ViscousValues<V> {
        ViscousValues { vd: x.vdis[i], v2: x.v2[i], eta: x.eta[i] }
    }
    #[inline(always)]
    fn pair(&self, a: &ViscousValues<V>, b: &ViscousValues<V>, _dr: V, dw_over_r: f64) -> V {
        pair(pair_viscosity(a.eta, b.eta), a.v2 + b.v2, dw_over_r, a.vd - b.vd)
    }
}

/// Pair `(i, j)`'s `W'/r` as the viscous friction weighs it: scaled by [`renormalisation`] where
/// the run has tensors (`a` not empty), `d()` giving `r_i - r_j`.
#[inline(always)]
pub fn friction_dw_over_r<V: Vector>(
    dw_over_r: f64,
    eta: &[f64],
    a: &[V::Mat],
    i: usize,
    j: usize,
    d: impl FnOnce() -> V,
) -> f64 {
    if a.is_empty() {
        dw_over_r
    } else {
        dw_over_r * renormalisation(eta[i], eta[j], a[i], a[j], d())
    }
}

/// The values of one particle the renormalised viscous term reads.
#[derive(Copy, Clone, Debug)]
pub struct RenormalisedValues<V: Vector> {
    plain: ViscousValues<V>,
    a: V::Mat,
}

/// The viscous term with the renormalised pair weights; reads also each particle's `A`.
#[derive(Copy, Clone, Debug, Default)]
pub struct RenormalisedViscous;

impl<V: Vector> PairTerm<V> for RenormalisedViscous {
    const NAME: &'static str = "viscous_renormalised";
    type Packed = RenormalisedValues<V>;
    #[inline(always)]
    fn pack(&self, x: &Inputs<V>, i: usize) -> RenormalisedValues<V> {
        RenormalisedValues { plain: Viscous.pack(x, i), a: x.renormalisation[i] }
    }
    #[inline(always)]
    fn pair(&self, a: &RenormalisedValues<V>, b: &RenormalisedValues<V>, dr: V, dw_over_r: f64) -> V {
        let c = renormalisation(a.plain.eta, b.plain.eta, a.a, b.a, dr);
        Viscous.pair(&a.plain, &b.plain, dr, dw_over_r * c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::terms::test_support::assert_antisymmetric;
    use glam::DVec2;

    #[test]
    fn antisymmetric() {
        assert_antisymmetric(Viscous);
    }

    #[test]
    fn slows_the_faster_particle_and_keeps_the_wall_partner_viscosity() {
        let f = pair(pair_viscosity(1e-3, 0.0), 2.0, -1.0, DVec2::new(1.0, 0.0));
        assert!(f.x < 0.0);
        assert_eq!(pair_viscosity(0.0, 2.0), 2.0);
        assert!((pair_viscosity(1.0, 3.0) - 1.5).abs() < 1e-15);
    }

    #[test]
    fn no_force_between_equal_velocities() {
        assert_eq!(pair(1.0, 1.0, -1.0, DVec2::ZERO), DVec2::ZERO);
    }

    #[test]
    fn renormalised_antisymmetric() {
        assert_antisymmetric(RenormalisedViscous);
    }

    /// The moment of particle `i` at the origin of a square lattice of spacing 1 whose rows `y = n`
    /// are shifted by `n δ` (rows sliding past each other), the weights those of uniform volumes.
    fn lattice_moment(shift: f64, keep: impl Fn(DVec2) -> bool) -> (FourthMoment, Vec<(DVec2, f64)>) {
        use crate::physics::kernels::{Kernel, KernelKind};
        let kernel = Kernel::new(KernelKind::Quintic, 1.0, 2);
        let (mut m, mut pairs) = (FourthMoment::default(), Vec::new());
        for n in -4..=4 {
            for k in -6..=6 {
                let rj = DVec2::new(k as f64 + shift * n as f64, n as f64);
                let d = -rj;
                let r = d.length();
                if r == 0.0 || r >= kernel.support() || !keep(rj) {
                    continue;
                }
                let (_, g) = kernel.w_and_dw_over_r(r);
                m.add(d, g);
                pairs.push((d, g));
            }
        }
        (m, pairs)
    }

    #[test]
    fn the_renormalised_operator_is_exact_for_quadratics_where_rows_slide() {
        for shift in [0.0, 0.13, 0.31, 0.5] {
            let (m, pairs) = lattice_moment(shift, |_| true);
            let a: glam::DMat2 = m.tensor::<DVec2>();
            let (mut plain, mut renorm) = (glam::DMat2::ZERO, glam::DMat2::ZERO);
            for &(d, g) in &pairs {
                plain += d.outer(d) * g;
                renorm += d.outer(d) * (g * d.dot(a * d) / d.length_squared());
            }
            let err = |m: glam::DMat2| {
                (m + glam::DMat2::IDENTITY).to_cols_array().iter().map(|v| v.abs()).fold(0.0, f64::max)
            };
            assert!(err(renorm) < 1e-12, "shift {shift}: {renorm:?}");
            if shift > 0.0 {
                // The standard operator's second moment depends on the rows' offset.
                let (m0, _) = lattice_moment(0.0, |_| true);
                let a0: glam::DMat2 = m0.tensor::<DVec2>();
                assert!((a.col(1).y - a0.col(1).y).abs() > 1e-4, "shift {shift}: {a:?} vs {a0:?}");
            }
        }
    }

    #[test]
    fn a_truncated_support_is_left_alone() {
        // Half the neighbours (a free surface): the solve would double the weights; it fades out.
        let (m, _) = lattice_moment(0.0, |r| r.y <= 0.0);
        let a: glam::DMat2 = m.tensor::<DVec2>();
        assert_eq!(a, glam::DMat2::IDENTITY);
        let d = DVec2::new(0.3, 0.7);
        assert_eq!(renormalisation(1.0, 0.0, a, glam::DMat2::ZERO, d), 1.0);
    }

    #[test]
    fn the_renormalisation_is_exact_in_3d_between_sliding_layers() {
        use crate::physics::kernels::{Kernel, KernelKind};
        use glam::{DMat3, DVec3};
        let kernel = Kernel::new(KernelKind::Quintic, 1.0, 3);
        let (mut m, mut pairs) = (FourthMoment::default(), Vec::new());
        for n in -4..=4 {
            for k in -6..=6 {
                for l in -6..=6 {
                    let rj = DVec3::new(k as f64 + 0.23 * n as f64, l as f64 - 0.11 * n as f64, n as f64);
                    let r = rj.length();
                    if r > 0.0 && r < kernel.support() {
                        let (_, g) = kernel.w_and_dw_over_r(r);
                        m.add(-rj, g);
                        pairs.push((-rj, g));
                    }
                }
            }
        }
        let a: DMat3 = m.tensor::<DVec3>();
        let mut renorm = DMat3::ZERO;
        for &(d, g) in &pairs {
            renorm += d.outer(d) * (g * d.dot(a * d) / d.length_squared());
        }
        let err = (renorm + DMat3::IDENTITY).to_cols_array().iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(err < 1e-12, "{renorm:?}");
        assert!(a != DMat3::IDENTITY);
    }
}

//! The implicit dissipative step: viscous friction and, with `thermal`, the SDPD random pair
//! forces over a whole step, after the conservative velocity-Verlet step.
//!
//! The friction is linear in the velocities, `M dv/dt = -L v` with `L` the pair-friction Laplacian
//! (weights `γ_ij`, see `thermal_noise::friction`), and the noise has covariance `2 k_B T L dt`.
//! Crank-Nicolson,
//! `(M + dt/2 L) v⁺ = (M - dt/2 L) v + ξ`,
//! keeps the Maxwell-Boltzmann distribution `N(0, k_B T M⁻¹)` exactly for any `dt` (with
//! `Γ = M^{-1/2} L M^{-1/2}`: `(1 - Γdt/2)² + 2Γdt = (1 + Γdt/2)²`), where explicit friction is off by
//! a fraction of order `γ dt / m`. The conservative step, then this one, is the splitting
//! "BAB O", second order as a Strang splitting up to where outputs fall.
//!
//! The system is symmetric positive definite; conjugate gradients with the mass as preconditioner
//! keep every residual's sum at zero, so momentum is conserved to round-off whatever the number of
//! iterations. Dot products sum fixed chunks in a fixed order, so the iteration count and the
//! result do not depend on the thread count. Wall neighbours enter with their no-slip velocity
//! `ṽ_w` (Adami 2012) from the velocities before the step, as a fixed bath; with noise, each fluid
//! particle sees `ṽ_w` extrapolated from its other neighbours only.

use super::decompose::{ordered_sum, sync_vec};
use super::neighbours::{for_each_row, for_each_row2, Shared};
use super::Simulation;
use crate::lower::particles::Kind;
use crate::math::Vector;
use crate::physics::terms::wall_adami2012::{no_slip_velocity, scale_of};
use crate::physics::terms::{thermal_noise, viscous};
use rayon::prelude::*;

/// Relative reduction of the residual's `M⁻¹` norm at which the iteration stops.
const TOLERANCE: f64 = 1e-8;
/// The most iterations per step (the system's condition number is `1 + dt λ_max / 2`).
const MAX_ITERATIONS: u32 = 200;
/// The most iterations per step of the non-symmetric system with walls inside.
const MAX_ITERATIONS_WALLS: u32 = 2000;
/// The fewest particles a task of the iterations' vector updates takes: each update is a few
/// flops a particle, and below this the fork-join costs more than the work (a 1024-particle
/// thermal box spent more time splitting than computing).
const MIN_LEN: usize = 4096;

/// The noise of a thermal scene.
#[derive(Copy, Clone, Debug)]
pub struct Noise {
    /// `k_B T`, divided by the out-of-plane thickness in 2D (masses are per unit depth), J (J/m).
    pub kt: f64,
    /// The stream's seed.
    pub seed: u64,
}

/// Scratch vectors and statistics of the solver.
#[derive(Clone, Debug, Default)]
pub struct Dissipation<V: Vector> {
    /// The noise, with `thermal`.
    pub noise: Option<Noise>,
    /// The walls' no-slip velocity inside the implicit system (the splitting integrator) instead
    /// of a bath fixed at the start of the step.
    pub implicit_walls: bool,
    /// The implicit weight θ: `(M + θ dt L) v⁺ = (M - (1 - θ) dt L) v + ξ`.
    pub theta: f64,
    /// Each particle's summed random impulse of the step (with noise).
    xi: Vec<V>,
    /// Per list entry: the pair friction `γ_ij`, and `W_ij`.
    gamma: Vec<f64>,
    w: Vec<f64>,
    exclusion: Vec<f64>,
    diagonal: Vec<f64>,
    wall_sums: Vec<(f64, V)>,
    r: Vec<V>,
    z: Vec<V>,
    p: Vec<V>,
    q: Vec<V>,
    rhat: Vec<V>,
    s: Vec<V>,
    t: Vec<V>,
    fill: Vec<V>,
    /// Iterations over the run.
    pub iterations: u64,
    /// The most iterations of one step.
    pub max_iterations: u32,
    /// Steps whose iteration did not reach the tolerance.
    pub unconverged: u64,
    /// The residual's norm relative to its start after the last step, where that step's
    /// iteration stopped short of the tolerance: the guard stops the run on it.
    pub last_unconverged: Option<f64>,
    /// The most iterations per step, where a caller lowered it (tests of the guard).
    pub cap: Option<u32>,
}

impl<V: Vector> Dissipation<V> {
    /// A solver for `noise` (none: friction only) by `method` (none: no dissipative step is
    /// scheduled, and this one stays empty).
    pub fn new(noise: Option<Noise>, method: Option<crate::lower::schedule::ImplicitMethod>) -> Self {
        let (implicit_walls, theta) = method.map_or((false, 1.0), |m| (m.walls_inside, m.theta));
        Dissipation { noise, implicit_walls, theta, ..Default::default() }
    }

    /// Bytes per particle held, over `n` particles.
    pub fn bytes(&self, n: usize) -> usize {
        (self.gamma.capacity() * 8
            + self.w.capacity() * 8
            + self.xi.capacity() * 8 * V::DIM
            + self.exclusion.capacity() * 8
            + self.diagonal.capacity() * 8
            + self.wall_sums.capacity() * (8 + 8 * V::DIM)
            + [&self.r, &self.z, &self.p, &self.q, &self.rhat, &self.s, &self.t, &self.fill]
                .iter()
                .map(|v| v.capacity())
                .sum::<usize>()
                * 8
                * V::DIM)
            / n.max(1)
    }
}

#[inline(always)]
fn cmul<V: Vector>(a: V, b: V) -> V {
    let mut out = V::ZERO;
    for k in 0..V::DIM {
        out.set(k, a.get(k) * b.get(k));
    }
    out
}

/// `a / b` per component, 0 where `b` is not positive (a converged or empty component).
#[inline(always)]
fn cratio<V: Vector>(a: V, b: V) -> V {
    let mut out = V::ZERO;
    for k in 0..V::DIM {
        out.set(k, if b.get(k) > 0.0 { a.get(k) / b.get(k) } else { 0.0 });
    }
    out
}

/// `a / b` per component, 0 where `b` vanishes (a breakdown of the iteration in that component).
#[inline(always)]
fn cdiv<V: Vector>(a: V, b: V) -> V {
    let mut out = V::ZERO;
    for k in 0..V::DIM {
        let b = b.get(k);
        out.set(k, if b != 0.0 && b.is_finite() { a.get(k) / b } else { 0.0 });
    }
    out
}

/// The largest component of `sqrt(now / start)`: the residual's norm relative to its start.
fn relative<V: Vector>(now: V, start: V) -> f64 {
    (0..V::DIM)
        .map(|k| if start.get(k) > 0.0 { (now.get(k) / start.get(k)).abs().sqrt() } else { 0.0 })
        .fold(0.0, f64::max)
}

/// `Σ_j γ_ij (x_i - x_j) = diag_i x_i - Σ_j γ_ij x_j` over particle `i`'s row of partners.
#[inline(always)]
fn row_laplacian<V: Vector>(row: &[u32], gamma: &[f64], diagonal: f64, x: &[V], i: usize) -> V {
    let mut s = V::ZERO;
    for (&j, &g) in row.iter().zip(gamma) {
        s += x[j as usize] * g;
    }
    x[i] * diagonal - s
}

impl<V: Vector> Simulation<V> {
    /// The implicit dissipative step over `dt` (see the module).
    pub(super) fn dissipation(&mut self, dt: f64) {
        self.ran("dissipation");
        // What the step below evaluates: the renormalised friction where the tensors exist.
        self.ran_term(if self.state.renormalisation.is_empty() { "viscous" } else { "viscous_renormalised" });
        if self.dissipation.noise.is_some() {
            self.ran_term("thermal_noise");
        }
        let before = self.energy.is_some().then(|| self.kinetic_energy());
        self.implicit_step(dt);
        if let Some(before) = before {
            let after = self.kinetic_energy();
            if let Some(e) = self.energy.as_mut() {
                e.add_implicit(before - after);
            }
        }
    }

    fn implicit_step(&mut self, dt: f64) {
        let n = self.state.len();
        let d = &mut self.dissipation;
        d.gamma.resize(self.list.len(), 0.0);
        d.w.resize(self.list.len(), 0.0);
        for v in [&mut d.r, &mut d.z, &mut d.p, &mut d.q] {
            v.resize(n, V::ZERO);
        }
        if d.implicit_walls {
            for v in [&mut d.rhat, &mut d.s, &mut d.t, &mut d.fill] {
                v.resize(n, V::ZERO);
            }
        }
        let list = &self.list;
        let (layout, comm) = (&self.layout, &*self.comm);
        let st = &mut self.state;
        let (kind, ids, mass, v2, eta) = (&st.particles.kind, &st.particles.id, &st.particles.mass, &st.v2, &st.eta);
        let (renorm, pos, cells, kernel) = (&st.renormalisation, &st.particles.pos, &self.cells, self.kernel);
        // Each entry's W and γ, computed from both sides of a pair with the same operands: the
        // two are equal, so the friction matrix is exactly symmetric.
        let s2 = kernel.support() * kernel.support();
        for_each_row2(&mut d.w, &mut d.gamma, &list.offsets, 0..n, &|i, w_row: &mut [f64], g_row: &mut [f64]| {
            for ((&j, w), g) in list.row(i).iter().zip(w_row.iter_mut()).zip(g_row.iter_mut()) {
                let j = j as usize;
                let dr = cells.delta(pos[i], pos[j]);
                let r2 = dr.length_squared();
                (*w, *g) = if r2 < s2 {
                    let (wk, dwr) = kernel.w_and_dw_over_r(r2.sqrt());
                    let dwr = viscous::friction_dw_over_r(dwr, eta, renorm, i, j, || dr);
                    (wk, thermal_noise::friction(eta[i], eta[j], v2[i] + v2[j], dwr))
                } else {
                    (0.0, 0.0)
                };
            }
        });
        let (gamma, wd) = (&d.gamma, &d.w);

        // The velocities the friction sees: the fluid's own, the walls' no-slip ṽ_w from them
        // (Adami 2012), kept as the sums `Σ W`, `Σ W v_f` of each wall particle.
        let vel = &st.particles.vel;
        d.wall_sums.resize(n, (0.0, V::ZERO));
        d.wall_sums.par_iter_mut().enumerate().for_each(|(w, sums)| {
            *sums = (0.0, V::ZERO);
            if kind[w] == Kind::Wall {
                for (f, u) in list.partners(w) {
                    sums.0 += wd[u];
                    sums.1 += vel[f] * wd[u];
                }
            }
        });
        // Fluid rows read their wall partners' sums: the halo's from their owners.
        sync_vec(layout, comm, &mut d.wall_sums);
        let wall_sums = &d.wall_sums;
        // The wall velocity that fluid particle `i` sees through pair slot `u`. With noise, `i`'s
        // own velocity is left out of the extrapolation: it would make `ṽ_w` anti-correlated with
        // `v_i`, a friction stronger than the one the noise is balanced against (the first fluid
        // rows ran 10% cold, the whole channel 1.2%).
        let noisy = d.noise.is_some();
        // The linear no-slip scale of each wall particle (Adami's 1 where not scheduled).
        let scale = &st.no_slip_scale;
        let wall_seen = |w: usize, i: usize, u: usize| {
            let (mut sw, mut sv) = wall_sums[w];
            if noisy {
                sw -= wd[u];
                sv -= vel[i] * wd[u];
            }
            let vw = vel[w];
            if sw > 1e-12 * wall_sums[w].0 {
                no_slip_velocity(vw, sw, sv, scale_of(scale, w))
            } else {
                vw
            }
        };

        // Each particle's frictions summed: the diagonal of the friction Laplacian.
        d.diagonal.resize(n, 0.0);
        d.diagonal.par_iter_mut().enumerate().for_each(|(i, diag)| {
            *diag = gamma[list.range(i)].iter().sum();
        });
        // With noise and the walls inside the system, the linear part of the no-slip velocity a
        // fluid particle sees leaves its own velocity out (as `wall_seen` does):
        // `(S - a x_i)/(W - a) = S/W - a/(W - a) (x_i - S/W)`, `a` its own weight.
        if noisy && d.implicit_walls {
            d.exclusion.resize(list.len(), 0.0);
            for_each_row(&mut d.exclusion, &list.offsets, 0..n, &|i, row: &mut [f64]| {
                for ((j, u), slot) in list.partners(i).zip(row.iter_mut()) {
                    let rest = wall_sums[j].0 - wd[u];
                    *slot = if kind[i] == Kind::Fluid && kind[j] == Kind::Wall && rest > 1e-12 * wall_sums[j].0 {
                        gamma[u] * wd[u] / rest
                    } else {
                        0.0
                    };
                }
            });
        }
        let diagonal = &d.diagonal;
        // Wall entries of `x` are zero here: the walls are a bath.
        let laplacian = |x: &[V], i: usize| row_laplacian(list.row(i), &gamma[list.range(i)], diagonal[i], x, i);
        // The random impulse of pair (i, j) on i (its partner computes the exact negative).
        let noise = d.noise;
        let step = self.steps;
        let impulse = |i: usize, j: usize, k: usize| match noise {
            Some(noise) if gamma[k] > 0.0 => {
                let amp = thermal_noise::amplitude(noise.kt, gamma[k], dt);
                thermal_noise::impulse(noise.seed, step, ids[i], ids[j], amp)
            }
            _ => V::ZERO,
        };
        // ξ: each pair's random impulse drawn once, on both particles.
        d.xi.clear();
        if noisy {
            d.xi.resize(n, V::ZERO);
            list.symmetric(Shared::new(&mut d.xi), &|i, j, k| {
                let f = impulse(i, j, k);
                Some((f, -f))
            });
        }
        let xi = &d.xi;
        // r₀ = b - A v = -dt L v (walls at ṽ) + ξ.
        d.r.par_iter_mut().enumerate().for_each(|(i, r)| {
            *r = V::ZERO;
            if kind[i] != Kind::Fluid {
                return;
            }
            let mut friction = V::ZERO;
            for (j, u) in list.partners(i) {
                let other = if kind[j] == Kind::Fluid { vel[j] } else { wall_seen(j, i, u) };
                friction += (vel[i] - other) * gamma[u];
            }
            *r = if noisy { xi[i] } else { V::ZERO } - friction * dt;
        });
        let theta = d.theta;
        let cap = d.cap;
        let (iterations, converged, ratio) = if d.implicit_walls {
            let exclusion = &d.exclusion;
            let ctx =
                System { kind, mass, list, wd, wall_sums, scale, gamma, exclusion, diagonal, theta, dt, layout, comm };
            let bufs = Buffers {
                r: &mut d.r,
                rhat: &mut d.rhat,
                p: &mut d.p,
                v: &mut d.q,
                y: &mut d.z,
                z: &mut d.s,
                t: &mut d.t,
                fill: &mut d.fill,
            };
            ctx.bicgstab(&mut st.particles.vel, bufs, cap.unwrap_or(MAX_ITERATIONS_WALLS))
        } else {
            let precondition = |r: &[V], z: &mut [V]| {
                z.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, z)| {
                    *z = if kind[i] == Kind::Fluid { r[i] / mass[i] } else { V::ZERO };
                });
            };
            precondition(&d.r, &mut d.z);
            d.p.copy_from_slice(&d.z);
            let (r, z) = (&d.r, &d.z);
            let mut rho = ordered_sum(layout, comm, |i| cmul(r[i], z[i]));
            let rho0 = rho;
            let mut iterations = 0;
            let converged = |rho: V| (0..V::DIM).all(|k| rho.get(k) <= TOLERANCE * TOLERANCE * rho0.get(k));
            while !converged(rho) && iterations < cap.unwrap_or(MAX_ITERATIONS) {
                iterations += 1;
                // The halo's search direction from its owners: the product reads neighbours.
                sync_vec(layout, comm, &mut d.p);
                let p = &d.p;
                // q = A p = M p + θ dt L p (wall rows and entries zero).
                d.q.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, q)| {
                    *q = if kind[i] == Kind::Fluid { p[i] * mass[i] + laplacian(p, i) * (theta * dt) } else { V::ZERO };
                });
                let q = &d.q;
                let pq = ordered_sum(layout, comm, |i| cmul(p[i], q[i]));
                let alpha = cratio(rho, pq);
                st.particles.vel.par_iter_mut().zip(d.r.par_iter_mut()).enumerate().with_min_len(MIN_LEN).for_each(
                    |(i, (v, r))| {
                        if kind[i] == Kind::Fluid {
                            *v += cmul(alpha, p[i]);
                            *r -= cmul(alpha, q[i]);
                        }
                    },
                );
                precondition(&d.r, &mut d.z);
                let (r, z) = (&d.r, &d.z);
                let next = ordered_sum(layout, comm, |i| cmul(r[i], z[i]));
                let beta = cratio(next, rho);
                d.p.par_iter_mut().zip(z.par_iter()).with_min_len(MIN_LEN).for_each(|(p, z)| *p = *z + cmul(beta, *p));
                rho = next;
            }
            (iterations, converged(rho), relative(rho, rho0))
        };
        d.iterations += u64::from(iterations);
        d.max_iterations = d.max_iterations.max(iterations);
        if !converged {
            d.unconverged += 1;
        }
        d.last_unconverged = (!converged).then_some(ratio);
        let vel = &st.particles.vel;
        let vmax = (0..n)
            .into_par_iter()
            .filter(|&i| kind[i] == Kind::Fluid)
            .map(|i| vel[i].length())
            .reduce(|| 0.0, f64::max);
        self.vmax = super::comm::max_f64(self.comm(), vmax);
    }
}

/// The implicit system with the walls inside: `A x = M x + θ dt L x`, where a wall partner of a
/// fluid particle enters with the linear part of its no-slip velocity, `-Σ_f W_wf x_f / Σ_f W_wf`
/// (Adami 2012). Not symmetric, hence BiCGSTAB.
struct System<'a, V: Vector> {
    kind: &'a [Kind],
    mass: &'a [f64],
    list: &'a super::neighbours::VerletList<V>,
    wd: &'a [f64],
    wall_sums: &'a [(f64, V)],
    /// Each wall particle's no-slip scale `β` (empty: Adami's 1).
    scale: &'a [f64],
    /// Per list entry: the pair friction.
    gamma: &'a [f64],
    /// Per row entry, with noise: the own-velocity exclusion `γ a / (W - a)` of a wall partner.
    exclusion: &'a [f64],
    diagonal: &'a [f64],
    theta: f64,
    dt: f64,
    /// The decomposition: halo refreshes before each product, sums over every rank.
    layout: &'a super::decompose::Layout,
    comm: &'a dyn super::comm::Comm,
}

/// The vectors of BiCGSTAB.
struct Buffers<'a, V> {
    r: &'a mut Vec<V>,
    rhat: &'a mut Vec<V>,
    p: &'a mut Vec<V>,
    v: &'a mut Vec<V>,
    y: &'a mut Vec<V>,
    z: &'a mut Vec<V>,
    t: &'a mut Vec<V>,
    fill: &'a mut Vec<V>,
}

impl<V: Vector> System<'_, V> {
    /// Jacobi: `K⁻¹ r`, zero on walls.
    fn precondition(&self, r: &[V], z: &mut [V]) {
        let scale = self.theta * self.dt;
        z.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, z)| {
            *z = if self.kind[i] == Kind::Fluid { r[i] / (self.mass[i] + scale * self.diagonal[i]) } else { V::ZERO };
        });
    }

    /// Writes the wall entries of `x`: the linear part of each wall particle's no-slip velocity,
    /// `-β Σ_f W x_f / Σ_f W`.
    fn fill_walls(&self, x: &mut [V], fill: &mut [V]) {
        let (kind, list, wd, sums) = (self.kind, self.list, self.wd, self.wall_sums);
        fill.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(w, f)| {
            *f = V::ZERO;
            if kind[w] == Kind::Wall && sums[w].0 > 0.0 {
                let mut s = V::ZERO;
                for (j, u) in list.partners(w) {
                    s += x[j] * wd[u];
                }
                *f = -s / sums[w].0 * scale_of(self.scale, w);
            }
        });
        x.par_iter_mut().zip(fill.par_iter()).enumerate().with_min_len(MIN_LEN).for_each(|(i, (x, f))| {
            if kind[i] == Kind::Wall {
                *x = *f;
            }
        });
    }

    /// `out = A x` on the fluid rows (walls filled in `x` first).
    fn apply(&self, x: &mut [V], fill: &mut [V], out: &mut [V]) {
        // The halo's fluid entries, then its walls' (filled from fluid neighbours a halo copy
        // may lack), from their owners.
        sync_vec(self.layout, self.comm, x);
        self.fill_walls(x, fill);
        sync_vec(self.layout, self.comm, x);
        let x = &*x;
        let scale = self.theta * self.dt;
        out.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, o)| {
            *o = V::ZERO;
            if self.kind[i] == Kind::Fluid {
                let (row, range) = (self.list.row(i), self.list.range(i));
                let mut l = row_laplacian(row, &self.gamma[range.clone()], self.diagonal[i], x, i);
                if !self.exclusion.is_empty() {
                    // x_j holds -β S/W for a wall partner: -c β (x_i - S/W) = -c (β x_i + x_j).
                    for (&j, &c) in row.iter().zip(&self.exclusion[range]) {
                        l -= (x[i] * scale_of(self.scale, j as usize) + x[j as usize]) * c;
                    }
                }
                *o = x[i] * self.mass[i] + l * scale;
            }
        });
    }

    /// Preconditioned BiCGSTAB (van der Vorst 1992) per component from `x` with the residual in
    /// `b.r`; returns the iterations and whether the residual's `K⁻¹` norm fell by the tolerance.
    fn bicgstab(&self, x: &mut [V], b: Buffers<'_, V>, cap: u32) -> (u32, bool, f64) {
        let sum = |f: &(dyn Fn(usize) -> V + Sync)| ordered_sum(self.layout, self.comm, f);
        let kind = self.kind;
        let fluid = |i: usize| kind[i] == Kind::Fluid;
        b.rhat.copy_from_slice(b.r);
        b.p.fill(V::ZERO);
        b.v.fill(V::ZERO);
        self.precondition(b.r, b.y);
        let norm = |r: &[V], kr: &[V]| sum(&|i| cmul(r[i], kr[i]));
        let norm0 = norm(b.r, b.y);
        let converged = |nr: V| (0..V::DIM).all(|k| nr.get(k) <= TOLERANCE * TOLERANCE * norm0.get(k));
        if converged(norm0) {
            return (0, true, 0.0);
        }
        let one = V::from_dvec3(glam::DVec3::ONE);
        let (mut rho_old, mut alpha, mut omega) = (one, one, one);
        let mut iterations = 0;
        let mut last = norm0;
        while iterations < cap {
            iterations += 1;
            let (r, rhat) = (&*b.r, &*b.rhat);
            let rho = sum(&|i| cmul(rhat[i], r[i]));
            let beta = cmul(cdiv(rho, rho_old), cdiv(alpha, omega));
            let v = &*b.v;
            b.p.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, p)| {
                *p = if fluid(i) { r[i] + cmul(beta, *p - cmul(omega, v[i])) } else { V::ZERO };
            });
            self.precondition(b.p, b.y);
            self.apply(b.y, b.fill, b.v);
            let v = &*b.v;
            alpha = cdiv(rho, sum(&|i| cmul(rhat[i], v[i])));
            // s = r - α v, kept in r.
            b.r.par_iter_mut().zip(v.par_iter()).with_min_len(MIN_LEN).for_each(|(r, v)| *r -= cmul(alpha, *v));
            self.precondition(b.r, b.z);
            self.apply(b.z, b.fill, b.t);
            let (s, t) = (&*b.r, &*b.t);
            omega = cdiv(sum(&|i| cmul(t[i], s[i])), sum(&|i| cmul(t[i], t[i])));
            let (y, z) = (&*b.y, &*b.z);
            x.par_iter_mut().enumerate().with_min_len(MIN_LEN).for_each(|(i, x)| {
                if fluid(i) {
                    *x += cmul(alpha, y[i]) + cmul(omega, z[i]);
                }
            });
            b.r.par_iter_mut().zip(t.par_iter()).with_min_len(MIN_LEN).for_each(|(r, t)| *r -= cmul(omega, *t));
            self.precondition(b.r, b.z);
            last = norm(b.r, b.z);
            if converged(last) {
                return (iterations, true, relative(last, norm0));
            }
            rho_old = rho;
        }
        (iterations, false, relative(last, norm0))
    }
}

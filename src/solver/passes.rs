//! The passes of a step, one method each. Each reads and writes named fields of the state; the
//! schedule decides which run and in what order (see `Simulation::execute`).

use super::forces;
use super::neighbours::{CellList, Rows, Shared, Sink, VerletList};
use super::{Partners, Simulation};
use crate::lower::particles::Kind;
use crate::lower::schedule::ForceTerm;
use crate::lower::schedule::NoSlip;
use crate::math::{conditioned_inverse, Vector};
use crate::physics::eos;
use crate::physics::kernels::{Kernel, CHUNK};
use crate::physics::terms::surface_tension_csf::{stress, MIN_GRADIENT_H};
use crate::physics::terms::viscous::{FourthMoment, MomentEntries};
use crate::physics::terms::wall_adami2012::{no_slip_scale, scale_of, WallSums};
use crate::physics::terms::{
    colour_gradient, continuity, density_summation, edac, pressure_gradient, wall_adhesion, Inputs,
};
use rayon::prelude::*;

/// Particle `i`'s neighbours with the kernel computed where it is used: `each(i, f)` calls
/// `f(j, r_i - r_j, W, W'/r)` for every neighbour within the support, in the row's fixed order.
#[derive(Copy, Clone)]
pub struct Pairs<'a, V: Vector> {
    list: &'a VerletList<V>,
    cells: &'a CellList,
    pos: &'a [V],
    kernel: Kernel,
    support2: f64,
}

impl<'a, V: Vector> Pairs<'a, V> {
    /// The view over a list built for `pos`.
    pub fn new(list: &'a VerletList<V>, cells: &'a CellList, pos: &'a [V], kernel: Kernel) -> Self {
        Pairs { list, cells, pos, kernel, support2: kernel.support() * kernel.support() }
    }

    /// A symmetric pass over the pairs within the support (see [`VerletList::symmetric`]):
    /// `f(i, j, r_i - r_j, W, W'/r)` returns the contributions to `i` and to `j`.
    #[inline(always)]
    pub fn symmetric<S: Sink>(
        &self,
        sink: S,
        f: impl Fn(usize, usize, V, f64, f64) -> (S::Item, S::Item) + Sync,
    ) -> u64 {
        self.list.symmetric_rows(sink, &KernelRows { pairs: *self, f })
    }

    #[inline(always)]
    pub fn each(&self, i: usize, f: impl FnMut(usize, V, f64, f64)) {
        self.within(self.pos[i], self.list.row(i), f);
    }

    /// `f(j, p - r_j, W, W'/r)` for each of `partners` within the support of `p`, in their order:
    /// the kernel of a chunk at once (vectorised), then the terms.
    #[inline(always)]
    fn within(&self, p: V, partners: &[u32], mut f: impl FnMut(usize, V, f64, f64)) {
        for chunk in partners.chunks(CHUNK) {
            let mut d = [V::ZERO; CHUNK];
            let mut r2 = [self.support2; CHUNK];
            for (k, &j) in chunk.iter().enumerate() {
                d[k] = self.cells.delta(p, self.pos[j as usize]);
                r2[k] = d[k].length_squared();
            }
            let (mut w, mut dwr) = ([0.0; CHUNK], [0.0; CHUNK]);
            self.kernel.chunk(&r2, &mut w, &mut dwr);
            for (k, &j) in chunk.iter().enumerate() {
                if r2[k] < self.support2 {
                    f(j as usize, d[k], w[k], dwr[k]);
                }
            }
        }
    }
}

/// The row visitor of [`Pairs::symmetric`]: [`Pairs::within`] over the row's upper partners.
struct KernelRows<'a, V: Vector, F> {
    pairs: Pairs<'a, V>,
    f: F,
}

impl<V: Vector, S: Sink, F: Fn(usize, usize, V, f64, f64) -> (S::Item, S::Item) + Sync> Rows<S>
    for KernelRows<'_, V, F>
{
    #[inline(always)]
    unsafe fn row(&self, i: usize, _: usize, partners: &[u32], own: &mut S::Item, shared: &S) -> u64 {
        let mut count = 0;
        self.pairs.within(self.pairs.pos[i], partners, |j, d, w, dwr| {
            let (ci, cj) = (self.f)(i, j, d, w, dwr);
            count += 1;
            S::accumulate(own, ci);
            // SAFETY: `j` is one of `partners` (the caller's guarantee).
            unsafe { shared.add(j, cj) };
        });
        count
    }
}

/// Per-side sums of the colour gradient (at most `K` sides a phase).
#[derive(Copy, Clone)]
struct Sides<V, const K: usize>([V; K]);

impl<V: Vector, const K: usize> std::ops::AddAssign for Sides<V, K> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        for (a, b) in self.0.iter_mut().zip(o.0) {
            *a += b;
        }
    }
}

/// Neighbour `b`'s term (at `d = r_a - r_b`) in the colour gradient towards `side`: `b`'s phase,
/// or, towards empty space (`None`), minus every neighbour's (the deficit of the own colour).
#[inline(always)]
fn side_term<V: Vector>(side: Option<u16>, kind: &[Kind], phase: &[u16], sigma: &[f64], b: usize, d: V, dwr: f64) -> V {
    // A buffer particle counts as fluid of its phase (`eos_phase`, the phase of fluid too).
    match side {
        Some(l) if kind[b] != Kind::Wall && phase[b] == l => colour_gradient::term(sigma[b], dwr, d),
        Some(_) => V::ZERO,
        None => -colour_gradient::term(sigma[b], dwr, d),
    }
}

/// Writes the colour gradient's results, each field only where the schedule allocated it (zipping
/// an empty one writes nothing).
fn store_colour<V: Vector>(st: &mut super::State<V>, out: &[(V::Mat, V, V)]) {
    st.stress_v2.par_iter_mut().zip(out.par_iter()).for_each(|(s, o)| *s = o.0);
    st.colour.par_iter_mut().zip(out.par_iter()).for_each(|(c, o)| *c = o.1);
    st.surface_normal.par_iter_mut().zip(out.par_iter()).for_each(|(c, o)| *c = o.2);
}

/// A fluid particle's `(Π V², interface normal, free-surface normal)` from its summed colour
/// gradient towards each of its phase's `sides` (`g[k]`: `Σ_j ±V_j² ... ∇W`).
fn colour_finish<V: Vector>(
    sides: &[(Option<u16>, f64)],
    g: &[V],
    sigma: f64,
    v2: f64,
    min_gradient: f64,
) -> (V::Mat, V, V) {
    let (mut pi, mut normal, mut free) = (V::MAT_ZERO, V::ZERO, V::ZERO);
    for (&(side, alpha), &g) in sides.iter().zip(g) {
        match side {
            Some(_) => {
                let g = g * sigma;
                pi = pi + stress(alpha, g, min_gradient);
                normal += g;
            }
            None => {
                // Only the fluid's half of the transition exists: it carries the whole unit jump
                // of the colour (see `colour_gradient`).
                let g = g * (2.0 * sigma);
                free += g;
                normal += g;
            }
        }
    }
    (pi * v2, normal, free)
}

/// A fluid particle's `(p, V², (p - p_b) V²)` from its density and number density (`p_b` only
/// with the transport velocity's gauge).
#[inline(always)]
fn pressure_and_volume(ph: &super::PhaseConst<impl Vector>, rho: f64, sigma: f64, gauge: bool) -> (f64, f64, f64) {
    let p = eos::pressure(&ph.eos, ph.rho0, rho);
    let (v2, pv2) = volume_terms(ph, p, sigma, gauge);
    (p, v2, pv2)
}

/// A fluid particle's `(V², (p - p_b) V²)` from its pressure and number density.
#[inline(always)]
fn volume_terms(ph: &super::PhaseConst<impl Vector>, p: f64, sigma: f64, gauge: bool) -> (f64, f64) {
    let vol = 1.0 / sigma;
    let v2 = vol * vol;
    (v2, (p - if gauge { ph.eos.background_pressure } else { 0.0 }) * v2)
}

/// The local mean pressure taken out of the pressure gradient (`ForceTerm::MeanPressure`): each
/// fluid particle's `(p̄_i - p_g)/m_i Σ_j (V_i² + V_j²) W'_ij e_ij`, to be added to its acceleration,
/// `p̄_i` the mean over `i` and its neighbours (`pressure_gradient`'s module doc), `p_g` the gauge
/// the pressure term reads.
fn mean_pressure_correction<V: Vector>(
    st: &super::State<V>,
    pairs: Pairs<'_, V>,
    phases: &[super::PhaseConst<V>],
    gauge: bool,
) -> Vec<V> {
    (0..st.len())
        .into_par_iter()
        .map(|i| {
            if st.particles.kind[i] != Kind::Fluid {
                return V::ZERO;
            }
            let (mean, push) = local_mean_pressure(st, pairs, phases, gauge, i);
            push * (-mean / st.particles.mass[i])
        })
        .collect()
}

/// Fluid particle `i`'s local mean pressure over itself and its neighbours less the gauge the
/// pressure term reads, and `Σ_j pressure_gradient::pair(V_i², V_j²)`, the push a unit pressure
/// gives it: what the mean-pressure correction takes out, and the wall loads with it.
pub(super) fn local_mean_pressure<V: Vector>(
    st: &super::State<V>,
    pairs: Pairs<'_, V>,
    phases: &[super::PhaseConst<V>],
    gauge: bool,
    i: usize,
) -> (f64, V) {
    let (p, v2) = (&st.p, &st.v2);
    let (mut sum, mut n, mut push) = (p[i], 1.0, V::ZERO);
    pairs.each(i, |j, d, _, dwr| {
        sum += p[j];
        n += 1.0;
        push += pressure_gradient::pair(v2[i], v2[j], dwr, d);
    });
    let pg = if gauge { phases[st.particles.eos_phase[i] as usize].eos.background_pressure } else { 0.0 };
    (sum / n - pg, push)
}

impl<V: Vector> Simulation<V> {
    /// First half kick of the fluid, drift of every particle (walls with their own velocity),
    /// periodic wrap; the pair lists are marked stale once some particle has moved more than half
    /// the skin since they were built. Also sets the end-of-step velocity estimate the
    /// dissipative terms see, `v½ + ½ dt a` (second order).
    pub(super) fn kick_drift(&mut self, dt: f64) {
        self.ran("kick_drift");
        // A wall moves with its velocity at mid-step (second order where it varies in time).
        let mid = self.time + 0.5 * dt;
        let drift: Vec<V> = self
            .walls
            .iter()
            .map(|w| if w.moves_in_time() { V::from_dvec3(w.motion.at(glam::DVec3::ZERO, mid)) } else { w.velocity })
            .collect();
        let s = &mut self.state;
        let (min, max, periodic) = (self.domain_min, self.domain_max, self.periodic);
        let cells = &self.cells;
        let built = self.list.built();
        let fresh = built.len() == s.len();
        let shift = &s.shift;
        let moved2 = s
            .particles
            .vel
            .par_iter_mut()
            .zip(s.particles.pos.par_iter_mut())
            .zip(s.acc.par_iter().zip(s.vdis.par_iter_mut()))
            .zip(s.particles.kind.par_iter().zip(s.particles.group.par_iter()))
            .enumerate()
            .map(|(i, (((v, x), (a, vd)), (k, g)))| {
                if *k == Kind::Fluid {
                    *v += *a * (0.5 * dt);
                    // The transport velocity, where scheduled: v + a_b dt/2.
                    let transport = if shift.is_empty() { *v } else { *v + shift[i] * (0.5 * dt) };
                    *x += transport * dt;
                    *vd = *v + *a * (0.5 * dt);
                } else if *k == Kind::Wall {
                    *x += drift[*g as usize] * dt;
                } else {
                    // A buffer particle moves with its own prescribed or extrapolated velocity.
                    *x += *v * dt;
                }
                for (ax, _) in periodic.iter().enumerate().take(V::DIM).filter(|(_, p)| **p) {
                    let lo = min.get(ax);
                    let len = max.get(ax) - lo;
                    let mut y = lo + (x.get(ax) - lo).rem_euclid(len);
                    // rem_euclid can round up to `len` itself for a tiny negative offset.
                    if y >= lo + len {
                        y = lo;
                    }
                    x.set(ax, y);
                }
                if fresh {
                    let d2 = cells.delta(*x, built[i]).length_squared();
                    if d2.is_nan() {
                        f64::INFINITY
                    } else {
                        d2
                    }
                } else {
                    f64::INFINITY
                }
            })
            .reduce(|| 0.0, f64::max);
        self.stale = super::comm::any(self.comm(), moved2 > 0.25 * self.list.skin * self.list.skin);
        self.refresh_walls(self.clock);
    }

    /// Rebuilds the neighbour lists when stale (particles re-sorted by cell). Kernel values are
    /// not stored: each pass computes them where it uses them.
    pub(super) fn neighbour_search(&mut self) {
        self.ran("neighbour_search");
        if self.stale {
            let radius = self.kernel.support() + self.list.skin;
            self.decomposed_search(radius);
            self.stale = false;
        }
    }

    /// Number density `σ_i = Σ_j W_ij` (self included) and `ρ_i = m_i σ_i` of fluid particles,
    /// with the equation of state fused in where it is scheduled next (one pass, see
    /// [`Simulation::equation_of_state`]).
    pub(super) fn density_summation(&mut self) {
        self.ran("density_summation");
        if self.fuse_eos {
            self.ran("equation_of_state");
        }
        let w0 = self.kernel.w(0.0);
        let fused = self.fuse_eos;
        let (phases, gauge) = (&self.phases, self.transport);
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        st.sigma.par_iter_mut().for_each(|s| *s = w0);
        pairs.symmetric(Shared::new(&mut st.sigma), |_, _, _, w, _| (w, w));
        let (kind, mass, eos_phase) = (&st.particles.kind, &st.particles.mass, &st.particles.eos_phase);
        st.sigma
            .par_iter()
            .zip(st.rho.par_iter_mut())
            .zip(st.p.par_iter_mut().zip(st.v2.par_iter_mut().zip(st.pv2.par_iter_mut())))
            .enumerate()
            .for_each(|(i, ((&sum, rho), (p, (v2, pv2))))| {
                if kind[i] != Kind::Fluid {
                    return;
                }
                *rho = density_summation::density(mass[i], sum);
                if fused {
                    let ph = &phases[eos_phase[i] as usize];
                    (*p, *v2, *pv2) = pressure_and_volume(ph, *rho, sum, gauge);
                }
            });
    }

    /// Continuity: `dρ_i/dt = ρ_i Σ_j V_j v_ij · ∇W_ij` at the new positions with the volumes of the
    /// last step, then `ρ += dt/2 (dρ/dt_old + dρ/dt_new)` (trapezoidal, second order). Wall
    /// neighbours enter with their own velocity.
    pub(super) fn continuity(&mut self, dt: f64) {
        self.ran("continuity");
        let st = &self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let (kind, mass, rho, vd) = (&st.particles.kind, &st.particles.mass, &st.rho, &st.vdis);
        // The renormalised density gradient of the δ-SPH correction, from fluid neighbours.
        let mut grad: Vec<V> = (0..st.len())
            .into_par_iter()
            .map(|i| {
                if kind[i] != Kind::Fluid {
                    return V::ZERO;
                }
                let (mut m, mut g) = (V::MAT_ZERO, V::ZERO);
                pairs.each(i, |j, d, _, dwr| {
                    if kind[j] == Kind::Fluid {
                        let vol = mass[j] / rho[j];
                        m = m + d.outer(d) * (-vol * dwr);
                        g += d * (vol * dwr * (rho[j] - rho[i]));
                    }
                });
                conditioned_inverse::<V>(m).map_or(V::ZERO, |l| V::mat_mul(l, g))
            })
            .collect();
        // The pass reads its neighbours' gradients: the halo's from their owners.
        super::decompose::sync_vec(&self.layout, &*self.comm, &mut grad);
        let wall_vel = &st.particles.vel;
        let vel = |j: usize| if kind[j] == Kind::Fluid { vd[j] } else { wall_vel[j] };
        let (phases, eos_phase, h) = (&self.phases, &st.particles.eos_phase, self.kernel.h);
        (0..st.len())
            .into_par_iter()
            .map(|i| {
                if kind[i] != Kind::Fluid {
                    return (0.0, 0.0);
                }
                let (mut sum, mut diffusion) = (0.0, 0.0);
                pairs.each(i, |j, d, _, dwr| {
                    let vol = mass[j] / rho[j];
                    sum += continuity::term(vol, dwr, d, vd[i] - vel(j));
                    if kind[j] == Kind::Fluid {
                        diffusion += continuity::diffusion(rho[i], rho[j], vol, dwr, d, grad[i], grad[j]);
                    }
                });
                let c = phases[eos_phase[i] as usize].eos.sound_speed;
                (rho[i] * sum, continuity::DELTA * h * c * diffusion)
            })
            .collect_into_vec(&mut self.rates);
        // The diffusion's share of the compression energy's rate, Σ m p/ρ² D: numerical
        // dissipation that the energy budget reports on its own.
        if self.energy.is_some() {
            let (p, rates) = (&st.p, &self.rates);
            let rate =
                self.sum(
                    |i| if kind[i] == Kind::Fluid { mass[i] * p[i] / (rho[i] * rho[i]) * rates[i].1 } else { 0.0 },
                );
            if let Some(e) = self.energy.as_mut() {
                e.add_diffusion(-rate * dt);
            }
        }
        let st = &mut self.state;
        let (kind, mass, rates) = (&st.particles.kind, &st.particles.mass, &self.rates);
        st.rho.par_iter_mut().zip(st.drho.par_iter_mut()).zip(st.sigma.par_iter_mut()).enumerate().for_each(
            |(i, ((rho, drho), sigma))| {
                if kind[i] != Kind::Fluid {
                    return;
                }
                let new = rates[i].0 + rates[i].1;
                *rho += 0.5 * dt * (*drho + new);
                *drho = new;
                *sigma = *rho / mass[i];
            },
        );
    }

    /// Pressure from density, and the volumes `V = 1/σ` the pair terms read, of fluid particles
    /// (run by the density summation itself where it precedes: one pass over the particles less).
    pub(super) fn equation_of_state(&mut self) {
        if self.fuse_eos {
            return;
        }
        self.ran("equation_of_state");
        let phases = &self.phases;
        let gauge = self.transport;
        let st = &mut self.state;
        let (kind, eos_phase, sigma, rho) = (&st.particles.kind, &st.particles.eos_phase, &st.sigma, &st.rho);
        st.p.par_iter_mut().zip(st.v2.par_iter_mut().zip(st.pv2.par_iter_mut())).enumerate().for_each(
            |(i, (p, (v2, pv2)))| {
                if kind[i] != Kind::Fluid {
                    return;
                }
                (*p, *v2, *pv2) = pressure_and_volume(&phases[eos_phase[i] as usize], rho[i], sigma[i], gauge);
            },
        );
    }

    /// The evolved pressure (`pressure edac`, `physics::terms::edac`): `dp/dt` at the new
    /// positions, with the end-of-step velocity estimate, the volumes of the summation just run and
    /// the walls' pressures of the last extrapolation (wall neighbours enter with their own
    /// velocity), then `p += dt/2 (ṗ_old + ṗ_new)` (trapezoidal, as the continuity equation), and
    /// the volumes the pair terms read.
    pub(super) fn pressure_evolution(&mut self, dt: f64) {
        self.ran("pressure_evolution");
        let (phases, h) = (&self.phases, self.kernel.h);
        let st = &self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let (kind, mass, eos_phase) = (&st.particles.kind, &st.particles.mass, &st.particles.eos_phase);
        let (sigma, rho, p, vd, wall_vel) = (&st.sigma, &st.rho, &st.p, &st.vdis, &st.particles.vel);
        let vel = |j: usize| if kind[j] == Kind::Fluid { vd[j] } else { wall_vel[j] };
        let rates: Vec<f64> = (0..st.len())
            .into_par_iter()
            .map(|i| {
                if kind[i] != Kind::Fluid {
                    return 0.0;
                }
                let vi2 = 1.0 / (sigma[i] * sigma[i]);
                let (mut div, mut lap) = (0.0, 0.0);
                pairs.each(i, |j, d, _, dwr| {
                    let vol = 1.0 / sigma[j];
                    div += continuity::term(vol, dwr, d, vd[i] - vel(j));
                    lap += edac::damping(rho[i], rho[j], vi2, vol * vol, dwr, p[i], p[j]);
                });
                let c = phases[eos_phase[i] as usize].eos.sound_speed;
                rho[i] * c * c * div + edac::diffusivity(h, c) * lap / mass[i]
            })
            .collect();
        // Where no wall moves as a body the fluid's volume is fixed, and the rates' mean is the
        // discrete divergence's round-off of a uniform compression that cannot happen: taken
        // out, or the mean pressure drifts (the circular Couette cell at Re 2.5 by 5% of ρ c²
        // in one second, which the walls' extrapolated densities then read).
        let mut rates = rates;
        if self.fixed_volume {
            // Over every rank, in the fixed order of the decomposition's sums.
            let sum = self.sum(|i| if kind[i] == Kind::Fluid { rates[i] } else { 0.0 });
            let n = self.sum(|i| if kind[i] == Kind::Fluid { 1.0 } else { 0.0 });
            if n > 0.0 {
                let mean = sum / n;
                rates.par_iter_mut().enumerate().filter(|(i, _)| kind[*i] == Kind::Fluid).for_each(|(_, r)| *r -= mean);
            }
        }
        let gauge = self.transport;
        let st = &mut self.state;
        let (kind, eos_phase, sigma) = (&st.particles.kind, &st.particles.eos_phase, &st.sigma);
        st.p.par_iter_mut()
            .zip(st.dp.par_iter_mut())
            .zip(st.v2.par_iter_mut().zip(st.pv2.par_iter_mut()))
            .enumerate()
            .for_each(|(i, ((p, dp), (v2, pv2)))| {
                if kind[i] != Kind::Fluid {
                    return;
                }
                *p += 0.5 * dt * (*dp + rates[i]);
                *dp = rates[i];
                (*v2, *pv2) = volume_terms(&phases[eos_phase[i] as usize], *p, sigma[i], gauge);
            });
    }

    /// Adami (2012) walls: pressure, density and no-slip velocity from the fluid neighbours (a
    /// wall's pairs are all with fluid). Walls read only fluid values, so they are computed first
    /// and written after.
    pub(super) fn wall_extrapolation(&mut self, no_slip: NoSlip) {
        self.ran("wall_extrapolation");
        if no_slip == NoSlip::Linear {
            self.ran_term("no_slip_linear");
            self.no_slip_scales();
        } else {
            self.ran_term("no_slip_adami");
        }
        let phases = &self.phases;
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let scale = &st.no_slip_scale;
        let (kind, eos_phase, p_in, rho_in, vd_in) =
            (&st.particles.kind, &st.particles.eos_phase, &st.p, &st.rho, &st.vdis);
        let wall_vel = &st.particles.vel;
        let out: Vec<(usize, f64, f64, V)> = (0..kind.len())
            .into_par_iter()
            .filter(|&w| kind[w] == Kind::Wall)
            .map(|w| {
                let mut sums = WallSums::<V>::default();
                pairs.each(w, |f, d, wf, _| sums.add(wf, p_in[f], rho_in[f], d, vd_in[f]));
                let ph = &phases[eos_phase[w] as usize];
                let vwall = wall_vel[w];
                match sums.finish(ph.g, V::ZERO, vwall, scale_of(scale, w)) {
                    Some((pressure, v)) => (w, pressure, eos::density(&ph.eos, ph.rho0, pressure), v),
                    None => (w, ph.eos.background_pressure, ph.rho0, vwall),
                }
            })
            .collect();
        for (w, p, rho, v) in out {
            let pb = if self.transport { phases[eos_phase[w] as usize].eos.background_pressure } else { 0.0 };
            st.p[w] = p;
            st.rho[w] = rho;
            st.sigma[w] = rho / st.particles.mass[w];
            st.vdis[w] = v;
            let vol = st.particles.mass[w] / rho;
            st.v2[w] = vol * vol;
            st.pv2[w] = (p - pb) * vol * vol;
        }
    }

    /// Each wall particle's linear no-slip scale `β = d_w / d̄_f` (`wall_adami2012::no_slip_scale`),
    /// from its depth and its fluid neighbours' distances from its wall's surface (the shape's
    /// signed distance, in the shape's frame at the start: walls move rigidly); `β = 1` (Adami)
    /// where it has no depth or no fluid neighbour.
    fn no_slip_scales(&mut self) {
        let (frame, walls) = (&self.wall_frame, &self.walls);
        let floor = 0.25 * self.spacing;
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let (kind, ids, group) = (&st.particles.kind, &st.particles.id, &st.particles.group);
        st.no_slip_scale.par_iter_mut().enumerate().for_each(|(w, beta)| {
            *beta = 1.0;
            if kind[w] != Kind::Wall {
                return;
            }
            let (depth, start) = frame[ids[w] as usize];
            if depth <= 0.0 {
                return;
            }
            let shape = &walls[group[w] as usize].shape;
            let (mut sw, mut sd) = (0.0, 0.0);
            pairs.each(w, |_, d, wf, _| {
                let at = start - d.to_dvec3();
                let distance = shape.signed_distance(at, V::DIM).map_or(0.0, |(d, _)| d);
                sw += wf;
                sd += wf * distance;
            });
            if sw > 0.0 {
                *beta = no_slip_scale(depth, sd / sw, floor);
            }
        });
    }

    /// The transport velocity's background-pressure acceleration `-(p_b/m_i) Σ (V_i² + V_j²) W' e_ij`
    /// (Adami, Hu & Adams 2013): zero on a uniform arrangement, it pushes particles apart where
    /// they crowd, so it keeps the distribution regular through the drift alone. It reads the
    /// pairs and volumes the pair forces read, so the force pass computes it in the same loop
    /// (`forces::accelerations`, which records this stage in the trace); nothing is left to do
    /// here.
    pub(super) fn transport_velocity(&mut self) {
        debug_assert!(self.transport);
    }

    /// Colour gradient of every fluid particle towards each side it has surface tension with (Hu &
    /// Adams 2006; empty space from the deficit of the own colour field), and the interface stress
    /// `Π V²` the CSF pair term reads; towards empty space, the free-surface normal instead.
    pub(super) fn colour_gradient(&mut self, wetting: bool) {
        self.ran("colour_gradient");
        // Each pair once, with every side of both particles; the gather where a phase has more
        // sides than the symmetric pass carries.
        let colours = self.outlet_colours();
        match self.partners.iter().map(Vec::len).max().unwrap_or(0) {
            0 | 1 => self.colour_gradient_symmetric::<1>(colours.as_deref()),
            2 => self.colour_gradient_symmetric::<2>(colours.as_deref()),
            3 | 4 => self.colour_gradient_symmetric::<4>(colours.as_deref()),
            _ => self.colour_gradient_gather(colours.as_deref()),
        }
        if wetting {
            self.ran_term("wall_adhesion");
            self.wall_adhesion(colours.as_deref());
        }
    }

    /// Wetting (`wall_adhesion`): on each fluid particle next to a wall with contact angles, the
    /// walls' tension with its phase as a stress along the walls, the whole band carried by the
    /// fluid; then on that wall's particles the mirror image across the wall of the fluid's stress
    /// (its Shepard average, interface and wall tension together), so that the pair sums across
    /// the wall's surface carry no tangential part of either. Added to the interface stress `Π V²`.
    fn wall_adhesion(&mut self, colours: Option<&[u16]>) {
        let min_gradient = MIN_GRADIENT_H / self.kernel.h;
        let walls = &self.walls;
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let (kind, group, phase, sigma, v2) =
            (&st.particles.kind, &st.particles.group, colours.unwrap_or(&st.particles.eos_phase), &st.sigma, &st.v2);
        let tension: Vec<V::Mat> = (0..st.len())
            .into_par_iter()
            .map(|i| {
                if kind[i] == Kind::Wall {
                    return V::MAT_ZERO;
                }
                let k = phase[i] as usize;
                let mut g = V::ZERO;
                pairs.each(i, |j, d, _, dwr| {
                    if kind[j] == Kind::Wall {
                        if let Some(&gamma) = walls[group[j] as usize].adhesion.get(k) {
                            g += colour_gradient::term(sigma[j], dwr, d) * gamma;
                        }
                    }
                });
                // Only the fluid's half of the transition has particles: it carries the whole jump.
                wall_adhesion::stress(g * (2.0 * sigma[i]), min_gradient) * v2[i]
            })
            .collect();
        st.stress_v2.par_iter_mut().zip(tension.par_iter()).for_each(|(s, e)| *s = *s + *e);
        // The walls read their fluid neighbours' stress: the halo's from their owners.
        super::decompose::sync_vec(&self.layout, &*self.comm, &mut st.stress_v2);
        let fluid = &st.stress_v2;
        let mirrored: Vec<V::Mat> = (0..st.len())
            .into_par_iter()
            .map(|i| {
                if kind[i] != Kind::Wall || walls[group[i] as usize].adhesion.is_empty() {
                    return V::MAT_ZERO;
                }
                // The wall's normal from where its fluid neighbours lie (`Σ W' e_wf` points
                // towards them): no shape needed, and it follows a moving wall.
                let (mut sum, mut weight, mut towards) = (V::MAT_ZERO, 0.0, V::ZERO);
                pairs.each(i, |j, d, w, dwr| {
                    if kind[j] != Kind::Wall {
                        sum = sum + fluid[j] * (w / v2[j]);
                        weight += w;
                        towards += d * dwr;
                    }
                });
                let len = towards.length();
                if weight > 0.0 && len > 0.0 {
                    wall_adhesion::mirror(sum * (1.0 / weight), towards / len) * v2[i]
                } else {
                    V::MAT_ZERO
                }
            })
            .collect();
        st.stress_v2.par_iter_mut().zip(mirrored.par_iter()).for_each(|(s, e)| *s = *s + *e);
    }

    /// [`Simulation::colour_gradient`] as a symmetric pass: each pair's terms for the (at most
    /// `K`) sides of both its particles, `±V_j² ...` summed per side.
    fn colour_gradient_symmetric<const K: usize>(&mut self, colours: Option<&[u16]>) {
        let partners = &self.partners;
        let min_gradient = MIN_GRADIENT_H / self.kernel.h;
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        // Each particle's phase as the colour field reads it ([`Simulation::outlet_colours`]).
        let (kind, group, sigma, v2) =
            (&st.particles.kind, colours.unwrap_or(&st.particles.eos_phase), &st.sigma, &st.v2);
        let n = st.len();
        // Particle `a`'s terms from `b` at `d = r_a - r_b`, one per side of `a`'s phase (a named
        // inline fn: a closure called twice a pair was not inlined into the sweep).
        #[inline(always)]
        fn terms<V: Vector, const K: usize>(
            x: (&Partners, &[Kind], &[u16], &[f64]),
            a: usize,
            b: usize,
            d: V,
            dwr: f64,
        ) -> Sides<V, K> {
            let (partners, kind, group, sigma) = x;
            let mut out = Sides([V::ZERO; K]);
            if kind[a] != Kind::Wall {
                for (slot, &(side, _)) in out.0.iter_mut().zip(&partners[group[a] as usize]) {
                    *slot = side_term(side, kind, group, sigma, b, d, dwr);
                }
            }
            out
        }
        let x = (partners, kind.as_slice(), group, sigma.as_slice());
        let mut sums = vec![Sides([V::ZERO; K]); n];
        pairs.symmetric(Shared::new(&mut sums), |i, j, d, _, dwr| (terms(x, i, j, d, dwr), terms(x, j, i, -d, dwr)));
        let out: Vec<(V::Mat, V, V)> = (0..n)
            .into_par_iter()
            .map(|i| {
                if kind[i] == Kind::Wall {
                    return (V::MAT_ZERO, V::ZERO, V::ZERO);
                }
                colour_finish(&partners[group[i] as usize], &sums[i].0, sigma[i], v2[i], min_gradient)
            })
            .collect();
        store_colour(st, &out);
    }

    /// [`Simulation::colour_gradient`] as a gather over each particle's row, one side at a time.
    fn colour_gradient_gather(&mut self, colours: Option<&[u16]>) {
        let partners = &self.partners;
        let min_gradient = MIN_GRADIENT_H / self.kernel.h;
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        // Each particle's phase as the colour field reads it ([`Simulation::outlet_colours`]).
        let (kind, group, sigma, v2) =
            (&st.particles.kind, colours.unwrap_or(&st.particles.eos_phase), &st.sigma, &st.v2);
        let n = st.len();
        let one = |i: usize| {
            if kind[i] == Kind::Wall {
                return (V::MAT_ZERO, V::ZERO, V::ZERO);
            }
            let sides = &partners[group[i] as usize];
            let g: Vec<V> = sides
                .iter()
                .map(|&(side, _)| {
                    let mut g = V::ZERO;
                    pairs.each(i, |j, d, _, dwr| g += side_term(side, kind, group, sigma, j, d, dwr));
                    g
                })
                .collect();
            colour_finish(sides, &g, sigma[i], v2[i], min_gradient)
        };
        let out: Vec<(V::Mat, V, V)> = (0..n).into_par_iter().map(one).collect();
        store_colour(st, &out);
    }

    /// Free surfaces (CSF in force form; Brackbill, Kothe & Zemach 1992, Morris 2000): unit normals
    /// `n̂ = n/|n|` where `|n| > 0.1/h`, curvature `κ = d Σ_j V_j (n̂_j - n̂_i)·∇W_ij / Σ_j V_j (r_j -
    /// r_i)·∇W_ij` over the neighbours with a normal (the denominator renormalises the truncated
    /// support, so that `κ` is right where the support leaves the fluid), and the force per unit
    /// mass `-α κ n / ρ`. It needs no negative pressure in the surface layer, which the stress form
    /// would (see `surface_tension_csf::free_surface_stress`).
    pub(super) fn curvature(&mut self) {
        self.ran("curvature");
        let eps = 0.1 / self.kernel.h;
        let alpha_of: Vec<f64> = self
            .partners
            .iter()
            .map(|ps| ps.iter().filter(|(side, _)| side.is_none()).map(|(_, a)| *a).sum())
            .collect();
        let w0 = self.kernel.w(0.0);
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let (kind, group, sigma, rho, normal) =
            (&st.particles.kind, &st.particles.group, &st.sigma, &st.rho, &st.surface_normal);
        let shepard: Vec<f64> = (0..st.particles.len())
            .into_par_iter()
            .map(|i| {
                let mut s = 0.0;
                pairs.each(i, |j, _, w, _| s += w / sigma[j]);
                w0 / sigma[i] + s
            })
            .collect();
        let unit = |i: usize| {
            let m = normal[i].length();
            (kind[i] == Kind::Fluid && m > eps).then(|| normal[i] / m)
        };
        st.surface_acc.par_iter_mut().enumerate().for_each(|(i, a)| {
            *a = V::ZERO;
            let alpha = if kind[i] == Kind::Fluid { alpha_of[group[i] as usize] } else { 0.0 };
            let Some(ni) = (alpha > 0.0).then(|| unit(i)).flatten() else { return };
            // ∇·n̂ with the kernel gradient renormalised by `L = (Σ_j V_j ∇W_ij ⊗ (r_j - r_i))⁻¹`
            // (Bonet & Lok 1999) over the neighbours that have a normal: the surface band is
            // thin across and wide along, and a scalar renormalisation overestimates κ by half.
            let (mut m, mut terms) = (V::MAT_ZERO, Vec::with_capacity(64));
            pairs.each(i, |j, d, _, dwr| {
                if let Some(nj) = unit(j) {
                    let vol = 1.0 / sigma[j];
                    m = m + d.outer(d) * (-vol * dwr);
                    terms.push((nj - ni, d * (vol * dwr)));
                }
            });
            // A particle alone in its band (or in a line) has no curvature to speak of.
            let Some(l) = conditioned_inverse::<V>(m) else { return };
            let kappa_i: f64 = terms.iter().map(|(dn, gw)| dn.dot(V::mat_mul(l, *gw))).sum();
            // κ at the particle is that of the parallel surface through it; the interface lies
            // `d = (c̃ - 1/2) / |∇c̃|` further out (c̃ the Shepard sum of the colour, |∇c̃| = |n|/2).
            let d = ((shepard[i] - 0.5) / (0.5 * normal[i].length())).max(0.0);
            let kappa = kappa_i / (1.0 + kappa_i * d);
            *a = normal[i] * (-alpha * kappa / rho[i]);
        });
    }

    /// Each fluid particle's viscous renormalisation tensor (`viscous::FourthMoment`) over all its
    /// neighbours, fluid and wall, with the weights the viscous term gives them,
    /// `w_ij = (V_i² + V_j²) / (2 V_i)`. Walls keep the identity: a wall pair takes its fluid
    /// particle's tensor.
    pub(super) fn viscous_renormalisation(&mut self) {
        self.ran("viscous_tensor");
        if V::DIM == 2 {
            self.renormalisation_tensors::<6>();
        } else {
            self.renormalisation_tensors::<21>();
        }
    }

    /// [`Simulation::viscous_renormalisation`] with the moments' `M` entries per particle.
    fn renormalisation_tensors<const M: usize>(&mut self) {
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let (kind, v2) = (&st.particles.kind, &st.v2);
        let mut moments = vec![MomentEntries::<M>::default(); kind.len()];
        // Each pair once: `r ⊗ r ⊗ r ⊗ r` is the same from both sides, the weights differ by
        // each side's `1 / (2 V)`.
        let none = MomentEntries::<M>::default();
        // `1 / (2 V)` once a particle rather than twice a pair (a square root and a division).
        let half_inv_volume: Vec<f64> = v2.par_iter().map(|&v2| 0.5 / v2.sqrt()).collect();
        let hv = &half_inv_volume;
        pairs.symmetric(Shared::new(&mut moments), |i, j, d, _, dwr| {
            if dwr == 0.0 {
                return (none, none);
            }
            let mi = if kind[i] == Kind::Fluid {
                FourthMoment::contribution::<V, M>(d, (v2[i] + v2[j]) * hv[i] * dwr)
            } else {
                none
            };
            let mj = if kind[j] == Kind::Fluid {
                FourthMoment::contribution::<V, M>(-d, (v2[j] + v2[i]) * hv[j] * dwr)
            } else {
                none
            };
            (mi, mj)
        });
        st.renormalisation.par_iter_mut().zip(moments.par_iter()).enumerate().for_each(|(i, (a, m))| {
            *a = if kind[i] == Kind::Fluid { FourthMoment::from_entries(&m.0).tensor::<V>() } else { V::MAT_IDENTITY };
        });
    }

    /// The scheduled pair terms, fused into one symmetric pass over the pairs (the transport
    /// velocity's push with them where it is scheduled next), with the body and free-surface
    /// forces.
    pub(super) fn forces(&mut self, terms: &[ForceTerm]) {
        let sel = forces::Selection::of(terms, self.transport);
        let (body, body_at) =
            if terms.contains(&ForceTerm::BodyForce) { self.body_forces() } else { (Vec::new(), Vec::new()) };
        let background: Vec<f64> =
            if sel.transport { self.phases.iter().map(|p| p.eos.background_pressure).collect() } else { Vec::new() };
        let st = &mut self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let surface: &[V] = if terms.contains(&ForceTerm::FreeSurfaceTension) { &st.surface_acc } else { &[] };
        let c = forces::Context {
            pairs,
            inputs: Inputs {
                pv2: &st.pv2,
                v2: &st.v2,
                vdis: &st.vdis,
                eta: &st.eta,
                stress_v2: &st.stress_v2,
                renormalisation: &st.renormalisation,
            },
            kind: &st.particles.kind,
            mass: &st.particles.mass,
            group: &st.particles.group,
            eos_phase: &st.particles.eos_phase,
            body: &body,
            body_at: &body_at,
            surface,
            background: &background,
        };
        let mut names = Vec::new();
        self.pairs = forces::accelerations(sel, &c, &mut st.acc, &mut st.shift, &mut names);
        if terms.contains(&ForceTerm::MeanPressure) {
            let correction = mean_pressure_correction(st, pairs, &self.phases, self.transport);
            st.acc.par_iter_mut().zip(correction.par_iter()).for_each(|(a, c)| *a += *c);
            names.insert(names.iter().position(|n| *n == "transport_velocity").unwrap_or(names.len()), "mean_pressure");
        }
        self.ran("forces");
        for t in names {
            if t == "transport_velocity" {
                self.ran(t);
            } else {
                self.ran_term(t);
            }
        }
    }

    /// Second half kick; the peak speed is kept for the next step's acoustic limit.
    pub(super) fn kick(&mut self, half_dt: f64) {
        self.ran("kick");
        let st = &mut self.state;
        let kind = &st.particles.kind;
        self.vmax = st
            .particles
            .vel
            .par_iter_mut()
            .zip(st.acc.par_iter())
            .enumerate()
            .map(|(i, (v, a))| {
                if kind[i] != Kind::Fluid {
                    return 0.0;
                }
                *v += *a * half_dt;
                v.length()
            })
            .reduce(|| 0.0, f64::max);
        self.vmax = super::comm::max_f64(self.comm(), self.vmax);
    }
}

//! The solver: runs the lowered schedule step after step.
//!
//! One step is velocity-Verlet (kick-drift-kick): half kick, drift, neighbour search, number
//! density, equation of state, wall extrapolation, the fused pair loop of the scheduled force terms,
//! half kick. Every per-particle sum is a gather over that particle's own neighbours in a fixed order
//! (no atomics, no order dependence), so a run is bit-identical for any thread count.

pub mod guard;
pub mod measure;
pub mod neighbours;

use crate::geometry::Shape;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::scene::{DensityMethod, Eos, Integrator, TimeStep};
use crate::lang::source::Span;
use crate::lower::particles::Kind;
use crate::lower::particles::{permute, ParticleSet};
use crate::lower::schedule::{ForceTerm, Stage};
use crate::lower::timestep::Limit;
use crate::lower::Lowered;
use crate::math::Vector;
use crate::physics::eos;
use crate::physics::kernels::Kernel;
use crate::physics::terms::wall_adami2012::WallSums;
use crate::physics::terms::{body_force, density_summation, pressure_gradient, viscous};
use neighbours::{CellList, VerletList};
use rayon::prelude::*;

/// Constants of one phase.
#[derive(Clone, Debug)]
pub struct PhaseConst<V: Vector> {
    /// Name.
    pub name: String,
    /// ρ0.
    pub rho0: f64,
    /// η.
    pub eta: f64,
    /// Equation of state.
    pub eos: Eos,
    /// Body force.
    pub g: V,
    /// The `eos` entry.
    pub eos_origin: Span,
}

/// A wall.
#[derive(Clone, Debug)]
pub struct WallConst<V: Vector> {
    /// Name.
    pub name: String,
    /// Velocity.
    pub velocity: V,
    /// Region at t = 0.
    pub shape: Shape,
    /// The `wall` statement.
    pub origin: Span,
}

/// The particle state, structure of arrays, in cell order: the lowered particles plus the fields
/// the schedule computes.
#[derive(Clone, Debug, Default)]
pub struct State<V: Vector> {
    /// Ids, kinds, groups, positions, velocities (half-step velocity between the kicks) and masses.
    pub particles: ParticleSet<V>,
    /// Number density σ (fluid).
    pub sigma: Vec<f64>,
    /// Density ρ (fluid: m σ; wall: from the extrapolated pressure).
    pub rho: Vec<f64>,
    /// Pressure.
    pub p: Vec<f64>,
    /// Acceleration of the last force evaluation.
    pub acc: Vec<V>,
    /// Velocity the dissipative terms see: the end-of-step estimate for fluid, ṽ for walls.
    pub vdis: Vec<V>,
    /// Squared volume V² (V = 1/σ for fluid, m/ρ for walls).
    pub v2: Vec<f64>,
    /// p V².
    pub pv2: Vec<f64>,
    /// Dynamic viscosity of a fluid particle's phase; 0 for walls, which take their fluid
    /// neighbour's.
    pub eta: Vec<f64>,
}

impl<V: Vector> State<V> {
    fn permute(&mut self, perm: &[u32]) {
        self.particles.permute(perm);
        for v in [&mut self.sigma, &mut self.rho, &mut self.p, &mut self.v2, &mut self.pv2, &mut self.eta] {
            permute(v, perm);
        }
        permute(&mut self.acc, perm);
        permute(&mut self.vdis, perm);
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }
}

/// One particle's values as the pair-force pass reads them.
#[derive(Copy, Clone, Debug, Default)]
struct Hot<V: Vector> {
    pos: V,
    vd: V,
    pv2: f64,
    v2: f64,
    eta: f64,
}

/// Which scheduled parts the step runs.
#[derive(Copy, Clone, Debug, Default)]
struct Flags {
    walls: bool,
    body_force: bool,
}

/// A running simulation of one lowered scene.
pub struct Simulation<V: Vector> {
    /// Particle state.
    pub state: State<V>,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// The last step's size, s.
    pub dt: f64,
    /// The limit that bound the last step.
    pub binding: Limit,
    /// Unordered pairs within the support at the last evaluation.
    pub pairs: u64,
    /// Phase constants.
    pub phases: Vec<PhaseConst<V>>,
    /// Walls.
    pub walls: Vec<WallConst<V>>,
    /// The kernel.
    pub kernel: Kernel,
    /// The space's box.
    pub domain_min: V,
    /// The space's box.
    pub domain_max: V,
    /// Periodic axes.
    pub periodic: [bool; 3],
    /// Allowed relative density deviation.
    pub density_tolerance: f64,
    /// Total momentum at t = 0 (for the drift check in closed scenes).
    pub momentum0: V,
    /// The run's `time_step` span or statement, for diagnostics.
    pub run_origin: Span,
    fixed_dt: Option<f64>,
    static_limits: Vec<(Limit, f64)>,
    c_max: f64,
    flags: Flags,
    cells: CellList,
    /// The Verlet pair lists.
    pub list: VerletList<V>,
    /// (W, W'/r) of each pair.
    wd: Vec<f64>,
    /// W'/r of each pair.
    dwr: Vec<f64>,
    /// The per-particle values the pair-force pass reads, packed together for locality.
    hot: Vec<Hot<V>>,
    /// Peak fluid speed after the last step.
    vmax: f64,
    /// Pressure and viscous force of each pair on its first particle.
    fpair: Vec<V>,
}

/// Verlet-list skin as a fraction of the kernel support.
const SKIN: f64 = 0.1;

fn unsupported(what: &str, span: Span, help: &str) -> Diagnostic {
    Diagnostic::error(Code::Unsupported, span, format!("the solver does not run {what} yet"), "scheduled here")
        .with_help(help.to_string())
}

impl<V: Vector> Simulation<V> {
    /// Prepares a run: copies the particles, checks that every scheduled stage is one the solver
    /// runs, and evaluates the forces at t = 0.
    pub fn new(l: &Lowered<V>) -> Result<Self, Diagnostic> {
        let mut flags = Flags::default();
        for st in &l.schedule.stages {
            match st {
                Stage::NeighbourSearch | Stage::DensitySummation | Stage::EquationOfState | Stage::MoveWalls => {}
                Stage::WallExtrapolation => flags.walls = true,
                Stage::Continuity => {
                    return Err(unsupported(
                        "the continuity equation",
                        l.run.origin,
                        "use `density summation` for now; free-surface scenes need the continuity solver",
                    ))
                }
                Stage::ColourGradient => {
                    return Err(unsupported(
                        "surface tension (colour gradient and CSF stress)",
                        l.run.origin,
                        "remove the `surface_tension` lines to run this scene without it",
                    ))
                }
                Stage::Integrate(Integrator::Splitting) => {
                    return Err(unsupported(
                        "the splitting integrator",
                        l.run.origin,
                        "use `integrator verlet` with `time_step auto`",
                    ))
                }
                Stage::Integrate(Integrator::Verlet) => {}
                Stage::Forces(terms) => {
                    for t in terms {
                        match t {
                            ForceTerm::PressureGradient | ForceTerm::Viscous => {}
                            ForceTerm::BodyForce => flags.body_force = true,
                            ForceTerm::SurfaceTension => {
                                return Err(unsupported(
                                    "surface tension",
                                    l.run.origin,
                                    "remove the `surface_tension` lines to run this scene without it",
                                ))
                            }
                            ForceTerm::ThermalNoise => {
                                return Err(unsupported(
                                    "thermal noise",
                                    l.thermal.as_ref().map(|t| t.origin).unwrap_or(l.run.origin),
                                    "remove the `thermal` block to run the deterministic SPH limit",
                                ))
                            }
                        }
                    }
                }
            }
        }
        debug_assert_eq!(l.run.density, DensityMethod::Summation);
        let p = &l.particles;
        let n = p.len();
        let phases: Vec<PhaseConst<V>> = l
            .phases
            .iter()
            .map(|ph| PhaseConst {
                name: ph.name.clone(),
                rho0: ph.density,
                eta: ph.viscosity,
                eos: ph.eos,
                g: V::from_dvec3(ph.body_force),
                eos_origin: ph.eos_origin,
            })
            .collect();
        let walls = l
            .walls
            .iter()
            .map(|w| WallConst {
                name: w.name.clone(),
                velocity: V::from_dvec3(w.velocity),
                shape: w.shape.clone(),
                origin: w.origin,
            })
            .collect();
        let state = State {
            particles: p.clone(),
            sigma: vec![0.0; n],
            rho: (0..n).map(|i| phases[p.eos_phase[i] as usize].rho0).collect(),
            p: vec![0.0; n],
            acc: vec![V::ZERO; n],
            vdis: p.vel.clone(),
            v2: vec![0.0; n],
            pv2: vec![0.0; n],
            eta: (0..n).map(|i| if p.kind[i] == Kind::Fluid { phases[p.group[i] as usize].eta } else { 0.0 }).collect(),
        };
        let static_limits: Vec<(Limit, f64)> =
            l.time_step.limits.iter().copied().filter(|(k, _)| *k != Limit::Acoustic).collect();
        let (fixed_dt, run_origin) = match l.run.time_step {
            TimeStep::Fixed(v, span) => (Some(v), span),
            TimeStep::Auto => (None, l.run.origin),
        };
        let mut min = [0.0; 3];
        let mut max = [0.0; 3];
        for a in 0..V::DIM {
            min[a] = l.domain_min.get(a);
            max[a] = l.domain_max.get(a);
        }
        let skin = SKIN * l.kernel.support();
        let cells = CellList::new(V::DIM, l.kernel.support() + skin, min, max, l.periodic);
        let momentum0 = (0..n).filter(|&i| p.kind[i] == Kind::Fluid).fold(V::ZERO, |acc, i| acc + p.vel[i] * p.mass[i]);
        let mut sim = Simulation {
            state,
            time: 0.0,
            steps: 0,
            dt: l.time_step.dt,
            binding: l.time_step.binding,
            pairs: 0,
            phases,
            walls,
            kernel: l.kernel,
            domain_min: l.domain_min,
            domain_max: l.domain_max,
            periodic: l.periodic,
            density_tolerance: l.run.density_tolerance,
            momentum0,
            run_origin,
            fixed_dt,
            static_limits,
            c_max: l.phases.iter().map(|p| p.eos.sound_speed).fold(0.0, f64::max),
            flags,
            cells,
            list: VerletList::new(skin),
            wd: Vec::new(),
            dwr: Vec::new(),
            hot: Vec::new(),
            vmax: 0.0,
            fpair: Vec::new(),
        };
        sim.evaluate(0.0, 0.0, true);
        Ok(sim)
    }

    /// The step size for the current state: the fixed one, or the smallest of the limits with the
    /// acoustic one at the current peak speed.
    fn choose_dt(&mut self) -> f64 {
        if let Some(dt) = self.fixed_dt {
            return dt;
        }
        let vmax = self.vmax;
        let vwall = self.walls.iter().map(|w| w.velocity.length()).fold(0.0, f64::max);
        let acoustic = 0.25 * self.kernel.h / (self.c_max + vmax.max(vwall));
        let (mut binding, mut dt) = (Limit::Acoustic, acoustic);
        for &(k, v) in &self.static_limits {
            if v < dt {
                binding = k;
                dt = v;
            }
        }
        self.binding = binding;
        dt
    }

    /// Advances one velocity-Verlet step. Returns a diagnostic if an invariant broke.
    pub fn step(&mut self) -> Result<(), Diagnostic> {
        self.step_until(f64::INFINITY)
    }

    /// Advances one step, shortened if needed so as not to pass time `t_end` (outputs then fall on
    /// their exact times).
    pub fn step_until(&mut self, t_end: f64) -> Result<(), Diagnostic> {
        let mut dt = self.choose_dt();
        let clamped = self.time + dt >= t_end;
        if clamped {
            dt = t_end - self.time;
        }
        self.dt = dt;
        // Half kick and drift, measuring how far particles moved since the pair lists were built.
        let s = &mut self.state;
        let walls = &self.walls;
        let (min, max, periodic) = (self.domain_min, self.domain_max, self.periodic);
        let cells = &self.cells;
        let built = self.list.built();
        let fresh = built.len() == s.len();
        let moved2 = s
            .particles
            .vel
            .par_iter_mut()
            .zip(s.particles.pos.par_iter_mut())
            .zip(s.acc.par_iter())
            .zip(s.particles.kind.par_iter().zip(s.particles.group.par_iter()))
            .enumerate()
            .map(|(i, (((v, x), a), (k, g)))| {
                if *k == Kind::Fluid {
                    *v += *a * (0.5 * dt);
                    *x += *v * dt;
                } else {
                    *x += walls[*g as usize].velocity * dt;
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
        let stale = moved2 > 0.25 * self.list.skin * self.list.skin;
        // A step shortened to reach `t_end` lands on it exactly, so outputs carry their nominal times.
        self.time = if clamped { t_end } else { self.time + dt };
        self.evaluate(dt, 0.5 * dt, stale);
        self.steps += 1;
        guard::check(self)
    }

    /// Neighbour search, density, EOS, walls and forces at the current positions. `dt` is the
    /// step just taken (0 at start), used to estimate the end-of-step velocity for the dissipative
    /// terms.
    fn evaluate(&mut self, dt: f64, kick: f64, stale: bool) {
        let support = self.kernel.support();
        if stale {
            let mut min = [0.0; 3];
            let mut max = [0.0; 3];
            for a in 0..V::DIM {
                min[a] = self.domain_min.get(a);
                max[a] = self.domain_max.get(a);
            }
            let radius = support + self.list.skin;
            if let Some(perm) = self.cells.rebuild(radius, min, max, &self.state.particles.pos) {
                self.state.permute(&perm);
            }
            let solid: Vec<bool> = self.state.particles.kind.iter().map(|k| *k == Kind::Wall).collect();
            self.list.build(&self.cells, &self.state.particles.pos, &solid, radius);
            self.wd.resize(self.list.len(), 0.0);
            self.dwr.resize(self.list.len(), 0.0);
            self.fpair.resize(self.list.len(), V::ZERO);
        }
        let cells = &self.cells;
        let list = &self.list;
        let kernel = self.kernel;
        let s2 = support * support;
        let w0 = kernel.w(0.0);
        let phases = &self.phases;
        let walls = &self.walls;
        let flags = self.flags;

        // Kernel values of every pair, once per pair: (W, W'/r), both zero beyond the support.
        let pos = &self.state.particles.pos;
        let pairs: u64 = self
            .wd
            .par_iter_mut()
            .zip(self.dwr.par_iter_mut())
            .zip(list.pairs.par_iter())
            .map(|((wd, dwr), &[i, j])| {
                let r2 = cells.delta(pos[i as usize], pos[j as usize]).length_squared();
                let (w, g) = kernel.w_and_dw_over_r(r2.sqrt());
                *wd = w;
                *dwr = g;
                u64::from(r2 < s2)
            })
            .sum();
        self.pairs = pairs;
        let wd = &self.wd;

        // Number density, density, pressure and volume of fluid particles, and the dissipative
        // velocity estimate.
        let st = &mut self.state;
        let (kind, mass, vel, acc, eos_phase, pos, eta) = (
            &st.particles.kind,
            &st.particles.mass,
            &st.particles.vel,
            &st.acc,
            &st.particles.eos_phase,
            &st.particles.pos,
            &st.eta,
        );
        self.hot.resize(st.particles.kind.len(), Hot::default());
        st.sigma
            .par_iter_mut()
            .zip(st.rho.par_iter_mut())
            .zip(st.vdis.par_iter_mut())
            .zip(st.p.par_iter_mut().zip(st.v2.par_iter_mut().zip(st.pv2.par_iter_mut())))
            .zip(self.hot.par_iter_mut())
            .enumerate()
            .for_each(|(i, ((((sigma, rho), vd), (p, (v2, pv2))), hot))| {
                if kind[i] != Kind::Fluid {
                    return;
                }
                *vd = vel[i] + acc[i] * (0.5 * dt);
                let mut sum = w0;
                for &u in list.lower_of(i) {
                    sum += wd[u as usize];
                }
                for u in list.upper_of(i) {
                    sum += wd[u];
                }
                *sigma = sum;
                *rho = density_summation::density(mass[i], sum);
                let ph = &phases[eos_phase[i] as usize];
                *p = eos::pressure(&ph.eos, ph.rho0, *rho);
                let vol = 1.0 / sum;
                *v2 = vol * vol;
                *pv2 = *p * *v2;
                *hot = Hot { pos: pos[i], vd: *vd, pv2: *pv2, v2: *v2, eta: eta[i] };
            });

        // Adami (2012) walls: pressure, density and no-slip velocity from the fluid neighbours (a
        // wall's pairs are all with fluid). Walls read only fluid values, so they are computed first
        // and written after.
        if flags.walls {
            let st = &mut self.state;
            let (pos, kind, eos_phase, group, p_in, rho_in, vd_in) = (
                &st.particles.pos,
                &st.particles.kind,
                &st.particles.eos_phase,
                &st.particles.group,
                &st.p,
                &st.rho,
                &st.vdis,
            );
            let out: Vec<(usize, f64, f64, V)> = (0..pos.len())
                .into_par_iter()
                .filter(|&w| kind[w] == Kind::Wall)
                .map(|w| {
                    let pw = pos[w];
                    let mut sums = WallSums::<V>::default();
                    let mut add = |f: usize, u: usize| {
                        let d = cells.delta(pw, pos[f]);
                        sums.add(wd[u], p_in[f], rho_in[f], d, vd_in[f]);
                    };
                    for &u in list.lower_of(w) {
                        add(list.pairs[u as usize][0] as usize, u as usize);
                    }
                    for u in list.upper_of(w) {
                        add(list.pairs[u][1] as usize, u);
                    }
                    let ph = &phases[eos_phase[w] as usize];
                    let vwall = walls[group[w] as usize].velocity;
                    match sums.finish(ph.g, V::ZERO, vwall) {
                        Some((pressure, v)) => (w, pressure, eos::density(&ph.eos, ph.rho0, pressure), v),
                        None => (w, ph.eos.background_pressure, ph.rho0, vwall),
                    }
                })
                .collect();
            for (w, p, rho, v) in out {
                st.p[w] = p;
                st.rho[w] = rho;
                st.vdis[w] = v;
                let vol = st.particles.mass[w] / rho;
                st.v2[w] = vol * vol;
                st.pv2[w] = p * vol * vol;
                self.hot[w] = Hot { pos: st.particles.pos[w], vd: v, pv2: st.pv2[w], v2: st.v2[w], eta: st.eta[w] };
            }
        }

        // Pressure gradient and viscous force of every pair, once per pair (F_ji = -F_ij exactly).
        let hot = &self.hot;
        self.fpair.par_iter_mut().zip(list.pairs.par_iter()).zip(self.dwr.par_iter()).for_each(
            |((f, &[i, j]), &dwr)| {
                let (a, b) = (&hot[i as usize], &hot[j as usize]);
                let d = cells.delta(a.pos, b.pos);
                // A wall (η = 0 here) takes its fluid partner's viscosity; equal viscosities need no mean.
                let eta_ij = if a.eta == b.eta || b.eta == 0.0 {
                    a.eta
                } else if a.eta == 0.0 {
                    b.eta
                } else {
                    viscous::mean_viscosity(a.eta, b.eta)
                };
                *f = pressure_gradient::pair(a.pv2, b.pv2, dwr, d)
                    + viscous::pair(eta_ij, a.v2 + b.v2, dwr, a.vd - b.vd);
            },
        );

        // Each fluid particle gathers its pair forces in a fixed order, adds the body force, and
        // takes the second half kick; the peak speed is kept for the next step's acoustic limit.
        let fpair = &self.fpair;
        let st = &mut self.state;
        let (kind, group, mass) = (&st.particles.kind, &st.particles.group, &st.particles.mass);
        self.vmax = st
            .acc
            .par_iter_mut()
            .zip(st.particles.vel.par_iter_mut())
            .enumerate()
            .map(|(i, (a, v))| {
                if kind[i] != Kind::Fluid {
                    *a = V::ZERO;
                    return 0.0;
                }
                let mut f = V::ZERO;
                for &u in list.lower_of(i) {
                    f -= fpair[u as usize];
                }
                for u in list.upper_of(i) {
                    f += fpair[u];
                }
                let mut acc = f / mass[i];
                if flags.body_force {
                    acc += body_force::acceleration(phases[group[i] as usize].g);
                }
                *a = acc;
                *v += acc * kick;
                v.length()
            })
            .reduce(|| 0.0, f64::max);
    }

    /// Total fluid momentum (fixed-order sum).
    pub fn momentum(&self) -> V {
        let s = &self.state;
        (0..s.len())
            .filter(|&i| s.particles.kind[i] == Kind::Fluid)
            .fold(V::ZERO, |acc, i| acc + s.particles.vel[i] * s.particles.mass[i])
    }

    /// Total fluid kinetic energy (fixed-order sum).
    pub fn kinetic_energy(&self) -> f64 {
        let s = &self.state;
        (0..s.len())
            .filter(|&i| s.particles.kind[i] == Kind::Fluid)
            .map(|i| 0.5 * s.particles.mass[i] * s.particles.vel[i].length_squared())
            .sum()
    }

    /// Bytes per particle held by the state arrays and the neighbour lists.
    pub fn bytes_per_particle(&self) -> usize {
        let n = self.state.len().max(1);
        let d = V::DIM;
        let state = 4 + 1 + 2 + 2 + 8 * d * 4 + 8 * 6 + 8;
        let lists = (self.list.pairs.capacity() * (8 + 4 + 16 + 8 * d)
            + (self.list.upper_off.capacity() + self.list.lower_off.capacity()) * 4
            + self.state.len() * (8 * d + std::mem::size_of::<Hot<V>>()))
            / n;
        state + lists
    }

    /// Number of fluid particles.
    pub fn fluid_count(&self) -> usize {
        self.state.particles.kind.iter().filter(|k| **k == Kind::Fluid).count()
    }
}

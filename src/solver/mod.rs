//! The solver: executes the lowered schedule step after step.
//!
//! A step is exactly the schedule's list of passes, in its order (`sdpd lower` prints the same
//! list): for velocity-Verlet, kick and drift, neighbour search, density (summation or continuity),
//! equation of state, wall extrapolation, colour gradient and interface stress, the fused pair loop
//! of the scheduled force terms, kick. Every per-particle sum is made in an order fixed by the
//! neighbour list alone (symmetric passes in blocks of cell planes, gathers over each particle's
//! row; no atomics), so a run is bit-identical for any thread count.

pub mod comm;
pub mod decompose;
mod dissipation;
pub mod droplets;
pub mod energy;
pub mod fluctuations;
pub mod forces;
pub mod guard;
pub mod measure;
pub mod neighbours;
pub mod open;
mod passes;
pub mod restart;

use crate::field::VectorField;
use crate::geometry::Shape;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::source::Span;
use crate::lower::particles::Kind;
use crate::lower::particles::{permute, ParticleSet};
use crate::lower::schedule::{Array, ForceTerm, NoSlip, Schedule, Stage};
use crate::lower::timestep::{Limit, K_B};
use crate::lower::Lowered;
use crate::math::Vector;
use crate::physics::eos;
use crate::physics::eos::Eos;
use crate::physics::kernels::Kernel;
use glam::DVec3;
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
    /// Body force now (the field at the evaluation's time, where it varies only in time).
    pub g: V,
    /// The body force where it varies: evaluated each step (per particle where it varies in space).
    pub g_field: Option<VectorField>,
    /// The `eos` entry.
    pub eos_origin: Span,
}

/// A wall.
#[derive(Clone, Debug)]
pub struct WallConst<V: Vector> {
    /// Name.
    pub name: String,
    /// Velocity of the wall as a body now.
    pub velocity: V,
    /// Its velocity as a field of time.
    pub motion: VectorField,
    /// Its surface's velocity along itself, a field of position and time.
    pub surface: VectorField,
    /// Region at t = 0.
    pub shape: Shape,
    /// Its tension with each phase, N/m (empty: neutral wetting).
    pub adhesion: Vec<f64>,
    /// The `wall` statement.
    pub origin: Span,
}

impl<V: Vector> WallConst<V> {
    /// True where its body velocity varies in time.
    pub fn moves_in_time(&self) -> bool {
        self.motion.uses().time()
    }

    /// True where its particles' prescribed velocities change during the run: the body velocity
    /// in time, the surface velocity in time, or in space on a wall that moves.
    pub fn varies(&self) -> bool {
        self.moves_in_time() || self.surface.uses().time() || (self.surface.uses().space() && !self.motion.is_zero())
    }
}

/// The particle state, structure of arrays, in cell order: the lowered particles plus the fields
/// the schedule computes. Fields of stages that are not scheduled stay empty.
#[derive(Clone, Debug, Default)]
pub struct State<V: Vector> {
    /// Ids, kinds, groups, positions, velocities (half-step velocity between the kicks) and masses.
    pub particles: ParticleSet<V>,
    /// Number density σ = ρ/m (fluid; walls from their extrapolated density).
    pub sigma: Vec<f64>,
    /// Density ρ (fluid: m σ or the continuity equation; wall: from the extrapolated pressure).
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
    /// dρ/dt of the last evaluation (continuity only).
    pub drho: Vec<f64>,
    /// dp/dt of the last evaluation (evolved pressure only).
    pub dp: Vec<f64>,
    /// Interface stress times V², Π V² (surface tension only).
    pub stress_v2: Vec<V::Mat>,
    /// Total colour gradient towards the other phases or empty space: the interface normal, of
    /// magnitude about one over the interface width (surface tension only).
    pub colour: Vec<V>,
    /// Colour gradient towards empty space, the free-surface normal `n` (free surfaces only).
    pub surface_normal: Vec<V>,
    /// The free-surface force per unit mass, `-α κ n / ρ` (free surfaces only).
    pub surface_acc: Vec<V>,
    /// The background pressure's acceleration of the transport velocity (transport velocity only).
    pub shift: Vec<V>,
    /// Each particle's viscous renormalisation tensor (renormalised viscous operator only).
    pub renormalisation: Vec<V::Mat>,
    /// Each wall particle's no-slip scale `β` (linear no-slip only; 1 for fluid).
    pub no_slip_scale: Vec<f64>,
}

/// An operation on every per-particle array of the state, whatever its element type (the
/// arrays a schedule does not need are empty; the operation keeps them so).
pub(crate) trait EachField {
    /// Applies to one array.
    fn apply<T: Copy>(&mut self, v: &mut Vec<T>);
}

impl<V: Vector> State<V> {
    /// Applies `op` to every per-particle array, the particle set's included: the one list of
    /// them, so that reordering, appending and removing particles cannot miss a field.
    pub(crate) fn each_field(&mut self, op: &mut impl EachField) {
        let p = &mut self.particles;
        op.apply(&mut p.id);
        op.apply(&mut p.kind);
        op.apply(&mut p.group);
        op.apply(&mut p.eos_phase);
        op.apply(&mut p.pos);
        op.apply(&mut p.vel);
        op.apply(&mut p.mass);
        for v in [
            &mut self.sigma,
            &mut self.rho,
            &mut self.p,
            &mut self.v2,
            &mut self.pv2,
            &mut self.eta,
            &mut self.drho,
            &mut self.dp,
            &mut self.no_slip_scale,
        ] {
            op.apply(v);
        }
        for v in [
            &mut self.acc,
            &mut self.vdis,
            &mut self.colour,
            &mut self.surface_normal,
            &mut self.surface_acc,
            &mut self.shift,
        ] {
            op.apply(v);
        }
        op.apply(&mut self.stress_v2);
        op.apply(&mut self.renormalisation);
    }

    /// Applies `op` to the array `a` names.
    pub(crate) fn each_array(&mut self, a: Array, op: &mut impl EachField) {
        match a {
            Array::Velocity => op.apply(&mut self.particles.vel),
            Array::NumberDensity => op.apply(&mut self.sigma),
            Array::Density => op.apply(&mut self.rho),
            Array::Pressure => op.apply(&mut self.p),
            Array::Volume2 => op.apply(&mut self.v2),
            Array::PressureVolume2 => op.apply(&mut self.pv2),
            Array::DensityRate => op.apply(&mut self.drho),
            Array::PressureRate => op.apply(&mut self.dp),
            Array::NoSlipScale => op.apply(&mut self.no_slip_scale),
            Array::Acceleration => op.apply(&mut self.acc),
            Array::WallVelocity => op.apply(&mut self.vdis),
            Array::Colour => op.apply(&mut self.colour),
            Array::SurfaceNormal => op.apply(&mut self.surface_normal),
            Array::SurfaceForce => op.apply(&mut self.surface_acc),
            Array::TransportShift => op.apply(&mut self.shift),
            Array::InterfaceStress => op.apply(&mut self.stress_v2),
            Array::ViscousRenormalisation => op.apply(&mut self.renormalisation),
        }
    }

    fn permute(&mut self, perm: &[u32]) {
        struct Permute<'a>(&'a [u32]);
        impl EachField for Permute<'_> {
            fn apply<T: Copy>(&mut self, v: &mut Vec<T>) {
                permute(v, self.0);
            }
        }
        self.each_field(&mut Permute(perm));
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

/// For each phase, the other sides it has surface tension with (`None`: empty space) and α.
pub(crate) type Partners = Vec<Vec<(Option<u16>, f64)>>;

/// A running simulation of one lowered scene (on one rank of a decomposed run: its particles and
/// their halo, see [`decompose`]).
#[derive(Clone)]
pub struct Simulation<V: Vector> {
    /// Particle state.
    pub state: State<V>,
    /// Simulated time, s.
    pub time: f64,
    /// The time the passes running stand for: the end of the step being taken (the start at
    /// t = 0), where fields of time are evaluated.
    clock: f64,
    /// The fastest wall particle's prescribed velocity (body plus surface), m/s.
    vwall: f64,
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
    /// 2D out-of-plane thickness t_z, m.
    pub thickness: f64,
    /// Lattice spacing, m.
    pub spacing: f64,
    /// Allowed relative density deviation.
    pub density_tolerance: f64,
    /// Total momentum at t = 0 (for the drift check in closed scenes).
    pub momentum0: V,
    /// The run's `time_step` span or statement, for diagnostics.
    pub run_origin: Span,
    fixed_dt: Option<f64>,
    static_limits: Vec<(Limit, f64)>,
    c_max: f64,
    /// The schedule: its stages are what `execute` runs, in order.
    schedule: Schedule,
    partners: Partners,
    cells: CellList,
    /// The Verlet neighbour lists.
    pub list: VerletList<V>,
    /// Scratch of the list build: which particles are walls.
    solid: Vec<bool>,
    /// The density summation computes the equation of state in its own pass (the schedule runs
    /// the equation of state right after it).
    fuse_eos: bool,
    /// Peak fluid speed after the last step.
    vmax: f64,
    /// What the last step (or the initial evaluation) ran, in order: each pass as it ran, with
    /// the terms its loop evaluated (see [`Simulation::trace`]).
    trace: Vec<(&'static str, Vec<&'static str>)>,
    /// Wall-clock seconds spent in each stage of the schedule so far, in its order.
    pub stage_seconds: Vec<f64>,
    /// True when the last drift made the pair lists stale.
    stale: bool,
    /// Scratch: the advective and diffusive density rates of the continuity pass.
    rates: Vec<(f64, f64)>,
    /// The energy bookkeeping, where a run asked for it.
    energy: Option<energy::EnergyTally>,
    /// The implicit dissipative step's solver, where scheduled.
    dissipation: dissipation::Dissipation<V>,
    /// The schedule holds the transport velocity: the pressure term reads `p - p_b`, and the
    /// force pass computes the background pressure's push in its own loop (the trace test checks
    /// that it runs in the schedule's place, right after the forces).
    transport: bool,
    /// Per particle id, a wall particle's depth below its wall's surface and its position at the
    /// start, in the frame of its wall's shape, fixed since walls move rigidly (linear no-slip only;
    /// depth 0 where the shape has no surface: Adami's reflection there).
    wall_frame: Vec<(f64, glam::DVec3)>,
    /// No wall moves as a body: the fluid's volume cannot change (the evolved pressure's mean
    /// rate is then held at zero).
    fixed_volume: bool,
    /// The open boundaries.
    openings: Vec<crate::lower::open::OpeningInfo>,
    /// The phase with the most fluid at the start: the one an outlet's pressure is prescribed
    /// for, where droplets of another pass through it.
    continuous_phase: u16,
    /// Mass through each opening so far.
    flux: Vec<open::Flux>,
    /// The id the next particle an inlet creates takes.
    next_id: u32,
    /// Each non-reflecting outlet's running mean of its outflow speed (`None` before the first
    /// evaluation).
    outflow_mean: Vec<Option<f64>>,
    /// Each pressure opening's buffer gradient, relaxed over a tenth of `outflow_mean`'s time.
    section_gradient: Vec<Option<f64>>,
    /// The ranks the run is spread over.
    comm: std::sync::Arc<dyn comm::Comm>,
    /// This rank's particles and halo.
    layout: decompose::Layout,
}

/// The space's box as arrays.
fn box_arrays<V: Vector>(lo: V, hi: V) -> ([f64; 3], [f64; 3]) {
    let mut min = [0.0; 3];
    let mut max = [0.0; 3];
    for a in 0..V::DIM {
        min[a] = lo.get(a);
        max[a] = hi.get(a);
    }
    (min, max)
}

/// True when a stage matching `second` comes right after one matching `first`: the solver then
/// runs the two in one pass (still in the schedule's order: the second reads only what the first
/// wrote for the same particle, or what was written before both).
fn follows(stages: &[Stage], first: impl Fn(&Stage) -> bool, second: impl Fn(&Stage) -> bool) -> bool {
    stages.windows(2).any(|w| first(&w[0]) && second(&w[1]))
}

/// How far a fixed step may exceed the acoustic limit at the current peak speed before the run stops.
const ACOUSTIC_MARGIN: f64 = 1.5;

/// The most a step is stretched to land on an output time.
const STRETCH: f64 = 1e-6;

/// Verlet-list skin as a fraction of the kernel support.
const SKIN: f64 = 0.1;

impl<V: Vector> Simulation<V> {
    /// Prepares a run: turns the schedule into the passes of a step, copies the particles, allocates
    /// the fields the schedule needs and evaluates the forces at t = 0.
    pub fn new(l: &Lowered<V>) -> Result<Self, Diagnostic> {
        Self::new_in(l, comm::serial())
    }

    /// [`Simulation::new`] on one rank of `comm`: every rank starts from the whole lowered set,
    /// and the first neighbour search keeps each rank's part.
    pub fn new_in(l: &Lowered<V>, comm: std::sync::Arc<dyn comm::Comm>) -> Result<Self, Diagnostic> {
        let terms: &[ForceTerm] = l
            .schedule
            .stages
            .iter()
            .find_map(|st| match st {
                Stage::Forces(ts) => Some(ts.as_slice()),
                _ => None,
            })
            .unwrap_or(&[]);
        let step = l.schedule.dissipative_step();
        let noise = step.and_then(|d| d.bath).map(|bath| dissipation::Noise {
            kt: K_B * bath.temperature / if V::DIM == 2 { l.thickness } else { 1.0 },
            seed: bath.seed,
        });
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
                g: V::from_dvec3(ph.body_force.at(DVec3::ZERO, 0.0)),
                g_field: (!ph.body_force.uses().is_constant()).then(|| ph.body_force.clone()),
                eos_origin: ph.eos_origin,
            })
            .collect();
        let walls = l
            .walls
            .iter()
            .map(|w| WallConst {
                name: w.name.clone(),
                velocity: V::from_dvec3(w.velocity.at(DVec3::ZERO, 0.0)),
                motion: w.velocity.clone(),
                surface: w.surface_velocity.clone(),
                shape: w.shape.clone(),
                adhesion: w.adhesion.clone(),
                origin: w.origin,
            })
            .collect();
        let scheduled = |want: &Stage| l.schedule.stages.contains(want);
        let capillary = l.schedule.stages.iter().any(|s| matches!(s, Stage::ColourGradient { .. }));
        let free_surface = scheduled(&Stage::Curvature);
        let transport = scheduled(&Stage::TransportVelocity);
        let renormalised = scheduled(&Stage::ViscousRenormalisation);
        let linear_no_slip = scheduled(&Stage::WallExtrapolation(NoSlip::Linear));
        let wall_frame: Vec<(f64, glam::DVec3)> = if linear_no_slip {
            let mut frame = vec![(0.0, glam::DVec3::ZERO); p.id.iter().map(|&i| i as usize + 1).max().unwrap_or(0)];
            for i in (0..n).filter(|&i| p.kind[i] == Kind::Wall) {
                let at = p.pos[i].to_dvec3();
                if let Some((d, _)) = l.walls[p.group[i] as usize].shape.signed_distance(at, V::DIM) {
                    if d < 0.0 {
                        frame[p.id[i] as usize] = (-d, at);
                    }
                }
            }
            frame
        } else {
            Vec::new()
        };
        let stress = terms.contains(&ForceTerm::SurfaceTension);
        let mut partners: Partners = vec![Vec::new(); l.phases.len()];
        for &(a, b, alpha) in &l.surface_tension {
            partners[a].push((b.map(|b| b as u16), alpha));
            if let Some(b) = b {
                partners[b].push((Some(a as u16), alpha));
            }
        }
        let rho: Vec<f64> = (0..n).map(|i| phases[p.eos_phase[i] as usize].rho0).collect();
        let evolved = scheduled(&Stage::PressureEvolution);
        let mut state = State {
            particles: p.clone(),
            sigma: (0..n).map(|i| rho[i] / p.mass[i]).collect(),
            // The evolved pressure starts at rest, the equation of state's at ρ0; otherwise each
            // step computes it before its first use.
            p: if evolved {
                (0..n)
                    .map(|i| {
                        let ph = &phases[p.eos_phase[i] as usize];
                        eos::pressure(&ph.eos, ph.rho0, ph.rho0) + l.initial_pressure.get(i).copied().unwrap_or(0.0)
                    })
                    .collect()
            } else {
                vec![0.0; n]
            },
            rho,
            acc: vec![V::ZERO; n],
            vdis: p.vel.clone(),
            v2: vec![0.0; n],
            pv2: vec![0.0; n],
            eta: (0..n)
                .map(|i| if p.kind[i] == Kind::Wall { 0.0 } else { phases[p.eos_phase[i] as usize].eta })
                .collect(),
            drho: if scheduled(&Stage::Continuity) { vec![0.0; n] } else { Vec::new() },
            dp: if evolved { vec![0.0; n] } else { Vec::new() },
            stress_v2: if stress { vec![V::MAT_ZERO; n] } else { Vec::new() },
            colour: if capillary { vec![V::ZERO; n] } else { Vec::new() },
            surface_normal: if free_surface { vec![V::ZERO; n] } else { Vec::new() },
            surface_acc: if free_surface { vec![V::ZERO; n] } else { Vec::new() },
            shift: if transport { vec![V::ZERO; n] } else { Vec::new() },
            renormalisation: if renormalised { vec![V::MAT_IDENTITY; n] } else { Vec::new() },
            no_slip_scale: if linear_no_slip { vec![1.0; n] } else { Vec::new() },
        };
        let static_limits: Vec<(Limit, f64)> = l
            .time_step
            .limits
            .iter()
            .copied()
            .filter(|(k, _)| *k != Limit::Acoustic && (*k != Limit::Viscous || l.time_step.viscous_binds))
            .collect();
        let (fixed_dt, run_origin) = (l.time_step.fixed.then_some(l.time_step.dt), l.time_step.origin);
        let (min, max) = box_arrays(l.domain_min, l.domain_max);
        let skin = SKIN * l.kernel.support();
        let cells = CellList::new(V::DIM, l.kernel.support() + skin, min, max, l.periodic);
        let fluid = |i: &usize| p.kind[*i] == Kind::Fluid;
        let momentum0 = (0..n).filter(fluid).fold(V::ZERO, |acc, i| acc + p.vel[i] * p.mass[i]);
        let vmax = (0..n).filter(fluid).map(|i| p.vel[i].length()).fold(0.0, f64::max);
        let continuous_phase = {
            let mut count = vec![0usize; l.phases.len()];
            for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
                count[p.group[i] as usize] += 1;
            }
            // The first of equal counts, so that the choice does not depend on an ordering.
            (0..count.len()).max_by_key(|&k| (count[k], std::cmp::Reverse(k))).unwrap_or(0) as u16
        };
        let layout = decompose::Layout::replicated(&mut state);
        let mut sim = Simulation {
            comm,
            layout,
            state,
            time: 0.0,
            clock: 0.0,
            vwall: 0.0,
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
            thickness: l.thickness,
            spacing: l.spacing,
            density_tolerance: l.density_tolerance,
            momentum0,
            run_origin,
            fixed_dt,
            static_limits,
            c_max: l.phases.iter().map(|p| p.eos.sound_speed).fold(0.0, f64::max),
            schedule: l.schedule.clone(),
            partners,
            cells,
            list: VerletList::new(skin),
            solid: Vec::new(),
            fuse_eos: follows(&l.schedule.stages, |s| *s == Stage::DensitySummation, |s| *s == Stage::EquationOfState),
            vmax,
            stage_seconds: Vec::new(),
            trace: Vec::new(),
            stale: true,
            rates: Vec::new(),
            energy: None,
            transport,
            fixed_volume: l.walls.iter().all(|w| w.velocity.is_zero()) && l.openings.is_empty(),
            openings: l.openings.clone(),
            continuous_phase,
            flux: vec![open::Flux::default(); l.openings.len()],
            outflow_mean: vec![None; l.openings.len()],
            section_gradient: vec![None; l.openings.len()],
            next_id: p.id.iter().map(|&i| i + 1).max().unwrap_or(0),
            wall_frame,
            dissipation: dissipation::Dissipation::new(noise, step.map(|d| d.method)),
        };
        sim.refresh_walls(0.0);
        sim.execute(0.0, true);
        Ok(sim)
    }

    /// Sets the walls' body velocities to their fields at `t`, and the prescribed velocity of the
    /// wall particles whose fields vary (body velocity in time, surface velocity in time, or in
    /// space on a wall that moves) to body plus surface velocity at their place; then the fastest.
    pub(crate) fn refresh_walls(&mut self, t: f64) {
        for w in self.walls.iter_mut().filter(|w| w.moves_in_time()) {
            w.velocity = V::from_dvec3(w.motion.at(DVec3::ZERO, t));
        }
        // Fixed prescribed velocities need the fastest found once, at the start.
        if t > 0.0 && !self.walls.iter().any(WallConst::varies) {
            return;
        }
        let s = &mut self.state;
        let walls = &self.walls;
        let (kind, group, pos) = (&s.particles.kind, &s.particles.group, &s.particles.pos);
        // Each particle takes its surface's velocity at the surface point nearest to it, in the
        // wall's frame (it has moved by ∫ V dt).
        let moved: Vec<DVec3> =
            walls.iter().map(|w| if w.varies() { w.motion.integral(t) } else { DVec3::ZERO }).collect();
        s.particles.vel.par_iter_mut().enumerate().filter(|(i, _)| kind[*i] == Kind::Wall).for_each(|(i, v)| {
            let g = group[i] as usize;
            let w = &walls[g];
            if w.varies() {
                let at = w.shape.surface_point(pos[i].to_dvec3() - moved[g], V::DIM) + moved[g];
                *v = w.velocity + V::from_dvec3(w.surface.at(at, t));
            }
        });
        let particles = (0..s.len())
            .filter(|&i| s.particles.kind[i] == Kind::Wall)
            .map(|i| s.particles.vel[i].length())
            .fold(0.0, f64::max);
        let particles = comm::max_f64(&*self.comm, particles);
        self.vwall = walls.iter().map(|w| w.velocity.length()).fold(particles, f64::max);
    }

    /// Each fluid particle's body force at the clock, where a phase's varies in space (empty
    /// otherwise); each phase's otherwise.
    pub(crate) fn body_forces(&self) -> (Vec<V>, Vec<V>) {
        let t = self.clock;
        let phase: Vec<V> = self
            .phases
            .iter()
            .map(|p| match &p.g_field {
                Some(f) if !f.uses().space() => V::from_dvec3(f.at(DVec3::ZERO, t)),
                _ => p.g,
            })
            .collect();
        if !self.phases.iter().any(|p| p.g_field.as_ref().is_some_and(|f| f.uses().space())) {
            return (phase, Vec::new());
        }
        let s = &self.state;
        let per = (0..s.len())
            .into_par_iter()
            .map(|i| {
                if s.particles.kind[i] != Kind::Fluid {
                    return V::ZERO;
                }
                let g = s.particles.group[i] as usize;
                match &self.phases[g].g_field {
                    Some(f) if f.uses().space() => V::from_dvec3(f.at(s.particles.pos[i].to_dvec3(), t)),
                    _ => phase[g],
                }
            })
            .collect();
        (phase, per)
    }

    /// The acoustic limit at the flow's current peak speed.
    fn acoustic_limit(&self) -> f64 {
        0.25 * self.kernel.h / (self.c_max + self.vmax.max(self.vwall))
    }

    /// The step size for the current state: the fixed one, or the smallest of the limits with the
    /// acoustic one at the current peak speed.
    fn choose_dt(&mut self) -> f64 {
        if let Some(dt) = self.fixed_dt {
            return dt;
        }
        let acoustic = self.acoustic_limit();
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

    /// Advances one step. Returns a diagnostic if an invariant broke.
    pub fn step(&mut self) -> Result<(), Diagnostic> {
        self.step_until(f64::INFINITY)
    }

    /// Advances one step, shortened if needed so as not to pass time `t_end` (outputs then fall on
    /// their exact times).
    pub fn step_until(&mut self, t_end: f64) -> Result<(), Diagnostic> {
        let mut dt = self.choose_dt();
        // A fixed step was checked against the speeds the scene states; a flow that speeds up
        // past them makes it unstable mid-run. The limit carries a safety factor (0.25 of the
        // support crossed per step), so the run stops once the step exceeds it by half: a noisy
        // box's fastest particle runs a few thermal speeds above the estimate.
        if let Some(fixed) = self.fixed_dt {
            let acoustic = self.acoustic_limit();
            if fixed > ACOUSTIC_MARGIN * acoustic {
                return Err(Diagnostic::error(
                    Code::UnstableTimeStep,
                    self.run_origin,
                    format!(
                        "step {}, t = {:.6e} s: the fixed time step {fixed:.4e} s is above the acoustic limit {acoustic:.4e} s now that the flow reaches {:.4e} m/s",
                        self.steps, self.time, self.vmax
                    ),
                    "the fixed step",
                )
                .with_help(format!(
                    "use `time_step auto`, which follows the peak speed, or a fixed step of at most {acoustic:.4e} s"
                )));
            }
        }
        // What remains to `t_end` is split into equal steps no longer than the limit (stretched by
        // at most a millionth): otherwise a step a little under the limit leaves a sliver before
        // each output (with the splitting integrator a third of Poiseuille's steps were slivers,
        // each a whole implicit solve).
        let remaining = t_end - self.time;
        if remaining.is_finite() && remaining > dt * (1.0 + STRETCH) {
            dt = remaining / (remaining / dt * (1.0 - STRETCH)).ceil();
        }
        let clamped = self.time + dt * (1.0 + STRETCH) >= t_end;
        if clamped {
            dt = t_end - self.time;
        }
        self.dt = dt;
        self.execute(dt, false);
        self.account_energy(dt);
        // A step shortened to reach `t_end` lands on it exactly, so outputs carry their nominal times.
        self.time = if clamped { t_end } else { self.time + dt };
        self.steps += 1;
        let verdict = guard::check(self);
        guard::agree(self, verdict)
    }

    /// Executes the schedule's passes in order; `initial` runs only the evaluation passes, at the
    /// current positions (t = 0).
    fn execute(&mut self, dt: f64, initial: bool) {
        // Taken out for the loop, so that each pass may borrow the simulation mutably.
        let stages = std::mem::take(&mut self.schedule.stages);
        self.clock = if initial { self.time } else { self.time + dt };
        self.trace.clear();
        if self.stage_seconds.len() != stages.len() {
            self.stage_seconds = vec![0.0; stages.len()];
        }
        for (k, stage) in stages.iter().enumerate().filter(|(_, s)| !initial || s.evaluates()) {
            let t0 = std::time::Instant::now();
            match stage {
                // `new` refused the integrators the solver does not run.
                Stage::KickDrift(_) => self.kick_drift(dt),
                Stage::OpenBoundaries => self.open_boundaries(),
                Stage::BufferValues => self.buffer_values(),
                Stage::NeighbourSearch => self.neighbour_search(),
                Stage::DensitySummation => self.density_summation(),
                Stage::Continuity => self.continuity(dt),
                Stage::EquationOfState => self.equation_of_state(),
                Stage::PressureEvolution => self.pressure_evolution(dt),
                Stage::WallExtrapolation(no_slip) => self.wall_extrapolation(*no_slip),
                Stage::ColourGradient { wetting } => self.colour_gradient(*wetting),
                Stage::Curvature => self.curvature(),
                Stage::Forces(terms) => self.forces(terms),
                Stage::TransportVelocity => self.transport_velocity(),
                Stage::ViscousRenormalisation => self.viscous_renormalisation(),
                Stage::Kick(_) => self.kick(0.5 * dt),
                Stage::Dissipation(_) => self.dissipation(dt),
            }
            self.sync_halo(stage.halo_writes());
            self.stage_seconds[k] += t0.elapsed().as_secs_f64();
        }
        self.schedule.stages = stages;
    }

    /// What the last step ran, in order: each pass as the solver ran it, with the terms its loop
    /// evaluated, as recorded by the passes themselves (not read off the schedule). A test
    /// compares it with the schedule's [`Stage::expected_trace`] for every shipped scenario.
    pub fn trace(&self) -> &[(&'static str, Vec<&'static str>)] {
        &self.trace
    }

    /// Records that a pass runs.
    pub(crate) fn ran(&mut self, stage: &'static str) {
        self.trace.push((stage, Vec::new()));
    }

    /// Records that the pass running evaluated a term.
    pub(crate) fn ran_term(&mut self, term: &'static str) {
        if let Some(last) = self.trace.last_mut() {
            last.1.push(term);
        }
    }

    /// The schedule's stages with the seconds spent in each so far.
    pub fn stage_times(&self) -> Vec<(&'static str, f64)> {
        self.schedule.stages.iter().zip(&self.stage_seconds).map(|(s, t)| (s.name(), *t)).collect()
    }

    /// The fluid mass (per unit depth in 2D; a fixed-order sum over every rank).
    pub fn fluid_mass(&self) -> f64 {
        let p = &self.state.particles;
        self.sum(|i| if p.kind[i] == Kind::Fluid { p.mass[i] } else { 0.0 })
    }

    /// Total fluid momentum (a sum in the fixed order of [`decompose::ordered_sum`], over every rank).
    pub fn momentum(&self) -> V {
        let p = &self.state.particles;
        self.sum(|i| if p.kind[i] == Kind::Fluid { p.vel[i] * p.mass[i] } else { V::ZERO })
    }

    /// Total fluid kinetic energy (a fixed-order sum over every rank).
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.state.particles;
        self.sum(|i| if p.kind[i] == Kind::Fluid { 0.5 * p.mass[i] * p.vel[i].length_squared() } else { 0.0 })
    }

    /// `Σ f(i)` over the particles of every rank, in an order that depends on neither the rank nor
    /// the thread count (see [`decompose::ordered_sum`]).
    pub fn sum<T>(&self, f: impl Fn(usize) -> T + Sync) -> T
    where
        T: Copy + Send + Default + std::ops::Add<Output = T>,
    {
        decompose::ordered_sum(&self.layout, &*self.comm, f)
    }

    /// Bytes per particle held by the particle state, the fields the schedule allocated, the
    /// neighbour lists and the implicit step's buffers (capacities, not lengths).
    pub fn bytes_per_particle(&self) -> usize {
        let n = self.state.len().max(1);
        let s = &self.state;
        let v = std::mem::size_of::<V>();
        let m = std::mem::size_of::<V::Mat>();
        let p = &s.particles;
        let particles = p.id.capacity() * 4
            + p.kind.capacity() * std::mem::size_of::<Kind>()
            + (p.group.capacity() + p.eos_phase.capacity()) * 2
            + (p.pos.capacity() + p.vel.capacity()) * v
            + p.mass.capacity() * 8;
        let scalars = [&s.sigma, &s.rho, &s.p, &s.v2, &s.pv2, &s.eta, &s.drho, &s.dp, &s.no_slip_scale]
            .iter()
            .map(|x| x.capacity() * 8)
            .sum::<usize>();
        let vectors = [&s.acc, &s.vdis, &s.colour, &s.surface_normal, &s.surface_acc, &s.shift]
            .iter()
            .map(|x| x.capacity() * v)
            .sum::<usize>();
        let tensors = (s.stress_v2.capacity() + s.renormalisation.capacity()) * m;
        let walls = self.wall_frame.capacity() * std::mem::size_of::<(f64, glam::DVec3)>();
        (particles
            + scalars
            + vectors
            + tensors
            + walls
            + self.list.bytes()
            + self.solid.capacity()
            + self.cells.bytes())
            / n
            + self.dissipation.bytes(n)
    }

    /// True when the schedule has an implicit dissipative step (the viscous term is not in the
    /// explicit pair pass).
    pub(crate) fn has_implicit_step(&self) -> bool {
        self.schedule.implicit_dissipation()
    }

    /// Caps the implicit step's iterations per step (below the solver's own cap: to test the guard).
    pub fn cap_implicit_iterations(&mut self, cap: u32) {
        self.dissipation.cap = Some(cap);
    }

    /// The implicit dissipative step's figures for the report, where the schedule has one.
    pub fn implicit_stats(&self) -> Option<crate::io::report::ImplicitStats> {
        if !self.has_implicit_step() {
            return None;
        }
        let d = &self.dissipation;
        Some(crate::io::report::ImplicitStats {
            integrator: if d.implicit_walls { "splitting" } else { "verlet" }.into(),
            solver: if d.implicit_walls { "bicgstab" } else { "cg" }.into(),
            theta: d.theta,
            iterations_mean: d.iterations as f64 / self.steps.max(1) as f64,
            iterations_max: d.max_iterations,
            unconverged_steps: d.unconverged,
        })
    }

    /// Conjugate-gradient iterations of the implicit dissipative step: total, most in one step,
    /// and steps that did not reach the tolerance.
    pub fn solver_iterations(&self) -> (u64, u32, u64) {
        let d = &self.dissipation;
        (d.iterations, d.max_iterations, d.unconverged)
    }

    /// What turns a mass into a real one: the out-of-plane thickness in 2D (masses are per unit
    /// depth), 1 in 3D.
    pub fn depth(&self) -> f64 {
        if V::DIM == 2 {
            self.thickness
        } else {
            1.0
        }
    }

    /// Fluid particle `i`'s density as its compression stands: the density itself, or with the
    /// evolved pressure the density its pressure stands for by the phase's equation of state (the
    /// summation density then gives only the particle's volume, and its deviations measure the
    /// arrangement, not the fluid's compression).
    pub fn compression_density(&self, i: usize) -> f64 {
        let s = &self.state;
        if s.dp.is_empty() {
            return s.rho[i];
        }
        let ph = &self.phases[s.particles.eos_phase[i] as usize];
        eos::density(&ph.eos, ph.rho0, s.p[i])
    }

    /// One more than the largest persistent id given so far (the same on every rank).
    pub fn id_bound(&self) -> u32 {
        self.next_id
    }

    /// Number of fluid particles, over every rank (every rank calls it).
    pub fn fluid_count(&self) -> usize {
        let kind = &self.state.particles.kind;
        let mine = self.owned().filter(|&i| kind[i] == Kind::Fluid).count() as u64;
        comm::sum_counts(&*self.comm, &[mine])[0] as usize
    }
}

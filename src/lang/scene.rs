//! The checked scene: names resolved, units converted to SI `f64`, defaults applied. Every part keeps
//! the span it came from (its origin), so later stages can point at the `.sdpd` text.

use super::source::{Sources, Span};
use crate::field::{ScalarField, VectorField};
use crate::geometry::Shape;
pub use crate::physics::eos::{Eos, EosKind};
pub use crate::physics::kernels::KernelKind;
pub use crate::physics::reference::ReferenceKind;
use glam::DVec3;
use std::sync::Arc;

/// Index of a phase in file order.
pub type PhaseId = usize;
/// Index of a wall in file order.
pub type WallId = usize;

/// A fluid phase.
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    /// Name.
    pub name: String,
    /// Rest density ρ0, kg/m³.
    pub density: f64,
    /// Dynamic viscosity η, Pa·s.
    pub viscosity: f64,
    /// Equation of state.
    pub eos: Eos,
    /// The `eos` entry.
    pub eos_origin: Span,
    /// Per-phase body force, m/s² (added to the scene's): a field of `x y z t`.
    pub body_force: VectorField,
    /// The `phase` statement.
    pub origin: Span,
}

/// A `fill` statement.
#[derive(Clone, Debug, PartialEq)]
pub struct Fill {
    /// The phase placed.
    pub phase: PhaseId,
    /// Where.
    pub shape: Shape,
    /// Initial velocity, m/s: a field of position.
    pub velocity: VectorField,
    /// Initial pressure above the background pressure, Pa: a field of position, with its place
    /// (`pressure edac` only: the equation of state reads pressure off the density).
    pub pressure: Option<(ScalarField, Span)>,
    /// The statement.
    pub origin: Span,
}

/// How many particle layers a wall gets.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Layers {
    /// Enough for the kernel support: `ceil(support / dx)`.
    Auto,
    /// As given.
    Fixed(u32),
}

/// A wall.
#[derive(Clone, Debug, PartialEq)]
pub struct Wall {
    /// Name.
    pub name: String,
    /// Where.
    pub shape: Shape,
    /// Velocity of the wall as a body, m/s: a field of time; its particles move with it.
    pub velocity: VectorField,
    /// Velocity of the surface along itself, m/s: a field of position and time; the particles
    /// stay put and the fluid sees it as the no-slip velocity (a sliding lid, a turning cylinder).
    pub surface_velocity: VectorField,
    /// Layer count.
    pub layers: Layers,
    /// Where `layers` is written (for the too-few-layers error), else the statement.
    pub layers_span: Span,
    /// Its particles on rings that follow its circular surface (`placement body_fitted`), not on
    /// the lattice.
    pub body_fitted: bool,
    /// The angles at which interfaces meet it (`contact_angle water oil 60 deg`); none: neutral
    /// wetting, 90 degrees.
    pub contact_angles: Vec<ContactAngle>,
    /// The statement.
    pub origin: Span,
}

/// The angle at which the interface between two phases meets a wall, measured through the first.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactAngle {
    /// The phase the angle is measured through.
    pub a: PhaseId,
    /// The other phase.
    pub b: PhaseId,
    /// The angle, radians, in (0, π).
    pub theta: f64,
    /// The entry.
    pub origin: Span,
}

impl Wall {
    /// The wall's tension with each phase, N/m, from its contact angles by Young's law: for an
    /// angle `θ` through `a` against `b` with surface tension `α`, `γ_b - γ_a = α cos θ`. Each
    /// group of phases linked by angles has its least tension zero (only differences act at a
    /// contact line); a phase without an angle has none. `Err(k)`: angle `k` contradicts the
    /// others (three phases whose angles do not close).
    pub fn adhesion(&self, phases: usize, tensions: &[SurfaceTension]) -> Result<Vec<f64>, usize> {
        let alpha = |a: PhaseId, b: PhaseId| tensions.iter().find(|s| s.joins(a, Some(b))).map_or(0.0, |s| s.alpha);
        let mut gamma: Vec<Option<f64>> = vec![None; phases];
        let mut group = vec![usize::MAX; phases];
        // Propagate from each unvisited phase of an angle until nothing changes: few phases, few
        // angles, so the quadratic sweep is nothing.
        for (start, c) in self.contact_angles.iter().enumerate() {
            if gamma[c.a].is_some() {
                continue;
            }
            gamma[c.a] = Some(0.0);
            group[c.a] = start;
            let mut changed = true;
            while changed {
                changed = false;
                for (k, e) in self.contact_angles.iter().enumerate() {
                    let jump = alpha(e.a, e.b) * e.theta.cos();
                    match (gamma[e.a], gamma[e.b]) {
                        (Some(ga), None) => {
                            (gamma[e.b], group[e.b], changed) = (Some(ga + jump), start, true);
                        }
                        (None, Some(gb)) => {
                            (gamma[e.a], group[e.a], changed) = (Some(gb - jump), start, true);
                        }
                        (Some(ga), Some(gb)) => {
                            if (gb - ga - jump).abs() > 1e-9 * alpha(e.a, e.b).max(f64::MIN_POSITIVE) {
                                return Err(k);
                            }
                        }
                        (None, None) => {}
                    }
                }
            }
        }
        let mut out = vec![0.0; phases];
        for (p, g) in gamma.iter().enumerate() {
            let Some(g) = g else { continue };
            let least =
                (0..phases).filter(|&q| group[q] == group[p]).filter_map(|q| gamma[q]).fold(f64::INFINITY, f64::min);
            out[p] = g - least;
        }
        Ok(out)
    }
}

/// How an inlet prescribes its velocity.
#[derive(Clone, Debug, PartialEq)]
pub enum InletVelocity {
    /// A field of position and time, m/s.
    Field(VectorField),
    /// A profile across the opening along its inward normal: `parabolic` (Poiseuille's in 2D, the
    /// product of two parabolas across a rectangular duct in 3D) or `uniform`, of a mean speed.
    Profile {
        /// Parabolic, else uniform.
        parabolic: bool,
        /// What sets its size.
        rate: Rate,
    },
}

/// The size of an inlet's profile.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Rate {
    /// Mean speed across the opening, m/s.
    MeanSpeed(f64),
    /// Volume flow rate, m³/s (in 2D over the thickness `t_z`).
    FlowRate(f64),
    /// Flow rate per unit depth of a 2D scene, m²/s.
    FlowRatePerDepth(f64),
}

impl Rate {
    /// The mean speed across an opening of area `across` (its width in 2D), m/s; `depth` is the
    /// out-of-plane thickness in 2D (1 in 3D), over which a volume rate spreads.
    pub fn mean_speed(self, across: f64, depth: f64) -> f64 {
        match self {
            Rate::MeanSpeed(u) => u,
            Rate::FlowRate(q) => q / (across * depth),
            Rate::FlowRatePerDepth(q) => q / across,
        }
    }
}

/// An open boundary: a face of the space's box where fluid enters (`inlet`) or leaves (`outlet`)
/// through a buffer of particles beyond the face.
#[derive(Clone, Debug, PartialEq)]
pub struct Opening {
    /// Name.
    pub name: String,
    /// An outlet (else an inlet).
    pub outlet: bool,
    /// The axis the face is normal to.
    pub axis: usize,
    /// The inward normal's sign along `axis`: +1 where the buffer lies below the face.
    pub inward: f64,
    /// The face's coordinate on `axis`, m.
    pub plane: f64,
    /// The phase that enters (inlets).
    pub phase: Option<PhaseId>,
    /// The prescribed velocity (inlets; else the fluid's, extrapolated).
    pub velocity: Option<InletVelocity>,
    /// The time over which the prescribed velocity rises from zero, s (0: none).
    pub ramp: f64,
    /// A pressure outlet that lets plane pressure waves through (`non_reflecting on`).
    pub non_reflecting: bool,
    /// The prescribed pressure above the background, Pa, a field of position and time (else the
    /// fluid's, extrapolated).
    pub pressure: Option<ScalarField>,
    /// The statement.
    pub origin: Span,
}

/// Surface tension between two phases.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceTension {
    /// First phase.
    pub a: PhaseId,
    /// Second phase, or `None` for empty space (a free surface: `surface_tension water empty α`).
    pub b: Option<PhaseId>,
    /// Coefficient α, N/m.
    pub alpha: f64,
    /// The statement.
    pub origin: Span,
}

impl SurfaceTension {
    /// True where it is the pair `a`, `b` (in either order; `b = None` is empty space).
    pub fn joins(&self, a: PhaseId, b: Option<PhaseId>) -> bool {
        (self.a, self.b) == (a, b) || (Some(self.a) == b && self.b == Some(a))
    }
}

/// Thermal fluctuations.
#[derive(Clone, Debug, PartialEq)]
pub struct Thermal {
    /// Temperature, K.
    pub temperature: f64,
    /// Seed of the counter-based noise stream.
    pub seed: u64,
    /// The statement.
    pub origin: Span,
}

/// A run option the file sets itself: on (the second of its two words) or off, and where.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Explicit {
    /// `on` (`renormalised`, `linear`) rather than `off` (`standard`, `adami`).
    pub on: bool,
    /// The setting.
    pub origin: Span,
}

/// Time-step choice.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum TimeStep {
    /// Chosen each step from the stability limits.
    Auto,
    /// Fixed, in s, with the span of the value.
    Fixed(f64, Span),
}

/// Time integrators.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Velocity-Verlet (kick-drift-kick).
    Verlet,
    /// Pairwise exact splitting of the dissipative terms (Litvinov et al. 2010): not bound by the
    /// viscous limit.
    Splitting,
}

impl Integrator {
    /// The language's names.
    pub const NAMES: &'static [&'static str] = &["verlet", "splitting"];

    /// The language name.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Verlet => "verlet",
            Integrator::Splitting => "splitting",
        }
    }
}

/// How density is computed.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum DensityMethod {
    /// Number-density summation (Hu & Adams 2006).
    Summation,
    /// Continuity equation (for free surfaces).
    Continuity,
}

/// How pressure is found.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum PressureMethod {
    /// From the density, by each phase's equation of state.
    Eos,
    /// Evolved by the entropically damped artificial compressibility equation
    /// `dp/dt = -ρ c² ∇·v + ν_e ∇²p` (Clausen 2013; Ramachandran & Puri 2019): the density
    /// (by summation) gives only the particles' volumes.
    Edac,
}

impl PressureMethod {
    /// The language's names.
    pub const NAMES: &'static [&'static str] = &["equation_of_state", "edac"];
}

/// Quantities `stop_if` can watch.
pub const STOP_QUANTITIES: &[&str] = &["max_density_error", "kinetic_energy", "max_speed", "error"];

/// A stop condition.
#[derive(Clone, Debug, PartialEq)]
pub struct StopIf {
    /// One of [`STOP_QUANTITIES`].
    pub quantity: String,
    /// True for `>`/`>=`, false for `<`/`<=`.
    pub above: bool,
    /// Threshold, SI.
    pub value: f64,
    /// The entry.
    pub origin: Span,
}

/// The `run` block.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// End time, s.
    pub until: f64,
    /// Time step.
    pub time_step: TimeStep,
    /// Integrator.
    pub integrator: Integrator,
    /// Density computation.
    pub density: DensityMethod,
    /// Pressure computation.
    pub pressure: PressureMethod,
    /// The `pressure` setting, where the file has one.
    pub pressure_origin: Option<Span>,
    /// Allowed relative density deviation from ρ0 before the run stops (default 5%).
    pub density_tolerance: f64,
    /// Transport-velocity formulation (Adami, Hu & Adams 2013): the background pressure moves
    /// the particles instead of entering the momentum equation. Unset, the lowering's rule decides.
    pub transport_velocity: Option<Explicit>,
    /// Renormalised viscous operator (`viscous_operator renormalised`): exact for quadratic
    /// velocity fields on any particle arrangement with a full support (physics.md). Unset, the
    /// lowering's rule decides.
    pub renormalised_viscosity: Option<Explicit>,
    /// Linear no-slip extrapolation (`no_slip linear`): a wall particle's velocity is the fluid's
    /// extrapolated linearly through the wall surface to its depth (physics.md). Unset, the
    /// lowering's rule decides.
    pub linear_no_slip: Option<Explicit>,
    /// Stop conditions.
    pub stop_if: Vec<StopIf>,
    /// The statement.
    pub origin: Span,
}

/// A per-particle quantity that outputs measure.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Velocity x component, m/s.
    Ux,
    /// Velocity y component, m/s.
    Uy,
    /// Velocity z component, m/s.
    Uz,
    /// Speed |v|, m/s.
    Speed,
    /// Density, kg/m³.
    Rho,
    /// Pressure, Pa.
    P,
    /// Particle mass (per unit depth in 2D).
    Mass,
    /// Phase index in file order.
    Phase,
    /// Kinetic temperature of the particle, `m |v|² / (d k_B)` (2D: `m` times the thickness), K;
    /// in a profile, the bin's `Σ m |v - ū|² / (d N k_B)` about its mean velocity `ū`, so that a flow
    /// is not read as heat.
    TKin,
    /// Height of the fluid's top surface, m: in a profile, the highest fluid particle of each bin
    /// plus half a spacing, along the vertical axis (y in 2D, z in 3D); a film-height profile.
    Height,
}

impl Quantity {
    /// Every quantity, in the order of [`Quantity::NAMES`].
    pub const ALL: [Quantity; 10] = [
        Quantity::Ux,
        Quantity::Uy,
        Quantity::Uz,
        Quantity::Speed,
        Quantity::Rho,
        Quantity::P,
        Quantity::Mass,
        Quantity::Phase,
        Quantity::TKin,
        Quantity::Height,
    ];
    /// The language names.
    pub const NAMES: &'static [&'static str] =
        &["u.x", "u.y", "u.z", "speed", "rho", "p", "mass", "phase", "t_kin", "height"];

    /// The quantity a language name stands for.
    pub fn from_name(name: &str) -> Option<Quantity> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::ALL[i])
    }

    /// The language name (also in file names).
    pub fn name(self) -> &'static str {
        Self::NAMES[Self::ALL.iter().position(|q| *q == self).unwrap_or(0)]
    }

    /// An axis label with the SI unit; `dim` picks the 2D per-depth mass unit.
    pub fn label(self, dim: usize) -> String {
        let unit = match self {
            Quantity::Ux | Quantity::Uy | Quantity::Uz | Quantity::Speed => "m/s",
            Quantity::Rho => "kg/m³",
            Quantity::P => "Pa",
            Quantity::Mass => {
                if dim == 2 {
                    "kg/m"
                } else {
                    "kg"
                }
            }
            Quantity::Phase => "",
            Quantity::TKin => "K",
            Quantity::Height => "m",
        };
        let sym = match self {
            Quantity::Ux => "u_x",
            Quantity::Uy => "u_y",
            Quantity::Uz => "u_z",
            Quantity::Speed => "|u|",
            Quantity::Rho => "ρ",
            Quantity::P => "p",
            Quantity::Mass => "m",
            Quantity::Phase => "phase",
            Quantity::TKin => "T_kin",
            Quantity::Height => "height",
        };
        if unit.is_empty() {
            sym.to_string()
        } else {
            format!("{sym} ({unit})")
        }
    }
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A plot an output block asks for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Plot {
    /// Each profile against the exact one at several times (SVG).
    Profile,
    /// The error against simulated and wall time (SVG).
    Error,
    /// The particles at every output time (PNG frames and an animated GIF), coloured by phase or by
    /// a quantity.
    Particles(Option<Quantity>),
    /// The energy budget against time (`energy.csv`, SVG).
    Energy,
    /// The kinetic temperature and its running average against time, with `thermal` (SVG).
    Temperature,
    /// The velocity distribution against Maxwell-Boltzmann, with `thermal` (`velocities.csv`,
    /// SVG).
    Velocities,
}

impl Plot {
    /// The language names.
    pub const NAMES: &'static [&'static str] =
        &["profile", "error", "particles", "energy", "temperature", "velocities"];
}

impl std::fmt::Display for Plot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Plot::Profile => f.write_str("profile"),
            Plot::Error => f.write_str("error"),
            Plot::Particles(None) => f.write_str("particles"),
            Plot::Particles(Some(q)) => write!(f, "particles by {q}"),
            Plot::Energy => f.write_str("energy"),
            Plot::Temperature => f.write_str("temperature"),
            Plot::Velocities => f.write_str("velocities"),
        }
    }
}

/// A binned profile.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// What is measured.
    pub quantity: Quantity,
    /// Axis of the bins.
    pub along: usize,
    /// Optional slab position.
    pub at: Option<f64>,
    /// Bin count (default: one per particle row).
    pub bins: Option<u32>,
    /// The entry.
    pub origin: Span,
}

/// A point probe.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// What is measured.
    pub quantity: Quantity,
    /// Where.
    pub at: DVec3,
    /// The entry.
    pub origin: Span,
}

/// The `output` block.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Output {
    /// Output interval, s (default: a twentieth of the run).
    pub every: f64,
    /// HDF5 snapshots.
    pub snapshot: bool,
    /// Profiles.
    pub profiles: Vec<Profile>,
    /// Probes.
    pub probes: Vec<Probe>,
    /// JSON run report.
    pub report: bool,
    /// Plots asked for.
    pub plots: Vec<Plot>,
    /// Where each plot was asked for (parallel to `plots`).
    pub plot_origins: Vec<Span>,
}

/// A reference with its origin.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Which solution, with its parameters.
    pub kind: ReferenceKind,
    /// The statement.
    pub origin: Span,
}

/// The space: dimension, extent and periodic axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Space {
    /// 2 or 3.
    pub dim: usize,
    /// Lower corner, m (z = 0 in 2D).
    pub min: DVec3,
    /// Upper corner, m.
    pub max: DVec3,
    /// Periodic flags per axis.
    pub periodic: [bool; 3],
    /// The statement.
    pub origin: Span,
}

/// The `particles` block.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleParams {
    /// Lattice spacing dx, m.
    pub spacing: f64,
    /// Kernel.
    pub kernel: KernelKind,
    /// h / dx.
    pub smoothing: f64,
    /// Out-of-plane thickness t_z for 2D (default dx), m.
    pub thickness: f64,
    /// `relaxation on`: the particles next to curved walls and free surfaces are relaxed against
    /// them before the run (`lower/relax.rs`).
    pub relaxation: bool,
    /// The statement.
    pub origin: Span,
}

impl ParticleParams {
    /// Smoothing length h, m.
    pub fn h(&self) -> f64 {
        self.smoothing * self.spacing
    }

    /// Kernel support radius, m.
    pub fn support(&self) -> f64 {
        self.h() * self.kernel.support_factor()
    }
}

/// A checked scenario.
#[derive(Clone, Debug)]
pub struct Scene {
    /// `scenario "NAME"`.
    pub name: String,
    /// The space.
    pub space: Space,
    /// Particle parameters.
    pub particles: ParticleParams,
    /// Phases, in file order.
    pub phases: Vec<Phase>,
    /// Fills, in file order (later override earlier).
    pub fills: Vec<Fill>,
    /// Walls, in file order.
    pub walls: Vec<Wall>,
    /// Open boundaries (inlets and outlets), in file order.
    pub openings: Vec<Opening>,
    /// Scene body force, m/s²: a field of `x y z t`.
    pub body_force: VectorField,
    /// Surface tension pairs.
    pub surface_tension: Vec<SurfaceTension>,
    /// Thermal fluctuations, if any.
    pub thermal: Option<Thermal>,
    /// The run.
    pub run: Run,
    /// The outputs.
    pub output: Output,
    /// References.
    pub references: Vec<Reference>,
    /// What the run must show.
    pub expect: Option<super::expect::Expect>,
    /// The texts the origins point into.
    pub sources: Arc<Sources>,
}

impl Scene {
    /// Space dimension.
    pub fn dim(&self) -> usize {
        self.space.dim
    }

    /// The largest magnitude a field reaches in the space over the run (sampled; exact for a
    /// constant): the speed or acceleration the step-size and sound-speed rules take.
    pub fn peak(&self, f: &VectorField) -> f64 {
        f.peak(self.space.min, self.space.max, self.run.until)
    }

    /// The fastest speed an inlet prescribes (a profile's peak: 1.5 times its mean in 2D, 2.25
    /// in 3D; a field's sampled over the face); 0 without inlets.
    pub fn inlet_speed(&self) -> f64 {
        self.openings.iter().filter(|o| !o.outlet).map(|o| self.inlet_speed_of(o)).fold(0.0, f64::max)
    }

    /// The fastest speed one opening prescribes (0 where it prescribes none).
    pub fn inlet_speed_of(&self, o: &Opening) -> f64 {
        match &o.velocity {
            Some(InletVelocity::Profile { parabolic, rate }) => {
                let across = self.open_section(o);
                let depth = if self.dim() == 2 { self.particles.thickness } else { 1.0 };
                rate.mean_speed(across, depth) * if *parabolic { 1.5f64.powi(self.dim() as i32 - 1) } else { 1.0 }
            }
            Some(InletVelocity::Field(f)) => {
                let (mut lo, mut hi) = (self.space.min, self.space.max);
                lo[o.axis] = o.plane;
                hi[o.axis] = o.plane;
                f.peak(lo, hi, self.run.until)
            }
            None => 0.0,
        }
    }

    /// The area (2D: width) of an opening's face not covered by walls, sampled on a grid of a
    /// quarter spacing just inside the face: the walls bound the section a flow rate is spread
    /// over (the box's whole extent took the T-junction's inlets for three and ten times wider
    /// than their channels, and their speeds for as much slower).
    pub fn open_section(&self, o: &Opening) -> f64 {
        let dim = self.dim();
        let step = if dim == 2 { 0.25 } else { 0.5 } * self.particles.spacing;
        let across: Vec<usize> = (0..dim).filter(|&a| a != o.axis).collect();
        let counts: Vec<usize> = across
            .iter()
            .map(|&a| (((self.space.max[a] - self.space.min[a]) / step).ceil() as usize).clamp(1, 1 << 16))
            .collect();
        let cell: Vec<f64> =
            across.iter().zip(&counts).map(|(&a, &n)| (self.space.max[a] - self.space.min[a]) / n as f64).collect();
        let mut open = 0usize;
        let total: usize = counts.iter().product();
        for k in 0..total {
            let mut p = DVec3::ZERO;
            p[o.axis] = o.plane + o.inward * 0.25 * step;
            let mut rest = k;
            for (j, &a) in across.iter().enumerate() {
                p[a] = self.space.min[a] + (rest % counts[j]) as f64 * cell[j] + 0.5 * cell[j];
                rest /= counts[j];
            }
            if !self.walls.iter().any(|w| w.shape.contains(p, dim)) {
                open += 1;
            }
        }
        let area: f64 = cell.iter().product::<f64>() * open as f64;
        if area > 0.0 {
            area
        } else {
            across.iter().map(|&a| self.space.max[a] - self.space.min[a]).product()
        }
    }

    /// The largest pressure difference the open boundaries set up: between prescribed pressures
    /// (sampled at the start), and the viscous drop `8 η u_max ℓ / w²` (Poiseuille's) a velocity
    /// inlet drives down a channel as long as the box along its axis and as wide as the box's
    /// narrowest extent across.
    pub fn open_pressure_drop(&self) -> f64 {
        let prescribed: Vec<f64> =
            self.openings.iter().filter_map(|o| o.pressure.as_ref()).map(|f| f.at(self.space.min, 0.0)).collect();
        let mut drop = if prescribed.len() > 1 {
            prescribed.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - prescribed.iter().copied().fold(f64::INFINITY, f64::min)
        } else {
            prescribed.first().map_or(0.0, |p| p.abs())
        };
        let u = self.inlet_speed();
        for o in self.openings.iter().filter(|o| !o.outlet && o.velocity.is_some()) {
            let ell = self.space.max[o.axis] - self.space.min[o.axis];
            let w = (0..self.dim())
                .filter(|&a| a != o.axis)
                .map(|a| self.space.max[a] - self.space.min[a])
                .fold(f64::INFINITY, f64::min);
            let eta = o.phase.map_or(0.0, |p| self.phases[p].viscosity);
            drop = drop.max(8.0 * eta * u * ell / (w * w));
        }
        drop
    }

    /// The fastest a wall's fluid-facing surface moves: its body velocity plus its surface velocity,
    /// sampled over the part of the space the wall's shape bounds (a turning cylinder's rim, not
    /// the box's far corner).
    pub fn wall_speed(&self, w: &Wall) -> f64 {
        let field = w.velocity.plus(&w.surface_velocity);
        // A circle's surface is where its particles take their velocity: sampled along it (the
        // corners of its box turn 1.4 times as fast about its centre).
        if let Some(round) = w.shape.round(self.dim()) {
            let mut peak: f64 = 0.0;
            for k in 0..=64 {
                let t = self.run.until * k as f64 / 64.0;
                for j in 0..64 {
                    let th = std::f64::consts::TAU * j as f64 / 64.0;
                    let at = round.center + glam::DVec3::new(th.cos(), th.sin(), 0.0) * round.radius;
                    peak = peak.max(field.at(at, t).length());
                }
            }
            return peak;
        }
        let b = w.shape.bounds();
        let lo = b.min.max(self.space.min);
        let hi = b.max.min(self.space.max);
        let (lo, hi) =
            if (0..self.dim()).all(|a| lo[a] <= hi[a]) { (lo, hi) } else { (self.space.min, self.space.max) };
        field.peak(lo, hi, self.run.until)
    }

    /// The lowering's rule for the evolved pressure (`pressure edac`) where the file leaves it
    /// unset: on where a fill sets an initial pressure, a wall is body-fitted, or a wall's surface
    /// turns (its surface velocity varies along it: the lattice rows sliding past a curved wall
    /// raise the summation density, and the circular Couette cell was 26-35% off with `equation_of_state`,
    /// within 1.6% with `edac`), in scenes without a free surface, surface tension or noise; off
    /// elsewhere (the lid-driven cavity fails with it). With the reason.
    pub fn pressure_rule(&self) -> (bool, String) {
        let rule = "rule: edac where a fill sets a pressure, a wall is body-fitted, a wall's surface turns or the scene has inlets or outlets";
        let need = if self.fills.iter().any(|f| f.pressure.is_some()) {
            Some("a fill sets an initial pressure".to_string())
        } else if let Some(o) = self.openings.first() {
            Some(format!(
                "`{}` is open (the equation of state reads pressure off the particles' spacing, which the buffers keep at the lattice's: the pressure-driven channel ran 2-20% off, unsteady)",
                o.name
            ))
        } else if let Some(w) = self.walls.iter().find(|w| w.body_fitted) {
            Some(format!("wall `{}` is body-fitted", w.name))
        } else {
            self.walls
                .iter()
                .find(|w| w.surface_velocity.uses().space())
                .map(|w| format!("wall `{}`'s surface turns (circular Couette: 26-35% off with the equation of state, 1.6% with edac)", w.name))
        };
        let Some(need) = need else { return (false, format!("nothing needs it ({rule})")) };
        if self.run.density == DensityMethod::Continuity {
            (false, "not with a free surface (density continuity)".to_string())
        } else if self.thermal.is_some() {
            (false, "not with thermal noise".to_string())
        } else if self.surface_tension.iter().any(|s| s.alpha > 0.0) {
            (false, "not with surface tension (the T-junction under edac stopped within 0.3 ms)".to_string())
        } else {
            (true, format!("{need} ({rule})"))
        }
    }

    /// True where the pressure is evolved: as the file sets it, or by [`Scene::pressure_rule`].
    pub fn evolved_pressure(&self) -> bool {
        match self.run.pressure_origin {
            Some(_) => self.run.pressure == PressureMethod::Edac,
            None => self.pressure_rule().0,
        }
    }

    /// Total body force on a phase: the scene's plus the phase's own.
    pub fn body_force_on(&self, phase: PhaseId) -> VectorField {
        self.body_force.plus(&self.phases[phase].body_force)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(angles: &[(PhaseId, PhaseId, f64)]) -> Wall {
        Wall {
            name: "w".into(),
            shape: Shape::Everywhere,
            velocity: VectorField::default(),
            surface_velocity: VectorField::default(),
            layers: Layers::Auto,
            layers_span: Span::default(),
            body_fitted: false,
            contact_angles: angles
                .iter()
                .map(|&(a, b, deg)| ContactAngle { a, b, theta: deg.to_radians(), origin: Span::default() })
                .collect(),
            origin: Span::default(),
        }
    }

    fn tension(a: PhaseId, b: PhaseId, alpha: f64) -> SurfaceTension {
        SurfaceTension { a, b: Some(b), alpha, origin: Span::default() }
    }

    /// Young's law: `γ_b - γ_a = α cos θ`, the least tension zero, in either order of the pair.
    #[test]
    fn young_fixes_the_walls_tensions_up_to_a_constant() {
        let st = [tension(0, 1, 2.0)];
        let g = wall(&[(0, 1, 60.0)]).adhesion(2, &st).unwrap();
        assert!(g[0].abs() < 1e-12 && (g[1] - 1.0).abs() < 1e-12, "{g:?}");
        let g = wall(&[(1, 0, 60.0)]).adhesion(2, &st).unwrap();
        assert!((g[0] - 1.0).abs() < 1e-12 && g[1].abs() < 1e-12, "{g:?}");
        let g = wall(&[(0, 1, 120.0)]).adhesion(3, &st).unwrap();
        assert!((g[0] - 1.0).abs() < 1e-12 && g[1].abs() < 1e-12 && g[2] == 0.0, "{g:?}");
        assert_eq!(wall(&[]).adhesion(2, &st).unwrap(), vec![0.0, 0.0]);
    }

    /// Three phases: angles that close around the triangle are accepted, others refused.
    #[test]
    fn three_phases_angles_must_close() {
        let st = [tension(0, 1, 1.0), tension(1, 2, 1.0), tension(0, 2, 1.0)];
        // γ1 - γ0 = cos 60 = 0.5, γ2 - γ1 = cos 60 = 0.5, so γ2 - γ0 = 1: θ02 = 0.
        let ok = wall(&[(0, 1, 60.0), (1, 2, 60.0), (0, 2, 1e-7)]).adhesion(3, &st);
        assert!(ok.is_ok(), "{ok:?}");
        assert_eq!(wall(&[(0, 1, 60.0), (1, 2, 60.0), (0, 2, 90.0)]).adhesion(3, &st), Err(2));
    }
}

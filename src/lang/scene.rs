//! The checked scene: names resolved, units converted to SI `f64`, defaults applied. Every part keeps
//! the span it came from (its origin), so later stages can point at the `.sdpd` text.

use super::source::{Sources, Span};
use crate::geometry::Shape;
use glam::DVec3;
use std::sync::Arc;

/// Index of a phase in file order.
pub type PhaseId = usize;
/// Index of a wall in file order.
pub type WallId = usize;

/// The smoothing kernels.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum KernelKind {
    /// Morris (1997) quintic spline, support 3h.
    Quintic,
    /// Wendland C2, support 2h.
    WendlandC2,
    /// Cubic B-spline, support 2h.
    CubicSpline,
}

impl KernelKind {
    /// The language's names, in the order of the enum.
    pub const NAMES: &'static [&'static str] = &["quintic", "wendland_c2", "cubic_spline"];

    /// The language name.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Quintic => "quintic",
            KernelKind::WendlandC2 => "wendland_c2",
            KernelKind::CubicSpline => "cubic_spline",
        }
    }

    /// Support radius in units of h.
    pub fn support_factor(self) -> f64 {
        match self {
            KernelKind::Quintic => 3.0,
            KernelKind::WendlandC2 | KernelKind::CubicSpline => 2.0,
        }
    }
}

/// Equation of state.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum EosKind {
    /// `p = c² (ρ - ρ0) + p_b`
    Linear,
    /// `p = (c² ρ0 / γ) [(ρ/ρ0)^γ - 1] + p_b`
    Tait {
        /// Exponent (default 7).
        gamma: f64,
    },
}

/// Equation of state with its constants (SI).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Eos {
    /// Linear or Tait.
    pub kind: EosKind,
    /// Sound speed c, m/s.
    pub sound_speed: f64,
    /// Background pressure p_b, Pa.
    pub background_pressure: f64,
}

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
    /// Per-phase body force, m/s² (added to the scene's).
    pub body_force: DVec3,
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
    /// Initial velocity, m/s.
    pub velocity: DVec3,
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
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Layer count.
    pub layers: Layers,
    /// Where `layers` is written (for the too-few-layers error), else the statement.
    pub layers_span: Span,
    /// The statement.
    pub origin: Span,
}

/// Surface tension between two phases.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceTension {
    /// First phase.
    pub a: PhaseId,
    /// Second phase.
    pub b: PhaseId,
    /// Coefficient α, N/m.
    pub alpha: f64,
    /// The statement.
    pub origin: Span,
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
    /// Allowed relative density deviation from ρ0 before the run stops (default 5%).
    pub density_tolerance: f64,
    /// Stop conditions.
    pub stop_if: Vec<StopIf>,
    /// The statement.
    pub origin: Span,
}

/// Quantities outputs can measure.
pub const OUTPUT_QUANTITIES: &[&str] = &["u.x", "u.y", "u.z", "speed", "rho", "p", "mass", "phase", "t_kin"];

/// A binned profile.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// One of [`OUTPUT_QUANTITIES`].
    pub quantity: String,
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
    /// One of [`OUTPUT_QUANTITIES`].
    pub quantity: String,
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
    /// Plots asked for (`profile`, `error`).
    pub plots: Vec<String>,
}

/// Exact solutions a run measures itself against.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceKind {
    /// Body-force-driven channel (Morris 1997 series).
    Poiseuille {
        /// Channel width L, m.
        width: f64,
        /// Body force F, m/s².
        force: f64,
        /// Kinematic viscosity ν, m²/s.
        viscosity: f64,
    },
    /// Shear-driven channel (Morris 1997 series).
    Couette {
        /// Channel width L, m.
        width: f64,
        /// Top wall speed V0, m/s.
        wall_velocity: f64,
        /// Kinematic viscosity ν, m²/s.
        viscosity: f64,
    },
    /// Two layers in Couette flow (steady, piecewise linear).
    TwoLayerCouette {
        /// Channel width L, m.
        width: f64,
        /// Interface height a, m.
        interface: f64,
        /// Top wall speed V0, m/s.
        wall_velocity: f64,
        /// Lower layer dynamic viscosity, Pa·s.
        viscosity_lower: f64,
        /// Upper layer dynamic viscosity, Pa·s.
        viscosity_upper: f64,
    },
    /// Two layers in Poiseuille flow (steady, piecewise parabolic).
    TwoLayerPoiseuille {
        /// Channel width L, m.
        width: f64,
        /// Interface height a, m.
        interface: f64,
        /// Body force F, m/s².
        force: f64,
        /// Density of both layers, kg/m³.
        density: f64,
        /// Lower layer dynamic viscosity, Pa·s.
        viscosity_lower: f64,
        /// Upper layer dynamic viscosity, Pa·s.
        viscosity_upper: f64,
    },
    /// Pressure jump across a drop interface.
    Laplace {
        /// Drop radius R, m.
        radius: f64,
        /// Surface tension α, N/m.
        surface_tension: f64,
    },
    /// Kinetic temperature equals T.
    Equipartition {
        /// Temperature, K.
        temperature: f64,
    },
}

impl ReferenceKind {
    /// The language names.
    pub const NAMES: &'static [&'static str] =
        &["poiseuille", "couette", "two_layer_couette", "two_layer_poiseuille", "laplace", "equipartition"];

    /// The language name.
    pub fn name(&self) -> &'static str {
        match self {
            ReferenceKind::Poiseuille { .. } => "poiseuille",
            ReferenceKind::Couette { .. } => "couette",
            ReferenceKind::TwoLayerCouette { .. } => "two_layer_couette",
            ReferenceKind::TwoLayerPoiseuille { .. } => "two_layer_poiseuille",
            ReferenceKind::Laplace { .. } => "laplace",
            ReferenceKind::Equipartition { .. } => "equipartition",
        }
    }

    /// A characteristic speed of the flow, m/s, where the reference implies one.
    pub fn peak_speed(&self) -> Option<f64> {
        match *self {
            ReferenceKind::Poiseuille { width, force, viscosity } => Some(force * width * width / (8.0 * viscosity)),
            ReferenceKind::Couette { wall_velocity, .. } | ReferenceKind::TwoLayerCouette { wall_velocity, .. } => {
                Some(wall_velocity.abs())
            }
            ReferenceKind::TwoLayerPoiseuille { width, force, density, viscosity_lower, viscosity_upper, .. } => {
                Some(force * density * width * width / (8.0 * viscosity_lower.min(viscosity_upper)))
            }
            _ => None,
        }
    }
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
    /// Scene body force, m/s².
    pub body_force: DVec3,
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
    /// The texts the origins point into.
    pub sources: Arc<Sources>,
}

impl Scene {
    /// Space dimension.
    pub fn dim(&self) -> usize {
        self.space.dim
    }

    /// Total body force on a phase: the scene's plus the phase's own.
    pub fn body_force_on(&self, phase: PhaseId) -> DVec3 {
        self.body_force + self.phases[phase].body_force
    }
}

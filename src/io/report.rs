//! The machine-readable run report (`report.json`).

use serde::{Deserialize, Serialize};

/// Error of the run against its reference at one output time.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ErrorPoint {
    /// Simulated time, s.
    pub t: f64,
    /// Wall time since the run started, s.
    pub wall_s: f64,
    /// Relative L2 error (absent while the exact flow is zero).
    pub l2_rel: Option<f64>,
    /// Max error relative to the reference's peak speed.
    pub max_rel: f64,
}

/// A profile's integral at one time.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ProfileIntegral {
    /// The profile's file name without extension.
    pub profile: String,
    /// Simulated time, s.
    pub t: f64,
    /// `∫ mean d(axis)`.
    pub integral: f64,
    /// The kernel-weighted volume flux through the section, for a profile of the velocity
    /// component normal to its slab (`io::profile::section_flux`): m²/s per unit depth in 2D,
    /// m³/s in 3D. (Always written, `null` for other profiles: the checkpoint's binary encoding
    /// needs every field.)
    #[serde(default)]
    pub flux: Option<f64>,
}

impl ProfileIntegral {
    /// The flux through the profile's section: the kernel-weighted one where the profile has it,
    /// else the bins' integral.
    pub fn section_flux(&self) -> f64 {
        self.flux.unwrap_or(self.integral)
    }
}

/// Particle counts.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Counts {
    /// Fluid particles.
    pub fluid: usize,
    /// Wall particles.
    pub wall: usize,
    /// Open boundaries' buffer particles at the end (their count varies).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub buffer: usize,
    /// All particles.
    pub total: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Time-step statistics.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TimeStepStats {
    /// `auto` or `fixed`.
    pub mode: String,
    /// First step, s.
    pub first: f64,
    /// Smallest step, s.
    pub min: f64,
    /// Largest step, s.
    pub max: f64,
    /// The limit that bound the last step.
    pub binding: String,
}

/// Rank 0's share of a run decomposed over MPI ranks: what its halo exchanges moved.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct HaloStats {
    /// Particles rank 0 owned at the last list rebuild.
    pub owned: usize,
    /// Halo copies it held then.
    pub halo: usize,
    /// Bytes of one particle's record (every array the schedule uses).
    pub record_bytes: usize,
    /// Halo refreshes (one after each pass that reads neighbours), over the run.
    pub refreshes: u64,
    /// Bytes rank 0 sent in them.
    pub bytes_sent: u64,
    /// Wall time of the refreshes (packing, the exchange, unpacking), s.
    pub seconds: f64,
    /// Particles that changed rank at list rebuilds (rank 0's emigrants).
    pub migrated: u64,
    /// Times rank 0 held the whole particle set: at the start, and at each output (or step) where
    /// an output reads every particle (profiles, probes, measures); never for the snapshots, the
    /// checkpoint or the report, which every rank writes or sums its part of.
    #[serde(default)]
    pub gathers: u64,
}

/// The implicit dissipative step over a run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ImplicitStats {
    /// `verlet` (implicit only for the thermal noise) or `splitting`.
    pub integrator: String,
    /// `cg` (walls as a bath, symmetric) or `bicgstab` (walls inside the system).
    pub solver: String,
    /// θ of `(M + θ dt L) v⁺ = (M - (1 - θ) dt L) v + ξ`.
    pub theta: f64,
    /// Iterations per step, mean.
    pub iterations_mean: f64,
    /// The most iterations of one step.
    pub iterations_max: u32,
    /// Steps whose iteration stopped before the tolerance.
    pub unconverged_steps: u64,
}

/// Invariants measured at the end.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Invariants {
    /// Relative change of total fluid mass less what the inlets and outlets let through
    /// (exactly 0: masses are fixed).
    pub mass_change: f64,
    /// Total fluid momentum at the end.
    pub momentum: Vec<f64>,
    /// Largest |ρ/ρ0 - 1| over fluid particles at the end.
    pub max_density_error: f64,
    /// Fluid kinetic energy at the end, J (per unit depth in 2D).
    pub kinetic_energy: f64,
}

/// Everything a run reports.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Report {
    /// `completed`, `failed` or `running` (a report that still says `running` belongs to a run that
    /// was interrupted).
    pub status: String,
    /// The failure, when `status` is `failed`.
    pub failure: Option<String>,
    /// The failure's code.
    pub failure_code: Option<String>,
    /// Scenario name.
    pub scenario: String,
    /// Scenario file.
    pub file: String,
    /// 2 or 3.
    pub dimension: usize,
    /// Particle counts.
    pub particles: Counts,
    /// Threads used.
    pub threads: usize,
    /// MPI ranks the particles were decomposed over (1: one process).
    #[serde(default = "one")]
    pub ranks: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub simulated_time: f64,
    /// Time step statistics.
    pub time_step: TimeStepStats,
    /// Wall time the user waited for the run, from the command's start (reading and lowering the
    /// scene, start-up, stepping and outputs; summed over the invocations of a resumed run), s.
    pub wall_time_s: f64,
    /// The step loop's share of it (start-up and outputs excluded), s.
    #[serde(default)]
    pub step_loop_s: f64,
    /// From the command's start to the first step: reading, lowering, the neighbour lists and
    /// the outputs at t = 0, s.
    #[serde(default)]
    pub startup_s: f64,
    /// particles × steps / step-loop time.
    pub particle_steps_per_s: f64,
    /// The reference measured against, if any.
    pub reference: Option<String>,
    /// Error against simulated time (and wall time). For a `laplace` reference `l2_rel` is
    /// `|Δp / (α/R) - 1|` (2D; `2α/R` in 3D) and `max_rel` the interface radius spread.
    pub errors: Vec<ErrorPoint>,
    /// The drop's shape and pressure jump at every output time, in scenes with surface tension.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub interface: Vec<crate::solver::measure::DropShape>,
    /// Each profile's integral over its axis at every output time (the volume flux through the
    /// slab for a normal velocity component).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub profile_integrals: Vec<ProfileIntegral>,
    /// With a `ghia` reference, the deviation from the tables at each of their points (`u` points,
    /// then `v` points, in the tables' order without the walls' own) at every output.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub centreline: Vec<Centreline>,
    /// With a `reference exact`, the kinetic energy over the exact field's at every output.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kinetic_energy_ratio: Vec<EnergyRatio>,
    /// The force (and on round walls the torque) the fluid puts on each wall, at every output.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wall_loads: Vec<WallLoad>,
    /// The mass through each inlet and outlet at every output.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub open_boundaries: Vec<OpenFlux>,
    /// The dispersed phase's droplets, in open scenes with two phases under surface tension.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub droplets: Option<crate::solver::droplets::DropletSummary>,
    /// The energy budget at every output time, with `plot energy`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub energy: Vec<crate::solver::energy::EnergyPoint>,
    /// Largest change of the budget's total, relative to the mechanical energy released.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_drift: Option<f64>,
    /// Kinetic temperature, velocity distribution and fluctuation statistics, with `thermal`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal: Option<crate::solver::fluctuations::ThermalReport>,
    /// The implicit dissipative step's solver, where the schedule has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub implicit: Option<ImplicitStats>,
    /// Rank 0's halo exchanges, on a run over several MPI ranks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub halo: Option<HaloStats>,
    /// The last error point.
    pub final_error: Option<ErrorPoint>,
    /// Invariants at the end.
    pub invariants: Invariants,
    /// Files written, relative to the output folder.
    pub outputs: Vec<String>,
    /// The `expect` block's verdicts, in its order (the outcome first).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub expectations: Vec<crate::expect::Verdict>,
}

/// The deviation from a `ghia` reference's tables at one output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Centreline {
    /// Simulated time, s.
    pub t: f64,
    /// `(u_i - u_Ghia) / U` per table point (`None` where no fluid was there).
    pub deviation: Vec<Option<f64>>,
}

/// The load the fluid puts on one wall at one output, through the pair terms (pressure, and
/// viscous in the standard form; `solver::measure::wall_loads`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallLoad {
    /// Simulated time, s.
    pub t: f64,
    /// The wall.
    pub wall: String,
    /// Force, N (per unit depth in 2D: N/m).
    pub force: Vec<f64>,
    /// On a round wall (2D), the torque about its circle's centre, N·m (per unit depth: N), the
    /// counter-clockwise sense positive.
    pub torque: Option<f64>,
}

/// The mass through one inlet or outlet by one output, and the fluid's inside.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpenFlux {
    /// Simulated time, s.
    pub t: f64,
    /// The inlet or outlet.
    pub opening: String,
    /// Mass that entered the box through it so far, kg (kg/m per unit depth in 2D... times the
    /// thickness: kg).
    pub mass_in: f64,
    /// Mass that left through it so far, kg.
    pub mass_out: f64,
    /// The net volume rate into the box since the previous output, m³/s (`None` at the first).
    pub flow_rate_in: Option<f64>,
    /// The fluid mass inside the box now, kg.
    pub fluid_mass: f64,
}

/// The fluid's kinetic energy over the exact field's, at the particles, at one output (with a
/// `reference exact`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyRatio {
    /// Simulated time, s.
    pub t: f64,
    /// `Σ m |v_i|² / Σ m |u(x_i, t)|²` (`None` while the exact field is zero).
    pub ratio: Option<f64>,
}

fn one() -> usize {
    1
}

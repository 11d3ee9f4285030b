//! What a run accumulates for its report, output by output, and the report built from it.

use super::observer::output_error;
use super::RunOptions;
use crate::io::report::{Counts, ErrorPoint, Invariants, ProfileIntegral, Report, TimeStepStats};
use crate::lang::diagnostics::Diagnostic;
use crate::lower::particles::Kind;
use crate::lower::Lowered;
use crate::math::Vector;
use crate::solver::{measure, Simulation};

/// What a run accumulates for its report.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct Record {
    pub(crate) threads: usize,
    /// MPI ranks (set by each invocation, not kept in the checkpoint).
    #[serde(skip)]
    pub(crate) ranks: usize,
    pub(crate) fluid: usize,
    pub(crate) mass0: f64,
    /// Wall time spent stepping, s.
    pub(crate) stepping: f64,
    /// Wall time the user has waited, over every invocation of a resumed run, s.
    pub(crate) waited: f64,
    /// From the command's start to the first step, s.
    pub(crate) startup: f64,
    pub(crate) errors: Vec<ErrorPoint>,
    pub(crate) interface: Vec<measure::DropShape>,
    pub(crate) energy: Vec<crate::solver::energy::EnergyPoint>,
    pub(crate) integrals: Vec<ProfileIntegral>,
    /// The velocities at a `ghia` reference's table points at every output.
    pub(crate) centreline: Vec<crate::io::report::Centreline>,
    /// The kinetic energy over an exact reference's at every output.
    pub(crate) energy_ratio: Vec<crate::io::report::EnergyRatio>,
    /// The walls' loads at every output.
    pub(crate) wall_loads: Vec<crate::io::report::WallLoad>,
    pub(crate) open_boundaries: Vec<crate::io::report::OpenFlux>,
    /// The droplets so far, in scenes that count them.
    pub(crate) droplets: Option<crate::solver::droplets::DropletSummary>,
    pub(crate) outputs: Vec<String>,
    pub(crate) dt_first: Option<f64>,
    pub(crate) dt_min: f64,
    pub(crate) dt_max: f64,
    pub(crate) thermal: Option<crate::solver::fluctuations::ThermalReport>,
    /// The error shown on the progress line at this output (set by the measures in turn; not
    /// kept in the checkpoint).
    #[serde(skip)]
    pub(crate) current: Option<measure::ProfileError>,
    /// What the progress line says when the current error cannot be taken (NaN).
    #[serde(skip)]
    pub(crate) missing: &'static str,
}

impl Record {
    /// Nothing yet, for `fluid` fluid particles of total mass `mass0`, on `threads` threads.
    pub(crate) fn new(threads: usize, fluid: usize, mass0: f64) -> Self {
        Record {
            threads,
            ranks: 1,
            fluid,
            mass0,
            stepping: 0.0,
            waited: 0.0,
            startup: 0.0,
            errors: Vec::new(),
            interface: Vec::new(),
            energy: Vec::new(),
            integrals: Vec::new(),
            centreline: Vec::new(),
            energy_ratio: Vec::new(),
            wall_loads: Vec::new(),
            open_boundaries: Vec::new(),
            droplets: None,
            outputs: Vec::new(),
            dt_first: None,
            dt_min: f64::INFINITY,
            dt_max: 0.0,
            thermal: None,
            current: None,
            missing: "",
        }
    }

    /// An error against the exact answer at this output: into the report's series and onto the
    /// progress line; `missing` says why, should it be NaN.
    pub(crate) fn push_error(&mut self, e: measure::ProfileError, missing: &'static str) {
        self.missing = missing;
        self.errors.push(ErrorPoint { t: e.t, wall_s: self.stepping, l2_rel: e.l2_rel, max_rel: e.max_rel });
        self.current = Some(e);
    }

    pub(crate) fn report<V: Vector>(
        &self,
        l: &Lowered<V>,
        opts: &RunOptions,
        sim: &Simulation<V>,
        status: &str,
        failure: Option<&Diagnostic>,
    ) -> Report {
        // Every rank calls it on a decomposed run: the counts and sums are over every rank's
        // owned particles.
        let own = sim.owned();
        let kinds = &sim.state.particles.kind[own.clone()];
        let count = |k: Kind| kinds.iter().filter(|x| **x == k).count() as u64;
        let counts =
            crate::solver::comm::sum_counts(sim.comm(), &[own.len() as u64, count(Kind::Open), count(Kind::Wall)]);
        let [total, buffer, wall] = [0, 1, 2].map(|k| counts[k] as usize);
        let fluid = self.fluid;
        // In the fixed order of the start's total (see `Simulation::sum`).
        let mass = sim.fluid_mass();
        let m = sim.momentum();
        let stepping = self.stepping;
        Report {
            status: status.to_string(),
            failure: failure.map(|d| d.message.clone()),
            failure_code: failure.map(|d| d.code.as_str().to_string()),
            scenario: l.name.clone(),
            file: opts.file.clone(),
            dimension: V::DIM,
            particles: {
                // With open boundaries the counts are the end's; without, the fluid's is the start's.
                let fluid = if l.openings.is_empty() { fluid } else { total - wall - buffer };
                Counts { fluid, wall, buffer, total }
            },
            threads: self.threads,
            ranks: self.ranks.max(1),
            steps: sim.steps,
            simulated_time: sim.time,
            time_step: TimeStepStats {
                mode: if l.time_step.fixed { "fixed".into() } else { "auto".into() },
                first: self.dt_first.unwrap_or(l.time_step.dt),
                min: if self.dt_min.is_finite() { self.dt_min } else { l.time_step.dt },
                max: if self.dt_max > 0.0 { self.dt_max } else { l.time_step.dt },
                binding: sim.binding.name().to_string(),
            },
            wall_time_s: self.waited.max(stepping),
            step_loop_s: stepping,
            startup_s: self.startup,
            particle_steps_per_s: if stepping > 0.0 { total as f64 * sim.steps as f64 / stepping } else { 0.0 },
            reference: l.references.first().map(|r| r.kind.name().to_string()),
            final_error: self.errors.last().cloned(),
            errors: self.errors.clone(),
            interface: self.interface.clone(),
            energy_drift: energy_drift(&self.energy),
            profile_integrals: self.integrals.clone(),
            centreline: self.centreline.clone(),
            kinetic_energy_ratio: self.energy_ratio.clone(),
            wall_loads: self.wall_loads.clone(),
            open_boundaries: self.open_boundaries.clone(),
            droplets: self.droplets.clone(),
            energy: self.energy.clone(),
            thermal: self.thermal.clone(),
            implicit: sim.implicit_stats(),
            halo: (self.ranks > 1).then(|| sim.layout().stats()),
            invariants: Invariants {
                mass_change: if self.mass0 > 0.0 { (mass - self.mass0 - sim.net_inflow()) / self.mass0 } else { 0.0 },
                momentum: (0..V::DIM).map(|a| m.get(a)).collect(),
                max_density_error: max_density_error(sim),
                kinetic_energy: sim.kinetic_energy(),
            },
            outputs: self.outputs.clone(),
            expectations: Vec::new(),
        }
    }
}

/// The largest change of the budget's total over the run, relative to the mechanical energy
/// (kinetic + potential) the fluid gave up by the end: what dissipation and compression must
/// account for.
pub(crate) fn energy_drift(points: &[crate::solver::energy::EnergyPoint]) -> Option<f64> {
    let (first, last) = (points.first()?, points.last()?);
    let released = (first.kinetic + first.potential) - (last.kinetic + last.potential);
    if released.abs() <= 0.0 {
        return None;
    }
    Some(points.iter().map(|e| (e.total - first.total).abs()).fold(0.0, f64::max) / released.abs())
}

/// The largest relative density error of a fluid particle, over every rank (a collective).
pub(crate) fn max_density_error<V: Vector>(sim: &Simulation<V>) -> f64 {
    let s = &sim.state;
    let local = sim
        .owned()
        .filter(|&i| s.particles.kind[i] == Kind::Fluid)
        .map(|i| (sim.compression_density(i) / sim.phases[s.particles.group[i] as usize].rho0 - 1.0).abs())
        .fold(0.0, f64::max);
    crate::solver::comm::max_f64(sim.comm(), local)
}

/// `report.json`, replaced atomically.
pub(crate) fn write_report(
    out: &std::path::Path,
    r: &Report,
    origin: crate::lang::source::Span,
) -> Result<(), Diagnostic> {
    let text = serde_json::to_string_pretty(r).map_err(|e| output_error(&out.join("report.json"), e, origin))?;
    super::observer::write_file(out, "report.json", &(text + "\n"), origin)
}

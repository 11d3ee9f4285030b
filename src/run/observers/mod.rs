//! The outputs of a run, one file each, and the order the run calls them in.

mod drop_shape;
mod droplets;
mod energy;
mod error_plot;
mod expectations;
mod open_flux;
mod pictures;
mod probes;
mod profiles;
mod progress;
mod reference_error;
#[cfg(feature = "hdf5")]
mod snapshots;
mod thermometer;
mod wall_loads;

use super::observer::Observer;
use super::record::Record;
use super::RunOptions;
use crate::lang::diagnostics::Diagnostic;
use crate::lower::{Lowered, Plot};
use crate::math::Vector;
use crate::physics::reference::{peak_speed, ReferenceKind};
use crate::solver::Simulation;

/// A run's outputs, in the order it calls them.
pub(crate) type Observers<V> = Vec<Box<dyn Observer<V>>>;

/// The observers a scene's `output` block, references and schedule ask for, in the order they
/// run at each output: the files, then the measures (each may set the error shown), then the
/// progress line, then what is drawn only at the end. The collective ones come first; on a rank
/// other than 0 (`root` false) they are the whole list. `sim` is the whole state at the start,
/// where the caller has it: `None` where an observer needs it to start (the thermometer, an
/// averaged error, the droplet count), for the caller to gather it and call again.
pub(crate) fn build<V: Vector>(
    l: &Lowered<V>,
    sim: Option<&Simulation<V>>,
    opts: &RunOptions,
    until: f64,
    root: bool,
    #[cfg_attr(not(feature = "hdf5"), allow(unused_variables))] record: &mut Record,
) -> Result<Option<Observers<V>>, Diagnostic> {
    let mut list: Vec<Box<dyn Observer<V>>> = Vec::new();
    #[cfg(not(feature = "hdf5"))]
    if root && l.output.snapshot && opts.snapshots {
        eprintln!("warning: this sdpd was built without the `hdf5` feature: `snapshot hdf5` writes nothing");
    }
    #[cfg(feature = "hdf5")]
    if l.output.snapshot && opts.snapshots {
        let names = l.phases.iter().map(|p| p.name.clone()).collect();
        list.push(Box::new(snapshots::Snapshots::new(names, &mut record.outputs)));
    }
    if !l.walls.is_empty() {
        list.push(Box::new(wall_loads::WallLoads));
    }
    if !l.openings.is_empty() {
        list.push(Box::new(open_flux::OpenFluxes));
    }
    if !root {
        return Ok(Some(list));
    }
    if let Some(by) = l.output.plots.iter().find_map(|p| match p {
        Plot::Particles(by) => Some(*by),
        _ => None,
    }) {
        list.push(Box::new(pictures::Particles::new(l, &opts.out, by)?));
    }
    if l.output.plots.contains(&Plot::Energy) {
        list.push(Box::new(energy::Energy));
    }
    let flow = l.references.iter().find(|r| peak_speed(&r.kind).is_some()).map(|r| r.kind.clone());
    let equipartition = l.references.iter().find_map(|r| match r.kind {
        ReferenceKind::Equipartition { temperature } => Some(temperature),
        _ => None,
    });
    let thermometer = match (l.schedule.dissipative_step().and_then(|d| d.bath), sim) {
        (Some(bath), Some(sim)) => Some(thermometer::Thermometer::new(
            sim,
            equipartition.unwrap_or(bath.temperature),
            until,
            equipartition.is_some(),
        )),
        (Some(_), None) => return Ok(None),
        (None, _) => None,
    };
    if let Some(kind) = flow.clone() {
        // A noisy flow is compared averaged over time, after the thermometer's warm-up.
        list.push(Box::new(reference_error::ReferenceError::new(sim, kind, thermometer.as_ref().map(|t| t.warmup()))));
    }
    if let Some(t) = thermometer {
        list.push(Box::new(t));
    }
    let laplace = l.references.iter().find_map(|r| match r.kind {
        ReferenceKind::Laplace { radius, surface_tension } => Some((radius, surface_tension)),
        _ => None,
    });
    if !l.surface_tension.is_empty() {
        list.push(Box::new(drop_shape::DropShape { laplace }));
    }
    if let Some((axis, a, b)) = droplet_pair(l) {
        let Some(sim) = sim else { return Ok(None) };
        list.push(Box::new(droplets(l, sim, axis, a, b)));
    }
    if !l.output.profiles.is_empty() {
        list.push(Box::new(profiles::Profiles::new(l, flow)));
    }
    if !l.output.probes.is_empty() {
        list.push(Box::new(probes::Probes::new(l.output.probes.len())));
    }
    if let Some(e) = &l.expect {
        list.push(Box::new(expectations::Expectations::new(e.bounds(opts.quick))));
    }
    list.push(Box::new(progress::Progress::new(until, !opts.progress)));
    list.push(Box::new(error_plot::ErrorPlot { laplace: laplace.is_some() }));
    Ok(Some(list))
}

/// Droplets are counted in scenes with an outlet and a surface tension between two phases: the
/// first outlet's axis and the pair.
fn droplet_pair<V: Vector>(l: &Lowered<V>) -> Option<(usize, usize, usize)> {
    let axis = l.openings.iter().find(|o| o.outlet)?.axis;
    let &(a, b, _) = l.surface_tension.iter().find(|(_, b, _)| b.is_some())?;
    Some((axis, a, b?))
}

/// The count of the pair's phase with fewer particles at the start (the dispersed one).
fn droplets<V: Vector>(l: &Lowered<V>, sim: &Simulation<V>, axis: usize, a: usize, b: usize) -> droplets::DropletCount {
    let s = &sim.state.particles;
    let count = |ph: usize| {
        (0..s.len())
            .filter(|&i| s.kind[i] != crate::lower::particles::Kind::Wall && s.eos_phase[i] as usize == ph)
            .count()
    };
    let phase = if count(b) < count(a) { b } else { a };
    droplets::DropletCount {
        droplets: crate::solver::droplets::Droplets::new(phase, axis),
        phase: l.phases[phase].name.clone(),
    }
}

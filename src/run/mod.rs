//! A whole run: the solver stepping through the lowered scene, outputs at every output time, the
//! error against the reference as the run goes, progress on stderr, and the JSON report at the end.
//! A failed run keeps every output written so far valid, and its report says it failed.

mod checkpoint;
mod observer;
mod observers;
mod record;

use crate::io::report::Report;
use crate::io::Snapshot;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lower::particles::Kind;
use crate::lower::{AnyLowered, Lowered};
use crate::math::Vector;
use crate::solver::{measure, Simulation};
use checkpoint::Checkpoint;
use observer::{output_error, Ctx};
use record::Record;
use std::path::PathBuf;
use std::time::Instant;

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// Threads (0: all cores).
    pub threads: usize,
    /// Progress on stderr.
    pub progress: bool,
    /// Write HDF5 snapshots when the scene asks for them.
    pub snapshots: bool,
    /// The scenario file, for the report.
    pub file: String,
    /// Stop after this simulated time instead of the scene's `until`.
    pub until: Option<f64>,
    /// Continue from the checkpoint in `out` instead of starting at t = 0.
    pub resume: bool,
    /// When the user's wait began (the command's start, before reading the scene); `None`: when
    /// `run` is called. The report's `wall_time_s` counts from here.
    pub started: Option<Instant>,
    /// The quick run of `sdpd test --quick`: the `expect` block's quick bounds and stored outputs
    /// (its `let` overrides and `until` are applied by the caller).
    pub quick: bool,
}

/// What a run produced: its report, and the diagnostic that stopped it if it failed.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The report (also written as `report.json`).
    pub report: Report,
    /// Why the run stopped early.
    pub failure: Option<Diagnostic>,
}

/// Runs a lowered scene in a thread pool of `opts.threads`.
pub fn run(lowered: &AnyLowered, opts: &RunOptions) -> Result<Outcome, Diagnostic> {
    run_in(lowered, opts, crate::solver::comm::serial())
}

/// [`run`] as one rank of `comm` (every rank calls it): the particles are decomposed over the
/// ranks, rank 0 writes every output, and the returned outcome is rank 0's (the others' carry the
/// same failure, if any).
pub fn run_in(
    lowered: &AnyLowered,
    opts: &RunOptions,
    comm: std::sync::Arc<dyn crate::solver::comm::Comm>,
) -> Result<Outcome, Diagnostic> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if opts.threads > 0 {
        builder = builder.num_threads(opts.threads);
    }
    let span = match lowered {
        AnyLowered::D2(l) => l.run.origin,
        AnyLowered::D3(l) => l.run.origin,
    };
    let pool = builder.build().map_err(|e| {
        Diagnostic::error(Code::OutputFailed, span, format!("cannot start {} threads: {e}", opts.threads), "this run")
            .with_help("use fewer threads")
    })?;
    // Running inside the pool keeps the stepping loop on a worker thread, so each parallel pass is
    // a fork-join within the pool rather than a hand-off from outside it.
    pool.install(|| match lowered {
        AnyLowered::D2(l) => run_dim(l, opts, pool.current_num_threads(), comm),
        AnyLowered::D3(l) => run_dim(l, opts, pool.current_num_threads(), comm),
    })
}

fn run_dim<V: Vector>(
    l: &Lowered<V>,
    opts: &RunOptions,
    threads: usize,
    comm: std::sync::Arc<dyn crate::solver::comm::Comm>,
) -> Result<Outcome, Diagnostic> {
    let began = opts.started.unwrap_or_else(Instant::now);
    let out = &opts.out;
    let origin = l.run.origin;
    let (root, ranks) = (comm.rank() == 0, comm.size());
    if root {
        std::fs::create_dir_all(out).map_err(|e| output_error(out, e, origin))?;
    }
    let until = opts.until.unwrap_or(l.run.until);
    let every = l.output.every.min(until);
    let checkpoint_path = out.join("checkpoint.bin");
    let checksum = crate::lower::summary::fingerprint(l);
    let resumed = if opts.resume {
        let c = checkpoint::read(&checkpoint_path).map_err(|e| checkpoint::error(&checkpoint_path, e, origin))?;
        if c.checksum != checksum {
            return Err(checkpoint::error(
                &checkpoint_path,
                "it was written by another scene (or other `--set` values)",
                origin,
            ));
        }
        Some(c)
    } else {
        None
    };

    let mut sim = Simulation::new_in(l, comm.clone())?;
    if l.output.plots.contains(&crate::lower::Plot::Energy) {
        sim.track_energy();
    }
    // The whole state on rank 0 (the simulation itself on one process): every rank calls it.
    let gather = |sim: &mut Simulation<V>| if ranks > 1 { sim.gathered() } else { None };
    let g = gather(&mut sim);
    let view = g.as_ref().unwrap_or(&sim);
    // Rank 0's view is whole (a sum there is no collective): the others do not sum.
    let fluid = |i: usize| view.state.particles.kind[i] == Kind::Fluid;
    let fluid_mass = if root { view.sum(|i| if fluid(i) { view.state.particles.mass[i] } else { 0.0 }) } else { 0.0 };
    let mut record = Record::new(threads, view.fluid_count(), fluid_mass);
    record.ranks = ranks;
    let mut observers = if root { observers::build(l, view, opts, until, &mut record)? } else { Vec::new() };
    drop(g);
    let per_step = crate::solver::comm::any(&*comm, observers.iter().any(|o| o.samples_steps()));
    let mut k = 0u64;
    // The wall time of the invocations a resumed run continues.
    let mut waited_before = 0.0;
    // Continuing: everything as it was right after the checkpoint's output.
    let mut skip_output = false;
    if let Some(c) = resumed {
        let bad = |e: String| checkpoint::error(&checkpoint_path, e, origin);
        sim.restore(&c.restart).map_err(bad)?;
        if root && c.observers.len() != observers.len() {
            return Err(bad("it holds other outputs than this scene's".into()));
        }
        for (o, bytes) in observers.iter_mut().zip(&c.observers) {
            o.restore(bytes).map_err(bad)?;
        }
        k = c.k;
        record = c.record;
        record.threads = threads;
        record.ranks = ranks;
        waited_before = record.waited;
        skip_output = true;
    }
    let mut failure: Option<Diagnostic> = None;

    loop {
        let g = gather(&mut sim);
        let view = g.as_ref().unwrap_or(&sim);
        let mut stop = false;
        if root {
            if !std::mem::take(&mut skip_output) {
                // Output at t = k · every (and at the end).
                let snap = Snapshot::of(view);
                record.current = None;
                let mut cx = Ctx { l, out, record: &mut record };
                for o in observers.iter_mut() {
                    o.on_output(view, &snap, &mut cx)?;
                }
                record.waited = waited_before + began.elapsed().as_secs_f64();
                record::write_report(out, &record.report(l, opts, view, "running", None), origin)?;
                // After every other output of this time, so that a run resumed from it rewrites nothing.
                if failure.is_none() {
                    let saved = observers.iter().map(|o| o.save()).collect::<Result<Vec<_>, _>>();
                    let saved = saved.map_err(|e| output_error(&checkpoint_path, e, origin))?;
                    let c =
                        Checkpoint { checksum, k, restart: view.restart_state(), record: &record, observers: saved };
                    checkpoint::write(&checkpoint_path, &c).map_err(|e| output_error(&checkpoint_path, e, origin))?;
                }
            }
            stop = stop_condition(l, view);
        }
        drop(g);
        let stop = crate::solver::comm::any(&*comm, stop);
        if failure.is_some() || sim.time >= until * (1.0 - 1e-12) || stop {
            break;
        }
        k += 1;
        let next = (k as f64 * every).min(until);
        let t0 = Instant::now();
        if record.startup <= 0.0 {
            record.startup = began.elapsed().as_secs_f64();
        }
        while sim.time < next * (1.0 - 1e-12) {
            if let Err(d) = sim.step_until(next) {
                failure = Some(d);
                break;
            }
            let stepping = record.stepping + t0.elapsed().as_secs_f64();
            let g = if per_step { gather(&mut sim) } else { None };
            let view = g.as_ref().unwrap_or(&sim);
            for o in observers.iter_mut() {
                o.on_step(view, &record, stepping);
            }
            record.dt_first.get_or_insert(sim.dt);
            record.dt_min = record.dt_min.min(sim.dt);
            record.dt_max = record.dt_max.max(sim.dt);
        }
        record.stepping += t0.elapsed().as_secs_f64();
    }

    let g = gather(&mut sim);
    let view = g.as_ref().unwrap_or(&sim);
    let status = if failure.is_some() { "failed" } else { "completed" };
    if !root {
        // Rank 0 reports; the others return the same verdict (with a report of their own part).
        let report = record.report(l, opts, &sim.detached(), status, failure.as_ref());
        return Ok(Outcome { report, failure });
    }
    let mut cx = Ctx { l, out, record: &mut record };
    for o in observers.iter_mut() {
        o.finish(view, &mut cx)?;
    }
    drop(observers);
    record.outputs.push("checkpoint.bin".into());
    record.outputs.push("report.json".into());
    record.waited = waited_before + began.elapsed().as_secs_f64();
    let mut report = record.report(l, opts, view, status, failure.as_ref());
    record::write_report(out, &report, origin)?;
    if let Some(e) = &l.expect {
        // After the report is written: a `matches` expectation compares it.
        report.expectations = crate::expect::evaluate(e, &report, out, opts.quick);
        record::write_report(out, &report, origin)?;
    }
    Ok(Outcome { report, failure })
}

fn stop_condition<V: Vector>(l: &Lowered<V>, sim: &Simulation<V>) -> bool {
    l.run.stop_if.iter().any(|s| {
        let v = match s.quantity.as_str() {
            "kinetic_energy" => sim.kinetic_energy(),
            "max_speed" => (0..sim.state.len())
                .filter(|&i| sim.state.particles.kind[i] == Kind::Fluid)
                .map(|i| sim.state.particles.vel[i].length())
                .fold(0.0, f64::max),
            "max_density_error" => record::max_density_error(sim),
            "error" => l
                .references
                .iter()
                .find_map(|r| measure::profile_error(sim, &r.kind))
                .and_then(|e| e.l2_rel)
                .unwrap_or(f64::NAN),
            _ => f64::NAN,
        };
        if s.above {
            v > s.value
        } else {
            v < s.value
        }
    })
}

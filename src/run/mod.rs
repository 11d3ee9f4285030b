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
    // The start's totals, over every rank (fixed-order sums: the bits of one process).
    let mut record = Record::new(threads, sim.fluid_count(), sim.fluid_mass());
    record.ranks = ranks;
    // The outputs, from the decomposed state where none needs the whole one to start; otherwise
    // rank 0 gathers it once, here.
    let mut first = record.clone();
    let trial = observers::build(l, (ranks == 1).then_some(&sim), opts, until, root, &mut first)?;
    let mut observers = if crate::solver::comm::any(&*comm, trial.is_none()) {
        let g = gather(&mut sim);
        let view = g.as_ref().unwrap_or(&sim);
        observers::build(l, Some(view), opts, until, root, &mut record)?.unwrap_or_default()
    } else {
        record = first;
        trial.unwrap_or_default()
    };
    // The collective outputs come first; the rest run on rank 0.
    let shared = observers.iter().take_while(|o| o.collective()).count();
    // Rank 0 holds the whole state only for the outputs that read it.
    let reads_whole = observers[shared..].iter().any(|o| o.whole_state());
    let whole = crate::solver::comm::any(&*comm, root && (reads_whole || stop_reads_whole(l)));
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
        // Every rank continues its own outputs (on ranks other than 0, the collective ones).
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
    // What the outputs that read no particles are handed for a snapshot.
    let no_snapshot = Snapshot::empty(V::DIM);

    loop {
        if !std::mem::take(&mut skip_output) {
            // Output at t = k · every (and at the end): first the collective outputs, every
            // rank on its own part, then rank 0's.
            record.current = None;
            let mut cx = Ctx { l, out, record: &mut record };
            for o in observers[..shared].iter_mut() {
                o.on_output(&sim, &no_snapshot, &mut cx)?;
            }
            let g = if whole { gather(&mut sim) } else { None };
            if root {
                let view = g.as_ref().unwrap_or(&sim);
                let snap = if reads_whole { Snapshot::of(view) } else { no_snapshot.clone() };
                for o in observers[shared..].iter_mut() {
                    o.on_output(view, &snap, &mut cx)?;
                }
            }
            drop(g);
            record.waited = waited_before + began.elapsed().as_secs_f64();
            let report = record.report(l, opts, &sim, "running", None);
            if root {
                record::write_report(out, &report, origin)?;
            }
            // After every other output of this time, so that a run resumed from it rewrites nothing.
            if failure.is_none() {
                let saved = if root { observers.iter().map(|o| o.save()).collect() } else { Ok(Vec::new()) };
                let saved: Vec<Vec<u8>> = saved.map_err(|e| output_error(&checkpoint_path, e, origin))?;
                let mut restart = sim.restart_state();
                let mine = std::mem::take(&mut restart.columns);
                let c = root.then(|| Checkpoint {
                    checksum,
                    k,
                    restart,
                    record: &record,
                    observers: saved,
                    lengths: Vec::new(),
                });
                checkpoint::write(&checkpoint_path, c, mine, &*comm)
                    .map_err(|e| output_error(&checkpoint_path, e, origin))?;
            }
        }
        let g = if stop_reads_whole(l) { gather(&mut sim) } else { None };
        let stop = stop_condition(l, &sim, g.as_ref());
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

    let status = if failure.is_some() { "failed" } else { "completed" };
    {
        let mut cx = Ctx { l, out, record: &mut record };
        for o in observers[..shared].iter_mut() {
            o.finish(&sim, &mut cx)?;
        }
    }
    let g = if whole { gather(&mut sim) } else { None };
    if root {
        let view = g.as_ref().unwrap_or(&sim);
        let mut cx = Ctx { l, out, record: &mut record };
        for o in observers[shared..].iter_mut() {
            o.finish(view, &mut cx)?;
        }
    }
    drop(g);
    drop(observers);
    record.outputs.push("checkpoint.bin".into());
    record.outputs.push("report.json".into());
    record.waited = waited_before + began.elapsed().as_secs_f64();
    // Every rank computes the report (its totals are collective); rank 0 writes it, and the
    // others return the same verdict.
    let mut report = record.report(l, opts, &sim, status, failure.as_ref());
    if !root {
        return Ok(Outcome { report, failure });
    }
    record::write_report(out, &report, origin)?;
    if let Some(e) = &l.expect {
        // After the report is written: a `matches` expectation compares it.
        report.expectations = crate::expect::evaluate(e, &report, out, opts.quick);
        record::write_report(out, &report, origin)?;
    }
    Ok(Outcome { report, failure })
}

/// True where a `stop if` reads what only the whole state gives (the error against a profile).
fn stop_reads_whole<V: Vector>(l: &Lowered<V>) -> bool {
    l.run.stop_if.iter().any(|s| s.quantity == "error")
}

/// Whether a `stop if` holds: every rank calls it with its own part (the totals are collective),
/// and rank 0 with the whole state `whole` where [`stop_reads_whole`].
fn stop_condition<V: Vector>(l: &Lowered<V>, sim: &Simulation<V>, whole: Option<&Simulation<V>>) -> bool {
    // Every quantity is computed, in order, before any is compared: each is a collective.
    let values: Vec<f64> = l
        .run
        .stop_if
        .iter()
        .map(|s| match s.quantity.as_str() {
            "kinetic_energy" => sim.kinetic_energy(),
            "max_speed" => crate::solver::comm::max_f64(
                sim.comm(),
                sim.owned()
                    .filter(|&i| sim.state.particles.kind[i] == Kind::Fluid)
                    .map(|i| sim.state.particles.vel[i].length())
                    .fold(0.0, f64::max),
            ),
            "max_density_error" => record::max_density_error(sim),
            "error" => {
                let view = if sim.comm().size() == 1 { Some(sim) } else { whole };
                view.and_then(|v| l.references.iter().find_map(|r| measure::profile_error(v, &r.kind)))
                    .and_then(|e| e.l2_rel)
                    .unwrap_or(f64::NAN)
            }
            _ => f64::NAN,
        })
        .collect();
    l.run.stop_if.iter().zip(values).any(|(s, v)| if s.above { v > s.value } else { v < s.value })
}

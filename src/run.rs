//! A whole run: the solver stepping through the lowered scene, outputs at every output time, the
//! error against the reference as the run goes, progress on stderr, and the JSON report at the end.
//! A failed run keeps every output written so far valid, and its report says it failed.

use crate::io::plot;
use crate::io::profile::{self, Binned};
use crate::io::report::{Counts, ErrorPoint, Invariants, ProfileIntegral, Report, TimeStepStats};
use crate::io::{write_atomic, xdmf, Snapshot};
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lower::particles::Kind;
use crate::lower::{AnyLowered, Lowered, Plot};
use crate::math::Vector;
use crate::solver::{measure, Simulation};
use std::io::IsTerminal;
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
}

/// What a run writes at every output to continue from there (`checkpoint.bin`, replaced
/// atomically): the simulation's restart state and everything the run has accumulated (`A`:
/// written from a borrowed [`Accumulated`], read back as an owned one).
#[derive(serde::Serialize, serde::Deserialize)]
struct Checkpoint<A> {
    /// The lowered scene's fingerprint: a checkpoint continues only the scene it was taken from.
    checksum: u64,
    /// The output index reached.
    k: u64,
    restart: crate::solver::restart::Restart,
    h5_steps: usize,
    frames: usize,
    acc: A,
}

/// What a run accumulates from output to output, for its outputs and report.
#[derive(serde::Serialize, serde::Deserialize)]
struct Accumulated {
    tally: Tally,
    series: Vec<Vec<Binned>>,
    probes: Vec<String>,
    xmf_steps: Vec<xdmf::XdmfStep>,
    thermometer: Option<crate::solver::fluctuations::Thermometer>,
    averaged: Option<measure::AveragedProfileError>,
}

/// The checkpoint file's first bytes.
const CHECKPOINT_MAGIC: &[u8] = b"sdpd checkpoint 2\n";

fn checkpoint_error(
    path: &std::path::Path,
    e: impl std::fmt::Display,
    origin: crate::lang::source::Span,
) -> Diagnostic {
    Diagnostic::error(Code::OutputFailed, origin, format!("cannot resume from {}: {e}", path.display()), "this run")
        .with_help("resume a run in the folder it wrote, of the same scenario and `--set` values; or run it again without `--resume`")
}

/// Streams the checkpoint into a temporary file, then renames it: no copy of the serialised
/// state is held in memory (it would be the run's largest allocation at every output).
fn write_checkpoint(path: &std::path::Path, c: &Checkpoint<&Accumulated>) -> std::io::Result<()> {
    use std::io::Write;
    let tmp = path.with_extension("tmp");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
    w.write_all(CHECKPOINT_MAGIC)?;
    bincode::serialize_into(&mut w, c).map_err(std::io::Error::other)?;
    w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    std::fs::rename(&tmp, path)
}

fn read_checkpoint(path: &std::path::Path) -> Result<Checkpoint<Accumulated>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let body = bytes.strip_prefix(CHECKPOINT_MAGIC).ok_or("not an sdpd checkpoint")?;
    bincode::deserialize(body).map_err(|e| format!("unreadable checkpoint ({e})"))
}

/// What a run produced: its report, and the diagnostic that stopped it if it failed.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The report (also written as `report.json`).
    pub report: Report,
    /// Why the run stopped early.
    pub failure: Option<Diagnostic>,
}

fn output_error(path: &std::path::Path, e: impl std::fmt::Display, origin: crate::lang::source::Span) -> Diagnostic {
    Diagnostic::error(Code::OutputFailed, origin, format!("cannot write {}: {e}", path.display()), "this output")
        .with_help("check that the output folder is writable and the disk has room")
}

/// Runs a lowered scene in a thread pool of `opts.threads`.
pub fn run(lowered: &AnyLowered, opts: &RunOptions) -> Result<Outcome, Diagnostic> {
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
        AnyLowered::D2(l) => run_dim(l, opts, pool.current_num_threads()),
        AnyLowered::D3(l) => run_dim(l, opts, pool.current_num_threads()),
    })
}

struct Progress {
    bar: Option<indicatif::ProgressBar>,
    until: f64,
}

impl Progress {
    fn new(enabled: bool, until: f64) -> Self {
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:30} {percent:>3}% t={msg} eta {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Progress { bar, until }
    }

    fn update(&self, enabled: bool, t: f64, steps: u64, rate: f64, err: Option<f64>, at_output: bool) {
        let err = err.map(|e| format!("  error {:.3}%", 100.0 * e)).unwrap_or_default();
        let msg = format!("{t:.4e} s  step {steps}  {rate:.0} steps/s{err}");
        match &self.bar {
            Some(b) => {
                b.set_position((1000.0 * t / self.until).clamp(0.0, 1000.0) as u64);
                b.set_message(msg);
            }
            None if enabled && at_output => eprintln!("{:5.1}%  {msg}", 100.0 * t / self.until),
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

fn run_dim<V: Vector>(l: &Lowered<V>, opts: &RunOptions, threads: usize) -> Result<Outcome, Diagnostic> {
    let began = opts.started.unwrap_or_else(Instant::now);
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(|e| output_error(out, e, l.run.origin))?;
    let until = opts.until.unwrap_or(l.run.until);
    let every = l.output.every.min(until);
    let reference = l.references.iter().find(|r| crate::physics::reference::peak_speed(&r.kind).is_some());
    let laplace = l.references.iter().find_map(|r| match r.kind {
        crate::physics::reference::ReferenceKind::Laplace { radius, surface_tension } => {
            Some((radius, surface_tension))
        }
        _ => None,
    });
    let phase_names: Vec<String> = l.phases.iter().map(|p| p.name.clone()).collect();
    #[cfg_attr(not(feature = "hdf5"), allow(unused_mut))]
    let mut outputs: Vec<String> = Vec::new();
    let checkpoint_path = out.join("checkpoint.bin");
    let checksum = crate::lower::summary::fingerprint(l);
    let resumed = if opts.resume {
        let c = read_checkpoint(&checkpoint_path).map_err(|e| checkpoint_error(&checkpoint_path, e, l.run.origin))?;
        if c.checksum != checksum {
            return Err(checkpoint_error(
                &checkpoint_path,
                "it was written by another scene (or other `--set` values)",
                l.run.origin,
            ));
        }
        Some(c)
    } else {
        None
    };

    #[cfg(not(feature = "hdf5"))]
    if l.output.snapshot && opts.snapshots {
        eprintln!("warning: this sdpd was built without the `hdf5` feature: `snapshot hdf5` writes nothing");
    }
    #[cfg(feature = "hdf5")]
    let mut h5 = if l.output.snapshot && opts.snapshots {
        let path = out.join("snapshots.h5");
        outputs.push("snapshots.h5".into());
        outputs.push("snapshots.xmf".into());
        Some(match &resumed {
            Some(c) => crate::io::hdf5::H5Writer::reopen(&path, c.h5_steps)
                .map_err(|e| checkpoint_error(&path, e, l.run.origin))?,
            None => crate::io::hdf5::H5Writer::create(&path, &phase_names)
                .map_err(|e| output_error(&path, e, l.run.origin))?,
        })
    } else {
        None
    };
    let mut period = [0.0; 3];
    for (a, p) in period.iter_mut().enumerate().take(V::DIM) {
        if l.periodic[a] {
            *p = l.domain_max.get(a) - l.domain_min.get(a);
        }
    }

    let mut sim = Simulation::new(l)?;
    if l.output.plots.contains(&Plot::Energy) {
        sim.track_energy();
    }
    let equipartition = l.references.iter().find_map(|r| match r.kind {
        crate::physics::reference::ReferenceKind::Equipartition { temperature } => Some(temperature),
        _ => None,
    });
    let thermometer = l.schedule.dissipative_step().and_then(|d| d.bath).map(|bath| {
        crate::solver::fluctuations::Thermometer::new(&sim, equipartition.unwrap_or(bath.temperature), until)
    });
    // A noisy flow is compared averaged over time (see `AveragedProfileError`), after the
    // thermometer's warm-up.
    let averaged = match (&thermometer, reference) {
        (Some(th), Some(_)) => Some(measure::AveragedProfileError::new(&sim, th.warmup())),
        _ => None,
    };
    let mut pictures = match l.output.plots.iter().find_map(|p| match p {
        Plot::Particles(by) => Some(*by),
        _ => None,
    }) {
        Some(by) => {
            // The space's box, widened to show the walls around it.
            let (mut lo, mut hi) =
                ([l.domain_min.get(0), l.domain_min.get(1)], [l.domain_max.get(0), l.domain_max.get(1)]);
            for x in &l.particles.pos {
                for a in 0..2 {
                    lo[a] = lo[a].min(x.get(a) - 0.5 * l.spacing);
                    hi[a] = hi[a].max(x.get(a) + 0.5 * l.spacing);
                }
            }
            let path = out.join("particles.gif");
            Some(
                crate::io::picture::Pictures::new(out, &l.name, by, phase_names.clone(), lo, hi, l.spacing)
                    .map_err(|e| output_error(&path, e, l.run.origin))?,
            )
        }
        None => None,
    };
    let mut tally = Tally {
        threads,
        fluid: sim.fluid_count(),
        mass0: 0.0,
        stepping: 0.0,
        waited: 0.0,
        startup: 0.0,
        errors: Vec::new(),
        interface: Vec::new(),
        energy: Vec::new(),
        integrals: Vec::new(),
        outputs,
        dt_first: None,
        dt_min: f64::INFINITY,
        dt_max: 0.0,
        thermal: None,
    };
    tally.mass0 = (0..sim.state.len())
        .filter(|&i| sim.state.particles.kind[i] == Kind::Fluid)
        .map(|i| sim.state.particles.mass[i])
        .sum();
    let mut acc = Accumulated {
        tally,
        series: vec![Vec::new(); l.output.profiles.len()],
        probes: vec!["t,value,count\n".to_string(); l.output.probes.len()],
        xmf_steps: Vec::new(),
        thermometer,
        averaged,
    };
    let mut k = 0u64;
    // The wall time of the invocations a resumed run continues.
    let mut waited_before = 0.0;
    // Continuing: everything as it was right after the checkpoint's output.
    let mut skip_output = false;
    if let Some(c) = resumed {
        sim.restore(&c.restart).map_err(|e| checkpoint_error(&checkpoint_path, e, l.run.origin))?;
        k = c.k;
        acc = c.acc;
        acc.tally.threads = threads;
        waited_before = acc.tally.waited;
        if let Some(p) = pictures.as_mut() {
            p.resume_at(c.frames);
        }
        skip_output = true;
    }
    let progress = Progress::new(opts.progress, until);
    let mut failure: Option<Diagnostic> = None;
    // `profile_<quantity>_<axis>`, with `_2`, `_3`, ... for further profiles of the same kind (at
    // other slabs).
    let profile_names: Vec<String> = {
        let bases: Vec<String> =
            l.output.profiles.iter().map(|p| format!("profile_{}_{}", p.quantity, ["x", "y", "z"][p.along])).collect();
        (0..bases.len())
            .map(|k| match bases[..k].iter().filter(|b| **b == bases[k]).count() {
                0 => bases[k].clone(),
                earlier => format!("{}_{}", bases[k], earlier + 1),
            })
            .collect()
    };

    loop {
        if !std::mem::take(&mut skip_output) {
            // Output at t = k · every (and at the end).
            let snap = Snapshot::of(&sim);
            #[cfg(feature = "hdf5")]
            if let Some(w) = h5.as_mut() {
                let path = out.join("snapshots.h5");
                let group = format!("Step#{}", w.steps());
                w.write(&snap).map_err(|e| output_error(&path, e, l.run.origin))?;
                acc.xmf_steps.push(xdmf::XdmfStep { group, time: snap.time, count: snap.len() });
                let xmf = out.join("snapshots.xmf");
                write_atomic(&xmf, &xdmf::render("snapshots.h5", V::DIM, &acc.xmf_steps))
                    .map_err(|e| output_error(&xmf, e, l.run.origin))?;
            }
            if let Some(p) = pictures.as_mut() {
                let name = p.frame(&snap).map_err(|e| output_error(&out.join("particles.gif"), e, l.run.origin))?;
                acc.tally.outputs.push(name);
            }
            if let Some(e) = sim.energy_point() {
                acc.tally.energy.push(e);
                let path = out.join("energy.csv");
                write_atomic(&path, &energy_csv(&acc.tally.energy))
                    .map_err(|e| output_error(&path, e, l.run.origin))?;
            }
            let mut err = match (&acc.averaged, reference) {
                // With noise, the rows' time average against the exact flow, once there is one.
                (Some(a), Some(r)) => crate::physics::reference::peak_speed(&r.kind).and_then(|p| a.error(sim.time, p)),
                _ => reference.and_then(|r| measure::profile_error(&sim, &r.kind)),
            };
            if let Some(th) = acc.thermometer.as_mut() {
                let point = th.output(sim.time);
                // The running average's deviation from T, once there is one.
                if equipartition.is_some() && point.average.is_finite() {
                    let e = (th.ratio() - 1.0).abs();
                    acc.tally.errors.push(ErrorPoint {
                        t: sim.time,
                        wall_s: acc.tally.stepping,
                        l2_rel: Some(e),
                        max_rel: e,
                    });
                    err = Some(measure::ProfileError { t: sim.time, l2_rel: Some(e), max_rel: e });
                }
                acc.tally.thermal = Some(th.report(&sim));
            }
            if let Some(e) = &err {
                acc.tally.errors.push(ErrorPoint {
                    t: e.t,
                    wall_s: acc.tally.stepping,
                    l2_rel: e.l2_rel,
                    max_rel: e.max_rel,
                });
            }
            if let Some(shape) = measure::drop_shape(&sim, &l.surface_tension, laplace.map(|(r, _)| r)) {
                if let Some((_, alpha)) = laplace {
                    // Against the reference's own α (the scene's first pair may differ when it warns).
                    let ratio = shape.laplace_ratio * l.surface_tension[0].2 / alpha;
                    let e = (ratio - 1.0).abs();
                    acc.tally.errors.push(ErrorPoint {
                        t: shape.t,
                        wall_s: acc.tally.stepping,
                        l2_rel: Some(e),
                        max_rel: shape.radius_spread,
                    });
                    err = Some(measure::ProfileError { t: shape.t, l2_rel: Some(e), max_rel: shape.radius_spread });
                }
                acc.tally.interface.push(shape);
            }
            for ((p, s), name) in l.output.profiles.iter().zip(acc.series.iter_mut()).zip(&profile_names) {
                let (lo, hi) = (l.domain_min.get(p.along), l.domain_max.get(p.along));
                let b = profile::bin(&snap, p, lo, hi, l.spacing, reference.map(|r| &r.kind));
                acc.tally.integrals.push(ProfileIntegral { profile: name.clone(), t: b.time, integral: b.integral() });
                s.push(b);
                let path = out.join(format!("{name}.csv"));
                write_atomic(&path, &profile::csv(s)).map_err(|e| output_error(&path, e, p.origin))?;
            }
            for (k, (p, text)) in l.output.probes.iter().zip(acc.probes.iter_mut()).enumerate() {
                let (v, n) = profile::probe(&snap, p.quantity, p.at, &l.kernel, period);
                text.push_str(&format!(
                    "{:.10e},{},{}\n",
                    snap.time,
                    if v.is_nan() { String::new() } else { format!("{v:.10e}") },
                    n
                ));
                let path = out.join(format!("probe{k}_{}.csv", p.quantity));
                write_atomic(&path, text).map_err(|e| output_error(&path, e, p.origin))?;
            }
            let rate = if acc.tally.stepping > 0.0 { sim.steps as f64 / acc.tally.stepping } else { 0.0 };
            progress.update(opts.progress, sim.time, sim.steps, rate, err.as_ref().and_then(|e| e.l2_rel), true);
            acc.tally.waited = waited_before + began.elapsed().as_secs_f64();
            let report = acc.tally.report(l, opts, &sim, "running", None);
            write_report(out, &report, l.run.origin)?;
            // After every other output of this time, so that a run resumed from it rewrites nothing.
            if failure.is_none() {
                #[cfg(feature = "hdf5")]
                let h5_steps = h5.as_ref().map_or(0, |w| w.steps());
                #[cfg(not(feature = "hdf5"))]
                let h5_steps = 0;
                let c = Checkpoint {
                    checksum,
                    k,
                    restart: sim.restart_state(),
                    h5_steps,
                    frames: pictures.as_ref().map_or(0, |p| p.frames()),
                    acc: &acc,
                };
                write_checkpoint(&checkpoint_path, &c).map_err(|e| output_error(&checkpoint_path, e, l.run.origin))?;
            }
        }

        if failure.is_some() || sim.time >= until * (1.0 - 1e-12) || stop_condition(l, &sim) {
            break;
        }
        k += 1;
        let next = (k as f64 * every).min(until);
        let t0 = Instant::now();
        if acc.tally.startup <= 0.0 {
            acc.tally.startup = began.elapsed().as_secs_f64();
        }
        while sim.time < next * (1.0 - 1e-12) {
            if let Err(d) = sim.step_until(next) {
                failure = Some(d);
                break;
            }
            if let Some(th) = acc.thermometer.as_mut() {
                th.sample(&sim);
            }
            if let (Some(a), Some(r)) = (acc.averaged.as_mut(), reference) {
                a.sample(&sim, &r.kind);
            }
            acc.tally.dt_first.get_or_insert(sim.dt);
            acc.tally.dt_min = acc.tally.dt_min.min(sim.dt);
            acc.tally.dt_max = acc.tally.dt_max.max(sim.dt);
            if progress.bar.is_some() && sim.steps % 256 == 0 {
                let el = acc.tally.stepping + t0.elapsed().as_secs_f64();
                progress.update(opts.progress, sim.time, sim.steps, sim.steps as f64 / el.max(1e-9), None, false);
            }
        }
        acc.tally.stepping += t0.elapsed().as_secs_f64();
    }
    progress.finish();

    for ((p, s), name) in l.output.profiles.iter().zip(&acc.series).zip(&profile_names) {
        acc.tally.outputs.push(format!("{name}.csv"));
        if l.output.plots.contains(&Plot::Profile) {
            let path = out.join(format!("{name}.svg"));
            let axis = ["x", "y", "z"][p.along];
            plot::profiles(
                &path,
                &format!("{}: {} along {axis} (markers: sdpd, lines: exact)", l.name, p.quantity),
                &p.quantity.label(V::DIM),
                &format!("{axis} (mm)"),
                1e3,
                s,
            )
            .map_err(|e| output_error(&path, e, p.origin))?;
            acc.tally.outputs.push(format!("{name}.svg"));
        }
    }
    for (k, p) in l.output.probes.iter().enumerate() {
        acc.tally.outputs.push(format!("probe{k}_{}.csv", p.quantity));
    }
    if !acc.tally.errors.is_empty() {
        let path = out.join("error.svg");
        let pts: Vec<(f64, f64)> = acc.tally.errors.iter().filter_map(|e| e.l2_rel.map(|v| (e.t, v))).collect();
        let wall: Vec<(f64, f64)> =
            acc.tally.errors.iter().filter_map(|e| e.l2_rel.map(|v| (e.wall_s, v))).filter(|p| p.0 > 0.0).collect();
        let label = if laplace.is_some() { "|Δp / (α/R) - 1|" } else { "relative L2 error" };
        plot::error_vs_time(&path, &l.name, label, &pts, &wall).map_err(|e| output_error(&path, e, l.run.origin))?;
        acc.tally.outputs.push("error.svg".into());
    }
    if !acc.tally.energy.is_empty() {
        acc.tally.outputs.push("energy.csv".into());
        let path = out.join("energy.svg");
        let e0 = &acc.tally.energy[0];
        let series = |name: &str, f: &dyn Fn(&crate::solver::energy::EnergyPoint) -> f64| {
            (name.to_string(), acc.tally.energy.iter().map(|e| (e.t, f(e))).collect::<Vec<_>>())
        };
        let (pot0, tot0) = (e0.potential, e0.total);
        let unit = if V::DIM == 2 { "J/m" } else { "J" };
        plot::lines(
            &path,
            &format!("{}: energy budget", l.name),
            "t (s)",
            &format!("energy ({unit})"),
            &[
                series("kinetic", &|e| e.kinetic),
                series("potential - initial", &|e| e.potential - pot0),
                series("compression", &|e| e.compression),
                series("dissipated", &|e| e.dissipated),
                series("wall work", &|e| e.wall_work),
                series("density diffusion", &|e| e.diffused),
                series("total - initial", &|e| e.total - tot0),
            ],
        )
        .map_err(|e| output_error(&path, e, l.run.origin))?;
        acc.tally.outputs.push("energy.svg".into());
    }
    if let (Some(th), Some(report)) = (acc.thermometer.as_ref(), acc.tally.thermal.clone()) {
        thermal_outputs(l, out, th, &report, &mut acc.tally)?;
    }
    if pictures.is_some() {
        acc.tally.outputs.push("particles.gif".into());
    }
    drop(pictures);
    acc.tally.outputs.push("checkpoint.bin".into());
    acc.tally.outputs.push("report.json".into());
    let status = if failure.is_some() { "failed" } else { "completed" };
    acc.tally.waited = waited_before + began.elapsed().as_secs_f64();
    let report = acc.tally.report(l, opts, &sim, status, failure.as_ref());
    write_report(out, &report, l.run.origin)?;
    Ok(Outcome { report, failure })
}

/// `temperature.csv`, `velocities.csv` and, where asked, their plots, from the report of the last
/// output (the thermometer is not sampled after it).
fn thermal_outputs<V: Vector>(
    l: &Lowered<V>,
    out: &std::path::Path,
    th: &crate::solver::fluctuations::Thermometer,
    report: &crate::solver::fluctuations::ThermalReport,
    tally: &mut Tally,
) -> Result<(), Diagnostic> {
    let mut csv = String::from("t,t_kin,average\n");
    for p in &report.series {
        csv.push_str(&format!("{:.10e},{:.10e},{:.10e}\n", p.t, p.t_kin, p.average));
    }
    let path = out.join("temperature.csv");
    write_atomic(&path, &csv).map_err(|e| output_error(&path, e, l.run.origin))?;
    tally.outputs.push("temperature.csv".into());
    let hist = th.histogram();
    let mut csv = String::from("u_over_thermal_speed,measured,maxwell_boltzmann\n");
    for (x, m, mb) in &hist {
        csv.push_str(&format!("{x:.6e},{m:.10e},{mb:.10e}\n"));
    }
    let path = out.join("velocities.csv");
    write_atomic(&path, &csv).map_err(|e| output_error(&path, e, l.run.origin))?;
    tally.outputs.push("velocities.csv".into());
    if l.output.plots.contains(&Plot::Temperature) {
        let path = out.join("temperature.svg");
        let t = report.temperature;
        let span = (report.series.first().map_or(0.0, |p| p.t), report.series.last().map_or(0.0, |p| p.t));
        plot::lines(
            &path,
            &format!("{}: kinetic temperature (average from t = {:.3e} s)", l.name, report.averaged_from),
            "t (s)",
            "T (K)",
            &[
                ("T_kin".into(), report.series.iter().map(|p| (p.t, p.t_kin)).collect()),
                ("running average".into(), report.series.iter().map(|p| (p.t, p.average)).collect()),
                ("T".into(), vec![(span.0, t), (span.1, t)]),
            ],
        )
        .map_err(|e| output_error(&path, e, l.run.origin))?;
        tally.outputs.push("temperature.svg".into());
    }
    if l.output.plots.contains(&Plot::Velocities) {
        let path = out.join("velocities.svg");
        plot::lines(
            &path,
            &format!("{}: velocity components (excess kurtosis {:.3})", l.name, report.excess_kurtosis[0]),
            "u / sqrt(k_B T / m)",
            "probability density",
            &[
                ("sdpd".into(), hist.iter().map(|h| (h.0, h.1)).collect()),
                ("Maxwell-Boltzmann".into(), hist.iter().map(|h| (h.0, h.2)).collect()),
            ],
        )
        .map_err(|e| output_error(&path, e, l.run.origin))?;
        tally.outputs.push("velocities.svg".into());
    }
    Ok(())
}

fn energy_csv(points: &[crate::solver::energy::EnergyPoint]) -> String {
    let mut o = String::from("t,kinetic,potential,compression,dissipated,wall_work,diffused,total\n");
    for e in points {
        o.push_str(&format!(
            "{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e}\n",
            e.t, e.kinetic, e.potential, e.compression, e.dissipated, e.wall_work, e.diffused, e.total
        ));
    }
    o
}

/// The largest change of the budget's total over the run, relative to the mechanical energy
/// (kinetic + potential) the fluid gave up by the end: what dissipation and compression must
/// account for.
fn energy_drift(points: &[crate::solver::energy::EnergyPoint]) -> Option<f64> {
    let (first, last) = (points.first()?, points.last()?);
    let released = (first.kinetic + first.potential) - (last.kinetic + last.potential);
    if released.abs() <= 0.0 {
        return None;
    }
    Some(points.iter().map(|e| (e.total - first.total).abs()).fold(0.0, f64::max) / released.abs())
}

fn stop_condition<V: Vector>(l: &Lowered<V>, sim: &Simulation<V>) -> bool {
    l.run.stop_if.iter().any(|s| {
        let v = match s.quantity.as_str() {
            "kinetic_energy" => sim.kinetic_energy(),
            "max_speed" => (0..sim.state.len())
                .filter(|&i| sim.state.particles.kind[i] == Kind::Fluid)
                .map(|i| sim.state.particles.vel[i].length())
                .fold(0.0, f64::max),
            "max_density_error" => max_density_error(sim),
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

fn max_density_error<V: Vector>(sim: &Simulation<V>) -> f64 {
    let s = &sim.state;
    (0..s.len())
        .filter(|&i| s.particles.kind[i] == Kind::Fluid)
        .map(|i| (s.rho[i] / sim.phases[s.particles.group[i] as usize].rho0 - 1.0).abs())
        .fold(0.0, f64::max)
}

fn write_report(out: &std::path::Path, r: &Report, origin: crate::lang::source::Span) -> Result<(), Diagnostic> {
    let path = out.join("report.json");
    let text = serde_json::to_string_pretty(r).map_err(|e| output_error(&path, e, origin))?;
    write_atomic(&path, &(text + "\n")).map_err(|e| output_error(&path, e, origin))
}

/// What a run accumulates for its report.
#[derive(serde::Serialize, serde::Deserialize)]
struct Tally {
    threads: usize,
    fluid: usize,
    mass0: f64,
    /// Wall time spent stepping, s.
    stepping: f64,
    /// Wall time the user has waited, over every invocation of a resumed run, s.
    waited: f64,
    /// From the command's start to the first step, s.
    startup: f64,
    errors: Vec<ErrorPoint>,
    interface: Vec<measure::DropShape>,
    energy: Vec<crate::solver::energy::EnergyPoint>,
    integrals: Vec<ProfileIntegral>,
    outputs: Vec<String>,
    dt_first: Option<f64>,
    dt_min: f64,
    dt_max: f64,
    thermal: Option<crate::solver::fluctuations::ThermalReport>,
}

impl Tally {
    fn report<V: Vector>(
        &self,
        l: &Lowered<V>,
        opts: &RunOptions,
        sim: &Simulation<V>,
        status: &str,
        failure: Option<&Diagnostic>,
    ) -> Report {
        let total = sim.state.len();
        let fluid = self.fluid;
        let mass: f64 = (0..total)
            .filter(|&i| sim.state.particles.kind[i] == Kind::Fluid)
            .map(|i| sim.state.particles.mass[i])
            .sum();
        let m = sim.momentum();
        let stepping = self.stepping;
        Report {
            status: status.to_string(),
            failure: failure.map(|d| d.message.clone()),
            failure_code: failure.map(|d| d.code.as_str().to_string()),
            scenario: l.name.clone(),
            file: opts.file.clone(),
            dimension: V::DIM,
            particles: Counts { fluid, wall: total - fluid, total },
            threads: self.threads,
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
            energy: self.energy.clone(),
            thermal: self.thermal.clone(),
            implicit: sim.implicit_stats(),
            invariants: Invariants {
                mass_change: if self.mass0 > 0.0 { (mass - self.mass0) / self.mass0 } else { 0.0 },
                momentum: (0..V::DIM).map(|a| m.get(a)).collect(),
                max_density_error: max_density_error(sim),
                kinetic_energy: sim.kinetic_energy(),
            },
            outputs: self.outputs.clone(),
        }
    }
}

//! The command line: a thin layer over the library pipeline. Exit codes: 0 ok, 1 diagnostics,
//! 2 usage, 3 an `expect` block's expectation failed (`sdpd run`, `sdpd test`).

/// `print!` that ignores a closed standard output (`sdpd lower FILE | head` must not panic).
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($t)*);
    }};
}

/// `println!` that ignores a closed standard output.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($t)*);
    }};
}

mod bench;
mod sweep;
mod test;

use crate::{Diagnostics, LowerOptions, Scenario};
use clap::{Parser, Subcommand, ValueEnum};
use miette::GraphicalTheme;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

/// sdpd: Smoothed Dissipative Particle Dynamics for microfluidic flows.
#[derive(Parser, Debug)]
#[command(name = "sdpd", version, about, long_about = None)]
pub struct Cli {
    /// Override a `let` binding: `--set spacing='12.5 um'` (repeatable; checked like the file).
    #[arg(long = "set", value_name = "NAME=VALUE", global = true)]
    pub set: Vec<String>,

    /// Colour in diagnostics.
    #[arg(long, value_enum, default_value_t = Color::Auto, global = true)]
    pub color: Color,

    /// Most particles a scene may have.
    #[arg(long, default_value_t = LowerOptions::default().max_particles, global = true)]
    pub max_particles: usize,

    /// Most memory the particle data may take, in GiB.
    #[arg(long, value_name = "GIB", default_value_t = 8.0, global = true)]
    pub max_memory: f64,

    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// When to colour diagnostics.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Color {
    /// When standard error is a terminal.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Check scenario files (parse, units, names, geometry) and report every problem.
    Check {
        /// Scenario files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Lower a scenario and print its particle set, schedule and time-step limits.
    Lower {
        /// Scenario file.
        file: PathBuf,
    },
    /// Run a scenario: snapshots, profiles, plots and report.json in the output folder.
    Run {
        /// Scenario file.
        file: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Threads (default: all cores). Results are bit-identical for any count.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Stop at this simulated time (seconds) instead of the scenario's `until`.
        #[arg(long)]
        until: Option<f64>,
        /// No progress on stderr.
        #[arg(long)]
        quiet: bool,
        /// Continue the run in `--out` from its last checkpoint (written at every output), bit
        /// for bit as if it had not stopped; with a later `--until`, extend a finished run.
        #[arg(long)]
        resume: bool,
        /// The coarse run of the `expect` block's `quick { }`: its overrides, `until` and bounds.
        #[arg(long)]
        quick: bool,
    },
    /// Run every scenario with an `expect` block under PATHS (files or folders) and check what
    /// each must show: one line per scenario, then `N passed, N failed`.
    Test {
        /// Scenario files or folders to search (default: `scenarios`).
        paths: Vec<PathBuf>,
        /// Each scenario's `quick { }` run: coarse, seconds each.
        #[arg(long, conflicts_with = "full")]
        quick: bool,
        /// Each scenario as written (the default; named for scripts).
        #[arg(long)]
        full: bool,
        /// Store this run's outputs as the files that `matches` compares against.
        #[arg(long)]
        bless: bool,
        /// Write a JUnit XML report here, for CI systems.
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
        /// Print the verdicts as a Markdown table (the validation tables of the docs).
        #[arg(long)]
        markdown: bool,
        /// Output folder (one subfolder per scenario).
        #[arg(long, default_value = "out/test")]
        out: PathBuf,
        /// Scenarios run at once (default: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Print every expectation, not only the failed ones.
        #[arg(long, short)]
        verbose: bool,
    },
    /// Compare two outputs (HDF5 snapshot files or report.json files) field by field.
    Compare {
        /// First output.
        a: PathBuf,
        /// Second output.
        b: PathBuf,
        /// Relative tolerance (0: bit-identical).
        #[arg(long, default_value_t = 0.0)]
        rtol: f64,
        /// Absolute tolerance.
        #[arg(long, default_value_t = 0.0)]
        atol: f64,
    },
    /// Run a scenario at several values of a binding and tabulate error against cost:
    /// `sdpd sweep FILE --vary 'spacing=[L/20, L/40, L/80]'`.
    Sweep {
        /// Scenario file.
        file: PathBuf,
        /// The binding and its values: `NAME=[V1, V2, ...]`, a `let` or `integrator`. Repeat it to
        /// sweep every combination: the last one labels the points (a resolution), the others
        /// name the series (`--vary 'integrator=[verlet, splitting]' --vary 'spacing=[L/20, L/40]'`).
        #[arg(long, required = true)]
        vary: Vec<String>,
        /// Output folder (one subfolder per run, plus sweep.csv and work_precision.svg).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Threads per run.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Stop each run at this simulated time (seconds).
        #[arg(long)]
        until: Option<f64>,
        /// Peer codes' figures to draw beside sdpd's: CSV lines `name, wall time (s), relative
        /// error[, label]`.
        #[arg(long)]
        peers: Option<PathBuf>,
    },
    /// Measure particle-steps per second and pair interactions per second on the Poiseuille scene.
    Bench {
        /// Scenario file; without one, the benchmark suite of `docs/performance.md`.
        file: Option<PathBuf>,
        /// A LAMMPS binary (with the SPH package): the suite runs the same cases in it and prints
        /// its particle-steps per second beside sdpd's (more ranks than one need an `mpiexec`
        /// beside it).
        #[arg(long)]
        lammps: Option<PathBuf>,
        /// Steps per measurement.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Values of `spacing` to measure.
        #[arg(long, default_value = "L / 40,L / 80")]
        spacings: String,
        /// Thread counts to measure.
        #[arg(long, default_value = "1,2")]
        threads: String,
    },
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
    // The user's wait starts here: reading and lowering the scene count in the run's wall time.
    let _ = crate::started();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let theme = match cli.color {
        Color::Always => GraphicalTheme::unicode(),
        Color::Never => GraphicalTheme::unicode_nocolor(),
        Color::Auto if std::io::stderr().is_terminal() => GraphicalTheme::unicode(),
        Color::Auto => GraphicalTheme::unicode_nocolor(),
    };
    let mut sets = Vec::new();
    for s in &cli.set {
        match s.split_once('=') {
            Some((n, v)) if !n.trim().is_empty() => sets.push((n.trim().to_string(), v.to_string())),
            _ => {
                eprintln!("error: `--set {s}`: expected NAME=VALUE, e.g. --set spacing='12.5 um'");
                return ExitCode::from(2);
            }
        }
    }
    if !(cli.max_memory > 0.0 && cli.max_memory.is_finite()) {
        eprintln!("error: --max-memory must be a positive number of GiB");
        return ExitCode::from(2);
    }
    let opts =
        LowerOptions { max_particles: cli.max_particles, max_memory: (cli.max_memory * (1u64 << 30) as f64) as u64 };
    let report = |d: &Diagnostics| eprint!("{}", d.render_with(theme.clone()));
    match &cli.command {
        Command::Check { files } => {
            let mut failed = false;
            for f in files {
                match pipeline(f, &sets, &opts) {
                    Ok((_, warnings)) => {
                        if !warnings.items.is_empty() {
                            report(&warnings);
                        }
                        outln!("{}: ok", f.display());
                    }
                    Err(d) => {
                        report(&d);
                        outln!("{}: {} error(s)", f.display(), d.items.iter().filter(|d| d.is_error()).count());
                        failed = true;
                    }
                }
            }
            if failed {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            }
        }
        Command::Run { file, out, threads, until, quiet, resume, quick } => {
            let (sets, quick_until) = match quick_sets(file, &sets, *quick) {
                Ok(v) => v,
                Err(d) => {
                    report(&d);
                    return ExitCode::from(1);
                }
            };
            match pipeline(file, &sets, &opts) {
                Ok((lowered, warnings)) => {
                    if !warnings.items.is_empty() {
                        report(&warnings);
                    }
                    let ro = crate::run::RunOptions {
                        out: out.clone(),
                        threads: *threads,
                        progress: !quiet,
                        snapshots: true,
                        file: file.display().to_string(),
                        until: until.or(quick_until),
                        resume: *resume,
                        started: Some(crate::started()),
                        quick: *quick,
                    };
                    let sources = sources_of(&lowered);
                    // Under `mpiexec` (feature `mpi`) each process is a rank; rank 0 speaks.
                    #[cfg(feature = "mpi")]
                    let mpi = crate::solver::comm::Mpi::init();
                    #[cfg(feature = "mpi")]
                    let comm = mpi.as_ref().map(|m| m.1.clone()).unwrap_or_else(crate::solver::comm::serial);
                    #[cfg(not(feature = "mpi"))]
                    let comm = crate::solver::comm::serial();
                    let root = comm.rank() == 0;
                    let ro = crate::run::RunOptions { progress: ro.progress && root, ..ro };
                    match crate::run::run_in(&lowered, &ro, comm) {
                        Ok(outcome) if !root => ExitCode::from(if outcome.failure.is_some() { 1 } else { 0 }),
                        Err(_) if !root => ExitCode::from(1),
                        Ok(outcome) => {
                            print_summary(&outcome.report, out);
                            let verdicts = &outcome.report.expectations;
                            // The bounds are stated for the run as written (or its quick run): with
                            // other values or another end they are shown, not enforced.
                            let binding = cli.set.is_empty() && until.is_none();
                            let tag = if binding { "" } else { " (informative: --set/--until changed the run)" };
                            for v in verdicts {
                                outln!("expect {}{tag}", v.line());
                            }
                            let expected_failure = binding && verdicts.first().is_some_and(|v| v.passed);
                            if let Some(d) = outcome.failure {
                                report(&Diagnostics::new(vec![d], sources));
                                if !expected_failure {
                                    return ExitCode::from(1);
                                }
                            }
                            if binding && verdicts.iter().any(|v| !v.passed) {
                                let n = verdicts.iter().filter(|v| !v.passed).count();
                                eprintln!(
                                    "error[{}]: {n} expectation(s) failed",
                                    crate::Code::ExpectationFailed.as_str()
                                );
                                ExitCode::from(3)
                            } else {
                                ExitCode::SUCCESS
                            }
                        }
                        Err(d) => {
                            report(&Diagnostics::new(vec![d], sources));
                            ExitCode::from(1)
                        }
                    }
                }
                Err(d) => {
                    report(&d);
                    ExitCode::from(1)
                }
            }
        }
        Command::Test { paths, quick, full: _, bless, junit, markdown, out, jobs, verbose } => {
            let t = crate::cli::test::TestOptions {
                paths,
                quick: *quick,
                bless: *bless,
                junit: junit.as_deref(),
                markdown: *markdown,
                out,
                jobs: *jobs,
                verbose: *verbose,
            };
            crate::cli::test::test(&t, &sets, &opts, &report)
        }
        Command::Compare { a, b, rtol, atol } => match crate::io::compare::compare(a, b, *rtol, *atol, 20) {
            Ok(diffs) if diffs.is_empty() => {
                outln!("{} and {} agree (rtol {rtol}, atol {atol})", a.display(), b.display());
                ExitCode::SUCCESS
            }
            Ok(diffs) => {
                outln!("{} and {} differ:", a.display(), b.display());
                for d in diffs {
                    outln!("  {d}");
                }
                ExitCode::from(1)
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Sweep { file, vary, out, threads, until, peers } => {
            let o = crate::cli::sweep::SweepOptions {
                file,
                vary,
                out,
                threads: *threads,
                until: *until,
                peers: peers.as_deref(),
            };
            crate::cli::sweep::sweep(&o, &sets, &opts, &report)
        }
        Command::Bench { file, lammps, steps, spacings, threads } => match file {
            Some(file) => crate::cli::bench::bench(file, *steps, spacings, threads, &sets, &opts, &report),
            None => crate::cli::bench::suite(threads, lammps.as_deref(), &opts, &report),
        },
        Command::Lower { file } => match pipeline(file, &sets, &opts) {
            Ok((lowered, warnings)) => {
                if !warnings.items.is_empty() {
                    report(&warnings);
                }
                out!("{}", lowered.summary());
                ExitCode::SUCCESS
            }
            Err(d) => {
                report(&d);
                ExitCode::from(1)
            }
        },
    }
}

fn sources_of(l: &crate::AnyLowered) -> std::sync::Arc<crate::lang::source::Sources> {
    match l {
        crate::AnyLowered::D2(l) => l.sources.clone(),
        crate::AnyLowered::D3(l) => l.sources.clone(),
    }
}

fn print_summary(r: &crate::io::report::Report, out: &std::path::Path) {
    let err = r
        .final_error
        .as_ref()
        .map(|e| {
            format!(
                ", error at t = {:.4e} s: L2 {} max {:.4}%",
                e.t,
                match e.l2_rel {
                    Some(v) if v.is_finite() => format!("{:.4}%", 100.0 * v),
                    Some(_) => "not measurable".into(),
                    None => "-".into(),
                },
                100.0 * e.max_rel
            )
        })
        .unwrap_or_default();
    outln!(
        "{}: {} after {} steps to t = {:.4e} s in {:.2} s (first step after {:.2} s; {:.2} s in the step loop, {:.3e} particle-steps/s, {} threads){}",
        r.scenario,
        r.status,
        r.steps,
        r.simulated_time,
        r.wall_time_s,
        r.startup_s,
        r.step_loop_s,
        r.particle_steps_per_s,
        r.threads,
        err
    );
    outln!("outputs in {}: {}", out.display(), summarise_outputs(&r.outputs).join(", "));
}

/// The output list with the numbered picture frames folded into one entry
/// (`particles_0000.png .. particles_0050.png (51 frames)`).
fn summarise_outputs(outputs: &[String]) -> Vec<String> {
    let is_frame = |o: &String| o.starts_with("particles_") && o.ends_with(".png");
    let frames: Vec<&String> = outputs.iter().filter(|o| is_frame(o)).collect();
    let mut out = Vec::new();
    let mut folded = false;
    for o in outputs {
        if !is_frame(o) {
            out.push(o.clone());
        } else if !folded {
            folded = true;
            out.push(match frames.len() {
                1 => o.clone(),
                n => format!("{} .. {} ({n} frames)", frames[0], frames[n - 1]),
            });
        }
    }
    out
}

/// `--set NAME=VALUE` pairs.
pub(crate) type Sets = Vec<(String, String)>;

/// The `--set` values of a run: the command line's, then, for `--quick`, the `expect` block's quick
/// overrides (the command line's win), and the quick `until`.
pub(crate) fn quick_sets(
    file: &std::path::Path,
    sets: &[(String, String)],
    quick: bool,
) -> Result<(Sets, Option<f64>), Diagnostics> {
    let mut all = sets.to_vec();
    if !quick {
        return Ok((all, None));
    }
    let mut sc = Scenario::load(file)?;
    for (n, v) in sets {
        sc = sc.set(n, v)?;
    }
    let checked = sc.check()?;
    let Some(q) = checked.scene.expect.as_ref().and_then(|e| e.quick.as_ref()) else {
        return Ok((all, None));
    };
    all.extend(q.overrides.iter().filter(|(n, _)| !sets.iter().any(|(s, _)| s == n)).cloned());
    Ok((all, q.until))
}

/// parse → set → check → lower for one file.
pub fn pipeline(
    file: &std::path::Path,
    sets: &[(String, String)],
    opts: &LowerOptions,
) -> Result<(crate::AnyLowered, Diagnostics), Diagnostics> {
    pipeline_editing(file, sets, opts, |_| {})
}

/// [`pipeline`] with `edit` applied to the checked scene before it is lowered (the benchmark's
/// noise-free variant of a thermal scene).
pub(crate) fn pipeline_editing(
    file: &std::path::Path,
    sets: &[(String, String)],
    opts: &LowerOptions,
    edit: impl FnOnce(&mut crate::lang::scene::Scene),
) -> Result<(crate::AnyLowered, Diagnostics), Diagnostics> {
    let mut sc = Scenario::load(file)?;
    for (n, v) in sets {
        sc = sc.set(n, v)?;
    }
    let mut checked = sc.check()?;
    edit(&mut checked.scene);
    let sources = checked.scene.sources.clone();
    let (lowered, warnings) = checked.lower_with(opts)?;
    Ok((lowered, Diagnostics::new(warnings, sources)))
}

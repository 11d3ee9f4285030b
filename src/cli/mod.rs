//! The command line: a thin layer over the library pipeline. Exit codes: 0 ok, 1 diagnostics,
//! 2 usage.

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
}

/// Runs the command line and returns the process exit code.
pub fn main() -> ExitCode {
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
                        println!("{}: ok", f.display());
                    }
                    Err(d) => {
                        report(&d);
                        println!("{}: {} error(s)", f.display(), d.items.iter().filter(|d| d.is_error()).count());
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
        Command::Lower { file } => match pipeline(file, &sets, &opts) {
            Ok((lowered, warnings)) => {
                if !warnings.items.is_empty() {
                    report(&warnings);
                }
                print!("{}", lowered.summary());
                ExitCode::SUCCESS
            }
            Err(d) => {
                report(&d);
                ExitCode::from(1)
            }
        },
    }
}

/// parse → set → check → lower for one file.
pub fn pipeline(
    file: &std::path::Path,
    sets: &[(String, String)],
    opts: &LowerOptions,
) -> Result<(crate::AnyLowered, Diagnostics), Diagnostics> {
    let mut sc = Scenario::load(file)?;
    for (n, v) in sets {
        sc = sc.set(n, v)?;
    }
    let checked = sc.check()?;
    let sources = checked.scene.sources.clone();
    let (lowered, warnings) = checked.lower_with(opts)?;
    Ok((lowered, Diagnostics::new(warnings, sources)))
}

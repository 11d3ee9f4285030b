//! `sdpd bench`: particle-steps per second and pair interactions per second, per thread count and
//! resolution, with bytes per particle; without a file, the benchmark suite (the cases of
//! `docs/performance.md`), with LAMMPS's figures beside sdpd's where a LAMMPS binary is given.

use super::pipeline;
use crate::solver::Simulation;
use crate::{AnyLowered, Diagnostics, LowerOptions};
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

pub(super) fn bench(
    file: &Path,
    steps: u64,
    spacings: &str,
    threads: &str,
    sets: &[(String, String)],
    opts: &LowerOptions,
    report: &dyn Fn(&Diagnostics),
) -> ExitCode {
    let threads = thread_counts(threads);
    outln!(
        "{:<10} {:>8} {:>8} {:>7} {:>14} {:>12} {:>13} {:>10}",
        "spacing",
        "particles",
        "threads",
        "steps",
        "particle-steps/s",
        "per thread",
        "pairs/s",
        "B/particle"
    );
    for sp in spacings.split(',') {
        let mut s = sets.to_vec();
        s.push(("spacing".to_string(), sp.trim().to_string()));
        let lowered = match pipeline(file, &s, opts) {
            Ok((l, _)) => l,
            Err(d) => {
                report(&d);
                return ExitCode::from(1);
            }
        };
        let mut base = None;
        for &t in &threads {
            let (n, rate, pairs, bytes) = match measure_on(&lowered, t, steps, "the bench scene") {
                Ok(m) => m,
                Err(code) => return code,
            };
            let speedup = base.map(|b: f64| format!("  ({:.2}x)", rate / b)).unwrap_or_default();
            base.get_or_insert(rate);
            outln!(
                "{:<10} {:>8} {:>8} {:>7} {:>14.3e} {:>12.3e} {:>13.3e} {:>10}{}",
                sp.trim(),
                n,
                t,
                steps,
                rate,
                rate / t as f64,
                pairs,
                bytes,
                speedup
            );
        }
    }
    ExitCode::SUCCESS
}

/// The thread counts of a `--threads` list.
fn thread_counts(list: &str) -> Vec<usize> {
    list.split(',').filter_map(|t| t.trim().parse().ok()).collect()
}

/// [`measure`] on `threads` threads; the exit code on failure (`what` names the scene).
fn measure_on(lowered: &AnyLowered, threads: usize, steps: u64, what: &str) -> Result<Measured, ExitCode> {
    let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(threads.max(1)).build() else {
        eprintln!("error: cannot start {threads} threads");
        return Err(ExitCode::from(2));
    };
    pool.install(|| match lowered {
        AnyLowered::D2(l) => measure(l, steps),
        AnyLowered::D3(l) => measure(l, steps),
    })
    .ok_or_else(|| {
        eprintln!("error: {what} did not run");
        ExitCode::from(1)
    })
}

/// Particles, particle-steps/s, pair interactions/s, bytes per particle.
type Measured = (usize, f64, f64, usize);

/// Particles, particle-steps/s, pair interactions/s (each pair from both sides, density and force
/// passes), bytes per particle (state and neighbour lists).
fn measure<V: crate::math::Vector>(l: &crate::lower::Lowered<V>, steps: u64) -> Option<Measured> {
    let mut sim = Simulation::new(l).ok()?;
    // Warm up (first list build, caches) before timing.
    for _ in 0..20 {
        sim.step().ok()?;
    }
    let t0 = Instant::now();
    let mut pairs = 0u64;
    for _ in 0..steps {
        sim.step().ok()?;
        pairs += sim.pairs;
    }
    let el = t0.elapsed().as_secs_f64();
    let n = sim.state.len();
    if std::env::var_os("SDPD_STAGE_TIMES").is_some() {
        let total: f64 = sim.stage_times().iter().map(|s| s.1).sum();
        for (name, t) in sim.stage_times() {
            eprintln!("  {name:<20} {:5.1}%", 100.0 * t / total);
        }
    }
    Some((n, n as f64 * steps as f64 / el, pairs as f64 / el, sim.bytes_per_particle()))
}

/// One case of the suite: a scene, the `let` values it runs at, its steps, and the LAMMPS input
/// (with its variables) that runs the same lattice.
struct Case {
    name: &'static str,
    file: &'static str,
    sets: &'static [(&'static str, &'static str)],
    steps: u64,
    /// Lowered without its `thermal` block: the deterministic step a noisy case is compared with.
    without_noise: bool,
    lammps: Option<(&'static str, &'static [(&'static str, &'static str)])>,
}

/// The suite: the seed Poiseuille as shipped and plain at two resolutions, the long strip for
/// thread scaling, a two-phase drop, a thermal box and the 3D channel.
const SUITE: &[Case] = &[
    Case {
        name: "poiseuille_2d",
        file: "scenarios/poiseuille.sdpd",
        sets: &[],
        steps: 3000,
        without_noise: false,
        lammps: None,
    },
    Case {
        name: "poiseuille_2d_plain",
        file: "benches/scenes/poiseuille_plain.sdpd",
        sets: &[],
        steps: 6000,
        without_noise: false,
        lammps: Some(("benches/lammps/poiseuille_2d.in", &[("N", "40"), ("nx", "20"), ("steps", "6000")])),
    },
    Case {
        name: "poiseuille_2d_plain",
        file: "benches/scenes/poiseuille_plain.sdpd",
        sets: &[("spacing", "L / 80")],
        steps: 3000,
        without_noise: false,
        lammps: Some(("benches/lammps/poiseuille_2d.in", &[("N", "80"), ("nx", "20"), ("steps", "3000")])),
    },
    Case {
        name: "poiseuille_2d_long",
        file: "benches/scenes/poiseuille_long.sdpd",
        sets: &[],
        steps: 150,
        without_noise: false,
        lammps: Some(("benches/lammps/poiseuille_2d.in", &[("N", "80"), ("nx", "400"), ("steps", "150")])),
    },
    Case {
        name: "square_drop_2d",
        file: "scenarios/square_drop.sdpd",
        sets: &[],
        steps: 400,
        without_noise: false,
        lammps: None,
    },
    Case {
        name: "thermal_box_2d",
        file: "scenarios/thermal_box.sdpd",
        sets: &[],
        steps: 1000,
        without_noise: false,
        lammps: None,
    },
    Case {
        name: "thermal_box_2d_off",
        file: "scenarios/thermal_box.sdpd",
        sets: &[],
        steps: 1000,
        without_noise: true,
        lammps: None,
    },
    Case {
        name: "poiseuille_3d",
        file: "benches/scenes/poiseuille_3d.sdpd",
        sets: &[],
        steps: 20,
        without_noise: false,
        lammps: Some(("benches/lammps/poiseuille_3d.in", &[("N", "40"), ("nx", "40"), ("steps", "20")])),
    },
];

/// Runs the suite on each thread count; with `lammps`, the same cases in LAMMPS on as many MPI
/// ranks (ranks above one need an `mpiexec` beside the LAMMPS binary).
pub(super) fn suite(
    threads: &str,
    lammps: Option<&Path>,
    opts: &LowerOptions,
    report: &dyn Fn(&Diagnostics),
) -> ExitCode {
    let threads = thread_counts(threads);
    outln!(
        "{:<20} {:>9} {:>7} {:>6} {:>16} {:>11} {:>8} {:>10} {:>16} {:>7}",
        "case",
        "particles",
        "threads",
        "steps",
        "particle-steps/s",
        "per thread",
        "speedup",
        "B/particle",
        "LAMMPS /s",
        "ratio"
    );
    for case in SUITE {
        let lowered = match lower_case(case, opts) {
            Ok(l) => l,
            Err(d) => {
                report(&d);
                return ExitCode::from(1);
            }
        };
        let mut base = None;
        for &t in &threads {
            let (n, rate, _, bytes) = match measure_on(&lowered, t, case.steps, case.name) {
                Ok(m) => m,
                Err(code) => return code,
            };
            let speedup = base.map(|b: f64| format!("{:.2}x", rate / b)).unwrap_or_default();
            base.get_or_insert(rate);
            let peer = lammps.zip(case.lammps).and_then(|(bin, (input, vars))| run_lammps(bin, input, vars, t));
            outln!(
                "{:<20} {:>9} {:>7} {:>6} {:>16.3e} {:>11.3e} {:>8} {:>10} {:>16} {:>7}",
                case.name,
                n,
                t,
                case.steps,
                rate,
                rate / t as f64,
                speedup,
                bytes,
                peer.map(|p| format!("{p:.3e}")).unwrap_or_else(|| "-".into()),
                peer.map(|p| format!("{:.2}", rate / p)).unwrap_or_else(|| "-".into())
            );
        }
    }
    ExitCode::SUCCESS
}

/// A case's scene through the pipeline, without its `thermal` block (and the equipartition
/// reference that needs it) where the case says so, with the schedule the lowering picks then.
fn lower_case(case: &Case, opts: &LowerOptions) -> Result<AnyLowered, Diagnostics> {
    let sets: Vec<(String, String)> = case.sets.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    let edit = |scene: &mut crate::lang::scene::Scene| {
        if case.without_noise {
            scene.thermal = None;
            scene.references.retain(|r| r.kind.name() != "equipartition");
        }
    };
    super::pipeline_editing(Path::new(case.file), &sets, opts, edit).map(|(l, _)| l)
}

/// LAMMPS's particle-steps per second on `input` with `vars`, on `ranks` MPI ranks, from the
/// `Loop time of T on P procs for S steps with N atoms` line of its output.
fn run_lammps(bin: &Path, input: &str, vars: &[(&str, &str)], ranks: usize) -> Option<f64> {
    let mut cmd = if ranks > 1 {
        let mpiexec = bin.parent()?.join("mpiexec");
        if !mpiexec.exists() {
            return None;
        }
        let mut c = std::process::Command::new(mpiexec);
        c.arg("-np").arg(ranks.to_string()).arg(bin);
        c
    } else {
        std::process::Command::new(bin)
    };
    cmd.arg("-in").arg(Path::new(env!("CARGO_MANIFEST_DIR")).join(input)).args(["-log", "none"]);
    for (k, v) in vars {
        cmd.args(["-var", k, v]);
    }
    let out = cmd.current_dir(std::env::temp_dir()).output().ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.starts_with("Loop time of "))?;
    let words: Vec<&str> = line.split_whitespace().collect();
    let seconds: f64 = words.get(3)?.parse().ok()?;
    let steps: f64 = words.get(8)?.parse().ok()?;
    let atoms: f64 = words.get(11)?.parse().ok()?;
    (seconds > 0.0).then(|| atoms * steps / seconds)
}

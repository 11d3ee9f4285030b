//! Shared helpers for the integration tests.
#![allow(dead_code)]

use sdpd::{AnyLowered, Diagnostics, LowerOptions};
use std::path::{Path, PathBuf};

/// The path relative to the package root (tests run there), so rendered file names are stable.
pub fn relative(path: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    path.strip_prefix(root).unwrap_or(path).to_path_buf()
}

/// parse → check → lower, returning the lowered scene and its warnings, or every diagnostic: the
/// command line's own pipeline, without `--set`.
pub fn pipeline(path: &Path, opts: &LowerOptions) -> Result<(AnyLowered, Diagnostics), Diagnostics> {
    sdpd::cli::pipeline(path, &[], opts)
}

/// The fingerprint after `steps` steps from the start of `l` in a pool of `threads` threads.
pub fn fingerprint_after<V: sdpd::math::Vector>(
    l: &sdpd::lower::Lowered<V>,
    steps: usize,
    threads: usize,
) -> Vec<(u32, Vec<u64>)> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = sdpd::solver::Simulation::new(l).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        fingerprint(&sim)
    })
}

/// A 2D scenario file through the pipeline with `let` overrides (no warnings kept).
pub fn lowered_2d(path: &str, sets: &[(&str, &str)]) -> sdpd::lower::Lowered<glam::DVec2> {
    let mut s = sdpd::Scenario::load(Path::new(path)).unwrap();
    for (k, v) in sets {
        s = s.set(k, v).unwrap();
    }
    match s.check().unwrap().lower().unwrap() {
        AnyLowered::D2(l) => l,
        AnyLowered::D3(_) => panic!("2d expected"),
    }
}

/// The codes a file's header expects: `# expect: CODE[, CODE ...]`.
pub fn expected_codes(text: &str) -> Vec<String> {
    text.lines()
        .find_map(|l| l.strip_prefix("# expect:"))
        .map(|s| s.split(',').map(|c| c.trim().to_string()).filter(|c| !c.is_empty()).collect())
        .unwrap_or_default()
}

/// Every particle's position and velocity bits, by persistent id: equal for two runs exactly when
/// they are bit-identical.
pub fn fingerprint<V: sdpd::math::Vector>(sim: &sdpd::solver::Simulation<V>) -> Vec<(u32, Vec<u64>)> {
    let p = &sim.state.particles;
    let mut out: Vec<(u32, Vec<u64>)> = (0..p.len())
        .map(|i| {
            let bits = (0..V::DIM).flat_map(|a| [p.pos[i].get(a).to_bits(), p.vel[i].get(a).to_bits()]).collect();
            (p.id[i], bits)
        })
        .collect();
    out.sort_unstable();
    out
}

/// Runs the `sdpd` binary: its exit code, standard output and standard error.
pub fn sdpd(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sdpd")).args(args).output().expect("run sdpd");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The simulated time a run's `report.json` has reached (0 before it has one).
pub fn simulated_time(dir: &Path) -> f64 {
    std::fs::read_to_string(dir.join("report.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["simulated_time"].as_f64())
        .unwrap_or(0.0)
}

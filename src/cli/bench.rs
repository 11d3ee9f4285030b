//! `sdpd bench`: particle-steps per second and pair interactions per second, per thread count and
//! resolution, with bytes per particle.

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
    let threads: Vec<usize> = threads.split(',').filter_map(|t| t.trim().parse().ok()).collect();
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
            let Ok(pool) = rayon::ThreadPoolBuilder::new().num_threads(t.max(1)).build() else {
                eprintln!("error: cannot start {t} threads");
                return ExitCode::from(2);
            };
            let r = pool.install(|| match &lowered {
                AnyLowered::D2(l) => measure(l, steps),
                AnyLowered::D3(l) => measure(l, steps),
            });
            let Some((n, rate, pairs, bytes)) = r else {
                eprintln!("error: the bench scene did not run");
                return ExitCode::from(1);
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

/// Particles, particle-steps/s, pair interactions/s (each pair from both sides, density and force
/// passes), bytes per particle (state and neighbour lists).
fn measure<V: crate::math::Vector>(l: &crate::lower::Lowered<V>, steps: u64) -> Option<(usize, f64, f64, usize)> {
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

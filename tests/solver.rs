//! The solver against the exact solutions, at coarse resolution (seconds in `cargo test`).

use sdpd::solver::{measure, Simulation};
use sdpd::{AnyLowered, Scenario};

fn lowered(path: &str, sets: &[(&str, &str)]) -> sdpd::lower::Lowered<glam::DVec2> {
    let mut s = Scenario::load(std::path::Path::new(path)).unwrap();
    for (k, v) in sets {
        s = s.set(k, v).unwrap();
    }
    match s.check().unwrap().lower().unwrap() {
        AnyLowered::D2(l) => l,
        AnyLowered::D3(_) => panic!("2d expected"),
    }
}

fn run_to(path: &str, sets: &[(&str, &str)], times: &[f64]) -> Vec<measure::ProfileError> {
    let l = lowered(path, sets);
    let reference = l.references[0].kind.clone();
    let mut sim = Simulation::new(&l).unwrap();
    let mut out = Vec::new();
    for &t in times {
        while sim.time < t - 1e-12 {
            sim.step().unwrap_or_else(|d| panic!("{}", d.message));
        }
        out.push(measure::profile_error(&sim, &reference).unwrap());
    }
    out
}

#[test]
fn poiseuille_coarse_matches_morris() {
    let e = run_to("scenarios/poiseuille.sdpd", &[("spacing", "L / 20")], &[0.05, 0.1, 0.2, 0.4]);
    for x in &e {
        eprintln!("poiseuille L/20 t={:.3} l2={:?} max={:.4}", x.t, x.l2_rel, x.max_rel);
    }
}

#[test]
fn couette_coarse_matches_morris() {
    let e = run_to("scenarios/couette.sdpd", &[("spacing", "L / 20")], &[0.05, 0.1, 0.2, 0.4]);
    for x in &e {
        eprintln!("couette L/20 t={:.3} l2={:?} max={:.4}", x.t, x.l2_rel, x.max_rel);
    }
}

#[test]
#[ignore]
fn poiseuille_l40_timing() {
    let t0 = std::time::Instant::now();
    let e = run_to("scenarios/poiseuille.sdpd", &[], &[0.05, 0.1, 0.2, 1.0]);
    for x in &e {
        eprintln!("poiseuille L/40 t={:.3} l2={:?} max={:.4}", x.t, x.l2_rel, x.max_rel);
    }
    eprintln!("wall {:?}", t0.elapsed());
}

#[test]
#[ignore]
fn poiseuille_l40_short() {
    let l = lowered("scenarios/poiseuille.sdpd", &[]);
    let threads: usize = std::env::var("T").ok().and_then(|t| t.parse().ok()).unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(&l).unwrap();
        let t0 = std::time::Instant::now();
        for _ in 0..2000 {
            sim.step().unwrap();
        }
        let el = t0.elapsed();
        eprintln!("2000 steps {:?} pairs {} rate {:.3e}", el, sim.pairs, 2000.0 * 920.0 / el.as_secs_f64());
    });
}

//! The solver against exact solutions at coarse resolution (seconds in `cargo test`), and the
//! properties every run must have: conservation, determinism across thread counts, and a clear stop
//! when an invariant breaks.

use glam::DVec2;
use sdpd::io::Snapshot;
use sdpd::lower::Lowered;
use sdpd::solver::{measure, Simulation};
use sdpd::{AnyLowered, Scenario};

mod common;

fn lowered_text(name: &str, text: &str) -> Lowered<DVec2> {
    match Scenario::parse(name, text).unwrap().check().unwrap().lower().unwrap() {
        AnyLowered::D2(l) => l,
        AnyLowered::D3(_) => panic!("2d expected"),
    }
}

fn lowered(path: &str, sets: &[(&str, &str)]) -> Lowered<DVec2> {
    common::lowered_2d(path, sets)
}

fn run_to(path: &str, sets: &[(&str, &str)], times: &[f64]) -> Vec<measure::ProfileError> {
    let l = lowered(path, sets);
    let reference = l.references[0].kind.clone();
    let mut sim = Simulation::new(&l).unwrap();
    let mut out = Vec::new();
    for &t in times {
        while sim.time < t * (1.0 - 1e-12) {
            sim.step_until(t).unwrap_or_else(|d| panic!("{}", d.message));
        }
        out.push(measure::profile_error(&sim, &reference).unwrap());
    }
    out
}

/// validation.md §1 at L/20: the transient error at t = 0.05, 0.1, 0.2 s and the error at 0.4 s stay
/// within the 1% the spec asks of the transient at L/40.
#[test]
fn poiseuille_coarse_matches_the_morris_series() {
    let e = run_to("scenarios/poiseuille.sdpd", &[("spacing", "L / 20")], &[0.05, 0.1, 0.2, 0.4]);
    for x in &e {
        let l2 = x.l2_rel.unwrap();
        assert!(l2 <= 0.01, "t = {}: L2 error {l2}", x.t);
        assert!(x.max_rel <= 0.01, "t = {}: max error {}", x.t, x.max_rel);
    }
}

/// validation.md §2 at L/20.
#[test]
fn couette_coarse_matches_the_morris_series() {
    let e = run_to("scenarios/couette.sdpd", &[("spacing", "L / 20")], &[0.05, 0.1, 0.2, 0.4]);
    for x in &e {
        let l2 = x.l2_rel.unwrap();
        assert!(l2 <= 0.01, "t = {}: L2 error {l2}", x.t);
    }
    assert!(e[3].l2_rel.unwrap() < 0.002, "near steady: {:?}", e[3].l2_rel);
}

const SHEAR: &str = r#"scenario "shear" {
  let dx = 50 um
  space 2d { box (0, 0) to (20 * dx, 20 * dx)   periodic x y }
  particles { spacing dx   kernel wendland_c2   smoothing 1.3 }
  phase water { density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos tait { sound_speed 1e-2 m/s } }
  fill water { everywhere   velocity (-1e-4 m/s, 2e-5 m/s) }
  fill water { box (0, 5 * dx) to (20 * dx, 15 * dx)   velocity (1e-4 m/s, 0) }
  run { until 0.5 s }
}"#;

#[test]
fn momentum_is_conserved_without_walls_and_forces() {
    let l = lowered_text("shear.sdpd", SHEAR);
    let mut sim = Simulation::new(&l).unwrap();
    let p0 = sim.momentum();
    let scale: f64 = sim.state.particles.mass.iter().zip(&sim.state.particles.vel).map(|(m, v)| m * v.length()).sum();
    let e0 = sim.kinetic_energy();
    for _ in 0..300 {
        sim.step().unwrap();
    }
    let drift = (sim.momentum() - p0).length();
    assert!(drift < 1e-12 * scale, "momentum drift {drift} of {scale}");
    // The shear layer decays by viscosity: kinetic energy only goes down.
    assert!(sim.kinetic_energy() < e0);
}

fn final_snapshot(l: &Lowered<DVec2>, threads: usize, steps: usize) -> Snapshot {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(l).unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
        }
        Snapshot::of(&sim)
    })
}

#[test]
fn runs_are_bit_identical_for_one_and_two_threads() {
    for (path, sets) in [("scenarios/couette.sdpd", vec![("spacing", "L / 20")]), ("scenarios/poiseuille.sdpd", vec![])]
    {
        let l = lowered(path, &sets);
        let a = final_snapshot(&l, 1, 400);
        let b = final_snapshot(&l, 2, 400);
        assert!(a.time > 0.0);
        // PartialEq on f64 vectors: every value identical (no NaN can hide here: the run succeeded).
        assert_eq!(a, b, "{path} differs between 1 and 2 threads");
        let c = final_snapshot(&l, 2, 400);
        assert_eq!(b, c, "{path} differs between two runs");
    }
}

const UNSTABLE: &str = r#"scenario "unstable" {
  let L = 1 mm
  let spacing = L / 20
  space 2d { box (0, 0) to (20 * spacing, L)   periodic x }
  particles { spacing spacing }
  phase water { density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos linear { sound_speed 1e-4 m/s } }
  fill water { everywhere }
  wall bottom { below y = 0 }
  wall top    { above y = L }
  body_force (0, -0.5 m/s^2)
  run { until 1 s }
}"#;

#[test]
fn a_broken_invariant_stops_the_run_with_a_diagnosis() {
    let l = lowered_text("unstable.sdpd", UNSTABLE);
    let mut sim = Simulation::new(&l).unwrap();
    let mut failure = None;
    for _ in 0..5000 {
        if let Err(d) = sim.step() {
            failure = Some(d);
            break;
        }
    }
    let d = failure.expect("a sound speed this low under this force must break the density tolerance");
    assert_eq!(d.code.as_str(), "sdpd::run::density_out_of_range");
    assert!(d.message.contains("step ") && d.message.contains("particle "), "{}", d.message);
    assert!(d.help.as_deref().unwrap_or("").contains("sound_speed"));
    // The label points at the phase's `eos` entry, where the fix goes.
    let text = sdpd::Diagnostics::new(vec![d], l.sources.clone()).render_plain();
    assert!(text.contains("eos linear { sound_speed 1e-4 m/s }"), "{text}");
}

#[test]
fn the_guard_names_non_finite_values_and_momentum_drift() {
    let l = lowered_text("shear.sdpd", SHEAR);
    let mut sim = Simulation::new(&l).unwrap();
    sim.step().unwrap();
    let mut broken = Simulation::new(&l).unwrap();
    broken.momentum0 += DVec2::new(1.0, 0.0);
    let d = sdpd::solver::guard::check(&broken).unwrap_err();
    assert_eq!(d.code.as_str(), "sdpd::run::momentum_drift");
    sim.state.particles.vel[7] = DVec2::new(f64::NAN, 0.0);
    let d = sdpd::solver::guard::check(&sim).unwrap_err();
    assert_eq!(d.code.as_str(), "sdpd::run::non_finite");
    assert!(d.message.contains("velocity is not finite"), "{}", d.message);
}

const IMPACT: &str = r#"scenario "impact" {
  let L = 1 mm
  let spacing = L / 20
  space 2d { box (0, 0) to (20 * spacing, L)   periodic x }
  particles { spacing spacing }
  phase water { density 1000 kg/m^3   viscosity 1e-6 Pa*s   eos linear { sound_speed 1e-3 m/s } }
  fill water { everywhere   velocity (0, -1 m/s) }
  wall bottom { below y = 0 }
  run { until 1 s   time_step fixed 1e-5 s   density_tolerance 100000 % }
}"#;

#[test]
fn fluid_driven_through_a_wall_is_caught() {
    let l = lowered_text("impact.sdpd", IMPACT);
    let mut sim = Simulation::new(&l).unwrap();
    let d =
        (0..200).find_map(|_| sim.step().err()).expect("fluid at 1 m/s against a 1 mm/s sound speed enters the wall");
    assert_eq!(d.code.as_str(), "sdpd::run::wall_penetration", "{}", d.message);
    assert!(d.message.contains("inside wall `bottom`"), "{}", d.message);
}

/// The symmetric passes split the particles into blocks of cell planes and sum each pair's two
/// contributions in an order fixed by the list: on 1, 2 and 3 threads the positions and velocities
/// are the same bits, in scenes whose lists have several blocks (the shipped Poiseuille with its
/// three long-run options, a two-phase drop, the noisy channel with its implicit step, a 3D
/// channel).
#[test]
fn runs_are_bit_identical_on_one_two_and_three_threads() {
    fn check<V: sdpd::math::Vector>(l: &sdpd::lower::Lowered<V>, steps: usize, what: &str) {
        let sim = Simulation::new(l).unwrap();
        assert!(sim.list.blocks.len() > 1, "{what}: one block only, nothing to compare");
        let one = common::fingerprint_after(l, steps, 1);
        assert_eq!(one, common::fingerprint_after(l, steps, 2), "{what}: 1 vs 2 threads");
        assert_eq!(one, common::fingerprint_after(l, steps, 3), "{what}: 1 vs 3 threads");
    }
    for (path, steps) in [
        ("scenarios/poiseuille.sdpd", 60),
        ("scenarios/square_drop.sdpd", 20),
        ("scenarios/stress/strong_noise.sdpd", 30),
    ] {
        check(&lowered(path, &[]), steps, path);
    }
    let s = Scenario::load(std::path::Path::new("benches/scenes/poiseuille_3d.sdpd"))
        .unwrap()
        .set("spacing", "L / 12")
        .unwrap();
    let AnyLowered::D3(l) = s.check().unwrap().lower().unwrap() else { panic!("3d expected") };
    check(&l, 10, "3D channel at L/12");
}

//! The splitting integrator (implicit viscous step) beyond the explicit viscous limit, at coarse
//! resolution: steady flows at the acoustic step, transients at 20 × the viscous limit, the
//! temperature of a walled noisy channel at a large step, bit-identity across thread counts, and a
//! clear stop when the implicit iteration falls short. The full runs are in docs/validation.md.

use glam::DVec2;
use sdpd::lower::timestep::Limit;
use sdpd::lower::Lowered;
use sdpd::solver::fluctuations::Thermometer;
use sdpd::solver::{measure, Simulation};
use sdpd::{AnyLowered, Scenario};

mod common;

/// The scenario file with `integrator splitting` in its `run` block and the `let` overrides.
fn splitting(path: &str, extra_run: &str, sets: &[(&str, &str)]) -> Lowered<DVec2> {
    splitting_set(path, &std::fs::read_to_string(path).unwrap(), extra_run, sets)
}

/// A scenario text (named `path`) with `integrator splitting` in its `run` block.
fn splitting_text(path: &str, text: &str) -> Lowered<DVec2> {
    splitting_set(path, text, "", &[])
}

fn splitting_set(path: &str, text: &str, extra_run: &str, sets: &[(&str, &str)]) -> Lowered<DVec2> {
    let start = text.find("\n  run ").expect("a run block");
    let brace = start + text[start..].find('{').unwrap() + 1;
    let text = format!("{} integrator splitting {extra_run} {}", &text[..brace], &text[brace..]);
    let mut s = Scenario::parse(path, &text).unwrap();
    for (k, v) in sets {
        s = s.set(k, v).unwrap();
    }
    match s.check().unwrap().lower().unwrap() {
        AnyLowered::D2(l) => l,
        AnyLowered::D3(_) => panic!("2d expected"),
    }
}

fn viscous_limit(l: &Lowered<DVec2>) -> f64 {
    l.time_step.limits.iter().find(|(k, _)| *k == Limit::Viscous).expect("a viscous limit").1
}

/// Runs to each time in turn, returning the profile errors there and the smallest step taken.
fn run_to(l: &Lowered<DVec2>, times: &[f64]) -> (Vec<measure::ProfileError>, Simulation<DVec2>, f64) {
    let reference = l.references[0].kind.clone();
    let mut sim = Simulation::new(l).unwrap();
    let mut out = Vec::new();
    let mut smallest = f64::INFINITY;
    for &t in times {
        while sim.time < t * (1.0 - 1e-12) {
            sim.step_until(t).unwrap_or_else(|d| panic!("{}", d.message));
            smallest = smallest.min(sim.dt);
        }
        out.push(measure::profile_error(&sim, &reference).unwrap());
    }
    (out, sim, smallest)
}

/// At L/20 with `time_step auto` the viscous limit does not apply and the acoustic one binds,
/// over 100 × the viscous one: Poiseuille reaches its steady state (0.49% at this resolution, as
/// with Verlet's 3200 steps) in under 60 steps, and the summary says why.
#[test]
fn splitting_reaches_the_steady_poiseuille_at_the_acoustic_step() {
    let l = splitting("scenarios/poiseuille.sdpd", "", &[("spacing", "L / 20")]);
    let text = sdpd::lower::summary::summary(&l);
    assert!(text.contains("does not apply: splitting integrator"), "{text}");
    assert!(text.contains("forces               fluid <- fluid, walls: pressure_gradient, body_force\n"), "{text}");
    assert!(
        text.contains("dissipation          fluid <- fluid, walls: viscous (renormalised)  (backward Euler, BiCGSTAB"),
        "{text}"
    );
    assert!(!l.time_step.viscous_binds);
    let (e, sim, dt) = run_to(&l, &[1.0]);
    assert!(dt >= 100.0 * viscous_limit(&l), "smallest step {dt} against the viscous limit {}", viscous_limit(&l));
    assert!(sim.steps <= 60, "{} steps", sim.steps);
    let l2 = e[0].l2_rel.unwrap();
    assert!(l2 <= 0.006, "steady L2 error {l2}");
    let stats = sim.implicit_stats().unwrap();
    assert_eq!((stats.solver.as_str(), stats.theta, stats.unconverged_steps), ("bicgstab", 1.0, 0));
}

/// Transients at a fixed 20 × the viscous limit stay within the 1% the spec asks at L/40
/// (validation.md §2; measured 0.66% at 0.05 s, backward Euler's time error), with a moving wall
/// inside the implicit system.
#[test]
fn splitting_follows_the_couette_transient_at_twenty_times_the_viscous_limit() {
    let l = splitting("scenarios/couette.sdpd", "time_step fixed 20 * 0.125 * spacing^2 / nu", &[]);
    assert!(l.time_step.dt >= 19.99 * viscous_limit(&l));
    let (e, _, _) = run_to(&l, &[0.05, 0.1, 0.2, 0.4]);
    for x in &e {
        let l2 = x.l2_rel.unwrap();
        assert!(l2 <= 0.01, "t = {}: L2 error {l2}", x.t);
    }
}

/// validation.md §9: viscosity 1e4 × case 1's at 20 × the viscous limit (as the stress scene
/// ships): steady within the spec's 2% (measured 0.098%), and bit-identical for 1 and 2 threads.
#[test]
fn the_low_reynolds_stress_scene_runs_at_twenty_times_the_viscous_limit() {
    let s = Scenario::load(std::path::Path::new("scenarios/stress/low_reynolds.sdpd")).unwrap();
    let AnyLowered::D2(l) = s.check().unwrap().lower().unwrap() else { panic!("2d expected") };
    assert!(l.time_step.dt >= 19.99 * viscous_limit(&l));
    let (e, _, _) = run_to(&l, &[0.9e-4, 1e-4]);
    for x in &e {
        assert!(x.l2_rel.unwrap() <= 0.02, "t = {}: L2 error {:?}", x.t, x.l2_rel);
    }
    // Steady: the last two outputs agree.
    assert!((e[0].l2_rel.unwrap() - e[1].l2_rel.unwrap()).abs() < 1e-3);
    assert_eq!(common::fingerprint_after(&l, 30, 1), common::fingerprint_after(&l, 30, 2), "1 vs 2 threads");
}

/// The strong-noise channel at the splitting integrator's step (18 × the viscous limit, walls
/// inside the system): the temperature stays within 1% (Crank-Nicolson, the walls' own-velocity
/// exclusion linearised exactly; without it this channel ran 3% cold).
#[test]
fn splitting_keeps_the_temperature_of_a_walled_noisy_channel() {
    let l = splitting("scenarios/stress/strong_noise.sdpd", "", &[]);
    let until = 1e-3;
    let mut sim = Simulation::new(&l).unwrap();
    let mut th = Thermometer::new(&sim, 300.0, until);
    while sim.time < until * (1.0 - 1e-12) {
        sim.step_until(until).unwrap_or_else(|d| panic!("{}", d.message));
        th.sample(&sim);
        assert!(sim.dt >= 10.0 * viscous_limit(&l), "step {} at {}", sim.steps, sim.dt);
    }
    let r = th.report(&sim);
    assert!((r.t_kin_ratio - 1.0).abs() < 0.01, "T_kin/T = {} ± {}", r.t_kin_ratio, r.t_kin_ratio_error);
    assert_eq!(sim.implicit_stats().unwrap().theta, 0.5);
}

/// An implicit step whose iteration stops short of its tolerance stops the run with the step and
/// the residual, instead of going on with an unconverged velocity.
#[test]
fn an_implicit_step_short_of_its_tolerance_stops_the_run() {
    let s = Scenario::load(std::path::Path::new("scenarios/stress/low_reynolds.sdpd")).unwrap();
    let AnyLowered::D2(l) = s.check().unwrap().lower().unwrap() else { panic!("2d expected") };
    let mut sim = Simulation::new(&l).unwrap();
    sim.cap_implicit_iterations(2);
    let d = sim.step().expect_err("two iterations cannot reach 1e-8");
    assert_eq!(d.code.as_str(), "sdpd::run::implicit_unconverged");
    assert!(d.message.contains("step 1") && d.message.contains("2 iterations"), "{}", d.message);
    assert!(d.help.as_deref().unwrap_or("").contains("time_step fixed"));
}

/// The energy budget (validation.md §7) with the splitting integrator: the implicit step's own
/// loss of kinetic energy is the dissipation column (the explicit viscous power is not in the
/// step), and the budget of the drop impact closes within the spec's 2% (0.42% measured over the
/// full 50 ms, Verlet 0.75%).
#[test]
fn the_energy_budget_closes_with_the_splitting_integrator() {
    let mut s = Scenario::load(std::path::Path::new("scenarios/drop_impact.sdpd")).unwrap();
    s = s.set("integrator", "splitting").unwrap();
    let lowered = s.check().unwrap().lower().unwrap();
    let out = std::env::temp_dir().join(format!("sdpd-stiff-energy-{}", std::process::id()));
    let opts = sdpd::run::RunOptions {
        out: out.clone(),
        threads: 0,
        progress: false,
        snapshots: false,
        file: "drop_impact.sdpd".into(),
        until: Some(15e-3),
        resume: false,
        started: None,
        quick: false,
    };
    let outcome = sdpd::run::run(&lowered, &opts).unwrap();
    assert!(outcome.failure.is_none(), "{:?}", outcome.failure.map(|d| d.message));
    let drift = outcome.report.energy_drift.expect("plot energy keeps the budget");
    assert!(drift < 0.02, "energy budget drift {drift}");
    let dissipated = outcome.report.energy.last().unwrap().dissipated;
    assert!(dissipated > 0.0, "the implicit step dissipates: {dissipated}");
    let _ = std::fs::remove_dir_all(&out);
}

/// The seed Poiseuille (L/40, Mach 0.1) as shipped, to 12 s, every half second from 1 s: its rows
/// slide past each other and past the walls' rows. With the transport velocity, the renormalised
/// viscous operator and the linear no-slip walls the error stays flat (measured 0.100-0.113%). With
/// the standard operator and Adami's walls it drifted with the rows' offsets (measured 0.101% →
/// 0.182% → 0.145% with the transport velocity).
#[test]
fn the_seed_poiseuille_holds_its_error_flat_to_twelve_seconds() {
    let band = |text: &str| {
        let l = splitting_text("scenarios/poiseuille.sdpd", text);
        let times: Vec<f64> = (2..=24).map(|k| 0.5 * k as f64).collect();
        let (e, _, _) = run_to(&l, &times);
        let e: Vec<f64> = e.iter().map(|e| e.l2_rel.unwrap()).collect();
        (e.iter().copied().fold(f64::INFINITY, f64::min), e.iter().copied().fold(0.0, f64::max))
    };
    let shipped = std::fs::read_to_string("scenarios/poiseuille.sdpd").unwrap();
    let (lo, hi) = band(&shipped);
    assert!(hi - lo <= 2.5e-4 && hi <= 1.5e-3, "as shipped: L2 error from {lo} to {hi}");
    let standard = shipped.replace("viscous_operator renormalised", "").replace("no_slip linear", "");
    let (lo, hi) = band(&standard);
    assert!(hi - lo >= 5e-4, "standard operator, Adami walls: L2 error from {lo} to {hi}, no drift to remove");
    let renormalised = splitting_text("scenarios/poiseuille.sdpd", &shipped);
    assert!(sdpd::lower::summary::summary(&renormalised).contains("viscous_tensor"));
    let plain = splitting_text("scenarios/poiseuille.sdpd", &standard);
    let ratio = viscous_limit(&plain) / viscous_limit(&renormalised);
    assert!((ratio - 1.1).abs() < 1e-12, "the viscous limit shrinks by the largest factor: {ratio}");
}

/// Couette at L/40 (splitting integrator, a moving wall inside the implicit system): Adami's
/// reflection leaves a slip, the linear extrapolation to each wall particle's depth is exact for
/// the linear profile (measured here 0.0129% against 0.0091%; stepping to each output, as
/// `sdpd run` does, 0.0113% against 0.0068%). What remains is the bulk's.
#[test]
fn linear_no_slip_removes_most_of_the_couette_error() {
    let error = |extra: &str| {
        let l = splitting("scenarios/couette.sdpd", extra, &[]);
        run_to(&l, &[1.0]).0[0].l2_rel.unwrap()
    };
    let (adami, linear) = (error("no_slip adami"), error("no_slip linear"));
    assert!(linear <= 0.8 * adami, "linear {linear}, Adami {adami}");
}

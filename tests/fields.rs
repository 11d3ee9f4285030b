//! Fields of position and time in the language: where they may stand, what the checker says where
//! they may not, and that the lowering and the solver evaluate them where and when they should.

mod common;

use glam::DVec2;
use sdpd::lower::particles::Kind;
use sdpd::{AnyLowered, Code, Scenario};

/// A periodic water box of `n` x `n` particles, side 1 mm, with `extra` statements.
fn scene(n: u32, extra: &str) -> String {
    format!(
        r#"scenario "fields" {{
  let L = 1 mm
  let U = 1 mm/s
  space 2d {{ box (0, 0) to (L, L)   periodic x y }}
  particles {{ spacing L / {n} }}
  phase water {{ density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos linear {{ sound_speed 0.05 m/s }} }}
  {extra}
  run {{ until 1 ms }}
}}"#
    )
}

fn lowered(text: &str) -> sdpd::lower::Lowered<DVec2> {
    match Scenario::parse("fields.sdpd", text).unwrap().check().unwrap().lower().unwrap() {
        AnyLowered::D2(l) => l,
        AnyLowered::D3(_) => panic!("2d expected"),
    }
}

/// The codes and messages of a scene that must not check or lower.
fn refused(text: &str) -> Vec<(Code, String)> {
    let checked = Scenario::parse("fields.sdpd", text).unwrap().check();
    let d = match checked {
        Ok(c) => match c.lower() {
            Ok(_) => panic!("the scene lowered, but should have been refused"),
            Err(d) => d,
        },
        Err(d) => d,
    };
    d.items.iter().filter(|d| d.is_error()).map(|d| (d.code, d.message.clone())).collect()
}

#[test]
fn a_fill_velocity_field_is_evaluated_at_each_particle() {
    let l = lowered(&scene(10, "fill water { everywhere   velocity (U * sin(2 * pi * x / L), -U * y / L) }"));
    let p = &l.particles;
    let mut seen = 0;
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
        let (x, y) = (p.pos[i].x, p.pos[i].y);
        let want = DVec2::new(1e-3 * (2.0 * std::f64::consts::PI * x / 1e-3).sin(), -1e-3 * y / 1e-3);
        assert!((p.vel[i] - want).length() <= 1e-15, "particle at ({x}, {y}): {:?} against {want:?}", p.vel[i]);
        seen += 1;
    }
    assert_eq!(seen, 100);
}

#[test]
fn a_bound_field_serves_a_fill_but_not_a_density() {
    let ok = scene(10, "let swirl = (U * y / L, -U * x / L)\n  fill water { everywhere   velocity swirl }");
    let l = lowered(&ok);
    assert!(l.particles.vel.iter().any(|v| v.length() > 0.0));
    let bad = ok.replace("density 1000 kg/m^3", "density 1000 kg/m^3 * (1 + y / L)");
    let (code, msg) = refused(&bad).into_iter().next().unwrap();
    assert_eq!(code, Code::FieldNotAllowed);
    assert!(msg.contains("`y`"), "{msg}");
    let (code, msg) = refused(
        &scene(4, "fill water { everywhere }").replace("viscosity 1e-3 Pa*s", "viscosity 1e-3 Pa*s * exp(t / 1 s)"),
    )
    .into_iter()
    .next()
    .unwrap();
    assert_eq!(code, Code::FieldNotAllowed);
    assert!(msg.contains("`t`"), "{msg}");
}

#[test]
fn each_place_takes_only_the_variables_it_can_use() {
    // A wall moves as one body: its velocity may vary in time, not in space.
    let wall = scene(10, "fill water { below y = 0.8 mm }\n  wall lid { above y = 0.8 mm   velocity (U * y / L, 0) }")
        .replace("periodic x y", "periodic x");
    let (code, msg) = refused(&wall).into_iter().next().unwrap();
    assert_eq!(code, Code::FieldNotAllowed);
    assert!(msg.contains("`y`"), "{msg}");
    // A fill is placed at t = 0.
    let (code, _) =
        refused(&scene(4, "fill water { everywhere   velocity (U * t / 1 s, 0) }")).into_iter().next().unwrap();
    assert_eq!(code, Code::FieldNotAllowed);
    // A 2D space has no z.
    let (code, _) =
        refused(&scene(4, "fill water { everywhere   velocity (U * z / L, 0) }")).into_iter().next().unwrap();
    assert_eq!(code, Code::AxisNotInSpace);
    // A transcendental function of a length says what it found.
    let (code, msg) =
        refused(&scene(4, "fill water { everywhere   velocity (U * sin(x), 0) }")).into_iter().next().unwrap();
    assert_eq!(code, Code::DimensionMismatch);
    assert!(msg.contains("plain number") && msg.contains('m'), "{msg}");
}

#[test]
fn a_field_without_a_value_somewhere_is_refused_where_it_is_evaluated() {
    let errs = refused(&scene(10, "fill water { everywhere   velocity (U * sqrt(x / L - 0.5), 0) }"));
    let (code, msg) = errs.into_iter().next().unwrap();
    assert_eq!(code, Code::BadArithmetic);
    assert!(msg.contains("not a finite number"), "{msg}");
}

/// A uniform box under `g0 cos(ω t)`: every particle's velocity is `g0 sin(ω t) / ω` (no shear, no
/// pressure gradient). The field's own limit gives a hundred steps a period, and the force taken at
/// each evaluation's time makes Verlet's velocity the trapezoidal rule's, `(ω dt)²/12` ≈ 3e-4 off;
/// taken at the start of each step it would be `ω dt / 2` ≈ 3% off.
#[test]
fn a_body_force_of_time_is_taken_at_each_step() {
    let text = scene(10, "fill water { everywhere }\n  body_force (2e-3 m/s^2 * cos(2 * pi * t / 1 ms), 0)");
    let l = lowered(&text);
    let mut sim = sdpd::solver::Simulation::new(&l).unwrap();
    let t_end = 0.3e-3;
    while sim.time < t_end {
        sim.step_until(t_end).unwrap();
    }
    let omega = 2.0 * std::f64::consts::PI / 1e-3;
    let want = 2e-3 * (omega * t_end).sin() / omega;
    let p = &sim.state.particles;
    for i in 0..p.len() {
        let err = (p.vel[i].x - want).abs() / want;
        assert!(err < 1e-3, "u = {} against {want} ({err:e})", p.vel[i].x);
        assert!(p.vel[i].y.abs() < 1e-6 * want, "v = {}", p.vel[i].y);
    }
}

/// Kolmogorov flow: a body force `g0 sin(k y)` in a periodic box drives `u = g0 / (ν k²) sin(k y)`
/// at steady state; the position-dependent force is evaluated per particle.
#[test]
fn a_body_force_of_position_drives_kolmogorov_flow() {
    let nu: f64 = 1e-6;
    let k = 2.0 * std::f64::consts::PI / 1e-3;
    let text = scene(
        20,
        "fill water { everywhere }\n  body_force (1e-3 m/s^2 * sin(2 * pi * y / L), 0)\n  output { every 20 ms   report }\n  reference exact { velocity (1e-3 m/s^2 * L^2 / (4 * pi^2 * 1e-6 m^2/s) * sin(2 * pi * y / L), 0) }",
    )
    .replace("until 1 ms", "until 0.12 s");
    let l = lowered(&text);
    let mut sim = sdpd::solver::Simulation::new(&l).unwrap();
    // Five viscous times 1/(ν k²).
    let t_end = 5.0 / (nu * k * k);
    while sim.time < t_end {
        sim.step_until(t_end).unwrap();
    }
    let sdpd::physics::reference::ReferenceKind::Exact { velocity, .. } = &l.references[0].kind else {
        panic!("exact reference expected")
    };
    let e = sdpd::solver::measure::field_error(&sim, velocity, None);
    // e^-5 of the start-up transient is left: 0.7%, plus the discretisation.
    assert!(e.l2_rel.unwrap() < 0.012, "L2 {:?}", e.l2_rel);
    assert!(e.l2_rel.unwrap() > 0.0);
    // The kinetic energy against the exact field's at the same particles.
    let ratio = sdpd::solver::measure::energy_ratio(&sim, velocity).unwrap();
    assert!((ratio - 1.0).abs() < 0.025, "KE ratio {ratio}");
}

/// The cavity's lid written as a translating wall: the checker warns (`wall_uncovers`, its file
/// under `tests/invalid/`), and the run that goes ahead stops at the corner the lid left, with the
/// lid, not the sound speed, named as the cause.
#[test]
fn the_guard_names_a_wall_that_slid_away() {
    let l = common::lowered_2d("tests/invalid/wall_uncovers.sdpd", &[]);
    let mut sim = sdpd::solver::Simulation::new(&l).unwrap();
    let err = loop {
        if let Err(d) = sim.step() {
            break d;
        }
        assert!(sim.time < 0.1, "the run did not stop");
    };
    assert_eq!(err.code, Code::DensityOutOfRange);
    let help = err.help.unwrap_or_default();
    assert!(help.contains("wall `lid`") && help.contains("surface_velocity"), "{help}");
}

/// Ghia's tables exist for Re 100, 400 and 1000, and the window-averaged deviation needs them.
#[test]
fn the_ghia_reference_takes_its_tables_and_its_measure_needs_it() {
    let cavity = |reference: &str, expect: &str| {
        format!(
            r#"scenario "cavity" {{
  let L = 1 mm
  let U = 0.1 m/s
  space 2d {{ box (0, 0) to (L, L) }}
  particles {{ spacing L / 20 }}
  phase water {{ density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos linear {{ sound_speed 10 * U }} }}
  fill water {{ everywhere }}
  wall left   {{ below x = 0 }}
  wall right  {{ above x = L }}
  wall bottom {{ below y = 0 }}
  wall lid    {{ above y = L   surface_velocity (U, 0) }}
  run {{ until 10 * L / U }}
  output {{ every L / U   report }}
  {reference}
  expect {{ {expect} }}
}}"#
        )
    };
    let ok = cavity("reference ghia { reynolds 100   lid_speed U   size L }", "mean_max_error < 2 % from 5 * L / U");
    assert!(Scenario::parse("c.sdpd", &ok).unwrap().check().is_ok());
    let (code, msg) = refused(&cavity("reference ghia { reynolds 3200   lid_speed U   size L }", "completes"))
        .into_iter()
        .next()
        .unwrap();
    assert_eq!(code, Code::UnknownChoice);
    assert!(msg.contains("Re 100, 400 and 1000"), "{msg}");
    let (code, _) = refused(&cavity("", "mean_max_error < 2 % from 5 * L / U")).into_iter().next().unwrap();
    assert_eq!(code, Code::ExpectUnavailable);
    let (code, _) = refused(&cavity("reference ghia { reynolds 100   lid_speed U   size L }", "mean_max_error < 2 %"))
        .into_iter()
        .next()
        .unwrap();
    assert_eq!(code, Code::BadWindow);
}

/// The cases kept beside the docs (the ones that do not hold yet) still check and lower, so that
/// the commands docs/validation.md gives for them keep working.
#[test]
fn the_documented_open_cases_lower() {
    for entry in std::fs::read_dir("docs/cases").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("sdpd") {
            continue;
        }
        let lowered = common::pipeline(&path, &sdpd::LowerOptions::default());
        assert!(lowered.is_ok(), "{}: {:?}", path.display(), lowered.err().map(|d| d.codes()));
    }
}

/// A periodic water box with the evolved pressure and the `extra` statements and run settings.
fn evolved(extra: &str, run: &str) -> String {
    format!(
        r#"scenario "evolved" {{
  let L = 1 mm
  space 2d {{ box (0, 0) to (L, L)   periodic x y }}
  particles {{ spacing L / 20 }}
  phase water {{ density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos linear {{ sound_speed 1 m/s }} }}
  {extra}
  run {{ until 1 ms   {run} }}
}}"#
    )
}

#[test]
fn an_initial_pressure_starts_the_evolved_pressure() {
    let l = lowered(&evolved("fill water { everywhere   pressure 2.5 Pa * cos(2 * pi * x / L) }", "pressure edac"));
    assert!(l.schedule.has("pressure_evolution") && !l.schedule.has("equation_of_state"));
    let sim = sdpd::solver::Simulation::new(&l).unwrap();
    let s = &sim.state;
    let pb = l.phases[0].eos.background_pressure;
    assert!(pb > 0.0);
    let mut seen = 0;
    for i in (0..s.len()).filter(|&i| s.particles.kind[i] == Kind::Fluid) {
        let want = pb + 2.5 * (2.0 * std::f64::consts::PI * s.particles.pos[i].x / 1e-3).cos();
        assert!((s.p[i] - want).abs() <= 1e-12 * pb, "{} against {want}", s.p[i]);
        // The guard's density is the one the pressure stands for, not the summation's.
        let rho = sim.compression_density(i);
        assert!((rho - (1000.0 + (want - pb) / 1.0)).abs() < 1e-9, "{rho}");
        seen += 1;
    }
    assert_eq!(seen, 400);
}

#[test]
fn the_evolved_pressure_refuses_what_it_cannot_serve() {
    let fill = "fill water { everywhere }";
    for (text, what) in [
        (evolved(fill, "pressure edac   density continuity"), "a second evolved density"),
        (evolved(&format!("{fill}\n  thermal {{ temperature 300 K   seed 1 }}"), "pressure edac"), "thermal noise"),
        (evolved("fill water { everywhere   pressure 1 Pa }", "pressure equation_of_state"), "without `pressure edac`"),
    ] {
        let codes = refused(&text);
        assert!(codes.iter().any(|(c, _)| *c == Code::IncompatibleSettings), "{what}: {codes:?}");
    }
    // The thermal case names the evolved pressure.
    let thermal = refused(&evolved(&format!("{fill}\n  thermal {{ temperature 300 K   seed 1 }}"), "pressure edac"));
    assert!(
        thermal.iter().any(|(c, m)| *c == Code::IncompatibleSettings && m.contains("thermal noise")),
        "{thermal:?}"
    );
}

#[test]
fn the_taylor_green_vortex_stops_with_its_density_and_holds_with_the_evolved_pressure() {
    // Pressure off the summation density at c = 10 U: the strained lattice, not the flow, leaves
    // the tolerance, at any resolution (here L/25), and the guard says so.
    let l = common::lowered_2d("docs/cases/taylor_green.sdpd", &[("n", "25")]);
    let mut sim = sdpd::solver::Simulation::new(&l).unwrap();
    let err = loop {
        if let Err(d) = sim.step() {
            break d;
        }
        assert!(sim.time < 3e-3, "the run did not stop");
    };
    assert_eq!(err.code, Code::DensityOutOfRange);
    let help = err.help.unwrap_or_default();
    assert!(help.contains("arrangement") && help.contains("pressure edac"), "{help}");
    assert!(sim.time > 1e-3, "stopped at {}", sim.time);
    // The same vortex with the evolved pressure (the shipped scenario), past the time the other
    // stopped and through the largest excursion of its kinetic energy (1.2% high at 0.3 decay
    // times, as the strained rows give way; 0.8% at one decay time, docs/validation.md §11).
    let l = common::lowered_2d("scenarios/taylor_green.sdpd", &[]);
    let mut sim = sdpd::solver::Simulation::new(&l).unwrap();
    let (k, nu, u) = (2.0 * std::f64::consts::PI / 1e-3, 1e-6, 0.1);
    while sim.time < 2e-3 {
        sim.step().unwrap();
    }
    let s = &sim.state;
    let (mut e, mut exact) = (0.0, 0.0);
    for i in (0..s.len()).filter(|&i| s.particles.kind[i] == Kind::Fluid) {
        let (x, y) = (s.particles.pos[i].x, s.particles.pos[i].y);
        let d = u * (-2.0 * k * k * nu * sim.time).exp();
        let want = DVec2::new(d * (k * x).sin() * (k * y).cos(), -d * (k * x).cos() * (k * y).sin());
        e += s.particles.vel[i].length_squared();
        exact += want.length_squared();
    }
    assert!((e / exact - 1.0).abs() < 0.015, "kinetic energy ratio {}", e / exact);
}

#[test]
fn a_body_fitted_cylinder_lays_rings_and_takes_its_rim_speed() {
    let l = common::lowered_2d("scenarios/circular_couette.sdpd", &[("n", "10")]);
    let (r1, r2, w, dx) = (0.5e-3, 1e-3, 2.0, 0.5e-4);
    let p = &l.particles;
    let (mut inner, mut outer) = (0, 0);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Wall) {
        let r = p.pos[i].length();
        let (surface, depth) = if p.group[i] == 0 { (r1, r1 - r) } else { (r2, r - r2) };
        // On a ring half a spacing, one and a half, ... into the wall.
        let k = depth / dx - 0.5;
        assert!((k - k.round()).abs() < 1e-9 && k.round() >= 0.0, "wall particle at r = {r}: depth {depth}");
        // The turning cylinder's particles take the rim's speed, w R1, whatever their depth;
        // the fixed bore's none.
        let speed = p.vel[i].length();
        let want = if p.group[i] == 0 { w * surface } else { 0.0 };
        assert!((speed - want).abs() < 1e-12, "r = {r}: speed {speed} against {want}");
        if p.group[i] == 0 {
            inner += 1;
        } else {
            outer += 1;
        }
    }
    // Three rings each: round(2π r / dx) particles per ring.
    let ring = |r: f64| (std::f64::consts::TAU * r / dx).round() as usize;
    assert_eq!(inner, (0..3).map(|k| ring(r1 - (k as f64 + 0.5) * dx)).sum::<usize>());
    assert_eq!(outer, (0..3).map(|k| ring(r2 + (k as f64 + 0.5) * dx)).sum::<usize>());
    // A box has no circle to follow.
    let codes = refused(&scene(
        10,
        "fill water { everywhere }\n  wall post { box (0.4 mm, 0.4 mm) to (0.6 mm, 0.6 mm)   placement body_fitted }",
    ));
    assert!(codes.iter().any(|(c, m)| *c == Code::BadShape && m.contains("body_fitted")), "{codes:?}");
    // Rings beside lattice fluid need the evolved pressure: the lowering's rule turns it on, and
    // set against the rule it is refused.
    let post =
        "fill water { everywhere }\n  wall post { circle (0.5 mm, 0.5 mm) radius 0.2 mm   placement body_fitted }";
    let l = lowered(&evolved(post, ""));
    assert!(l.schedule.has("pressure_evolution"), "{:?}", l.schedule.choices);
    let codes = refused(&evolved(post, "pressure equation_of_state"));
    assert!(codes.iter().any(|(c, m)| *c == Code::IncompatibleSettings && m.contains("post")), "{codes:?}");
}

#[test]
fn the_cylinders_of_circular_couette_carry_the_exact_torque() {
    // 4π η B per unit depth, B = w R1² R2² / (R2² - R1²): the turning cylinder held back, the fixed
    // one dragged round. Measured at L/10 after two viscous times: 0.994 and 0.971 of it
    // (L/20 at six viscous times: 0.997 and 0.989, docs/validation.md §11).
    let l = common::lowered_2d("scenarios/circular_couette.sdpd", &[("n", "10")]);
    let mut sim = sdpd::solver::Simulation::new(&l).unwrap();
    while sim.time < 0.5 {
        sim.step_until(0.5).unwrap();
    }
    let (r1, r2, w, eta) = (0.5e-3, 1e-3, 2.0, 1e-3);
    let exact = 4.0 * std::f64::consts::PI * eta * w * r1 * r1 * r2 * r2 / (r2 * r2 - r1 * r1);
    let loads = sdpd::solver::measure::wall_loads(&sim);
    let (inner, outer) = (loads[0].1.unwrap(), loads[1].1.unwrap());
    assert!((inner / -exact - 1.0).abs() < 0.01, "inner cylinder: {inner:e} against {:e}", -exact);
    assert!((outer / exact - 1.0).abs() < 0.035, "outer cylinder: {outer:e} against {exact:e}");
}

#[test]
fn the_lowering_evolves_the_pressure_beside_a_turning_wall_only() {
    let turning = "fill water { everywhere }\n  wall post { circle (0.5 mm, 0.5 mm) radius 0.2 mm   surface_velocity (-2 rad/s * (y - 0.5 mm), 2 rad/s * (x - 0.5 mm)) }";
    let l = lowered(&evolved(turning, ""));
    let choice = l.schedule.choices.iter().find(|c| c.option == "pressure").expect("the choice is printed");
    assert!(choice.on && choice.explicit.is_none() && choice.why.contains("post"), "{choice:?}");
    // A surface sliding uniformly (a lid's): the cavity fails with the evolved pressure, and
    // keeps the equation of state.
    let sliding = "fill water { everywhere }\n  wall post { circle (0.5 mm, 0.5 mm) radius 0.2 mm   surface_velocity (1 mm/s, 0) }";
    let l = lowered(&evolved(sliding, ""));
    assert!(l.schedule.has("equation_of_state") && !l.schedule.choices.iter().any(|c| c.option == "pressure"));
    // Set against the rule: a warning that names the consequence.
    let checked =
        Scenario::parse("fields.sdpd", &evolved(turning, "pressure equation_of_state")).unwrap().check().unwrap();
    let (_, warnings) = checked.lower_with(&sdpd::LowerOptions::default()).unwrap();
    assert!(
        warnings.iter().any(|d| d.code == Code::OptionAgainstRule && d.message.contains("pressure")),
        "{warnings:?}"
    );
}

/// `rotation W about (xc, yc)` is the turning surface `(-W (y - yc), W (x - xc))`: the circular
/// Couette cell written either way lowers to the same particles with the same velocities; `about`
/// without `rotation`, or the other way round, is a missing setting.
#[test]
fn a_rotation_about_a_point_is_the_turning_surface_field() {
    let text = std::fs::read_to_string("scenarios/circular_couette.sdpd").unwrap();
    let field = "surface_velocity (-w * y, w * x)";
    assert!(text.contains(field));
    let lower =
        |t: &str| match Scenario::parse("c.sdpd", t).unwrap().set("n", "10").unwrap().check().unwrap().lower().unwrap()
        {
            AnyLowered::D2(l) => l,
            AnyLowered::D3(_) => unreachable!(),
        };
    let a = lower(&text);
    let b = lower(&text.replace(field, "rotation w   about (0, 0)"));
    assert_eq!(a.particles.pos, b.particles.pos);
    let max = a.particles.vel.iter().map(|v| v.length()).fold(0.0, f64::max);
    assert!(max > 0.0);
    for (u, v) in a.particles.vel.iter().zip(&b.particles.vel) {
        assert!((*u - *v).length() <= 1e-12 * max, "{u:?} vs {v:?}");
    }
    // Off-centre, and in rpm: 60 rpm about (1 mm, 0) turns at 2π rad/s around that point.
    let c = lower(&text.replace(field, "rotation 60 rpm   about (1 mm, 0)"));
    let rim = (0..c.particles.len()).find(|&i| c.particles.kind[i] == Kind::Wall && c.particles.group[i] == 0).unwrap();
    let (p, v) = (c.particles.pos[rim], c.particles.vel[rim]);
    let w = 2.0 * std::f64::consts::PI;
    // Each wall particle takes the surface's velocity at its nearest surface point.
    let s = p * (0.5e-3 / p.length());
    assert!((v - DVec2::new(-w * s.y, w * (s.x - 1e-3))).length() < 1e-9, "{v:?}");
    for bad in ["rotation w", "about (0, 0)"] {
        let d = match Scenario::parse("c.sdpd", &text.replace(field, bad)).unwrap().check() {
            Err(d) => d,
            Ok(_) => panic!("{bad} was accepted"),
        };
        assert!(d.items.iter().any(|d| d.code == Code::MissingSetting), "{bad}");
    }
}

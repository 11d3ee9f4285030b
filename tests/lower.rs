//! Every scenario under `scenarios/` checks and lowers; its `sdpd lower` text is pinned by a
//! snapshot, so any change in lowering shows up as a reviewed diff.

mod common;

use sdpd::lower::schedule::ForceTerm;
use sdpd::{AnyLowered, LowerOptions};
use std::path::Path;

fn lower(path: &str) -> AnyLowered {
    match common::pipeline(Path::new(path), &LowerOptions::default()) {
        Ok((l, _)) => l,
        Err(d) => panic!("{path} does not lower:\n{}", d.render_plain()),
    }
}

#[test]
fn scenarios_lower_to_their_snapshots() {
    insta::glob!("../scenarios", "**/*.sdpd", |path| {
        let rel = common::relative(path);
        let (l, _) =
            common::pipeline(&rel, &LowerOptions::default()).unwrap_or_else(|d| panic!("{}", d.render_plain()));
        insta::assert_snapshot!(l.summary());
    });
}

fn terms(l: &AnyLowered) -> (&sdpd::lower::schedule::Schedule, usize) {
    match l {
        AnyLowered::D2(l) => (&l.schedule, 2),
        AnyLowered::D3(l) => (&l.schedule, 3),
    }
}

#[test]
fn single_phase_poiseuille_schedules_no_surface_tension_and_no_noise() {
    let l = lower("scenarios/poiseuille.sdpd");
    let (s, _) = terms(&l);
    assert!(!s.has_term(ForceTerm::SurfaceTension));
    assert!(!s.has_term(ForceTerm::ThermalNoise));
    assert!(!s.has("colour_gradient"));
    assert!(s.has("wall_extrapolation"));
    assert!(s.has_term(ForceTerm::BodyForce));
    let text = l.summary();
    assert!(!text.contains("move with their velocity"));
    // Neither the pass nor its fields.
    let fields = text.lines().find(|l| l.starts_with("fields ")).unwrap();
    assert!(!fields.contains("colour_gradient") && !fields.contains("interface_stress"), "{fields}");
}

#[test]
fn square_drop_schedules_colour_gradient_and_surface_tension() {
    let l = lower("scenarios/square_drop.sdpd");
    let (s, _) = terms(&l);
    assert!(s.has("colour_gradient"));
    assert!(s.has_term(ForceTerm::SurfaceTension));
    assert!(!s.has("wall_extrapolation"), "no walls, no wall stage");
    assert!(!s.has_term(ForceTerm::BodyForce), "no force, no term");
    let text = l.summary();
    let fields = text.lines().find(|l| l.starts_with("fields ")).unwrap();
    assert!(fields.contains("colour_gradient") && fields.contains("interface_stress"), "{fields}");
}

#[test]
fn the_printed_schedule_is_the_executed_order() {
    // Kick and drift first (walls move inside the drift), the evaluation passes, the kick last.
    let l = lower("scenarios/couette.sdpd");
    let (s, _) = terms(&l);
    let names: Vec<&str> = s.stages.iter().map(|st| st.name()).collect();
    assert_eq!(
        names,
        [
            "kick_drift",
            "neighbour_search",
            "density_summation",
            "equation_of_state",
            "wall_extrapolation",
            "forces",
            "transport_velocity",
            "kick"
        ]
    );
    let text = l.summary();
    let printed: Vec<&str> = text
        .lines()
        .skip_while(|l| *l != "schedule")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.split_whitespace().nth(1).unwrap())
        .collect();
    assert_eq!(printed, names);
}

/// The stages and terms the solver records as it runs one step, against the schedule's list.
fn executed_matches_schedule<V: sdpd::math::Vector>(l: &sdpd::lower::Lowered<V>, path: &str) {
    let mut sim = sdpd::solver::Simulation::new(l).unwrap_or_else(|d| panic!("{path}: {}", d.message));
    sim.step().unwrap_or_else(|d| panic!("{path}: {}", d.message));
    let sorted = |mut v: Vec<&'static str>| {
        v.sort_unstable();
        v
    };
    let expected: Vec<(&str, Vec<&str>)> = l
        .schedule
        .stages
        .iter()
        .map(|s| {
            let (name, terms) = s.expected_trace();
            (name, sorted(terms))
        })
        .collect();
    let ran: Vec<(&str, Vec<&str>)> = sim.trace().iter().map(|(n, t)| (*n, sorted(t.clone()))).collect();
    assert_eq!(ran, expected, "{path}: what the solver ran is not what the schedule holds");
}

#[test]
fn every_shipped_scenario_runs_exactly_its_schedule() {
    insta::glob!("../scenarios", "**/*.sdpd", |path| {
        let rel = common::relative(path);
        let name = rel.display().to_string();
        match common::pipeline(&rel, &LowerOptions::default()) {
            Ok((AnyLowered::D2(l), _)) => executed_matches_schedule(&l, &name),
            Ok((AnyLowered::D3(l), _)) => executed_matches_schedule(&l, &name),
            Err(d) => panic!("{}", d.render_plain()),
        }
    });
}

#[test]
fn thermal_box_schedules_noise_in_2d_and_3d() {
    for (path, dim) in [("scenarios/thermal_box.sdpd", 2), ("scenarios/thermal_box_3d.sdpd", 3)] {
        let l = lower(path);
        let (s, d) = terms(&l);
        assert_eq!(d, dim);
        assert!(s.has_term(ForceTerm::ThermalNoise));
        assert!(!s.has_term(ForceTerm::SurfaceTension));
    }
}

#[test]
fn couette_moves_its_top_wall() {
    let l = lower("scenarios/couette.sdpd");
    let (s, _) = terms(&l);
    assert!(l.summary().contains("walls top move with their velocity"));
    assert!(!s.has_term(ForceTerm::BodyForce));
}

#[test]
fn poiseuille_lattice_matches_the_spec() {
    let AnyLowered::D2(l) = lower("scenarios/poiseuille.sdpd") else { panic!("2d") };
    let dx = l.spacing;
    let p = &l.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == sdpd::lower::particles::Kind::Fluid).collect();
    // 20 × 40 fluid, 3 quintic layers (support 3h, h = dx) on each of 2 walls of 20 columns.
    assert_eq!(fluid.len(), 800);
    assert_eq!(p.len() - fluid.len(), 2 * 3 * 20);
    // Wall surface half a spacing outside the last fluid row.
    let ymin = fluid.iter().map(|&i| p.pos[i].y).fold(f64::INFINITY, f64::min);
    let ymax = fluid.iter().map(|&i| p.pos[i].y).fold(f64::NEG_INFINITY, f64::max);
    assert!((ymin - 0.5 * dx).abs() < 1e-12 * dx);
    assert!((1e-3 - ymax - 0.5 * dx).abs() < 1e-9 * dx);
    // Masses rho0 dx^2 per unit depth; ids persistent and unique.
    for &i in &fluid {
        assert!((p.mass[i] - 1000.0 * dx * dx).abs() < 1e-12 * p.mass[i]);
    }
    let mut ids = p.id.clone();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), p.len());
    // The viscous limit binds, about 300 times below the acoustic one (physics.md), and 1.1 times
    // lower again under the renormalised viscous operator, whose pair factors reach 1.1.
    let ts = &l.time_step;
    assert_eq!(ts.binding.name(), "viscous");
    let acoustic = ts.limits.iter().find(|(k, _)| k.name() == "acoustic").unwrap().1;
    assert!((acoustic / ts.stable - 291.0 * 1.1).abs() < 5.0, "{}", acoustic / ts.stable);
}

#[test]
fn later_fills_override_earlier_ones_and_walls_carve() {
    let AnyLowered::D2(l) = lower("scenarios/throat.sdpd") else { panic!("2d") };
    let p = &l.particles;
    let oil = l.phases.iter().position(|ph| ph.name == "oil").unwrap() as u16;
    let fluid = sdpd::lower::particles::Kind::Fluid;
    // The oil circle (radius 0.25 mm at (0.6, 0.5) mm) took its particles from the water fill.
    let n_oil = (0..p.len()).filter(|&i| p.kind[i] == fluid && p.group[i] == oil).count();
    let area = std::f64::consts::PI * 0.25e-3f64.powi(2) / l.spacing.powi(2);
    assert!((n_oil as f64 - area).abs() < 0.05 * area, "{n_oil} vs {area}");
    // No fluid inside the throat's polygons.
    let throat = l.walls.iter().position(|w| w.name == "throat").unwrap();
    assert!(l.walls[throat].count > 0);
    for i in 0..p.len() {
        if p.kind[i] == fluid {
            let (x, y) = (p.pos[i].x, p.pos[i].y);
            let inside = x > 1.5e-3 && x < 1.8e-3 && !(0.3e-3..=0.7e-3).contains(&y);
            assert!(!inside, "fluid particle inside the throat at ({x}, {y})");
        }
    }
}

#[test]
fn lowering_is_deterministic() {
    let a = lower("scenarios/oil_circle_couette.sdpd").summary();
    let b = lower("scenarios/oil_circle_couette.sdpd").summary();
    assert_eq!(a, b);
}

//! Open boundaries: the buffers the lowering lays beyond inlets and outlets, the transfers that
//! let particles enter and leave (new ids in a fixed order, mass counted exactly), the same run on
//! any thread count, and what the checker refuses.

mod common;

use sdpd::lower::particles::Kind;
use sdpd::solver::Simulation;
use sdpd::{Code, Scenario};
use std::path::Path;

/// The shipped open channel at L/10, its mean speed raised so that particles cross the faces
/// within a few hundred steps.
fn fast_channel() -> sdpd::lower::Lowered<glam::DVec2> {
    common::lowered_2d("scenarios/open_channel.sdpd", &[("spacing", "L / 10"), ("U", "0.5 mm/s")])
}

#[test]
fn buffers_lie_beyond_the_faces_as_deep_as_the_support() {
    let l = common::lowered_2d("scenarios/open_channel.sdpd", &[("spacing", "L / 10")]);
    let dx = l.spacing;
    let support = l.kernel.support();
    assert_eq!(l.openings.len(), 2);
    for (b, o) in l.openings.iter().enumerate() {
        assert!((o.depth - support).abs() < 1e-12 * support, "depth {} vs support {support}", o.depth);
        let mine: Vec<usize> = (0..l.particles.len())
            .filter(|&i| l.particles.kind[i] == Kind::Open && l.particles.group[i] as usize == b)
            .collect();
        // Three rows of the ten lanes across the channel, none inside the box.
        assert_eq!(mine.len(), 3 * 10, "{}", o.name);
        assert_eq!(o.count, mine.len());
        for &i in &mine {
            let at = l.particles.pos[i];
            let inside = o.inside(glam::DVec3::new(at.x, at.y, 0.0));
            assert!(inside < 0.0 && inside > -o.depth, "{}: {inside}", o.name);
        }
        // The section spans the channel, wall to wall.
        assert!((o.section_min.y).abs() < 1e-12 && (o.section_max.y - 10.0 * dx).abs() < 1e-12, "{o:?}");
    }
    // The inlet's buffer moves at its parabolic profile: mean U across its lanes.
    let feed = &l.openings[0];
    let lanes: Vec<f64> = (0..l.particles.len())
        .filter(|&i| l.particles.kind[i] == Kind::Open && l.particles.group[i] == 0)
        .map(|i| l.particles.vel[i].x)
        .collect();
    let mean = lanes.iter().sum::<f64>() / lanes.len() as f64;
    assert!((mean / 1e-4 - 1.0).abs() < 0.01, "mean inlet speed {mean}");
    assert!(!feed.outlet && l.openings[1].outlet);
    // The walls run on past the faces under the buffers, with their own layers beyond.
    let wall_x = (0..l.particles.len()).filter(|&i| l.particles.kind[i] == Kind::Wall).map(|i| l.particles.pos[i].x);
    let lowest = wall_x.fold(f64::INFINITY, f64::min);
    assert!(lowest < -support - 0.5 * dx, "walls reach {lowest}");
}

#[test]
fn particles_enter_and_leave_with_new_ids_and_the_mass_is_counted_exactly() {
    let l = fast_channel();
    let n0 = l.particles.len();
    let mut sim = Simulation::new(&l).unwrap();
    let mass0 = sim.fluid_mass();
    let mut counts = std::collections::BTreeSet::new();
    while sim.fluxes()[1].mass_out == 0.0 || sim.steps < 600 {
        sim.step().unwrap();
        counts.insert(sim.state.len());
        assert!(sim.steps < 20_000, "nothing left through the outlet by t = {}", sim.time);
    }
    let (feed, drain) = (sim.fluxes()[0], sim.fluxes()[1]);
    assert!(feed.mass_in > 0.0 && drain.mass_out > 0.0, "{feed:?} {drain:?}");
    // Every particle that entered has a new id beyond the lowered set's, each id once.
    let mut ids = sim.state.particles.id.clone();
    assert!(ids.iter().any(|&i| i as usize >= n0), "no particle was created");
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), sim.state.len(), "an id is held twice");
    assert!(counts.len() > 1, "the particle count never changed");
    // The fluid inside is what was there, plus what came in, less what went out.
    let balance = sim.fluid_mass() - (mass0 + sim.net_inflow());
    assert!(balance.abs() < 1e-12 * mass0, "mass balance off by {balance:e} of {mass0:e}");
    // Particles cross one way: the inlet gives nothing back, the outlet takes nothing in.
    assert_eq!(feed.mass_out, 0.0);
    assert_eq!(drain.mass_in, 0.0);
}

#[test]
fn an_open_run_is_the_same_on_one_two_and_three_threads() {
    let l = fast_channel();
    let one = common::fingerprint_after(&l, 400, 1);
    assert!(one.iter().any(|(id, _)| *id as usize >= l.particles.len()), "no transfer in the window");
    assert_eq!(one, common::fingerprint_after(&l, 400, 2), "1 vs 2 threads");
    assert_eq!(one, common::fingerprint_after(&l, 400, 3), "1 vs 3 threads");
}

/// The checker's refusals, each with its code.
#[test]
fn misplaced_or_overspecified_openings_are_refused() {
    let base = |extra: &str| {
        format!(
            r#"scenario "open" {{
  let L = 1 mm
  space 2d {{ box (0, 0) to (10 * L, L) }}
  particles {{ spacing L / 10 }}
  phase water {{ density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos linear {{ sound_speed 0.05 m/s }} }}
  fill water {{ everywhere }}
  wall bottom {{ below y = 0 }}
  wall top {{ above y = L }}
  {extra}
  run {{ until 1 s }}
}}"#
        )
    };
    let codes = |text: &str| -> Vec<Code> {
        match Scenario::parse("open.sdpd", text).and_then(|s| s.check()) {
            Ok(_) => Vec::new(),
            Err(d) => d.items.iter().map(|d| d.code).collect(),
        }
    };
    // On a periodic axis, and beyond no face.
    let periodic = base("inlet a { below y = 0  phase water  pressure 1 Pa }")
        .replace("box (0, 0) to (10 * L, L) }", "box (0, 0) to (10 * L, L)  periodic y }");
    assert!(codes(&periodic).contains(&Code::OpenBoundary), "{:?}", codes(&periodic));
    assert!(codes(&base("outlet a { above x = 3 * L }")).contains(&Code::OpenBoundary));
    assert!(codes(&base("outlet a { box (0, 0) to (L, L) }")).contains(&Code::OpenBoundary));
    // Two on one face.
    let two = base("inlet a { below x = 0  phase water  pressure 1 Pa }  outlet b { below x = 0 }");
    assert!(codes(&two).contains(&Code::OpenBoundary));
    // An inlet needs its phase, and one of velocity and pressure.
    assert!(codes(&base("inlet a { below x = 0  pressure 1 Pa }")).contains(&Code::MissingSetting));
    assert!(codes(&base("inlet a { below x = 0  phase water }")).contains(&Code::MissingSetting));
    let both = base("inlet a { below x = 0  phase water  velocity (1 mm/s, 0)  pressure 1 Pa }");
    assert!(codes(&both).contains(&Code::IncompatibleSettings));
    // A profile word needs its size, of the right dimension.
    assert!(codes(&base("inlet a { below x = 0  phase water  velocity parabolic }")).contains(&Code::MissingSetting));
    let wrong = base("inlet a { below x = 0  phase water  velocity parabolic  flow_rate 1 m/s }");
    assert!(codes(&wrong).contains(&Code::DimensionMismatch), "{:?}", codes(&wrong));
    let field_rate = base("inlet a { below x = 0  phase water  velocity (1 mm/s, 0)  mean_speed 1 mm/s }");
    assert!(codes(&field_rate).contains(&Code::IncompatibleSettings));
    // Valid: a flow rate per unit depth in 2D, and a field of position and time.
    assert!(codes(&base("inlet a { below x = 0  phase water  velocity parabolic  flow_rate 1e-7 m^2/s }")).is_empty());
    assert!(
        codes(&base("inlet a { below x = 0  phase water  velocity (1 mm/s * (1 - exp(-t / 1 ms)), 0) }")).is_empty()
    );
    // A non-reflecting outlet adjusts a prescribed pressure.
    assert!(codes(&base("outlet a { above x = 10 * L  non_reflecting on }")).contains(&Code::MissingSetting));
    assert!(codes(&base("outlet a { above x = 10 * L  pressure 0 Pa  non_reflecting on }")).is_empty());
    // Open boundaries with thermal noise are refused.
    let noisy = base("inlet a { below x = 0  phase water  pressure 1 Pa }  thermal { temperature 300 K  seed 1 }");
    assert!(codes(&noisy).contains(&Code::IncompatibleSettings));
}

#[test]
fn a_velocity_inlet_that_would_compress_the_fluid_is_warned() {
    // Ten times the flow speed as the sound speed: the channel's own pressure drop, 8 η u ℓ / w²,
    // is then about half of ρ0 c², and the impulsive start compresses the fluid by a tenth.
    let s = Scenario::load(Path::new("scenarios/open_channel.sdpd")).unwrap().set("spacing", "L / 10").unwrap();
    let text = std::fs::read_to_string("scenarios/open_channel.sdpd")
        .unwrap()
        .replace("sound_speed 0.05 m/s", "sound_speed 1.5 mm/s");
    let slow = Scenario::parse("slow.sdpd", &text).unwrap().check().unwrap();
    assert!(slow.warnings.iter().any(|d| d.code == Code::LowSoundSpeed && d.message.contains("pressure drop")));
    assert!(slow.warnings.iter().any(|d| d.code == Code::LowSoundSpeed && d.message.contains("u / c = 10.0%")));
    // A ramp takes the impulsive start's warning away (the pressure drop's stays).
    let ramped = text.replace("mean_speed U }", "mean_speed U   ramp 0.2 s }");
    let ramped = Scenario::parse("ramped.sdpd", &ramped).unwrap().check().unwrap();
    assert!(!ramped.warnings.iter().any(|d| d.message.contains("u / c")));
    assert!(ramped.warnings.iter().any(|d| d.message.contains("pressure drop")));
    assert!(!s.check().unwrap().warnings.iter().any(|d| d.code == Code::LowSoundSpeed));
}

/// The pressure pulse of docs/cases/pressure_pulse.sdpd at L/10: the half that reaches the right
/// outlet comes back inverted at nearly its full size from a fixed pressure, and with
/// `non_reflecting on` at a few percent of it.
#[test]
fn a_non_reflecting_outlet_lets_a_pressure_pulse_through() {
    let text = std::fs::read_to_string("docs/cases/pressure_pulse.sdpd").unwrap();
    let dir = std::env::temp_dir().join(format!("sdpd-open-pulse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let reflected = |non_reflecting: bool| -> (f64, f64) {
        let name = if non_reflecting { "nr" } else { "fixed" };
        let file = dir.join(format!("{name}.sdpd"));
        let line = "outlet right { above x = len   pressure 0 Pa }";
        assert!(text.contains(line));
        let body = if non_reflecting {
            text.replace(line, "outlet right { above x = len   pressure 0 Pa   non_reflecting on }")
        } else {
            text.clone()
        };
        std::fs::write(&file, body).unwrap();
        let out = dir.join(name);
        let (code, _, err) = common::sdpd(&[
            "run",
            file.to_str().unwrap(),
            "--set",
            "spacing=L/10",
            "--until",
            "0.019",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert_eq!(code, 0, "{err}");
        // The report counts the buffers apart from the walls, and the mass through each face.
        let report = std::fs::read_to_string(out.join("report.json")).unwrap();
        let buffers: usize = report
            .split("\"buffer\": ")
            .nth(1)
            .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next()?.parse().ok())
            .unwrap_or(0);
        assert!(buffers > 0 && report.contains("\"open_boundaries\""), "{report}");
        // The probe at 3/4 of the length: the incident half at 2.5 mm / c, its reflection from
        // the right end at 7.5 mm / c (c = 0.5 m/s).
        let csv = std::fs::read_to_string(out.join("probe1_p.csv")).unwrap();
        let series: Vec<(f64, f64)> = csv
            .lines()
            .skip(1)
            .filter_map(|l| {
                let mut f = l.split(',');
                Some((f.next()?.parse().ok()?, f.next()?.parse().ok()?))
            })
            .collect();
        let base = series[0].1;
        let window = |a: f64, b: f64| series.iter().filter(move |(t, _)| *t > a && *t < b).map(move |(_, p)| p - base);
        let incident = window(0.002, 0.008).fold(0.0, f64::max);
        let back = window(0.012, 0.018).fold(0.0, |m: f64, p| if p.abs() > m.abs() { p } else { m });
        (incident, back)
    };
    let (incident, fixed) = reflected(false);
    let (_, through) = reflected(true);
    assert!(incident > 0.5, "the incident half reaches the probe: {incident}");
    assert!(fixed < -0.5 * incident, "a fixed pressure reflects the pulse inverted: {fixed} of {incident}");
    assert!(through.abs() < 0.1 * fixed.abs(), "non-reflecting: {through} against {fixed}");
    let _ = std::fs::remove_dir_all(&dir);
}

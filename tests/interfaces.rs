//! Surface tension and free surfaces at coarse resolution (seconds in `cargo test`): the Laplace
//! pressure jump of a drop in 2D and 3D, the drop keeping its shape and mass, and a flat interface
//! feeling no net force.

use glam::{DVec2, DVec3};
use sdpd::lower::Lowered;
use sdpd::math::Vector;
use sdpd::solver::{measure, Simulation};
use sdpd::{AnyLowered, Scenario};

mod common;

fn lowered_any(name: &str, text: &str) -> AnyLowered {
    Scenario::parse(name, text).unwrap().check().unwrap().lower().unwrap()
}

fn lowered_2d(name: &str, text: &str) -> Lowered<DVec2> {
    let AnyLowered::D2(l) = lowered_any(name, text) else { panic!("{name}: 2d expected") };
    l
}

fn lowered_3d(name: &str, text: &str) -> Lowered<DVec3> {
    let AnyLowered::D3(l) = lowered_any(name, text) else { panic!("{name}: 3d expected") };
    l
}

fn run<V: Vector>(l: &Lowered<V>, until: f64) -> Simulation<V> {
    let mut sim = Simulation::new(l).unwrap();
    while sim.time < until * (1.0 - 1e-12) {
        sim.step_until(until).unwrap_or_else(|d| panic!("{}", d.message));
    }
    sim
}

/// A circular oil drop of radius 8 spacings in water, at rest from the start.
const DROP_2D: &str = r#"scenario "drop" {
  let dx = 10 um
  let W = 32 * dx
  let R = 8 * dx
  space 2d { box (0, 0) to (W, W)   periodic x y }
  particles { spacing dx   kernel quintic }
  phase water { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 400 Pa } }
  phase oil   { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 400 Pa } }
  fill water { everywhere }
  fill oil   { circle (0.5 * W, 0.5 * W) radius R }
  surface_tension oil water 0.01 N/m
  run { until 0.6 ms }
  reference laplace { radius R   surface_tension 0.01 N/m }
}"#;

#[test]
fn a_2d_drop_holds_the_laplace_pressure_jump() {
    let l = lowered_2d("drop.sdpd", DROP_2D);
    let sim: Simulation<DVec2> = run(&l, 0.6e-3);
    let shape = measure::drop_shape(&sim, &l.surface_tension, Some(80e-6)).unwrap();
    eprintln!("2d: {shape:?}");
    // At R = 8 spacings (the spec's 3% holds from 15 spacings, measured in the note).
    assert!((shape.laplace_ratio - 1.0).abs() < 0.05, "Δp/(α/R) = {}", shape.laplace_ratio);
    assert!(shape.radius_spread < 0.03, "radius spread {}", shape.radius_spread);
    assert!(shape.deformation < 0.02, "the drop stays round: D = {}", shape.deformation);
    assert!(shape.spurious_speed < 0.05, "spurious u η/α = {}", shape.spurious_speed);
}

/// Without surface tension the same drop feels no pressure jump: the jump above is the term's.
#[test]
fn without_surface_tension_there_is_no_jump() {
    let text = DROP_2D.replace("surface_tension oil water 0.01 N/m", "surface_tension oil water 0 N/m");
    let l = lowered_2d("drop.sdpd", &text);
    assert!(!l.schedule.has("colour_gradient"));
    let sim: Simulation<DVec2> = run(&l, 0.1e-3);
    let shape = measure::drop_shape(&sim, &[(1, Some(0), 0.01)], Some(80e-6)).unwrap();
    assert!(shape.laplace_ratio.abs() < 0.01, "Δp/(α/R) = {}", shape.laplace_ratio);
}

const DROP_3D: &str = r#"scenario "drop3d" {
  let dx = 10 um
  let W = 20 * dx
  let R = 5 * dx
  space 3d { box (0, 0, 0) to (W, W, W)   periodic x y z }
  particles { spacing dx   kernel wendland_c2   smoothing 1.3 }
  phase water { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 1000 Pa } }
  phase oil   { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 1000 Pa } }
  fill water { everywhere }
  fill oil   { sphere (0.5 * W, 0.5 * W, 0.5 * W) radius R }
  surface_tension oil water 0.01 N/m
  run { until 0.3 ms }
}"#;

#[test]
fn a_3d_drop_holds_twice_the_2d_jump() {
    let l = lowered_3d("drop3d.sdpd", DROP_3D);
    let sim: Simulation<DVec3> = run(&l, 0.3e-3);
    let shape = measure::drop_shape(&sim, &l.surface_tension, Some(50e-6)).unwrap();
    eprintln!("3d: {shape:?}");
    // 2α/R; R = 5 spacings is coarse: within 10%.
    assert!((shape.laplace_ratio - 1.0).abs() < 0.10, "Δp/(2α/R) = {}", shape.laplace_ratio);
}

/// validation.md §3 with surface tension on the flat interface: a flat interface feels no net
/// force, so the two-layer Couette error at L/20 is what it is without it. (α is chosen so that the
/// interface stress α|∇C| ≈ α/dx is 1% of the scene's background pressure c²ρ0: a weakly
/// compressible interface layer takes up its stress by compressing, 1% here.)
#[test]
fn a_flat_interface_with_surface_tension_keeps_the_two_layer_answer() {
    let base = std::fs::read_to_string("scenarios/two_layer_couette.sdpd").unwrap();
    let base = base.replace("let spacing = L / 40", "let spacing = L / 20");
    let tension = base.replace("  run    {", "  surface_tension lower upper 3e-11 N/m\n  run    {");
    let mut errors = Vec::new();
    for text in [&base, &tension] {
        let l = lowered_2d("two_layer.sdpd", text);
        let sim: Simulation<DVec2> = run(&l, 0.5);
        errors.push(measure::profile_error(&sim, &l.references[0].kind).unwrap().l2_rel.unwrap());
        if text.contains("surface_tension") {
            assert!(l.schedule.has("colour_gradient"));
            // No particle changed phase (phases are fixed) and the layers stayed apart: every upper
            // particle is still above every lower one but for one row of mixing at most.
            let s = &sim.state;
            let fluid = |g: u16| {
                (0..s.len()).filter(move |&i| {
                    s.particles.kind[i] == sdpd::lower::particles::Kind::Fluid && s.particles.group[i] == g
                })
            };
            let top_lower = fluid(0).map(|i| s.particles.pos[i].y).fold(f64::MIN, f64::max);
            let bottom_upper = fluid(1).map(|i| s.particles.pos[i].y).fold(f64::MAX, f64::min);
            assert!(top_lower < bottom_upper + 1e-12, "{top_lower} vs {bottom_upper}");
        }
    }
    eprintln!("two-layer Couette L/20 at t = 0.5 s: without {:.4}%, with {:.4}%", 100.0 * errors[0], 100.0 * errors[1]);
    assert!(errors[0] < 0.02 && errors[1] < 0.02, "{errors:?}");
    assert!((errors[1] - errors[0]).abs() < 0.1 * errors[0] + 1e-4, "{errors:?}");
}

/// A circular drop of radius 8 spacings in empty space (the one-phase drop, continuity density,
/// free-surface tension in force form), at the smoothing the checker asks for on a free surface.
const FREE_DROP: &str = r#"scenario "free_drop" {
  let dx = 10 um
  let W = 32 * dx
  let R = 8 * dx
  space 2d { box (0, 0) to (W, W) }
  particles { spacing dx   kernel quintic   smoothing 1.2 }
  phase water { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 0 Pa } }
  fill water { circle (0.5 * W, 0.5 * W) radius R }
  surface_tension water empty 0.01 N/m
  run { until 1 ms   density continuity }
}"#;

#[test]
fn a_free_drop_holds_its_pressure_and_shape() {
    let l = lowered_2d("free_drop.sdpd", FREE_DROP);
    assert!(l.schedule.has("curvature") && !l.schedule.has("density_summation"));
    let n0 = l.particles.len();
    let sim: Simulation<DVec2> = run(&l, 1e-3);
    let shape = measure::drop_shape(&sim, &l.surface_tension, Some(80e-6)).unwrap();
    eprintln!("free: {shape:?}");
    // At 8 spacings and h = 1.2 dx (measured 0.35%; 3.2% at h = dx; docs/validation.md §4).
    assert!((shape.laplace_ratio - 1.0).abs() < 0.02, "Δp/(α/R) = {}", shape.laplace_ratio);
    assert!(shape.radius_spread < 0.03, "radius spread {}", shape.radius_spread);
    assert!(shape.spurious_speed < 0.02, "spurious u η/α = {}", shape.spurious_speed);
    // No particle left the drop: all within 1.5 R of the centroid.
    let c = DVec2::new(shape.centroid[0], shape.centroid[1]);
    assert_eq!(sim.state.len(), n0);
    assert!(sim.state.particles.pos.iter().all(|p| (*p - c).length() < 1.5 * 80e-6));
}

#[test]
fn a_drop_impact_keeps_mass_walls_and_its_energy_budget() {
    let mut s = Scenario::load(std::path::Path::new("scenarios/drop_impact.sdpd")).unwrap();
    s = s.set("spacing", "50 um").unwrap();
    let AnyLowered::D2(l) = s.check().unwrap().lower().unwrap() else { panic!("2d") };
    let mut sim = Simulation::new(&l).unwrap();
    sim.track_energy();
    let e0 = sim.energy_point().unwrap();
    let mass0: f64 = sim.state.particles.mass.iter().sum();
    let mut worst: f64 = 0.0;
    let mut last = e0.clone();
    for k in 1..=30 {
        let t = k as f64 * 1e-3;
        while sim.time < t * (1.0 - 1e-12) {
            // Wall penetration, density or NaN would stop the run here.
            sim.step_until(t).unwrap_or_else(|d| panic!("{}", d.message));
        }
        last = sim.energy_point().unwrap();
        worst = worst.max((last.total - e0.total).abs());
    }
    assert_eq!(sim.state.particles.mass.iter().sum::<f64>(), mass0);
    let released = (e0.kinetic + e0.potential) - (last.kinetic + last.potential);
    eprintln!("impact: released {released:e} J/m, budget drift {:.3}%", 100.0 * worst / released);
    assert!(released > 0.0 && last.dissipated > 0.0);
    assert!(worst < 0.02 * released, "budget drift {} of {released}", worst);
}

/// The time between the first and third zero crossings of `M_xx - M_yy` (one period of mode 2).
fn oscillation_period(alpha: &str, until: f64) -> f64 {
    let mut s = Scenario::load(std::path::Path::new("scenarios/capillary_oscillation.sdpd")).unwrap();
    s = s.set("spacing", "W / 80").unwrap().set("alpha", alpha).unwrap();
    let AnyLowered::D2(l) = s.check().unwrap().lower().unwrap() else { panic!("2d") };
    let mut sim = Simulation::new(&l).unwrap();
    let (mut crossings, mut prev) = (Vec::new(), None::<(f64, f64)>);
    while sim.time < until && crossings.len() < 3 {
        for _ in 0..5 {
            sim.step().unwrap_or_else(|d| panic!("{}", d.message));
        }
        let m = measure::drop_shape(&sim, &l.surface_tension, None).unwrap().moment_difference;
        if let Some((t0, m0)) = prev {
            if m0 * m < 0.0 {
                crossings.push(t0 - m0 * (sim.time - t0) / (m - m0));
            }
        }
        prev = Some((sim.time, m));
    }
    assert_eq!(crossings.len(), 3, "the drop oscillates: crossings {crossings:?}");
    crossings[2] - crossings[0]
}

/// Capillary oscillation of an elliptical drop (mode 2) at 10 spacings per radius: the period is
/// the inviscid Rayleigh one within 15% (measured +12% here, -0.8% at 15 spacings: docs/validation.md),
/// and it scales as α^(-1/2): four times the surface tension halves it, within 5%.
#[test]
fn a_capillary_oscillation_follows_rayleigh_and_its_scaling() {
    let t1 = oscillation_period("0.05 N/m", 2e-3);
    let t4 = oscillation_period("0.2 N/m", 1e-3);
    let (rho, r) = (1000.0f64, 150e-6f64);
    let rayleigh = 2.0 * std::f64::consts::PI / (6.0 * 0.05 / (2.0 * rho * r.powi(3))).sqrt();
    eprintln!("oscillation: T(α) = {t1:e} s, T(4α) = {t4:e} s, Rayleigh {rayleigh:e} s");
    assert!((t1 / rayleigh - 1.0).abs() < 0.15, "{t1} vs {rayleigh}");
    assert!((t1 / t4 / 2.0 - 1.0).abs() < 0.05, "ratio {}", t1 / t4);
}

/// Interfaces and free surfaces are as reproducible as the rest: bit-identical positions and
/// velocities with one and two threads, for a two-phase drop (colour gradient, stress) and a free
/// drop (continuity, curvature).
#[test]
fn interface_runs_are_bit_identical_for_one_and_two_threads() {
    for (name, text) in [("drop.sdpd", DROP_2D), ("free_drop.sdpd", FREE_DROP)] {
        let l = lowered_2d(name, text);
        let state = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut sim = Simulation::new(&l).unwrap();
                sim.track_energy();
                for _ in 0..300 {
                    sim.step().unwrap();
                }
                (common::fingerprint(&sim), sim.energy_point().unwrap().total.to_bits())
            })
        };
        assert_eq!(state(1), state(2), "{name}");
    }
}

/// Three phases: two drops of different phases in water, each with its own coefficient, each
/// holding its own Laplace jump (the partner lists of N phases).
const TWO_DROPS: &str = r#"scenario "two_drops" {
  let dx = 10 um
  let W = 48 * dx
  let R = 8 * dx
  space 2d { box (0, 0) to (W, W / 2)   periodic x y }
  particles { spacing dx   kernel quintic }
  phase water { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 2000 Pa } }
  phase oil   { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 2000 Pa } }
  phase resin { density 1000 kg/m^3   viscosity 0.04 Pa*s   eos linear { sound_speed 10 m/s   background_pressure 2000 Pa } }
  fill water { everywhere }
  fill oil   { circle (0.25 * W, 0.25 * W) radius R }
  fill resin { circle (0.75 * W, 0.25 * W) radius R }
  surface_tension oil water 0.01 N/m
  surface_tension resin water 0.02 N/m
  run { until 0.6 ms }
}"#;

#[test]
fn each_of_two_drops_holds_its_own_laplace_jump() {
    let l = lowered_2d("two_drops.sdpd", TWO_DROPS);
    let sim: Simulation<DVec2> = run(&l, 0.6e-3);
    let (water, oil, resin) = (0usize, 1usize, 2usize);
    // The measure centres on the drop phase; the other drop is far outside its ring.
    let a = measure::drop_shape(&sim, &[(oil, Some(water), 0.01)], Some(80e-6)).unwrap();
    let b = measure::drop_shape(&sim, &[(resin, Some(water), 0.02)], Some(80e-6)).unwrap();
    eprintln!("two drops: oil {:.4}, resin {:.4}", a.laplace_ratio, b.laplace_ratio);
    assert!((a.laplace_ratio - 1.0).abs() < 0.05, "oil {}", a.laplace_ratio);
    assert!((b.laplace_ratio - 1.0).abs() < 0.05, "resin {}", b.laplace_ratio);
    // Twice the coefficient, twice the jump.
    assert!((b.pressure_jump / a.pressure_jump / 2.0 - 1.0).abs() < 0.05);
}

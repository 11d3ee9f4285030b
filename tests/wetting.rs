//! Wetting: a drop on a wall with a contact angle takes that angle (Young's law through the walls'
//! tensions and their mirror of the interface stress), a wall without one stays neutral, and the
//! runs are the same on any thread count.

mod common;

use glam::DVec2;
use sdpd::lower::Lowered;
use sdpd::solver::{measure, Simulation};

/// The shipped sessile drop at its quick resolution (a half disc of radius 10 spacings).
fn drop(sets: &[(&str, &str)]) -> Lowered<DVec2> {
    let mut all = vec![("spacing", "20 um")];
    all.extend_from_slice(sets);
    common::lowered_2d("scenarios/sessile_drop.sdpd", &all)
}

fn cap_after(l: &Lowered<DVec2>, until: f64) -> measure::Sessile {
    let mut sim = Simulation::new(l).unwrap();
    while sim.time < until * (1.0 - 1e-12) {
        sim.step_until(until).unwrap_or_else(|d| panic!("{}", d.message));
    }
    let shape = measure::drop_shape(&sim, &l.surface_tension, None).unwrap();
    assert_eq!(shape.components, 1, "the drop broke up");
    shape.sessile.expect("the drop sits on the floor")
}

/// From the half disc (90 degrees) a drop on a 60-degree wall spreads and one on a 120-degree wall
/// beads up, each to within 3 degrees of its angle in 8 ms (measured 58.6 and 121.0 at 10 ms
/// on the way; the full run and the other angles are in docs/validation.md §13).
#[test]
fn a_drop_spreads_or_beads_to_the_walls_contact_angle() {
    for (theta, lo, hi) in [(60.0, 57.0, 63.0), (120.0, 117.0, 123.0)] {
        let c = cap_after(&drop(&[("theta", &format!("{theta} deg"))]), 8e-3);
        assert!((c.target_deg - theta).abs() < 1e-9, "{c:?}");
        assert!(c.contact_angle_deg > lo && c.contact_angle_deg < hi, "theta {theta}: {c:?}");
    }
}

/// At 90 degrees the wall's tensions are equal and only its mirror of the interface stress acts:
/// the half disc keeps its angle and its shape.
#[test]
fn a_ninety_degree_wall_keeps_the_half_disc() {
    let c = cap_after(&drop(&[("theta", "90 deg")]), 4e-3);
    assert!((c.contact_angle_deg - 90.0).abs() < 2.0, "{c:?}");
    assert!((c.height / c.exact_height - 1.0).abs() < 0.02 && (c.base / c.exact_base - 1.0).abs() < 0.02, "{c:?}");
}

/// The wetting pass is a gather per particle: one and two threads give the same bits.
#[test]
fn wetting_runs_are_bit_identical_for_one_and_two_threads() {
    let l = drop(&[("theta", "60 deg")]);
    assert_eq!(common::fingerprint_after(&l, 200, 1), common::fingerprint_after(&l, 200, 2));
}

/// A flat cap wider than half the periodic floor is measured whole: its frame is under its
/// centroid, so that no part of it wraps to the other side (from the wall point under its
/// closest particle, an end of its base, the fit jumped between 31 and 41 degrees). The cap cut
/// from the lattice at 30 degrees, 833 um wide on a floor of 1280 um.
#[test]
fn a_cap_wider_than_half_the_period_is_measured_whole() {
    let c = cap_after(&drop(&[("theta", "30 deg"), ("theta0", "30 deg")]), 0.0);
    assert!(2.0 * c.exact_base > 0.5 * 1280e-6, "{c:?}");
    assert!((c.contact_angle_deg - 30.0).abs() < 3.0, "{c:?}");
    assert!((c.base / c.exact_base - 1.0).abs() < 0.03 && (c.height / c.exact_height - 1.0).abs() < 0.05, "{c:?}");
}

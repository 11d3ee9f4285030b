//! The T-junction droplet generator: two phases under surface tension through inlets, an outlet
//! and wetting walls. The oil's thread holds to the side channel's walls next to its inlet (the
//! buffers carry the interface and wall stresses the fluid next to them sees), and the run is
//! the same on any thread count.

mod common;

use glam::DVec2;
use sdpd::lower::particles::Kind;
use sdpd::lower::Lowered;
use sdpd::solver::Simulation;

fn junction() -> Lowered<DVec2> {
    common::lowered_2d("scenarios/t_junction.sdpd", &[])
}

/// The junction five times more viscous at a fifth of the sound speed: the same capillary stresses
/// by five times fewer steps a millisecond.
fn viscous_junction() -> Lowered<DVec2> {
    common::lowered_2d("scenarios/t_junction.sdpd", &[("eta", "3.5e-3 Pa*s"), ("c", "5 m/s")])
}

/// The side channel is full of oil, which the walls do not favour (30 degrees through the water):
/// along a wall under one phase the wall's tension is uniform and pulls nowhere. Where the
/// buffer of the oil's inlet carried none of it, the stress ended at the inlet's face, and the
/// line force there stirred the column until, at 5.4 ms, the oil at the inlet's corner fell 8%
/// below its density and the run stopped (at the viscous junction; 5.9 ms before the ramp was
/// shortened to 1 ms). Along the side channel's upper half, every spacing-high band of oil must
/// keep its edge within 0.8 spacings of both walls at 6 ms (a quiet column's stand half a spacing
/// off).
#[test]
fn the_oil_column_keeps_to_the_side_channel_walls_beside_its_inlet() {
    let l = viscous_junction();
    let (w, dx) = (100e-6, l.spacing);
    let mut sim = Simulation::new(&l).unwrap();
    while sim.time < 6e-3 {
        sim.step_until(6e-3).unwrap_or_else(|d| panic!("{}", d.message));
    }
    let p = &sim.state.particles;
    let bands = (1.5 * w / dx).round() as usize..(3.0 * w / dx).round() as usize;
    for b in bands {
        let (y0, y1) = (b as f64 * dx, (b + 1) as f64 * dx);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..p.len() {
            let (x, y) = (p.pos[i].x, p.pos[i].y);
            if p.kind[i] == Kind::Fluid && p.eos_phase[i] == 1 && y > y0 && y < y1 {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        let (up, down) = ((lo - 2.0 * w) / dx, (3.0 * w - hi) / dx);
        let at = (y0 + y1) / 2.0 * 1e6;
        assert!(up < 0.8, "at y = {at:.0} um the oil's edge stands {up:.2} spacings off the upstream wall");
        assert!(down < 0.8, "at y = {at:.0} um the oil's edge stands {down:.2} spacings off the downstream wall");
    }
}

/// Transfers, the interface across the buffers and the wetting pass: one and two threads give
/// the same bits.
#[test]
fn a_junction_run_is_bit_identical_for_one_and_two_threads() {
    let l = junction();
    assert_eq!(common::fingerprint_after(&l, 8000, 1), common::fingerprint_after(&l, 8000, 2));
}

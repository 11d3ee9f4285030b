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

/// A droplet's front leaves the colour field as it crosses the outlet's face: the outlet's buffer
/// reads as the phase of the first fluid row beside it. With the buffer read as its own water,
/// the front's meniscus stood in the buffer, whose pressure (the water's) does not balance its
/// tension: the outflow stopped under the droplet and every run failed at the outlet within
/// 0.4 ms of a droplet that filled the section reaching it. Here oil fills the channel's last
/// width up to the face, beside the outlet's buffer of water: the oil beside the face sees no
/// interface, the oil beside the water upstream does.
#[test]
fn oil_filling_the_outlet_face_sees_no_interface_with_the_outlets_water() {
    let mut l = junction();
    let (len, w, h) = (1e-3, 100e-6, l.kernel.h);
    let p = &mut l.particles;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid && p.pos[i].x > len - w {
            p.group[i] = 1;
            p.eos_phase[i] = 1;
        }
    }
    let mut sim = Simulation::new(&l).unwrap();
    sim.step().unwrap_or_else(|d| panic!("{}", d.message));
    let (p, colour) = (&sim.state.particles, &sim.state.colour);
    let support = l.kernel.support();
    let (mut at_face, mut upstream) = (0, 0);
    for (i, c) in colour.iter().enumerate() {
        let x = p.pos[i].x;
        if p.kind[i] != Kind::Fluid || p.eos_phase[i] != 1 {
            continue;
        }
        let g = c.length() * h;
        if x > len - support {
            at_face += 1;
            assert!(g < 1e-9, "oil at x = {:.1} um beside the outlet sees an interface: |∇c| h = {g:.3}", x * 1e6);
        } else if x < len - w + l.spacing && p.pos[i].y < w {
            upstream += 1;
            assert!(g > 0.1, "oil at x = {:.1} um beside the water sees no interface: |∇c| h = {g:.3}", x * 1e6);
        }
    }
    assert!(at_face > 0 && upstream > 0, "{at_face} particles beside the face, {upstream} beside the water");
}

/// With surface tension an outlet's buffer carries outflow only: backflow at its face would copy
/// a meniscus' pull into the buffer (docs/validation.md §14: three of four flow-rate ratios
/// stopped at the outlet after two or three droplets before). Without tension the buffer copies
/// the fluid's velocity both ways, as the open channels were measured with.
#[test]
fn with_surface_tension_an_outlet_buffer_carries_no_backflow() {
    let backflow_in_the_buffer = |mut l: Lowered<DVec2>| {
        for i in 0..l.particles.len() {
            if l.particles.kind[i] == Kind::Fluid {
                l.particles.vel[i] = DVec2::new(-0.02, 0.0);
            }
        }
        let outlet = l.openings.iter().position(|o| o.outlet).expect("an outlet");
        let mut sim = Simulation::new(&l).unwrap();
        sim.step().unwrap();
        let p = &sim.state.particles;
        (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Open && p.group[i] as usize == outlet)
            .map(|i| p.vel[i].x)
            .fold(f64::INFINITY, f64::min)
    };
    let junction = backflow_in_the_buffer(junction());
    assert!(junction >= 0.0, "the junction's outlet buffer flows back at {junction} m/s");
    let channel = backflow_in_the_buffer(common::lowered_2d("scenarios/open_channel.sdpd", &[]));
    assert!(channel < -0.01, "the open channel's outlet buffer does not follow its fluid: {channel} m/s");
}

//! Writes `scenarios/geometry/pipe.stl`, the round pipe of `scenarios/pipe_stl.sdpd`: a closed
//! cylinder along x (radius 1, from x = -1 to x = 2, 96 facets round, in file units), checked
//! closed and outward before it is written, and times the inside test and signed distance on a
//! finer one of 10^5 triangles.
//!
//! `cargo run --release --example pipe_stl`

use glam::DVec3;
use sdpd::geometry::{mesh, stl, Mesh};
use std::f64::consts::TAU;
use std::time::Instant;

/// A closed cylinder about the x axis: `n` facets round, `m` along, end caps as fans.
fn cylinder(n: usize, m: usize, radius: f64, x0: f64, x1: f64) -> Vec<[DVec3; 3]> {
    let ring = |i: usize, x: f64| {
        let a = TAU * (i % n) as f64 / n as f64;
        DVec3::new(x, radius * a.cos(), radius * a.sin())
    };
    let xs: Vec<f64> = (0..=m).map(|k| x0 + (x1 - x0) * k as f64 / m as f64).collect();
    let mut t = Vec::new();
    for w in xs.windows(2) {
        for i in 0..n {
            let (a, b, c, d) = (ring(i, w[0]), ring(i, w[1]), ring(i + 1, w[1]), ring(i + 1, w[0]));
            t.push([a, c, b]);
            t.push([a, d, c]);
        }
    }
    let (c0, c1) = (DVec3::new(x0, 0.0, 0.0), DVec3::new(x1, 0.0, 0.0));
    for i in 0..n {
        t.push([c0, ring(i + 1, x0), ring(i, x0)]);
        t.push([c1, ring(i, x1), ring(i + 1, x1)]);
    }
    t
}

fn main() {
    let pipe = cylinder(96, 1, 1.0, -1.0, 2.0);
    mesh::topology(&pipe).expect("the pipe is closed and points out");
    let path = "scenarios/geometry/pipe.stl";
    std::fs::write(path, stl::to_binary(&pipe)).expect("write the pipe");
    println!("{path}: {} triangles", pipe.len());

    // A fine pipe: ~10^5 triangles.
    let fine = cylinder(1000, 50, 1.0, -1.0, 2.0);
    mesh::topology(&fine).expect("closed");
    let t0 = Instant::now();
    let m = Mesh::new(fine);
    let build = t0.elapsed();
    let n = 1_000_000;
    let points: Vec<DVec3> = (0..n)
        .map(|k| {
            let f = |s: u64| ((k as u64).wrapping_mul(s) % 1_000_003) as f64 / 1_000_003.0;
            DVec3::new(-1.2 + 3.4 * f(7919), -1.2 + 2.4 * f(104_729), -1.2 + 2.4 * f(15_485_863))
        })
        .collect();
    let t1 = Instant::now();
    let inside = points.iter().filter(|p| m.contains(**p)).count();
    let contains = t1.elapsed();
    let t2 = Instant::now();
    let mut worst = 0.0f64;
    for p in &points[..100_000] {
        let (d, _) = m.signed_distance(*p);
        let r = (p.y * p.y + p.z * p.z).sqrt();
        let exact = if (-1.0..=2.0).contains(&p.x) { (r - 1.0).max(-(p.x + 1.0)).max(p.x - 2.0) } else { f64::NAN };
        if exact.is_finite() && exact.abs() > 1e-3 && r < 1.0 - 1e-3 || r > 1.0 + 1e-3 && (-1.0..=2.0).contains(&p.x) {
            worst = worst.max((d - exact).abs());
        }
    }
    let distance = t2.elapsed();
    println!(
        "{} triangles: grids built in {:.1} ms; inside test {:.2} us a point ({inside} of {n} inside); signed distance {:.2} us a point (worst |d - exact| {worst:.1e} where the chord error allows 5e-6)",
        m.len(),
        build.as_secs_f64() * 1e3,
        contains.as_secs_f64() * 1e6 / n as f64,
        distance.as_secs_f64() * 1e6 / 1e5,
    );
}

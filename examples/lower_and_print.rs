//! The library pipeline from Rust: parse → check → lower, then look at the particle set.
//!
//! `cargo run --example lower_and_print -- scenarios/poiseuille.sdpd`

use sdpd::lower::particles::Kind;
use sdpd::{AnyLowered, Scenario};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let path = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| "scenarios/poiseuille.sdpd".into());
    let lowered = match Scenario::load(&path)
        .and_then(|s| s.set("spacing", "L / 20"))
        .and_then(|s| s.check())
        .and_then(|c| c.lower())
    {
        Ok(l) => l,
        Err(d) => {
            eprint!("{d}");
            return ExitCode::FAILURE;
        }
    };
    print!("{}", lowered.summary());
    if let AnyLowered::D2(l) = &lowered {
        let p = &l.particles;
        let walls = (0..p.len()).filter(|&i| p.kind[i] == Kind::Wall).count();
        println!("from Rust: {} particles, {} of them wall, first fluid particle at {:?}", p.len(), walls, p.pos[0]);
    }
    ExitCode::SUCCESS
}

//! No input can break the pipeline: thousands of mutants of every scenario (truncations, byte flips,
//! deleted, duplicated and swapped tokens and lines) and random bytes each yield a lowered scene or
//! diagnostics, never a panic, and within bounded time.

use sdpd::{LowerOptions, Scenario};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

fn scenarios() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![PathBuf::from("scenarios")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "sdpd") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn tokens(text: &str) -> Vec<&str> {
    text.split_inclusive(|c: char| c.is_whitespace() || "(){},=*/+-^".contains(c)).collect()
}

fn mutate(text: &str, rng: &mut Rng) -> Vec<u8> {
    let b = text.as_bytes();
    match rng.below(7) {
        0 => b[..rng.below(b.len() + 1)].to_vec(),
        1 => {
            let mut v = b.to_vec();
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(v.len());
                v[i] = rng.next() as u8;
            }
            v
        }
        2..=4 => {
            let mut t = tokens(text);
            let i = rng.below(t.len());
            let j = rng.below(t.len());
            match rng.below(3) {
                0 => {
                    t.remove(i);
                }
                1 => t.insert(i, t[j]),
                _ => t.swap(i, j),
            }
            t.concat().into_bytes()
        }
        _ => {
            let mut l: Vec<&str> = text.split_inclusive('\n').collect();
            let i = rng.below(l.len());
            let j = rng.below(l.len());
            match rng.below(3) {
                0 => {
                    l.remove(i);
                }
                1 => l.insert(i, l[j]),
                _ => l.swap(i, j),
            }
            l.concat().into_bytes()
        }
    }
}

/// Runs the whole pipeline on bytes; returns whether it produced a scene, or panics.
fn run(origin: &Path, bytes: &[u8], opts: &LowerOptions) -> bool {
    let Ok(text) = std::str::from_utf8(bytes) else {
        // Not UTF-8: the file reader reports it (tested in diagnostics.rs); feed the lossy text too.
        let lossy = String::from_utf8_lossy(bytes).into_owned();
        return run(origin, lossy.as_bytes(), opts);
    };
    match Scenario::parse_at(origin, text).and_then(|s| s.check()).and_then(|c| c.lower_with(opts)) {
        Ok(_) => true,
        Err(d) => {
            assert!(!d.items.is_empty(), "an error without a diagnostic");
            assert!(d.has_errors());
            let _ = d.render_plain();
            false
        }
    }
}

#[test]
fn mutants_and_junk_never_panic() {
    let opts = LowerOptions { max_particles: 100_000, max_memory: 64 << 20 };
    let mut rng = Rng(0x5d9d_2026_1212_0001);
    let mut panics = Vec::new();
    let (mut ok, mut rejected, mut slowest) = (0usize, 0usize, Duration::ZERO);
    let files = scenarios();
    assert!(files.len() >= 20);
    let per_file = 400;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for k in 0..per_file {
            let bytes = if k % 25 == 0 {
                (0..rng.below(400)).map(|_| rng.next() as u8).collect()
            } else {
                mutate(&text, &mut rng)
            };
            let t0 = Instant::now();
            match catch_unwind(AssertUnwindSafe(|| run(f, &bytes, &opts))) {
                Ok(true) => ok += 1,
                Ok(false) => rejected += 1,
                Err(_) => panics.push(String::from_utf8_lossy(&bytes).into_owned()),
            }
            slowest = slowest.max(t0.elapsed());
        }
    }
    eprintln!(
        "{} inputs: {ok} lowered, {rejected} rejected with diagnostics, slowest {slowest:?}",
        files.len() * per_file
    );
    assert!(panics.is_empty(), "{} panics; first input:\n{}", panics.len(), panics[0]);
    // A hang guard, not a speed measurement: every input must finish.
    assert!(slowest < Duration::from_secs(10), "an input took {slowest:?}");
    assert!(ok > 0 && rejected > 0);
}

#[test]
fn pathological_inputs_are_bounded() {
    let deep = format!("scenario \"x\" {{ let a = {}1{} }}", "(".repeat(100_000), ")".repeat(100_000));
    let long_line = format!("scenario \"x\" {{ let a = {} }}", "1 + ".repeat(200_000));
    let braces = "{".repeat(1_000_000);
    for input in [deep, long_line, braces, "\u{0}".repeat(1000), String::new()] {
        let t0 = Instant::now();
        let r = Scenario::parse("junk.sdpd", &input);
        assert!(r.is_err());
        assert!(t0.elapsed() < Duration::from_secs(10));
    }
}

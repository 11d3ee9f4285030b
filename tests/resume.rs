//! Runs that survive interruption: `sdpd run` killed with SIGKILL mid-way and continued with
//! `--resume` gives outputs bit-identical to an uninterrupted run (`sdpd compare`, zero
//! tolerance), for a Verlet channel with snapshots and for a noisy walled channel under the
//! splitting integrator (the noise counter and the implicit step), for a sessile drop (surface
//! tension, a wetting wall, the drop's cap); a resume of another scene, or
//! without a checkpoint, is refused.

mod common;

use common::simulated_time;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn sdpd(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sdpd")).args(args).output().expect("run sdpd");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr),
    )
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sdpd-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs `args` to completion in `a`; in `b`, starts the same run (with its progress lines), kills
/// it with SIGKILL once its report has passed `kill_at` and before it ends, resumes it (quiet),
/// and compares the two folders.
fn kill_and_resume(name: &str, args: &[&str], kill_at: f64, compare: &[&str]) {
    let (a, b) = (scratch(&format!("{name}-a")), scratch(&format!("{name}-b")));
    let with = |dir: &Path| {
        let mut v: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        v.extend(["--out".into(), dir.display().to_string(), "--quiet".into(), "--threads".into(), "2".into()]);
        v
    };
    let args_a = with(&a);
    let (code, out) = sdpd(&args_a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{out}");
    let args_b = with(&b);
    // The killed run shows its progress and the resumed one does not: a checkpoint must not
    // depend on it (one taken with progress was refused by a quiet resume).
    let mut child = Command::new(env!("CARGO_BIN_EXE_sdpd"))
        .args(args_b.iter().filter(|a| *a != "--quiet"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(5));
        if simulated_time(&b) >= kill_at {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed at {kill_at}");
        assert!(start.elapsed() < Duration::from_secs(300), "no progress");
    }
    // Child::kill sends SIGKILL on Unix.
    child.kill().unwrap();
    child.wait().unwrap();
    let report = std::fs::read_to_string(b.join("report.json")).unwrap();
    assert!(report.contains("\"status\": \"running\""), "a killed run's report says it was running");
    let mut resume = args_b.clone();
    resume.push("--resume".into());
    let (code, out) = sdpd(&resume.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{out}");
    for f in compare {
        let (code, out) = sdpd(&["compare", &a.join(f).display().to_string(), &b.join(f).display().to_string()]);
        assert_eq!(code, 0, "{f}: {out}");
        assert!(out.contains("agree (rtol 0, atol 0)"), "{f}: {out}");
    }
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn a_killed_verlet_run_resumes_bit_identically() {
    let mut compare = vec!["report.json"];
    if cfg!(feature = "hdf5") {
        compare.push("snapshots.h5");
    }
    kill_and_resume(
        "poiseuille",
        &["run", "scenarios/poiseuille.sdpd", "--set", "spacing=L/20", "--until", "0.6"],
        0.25,
        &compare,
    );
}

/// An open channel: particles created and removed before and after the kill, new ids from the
/// checkpoint's counter, the masses through the faces carried on.
#[test]
fn a_killed_open_run_resumes_bit_identically() {
    kill_and_resume(
        "open",
        &["run", "scenarios/open_channel.sdpd", "--set", "spacing=L/10", "--set", "U=0.5 mm/s", "--until", "0.8"],
        0.35,
        &["report.json"],
    );
}

#[test]
fn a_killed_noisy_splitting_run_resumes_bit_identically() {
    kill_and_resume(
        "noise",
        &["run", "scenarios/stress/strong_noise.sdpd", "--set", "integrator=splitting", "--until", "1.5e-3"],
        0.6e-3,
        &["report.json"],
    );
}

/// Surface tension with a wetting wall: the drop's shape and its sessile cap are carried in the
/// checkpoint (an optional field skipped when absent made it unreadable).
#[test]
fn a_killed_sessile_drop_run_resumes_bit_identically() {
    kill_and_resume(
        "sessile",
        &["run", "scenarios/sessile_drop.sdpd", "--set", "spacing=40 um", "--until", "4e-3"],
        1e-3,
        &["report.json"],
    );
}

#[test]
fn resume_refuses_a_folder_without_a_checkpoint_or_of_another_scene() {
    let dir = scratch("refuse");
    let (code, out) =
        sdpd(&["run", "scenarios/couette.sdpd", "--out", &dir.display().to_string(), "--resume", "--quiet"]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("sdpd::run::output_failed") && out.contains("checkpoint.bin"), "{out}");
    let (code, out) = sdpd(&[
        "run",
        "scenarios/couette.sdpd",
        "--set",
        "spacing=L/20",
        "--until",
        "0.01",
        "--out",
        &dir.display().to_string(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{out}");
    let (code, out) = sdpd(&[
        "run",
        "scenarios/poiseuille.sdpd",
        "--set",
        "spacing=L/20",
        "--out",
        &dir.display().to_string(),
        "--resume",
        "--quiet",
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("written by another"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

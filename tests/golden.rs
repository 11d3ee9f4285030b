//! Golden-output regression: short runs whose snapshots and reports are committed under
//! `tests/golden/`; a run today must reproduce them bit for bit (`sdpd compare`, zero tolerance).
//! After an intended change of the numerics, regenerate them with
//! `SDPD_UPDATE_GOLDEN=1 cargo test --test golden` and review the diff of the reports.

// These tests read and write HDF5 snapshots: they need the `hdf5` feature (on by default).
#![cfg(feature = "hdf5")]

mod common;

use common::sdpd;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sdpd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn short_poiseuille_reproduces_its_golden_outputs() {
    let out = scratch("golden");
    let (code, _, err) = sdpd(&[
        "run",
        "tests/golden/poiseuille_short.sdpd",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    let golden = Path::new("tests/golden/poiseuille_short");
    if std::env::var_os("SDPD_UPDATE_GOLDEN").is_some() {
        std::fs::create_dir_all(golden).unwrap();
        for f in ["snapshots.h5", "report.json", "profile_u.x_y.csv"] {
            std::fs::copy(out.join(f), golden.join(f)).unwrap();
        }
    }
    for f in ["snapshots.h5", "report.json"] {
        let (code, stdout, stderr) =
            sdpd(&["compare", golden.join(f).to_str().unwrap(), out.join(f).to_str().unwrap()]);
        assert_eq!(code, 0, "{f} differs from its golden copy:\n{stdout}{stderr}");
    }
    assert_eq!(
        std::fs::read_to_string(golden.join("profile_u.x_y.csv")).unwrap(),
        std::fs::read_to_string(out.join("profile_u.x_y.csv")).unwrap()
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn compare_says_where_two_outputs_differ() {
    let a = scratch("cmp-a");
    let b = scratch("cmp-b");
    for (dir, v) in [(&a, "L / 10"), (&b, "L / 10 * 1.0000001")] {
        let set = format!("spacing={v}");
        let (code, _, err) = sdpd(&[
            "run",
            "tests/golden/poiseuille_short.sdpd",
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
            "--set",
            &set,
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let (code, stdout, _) =
        sdpd(&["compare", a.join("snapshots.h5").to_str().unwrap(), b.join("snapshots.h5").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stdout.contains("Step#0/x") && stdout.contains("first at row"), "{stdout}");
    // Within a loose tolerance the two runs agree.
    let (code, stdout, _) = sdpd(&[
        "compare",
        "--rtol",
        "1e-3",
        "--atol",
        "1e-12",
        a.join("snapshots.h5").to_str().unwrap(),
        b.join("snapshots.h5").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}");
    let (code, stdout, _) =
        sdpd(&["compare", a.join("report.json").to_str().unwrap(), b.join("report.json").to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(stdout.contains("errors["), "{stdout}");
    std::fs::remove_dir_all(&a).unwrap();
    std::fs::remove_dir_all(&b).unwrap();
}

#[test]
fn run_writes_every_output_and_a_completed_report() {
    let out = scratch("run");
    let (code, stdout, err) = sdpd(&[
        "run",
        "scenarios/poiseuille.sdpd",
        "--set",
        "spacing=L / 20",
        "--until",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("completed"), "{stdout}");
    for f in ["snapshots.h5", "snapshots.xmf", "profile_u.x_y.csv", "profile_u.x_y.svg", "error.svg", "report.json"] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["status"], "completed");
    assert_eq!(report["particles"]["fluid"], 400);
    let errors = report["errors"].as_array().unwrap();
    assert_eq!(errors.len(), 3, "outputs at 0, 0.05 and 0.1 s");
    assert!(errors[0]["l2_rel"].is_null(), "no relative error while the exact flow is at rest");
    assert!((errors[2]["t"].as_f64().unwrap() - 0.1).abs() < 1e-12);
    assert!(errors[2]["l2_rel"].as_f64().unwrap() < 0.01);
    assert!(report["particle_steps_per_s"].as_f64().unwrap() > 0.0);
    // Progress went to stderr as plain lines (not a terminal here).
    assert!(err.contains("100.0%"), "{err}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_failed_run_keeps_its_outputs_and_says_it_failed() {
    let out = scratch("fail");
    let (code, _, err) = sdpd(&[
        "--color",
        "never",
        "run",
        "scenarios/poiseuille.sdpd",
        "--set",
        "spacing=L / 10",
        "--set",
        "F=2 m/s^2",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("sdpd::run::density_out_of_range"), "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["status"], "failed");
    assert_eq!(report["failure_code"], "sdpd::run::density_out_of_range");
    // The snapshots written before the failure are a valid file.
    let h5 = out.join("snapshots.h5");
    let (code, stdout, stderr) = sdpd(&["compare", h5.to_str().unwrap(), h5.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn an_unwritable_output_folder_is_a_diagnostic() {
    let blocker = scratch("blocker");
    std::fs::write(&blocker, "a file where the output folder should go").unwrap();
    let (code, _, err) = sdpd(&[
        "--color",
        "never",
        "run",
        "tests/golden/poiseuille_short.sdpd",
        "--out",
        blocker.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("sdpd::run::output_failed"), "{err}");
    std::fs::remove_file(&blocker).unwrap();
}

#[test]
fn probes_sample_the_flow_at_a_point() {
    let dir = scratch("probe");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string("tests/golden/poiseuille_short.sdpd")
        .unwrap()
        .replace("output { every 0.01 s", "output { every 0.01 s   probe u.x at (L, 0.5 * L)");
    let file = dir.join("probe.sdpd");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let (code, _, err) = sdpd(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(out.join("probe0_u.x.csv")).unwrap();
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    // At the centre line the probe follows the Morris series within the coarse run's error.
    for r in &rows[1..] {
        let exact = sdpd::physics::reference::poiseuille(1e-3, 2e-4, 1e-6, 0.5e-3, r[0]);
        assert!((r[1] - exact).abs() < 0.03 * exact, "t = {}: probe {} vs exact {exact}", r[0], r[1]);
        assert!(r[2] > 0.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

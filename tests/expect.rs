//! `expect` blocks and `sdpd test`: the block's checked form, verdicts that follow the run, exit
//! codes, JUnit, `--bless` and `stops_with`.

mod common;

use common::sdpd;
use std::path::{Path, PathBuf};

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sdpd-expect-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The seed Poiseuille channel at L/20 to 0.2 s (under a second), with `expect` entries.
fn channel(expect: &str) -> String {
    format!(
        r#"scenario "channel" {{
  let L       = 1 mm
  let spacing = L / 20
  let F       = 2e-4 m/s^2
  space 2d {{ box (0, 0) to (20 * spacing, L)   periodic x }}
  particles {{ spacing spacing   kernel quintic   smoothing 1.0 }}
  phase water {{ density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos linear {{ sound_speed 2.5e-4 m/s }} }}
  fill water {{ everywhere }}
  wall bottom {{ below y = 0 }}
  wall top    {{ above y = L }}
  body_force (F, 0)
  run    {{ until 0.2 s   viscous_operator renormalised }}
  output {{ every 0.02 s   snapshot hdf5   report }}
  reference poiseuille {{ width L   force F   viscosity 1e-6 m^2/s }}
  expect {{ {expect} }}
}}"#
    )
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn the_checked_block_keeps_units_windows_and_the_quick_run() {
    let text = channel(
        r#"error < 2 % from 0.1 s   max_density_error <= 1 %   steps > 10
           matches "golden/report.json" rtol 1e-9
           quick { spacing = L / 10   until 0.1 s   error < 5 % always }"#,
    );
    let checked = sdpd::Scenario::parse("channel.sdpd", &text).unwrap().check().unwrap();
    let e = checked.scene.expect.expect("the block is kept");
    let mut lines = Vec::new();
    for b in &e.bounds {
        lines.push(format!(
            "{} | {:?} above={} incl={} value={:e} {:?} shown={:?}",
            b.text, b.measure, b.above, b.inclusive, b.value, b.when, b.shown
        ));
    }
    for m in &e.matches {
        lines.push(format!("matches {} -> {} rtol={:e} atol={:e}", m.written, m.path.display(), m.rtol, m.atol));
    }
    let q = e.quick.as_ref().unwrap();
    lines.push(format!("quick overrides={:?} until={:?}", q.overrides, q.until));
    for b in &q.bounds {
        lines.push(format!("quick {} | {:?} {:?}", b.text, b.measure, b.when));
    }
    lines.push(format!("stops_with={:?}", e.stops_with.as_ref().map(|s| &s.0)));
    let quick: Vec<&str> = e.bounds(true).iter().map(|b| b.text.as_str()).collect();
    lines.push(format!("quick bounds: {quick:?}"));
    insta::assert_snapshot!(lines.join("\n"));
}

#[test]
fn a_failing_expectation_fails_the_run_with_its_code() {
    let dir = scratch("fail");
    // A coarse channel at 0.2 s is off the Morris series by far more than 0.001%.
    let file = write(&dir, "channel.sdpd", &channel("error < 0.001 %   mass_change < 1e-12"));
    let out = dir.join("out").display().to_string();
    let (code, stdout, stderr) = sdpd(&["run", &file, "--out", &out, "--quiet"]);
    assert_eq!(code, 3, "{stdout}\n{stderr}");
    assert!(stderr.contains("sdpd::run::expectation_failed"), "{stderr}");
    assert!(stdout.contains("expect error < 0.001 %: FAILED"), "{stdout}");
    assert!(stdout.contains("expect mass_change < 1e-12: ok"), "{stdout}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/report.json")).unwrap()).unwrap();
    let v = &report["expectations"];
    assert_eq!(v[0]["expectation"], "completes");
    assert_eq!(v[1]["passed"], false);
    // The verdict's value is the report's own final error.
    assert_eq!(v[1]["measured"], report["final_error"]["l2_rel"]);
    assert_eq!(v[2]["passed"], true);
    // Another run than the file's (`--set`, `--until`) shows the verdicts without enforcing them.
    let (code, stdout, _) = sdpd(&["run", &file, "--out", &out, "--quiet", "--until", "0.1"]);
    assert_eq!(code, 0, "{stdout}");
    assert!(stdout.contains("FAILED (") && stdout.contains("(informative: --set/--until changed the run)"), "{stdout}");
}

#[test]
fn a_window_is_judged_by_its_worst_output() {
    let dir = scratch("window");
    // The error is largest early (the start-up transient) and falls: a bound between the late
    // and the early values holds from 0.1 s and fails from 0.
    let file = write(&dir, "channel.sdpd", &channel("error < 100 %"));
    let out = dir.join("probe").display().to_string();
    assert_eq!(sdpd(&["run", &file, "--out", &out, "--quiet"]).0, 0);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("probe/report.json")).unwrap()).unwrap();
    let errs: Vec<(f64, f64)> = report["errors"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| Some((e["t"].as_f64()?, e["l2_rel"].as_f64()?)))
        .collect();
    let late = errs.iter().filter(|e| e.0 >= 0.1 - 1e-9).map(|e| e.1).fold(0.0, f64::max);
    let all = errs.iter().map(|e| e.1).fold(0.0, f64::max);
    assert!(all > 1.2 * late, "the transient should be larger: {errs:?}");
    let mid = 100.0 * 0.5 * (late + all);
    let file = write(&dir, "channel.sdpd", &channel(&format!("error < {mid} % from 0.1 s   max_error >= 0 always")));
    let (code, stdout, _) = sdpd(&["run", &file, "--out", &out, "--quiet"]);
    assert_eq!(code, 0, "{stdout}");
    let file = write(&dir, "channel.sdpd", &channel(&format!("error < {mid} % always")));
    let (code, stdout, _) = sdpd(&["run", &file, "--out", &out, "--quiet"]);
    assert_eq!(code, 3, "{stdout}");
    assert!(stdout.contains("largest"), "{stdout}");
}

#[test]
fn sdpd_test_summarises_writes_junit_and_fails_with_a_failure() {
    let dir = scratch("suite");
    write(&dir, "good.sdpd", &channel("error < 50 %   quick { spacing = L / 10   until 0.1 s }"));
    write(&dir, "bad.sdpd", &channel("error < 0.001 %   quick { spacing = L / 10   until 0.1 s }"));
    write(&dir, "plain.sdpd", &channel("").replace("expect {  }", ""));
    let junit = dir.join("junit.xml");
    let out = dir.join("out");
    let (code, stdout, stderr) = sdpd(&[
        "test",
        dir.to_str().unwrap(),
        "--quick",
        "--junit",
        junit.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{stdout}\n{stderr}");
    assert!(stdout.contains("1 passed, 1 failed; 1 file(s) without an expect block"), "{stdout}");
    assert!(stdout.contains("bad.sdpd ... FAILED") && stdout.contains("good.sdpd ... ok"), "{stdout}");
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("failures=\"1\"") && xml.contains("<failure message="), "{xml}");
    assert!(xml.contains("name=\"error &lt; 0.001 %\""), "{xml}");
    // The quick run is the quick block's: L/10 and 0.1 s.
    let r: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(std::fs::read_dir(&out).unwrap().next().unwrap().unwrap().path().join("report.json"))
            .unwrap(),
    )
    .unwrap();
    assert!((r["simulated_time"].as_f64().unwrap() - 0.1).abs() < 1e-12, "{r}");
}

#[test]
#[cfg(feature = "hdf5")]
fn bless_stores_what_matches_compares_and_a_change_fails_it() {
    let dir = scratch("bless");
    let file = write(
        &dir,
        "channel.sdpd",
        &channel(r#"quick { spacing = L / 10   until 0.06 s   matches "golden/quick.h5" }"#),
    );
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        let mut a = vec!["test", file.as_str(), "--quick", "--out", out.to_str().unwrap()];
        a.extend_from_slice(extra);
        sdpd(&a)
    };
    let (code, stdout, _) = run(&[]);
    assert_eq!(code, 3, "nothing stored yet: {stdout}");
    assert!(stdout.contains("--bless"), "{stdout}");
    assert_eq!(run(&["--bless"]).0, 0);
    assert!(dir.join("golden/quick.h5").exists());
    let (code, stdout, _) = run(&[]);
    assert_eq!(code, 0, "the same run matches bit for bit: {stdout}");
    // Another body force is another flow: the stored snapshots no longer match.
    let changed = std::fs::read_to_string(&file).unwrap().replace("let F       = 2e-4", "let F       = 3e-4");
    std::fs::write(&file, changed).unwrap();
    let (code, stdout, _) = run(&[]);
    assert_eq!(code, 3, "{stdout}");
    assert!(stdout.contains("values differ"), "{stdout}");
}

#[test]
fn stops_with_passes_when_the_run_stops_as_stated() {
    let dir = scratch("stops");
    // Too low a sound speed under this force: the density leaves its tolerance.
    let text = channel("stops_with sdpd::run::density_out_of_range")
        .replace("sound_speed 2.5e-4 m/s", "sound_speed 1e-4 m/s")
        .replace("body_force (F, 0)", "body_force (0, -0.5 m/s^2)");
    let file = write(&dir, "unstable.sdpd", &text);
    let out = dir.join("out").display().to_string();
    let (code, stdout, stderr) = sdpd(&["run", &file, "--out", &out, "--quiet"]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(stdout.contains("expect stops_with sdpd::run::density_out_of_range: ok"), "{stdout}");
    // The same file expecting completion fails, with the run's own diagnostic.
    let file = write(&dir, "unstable.sdpd", &text.replace("stops_with sdpd::run::density_out_of_range", "completes"));
    let (code, _, stderr) = sdpd(&["run", &file, "--out", &out, "--quiet"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("sdpd::run::density_out_of_range"), "{stderr}");
}

#[test]
fn every_shipped_scenario_passes_its_quick_expectations() {
    // `sdpd test --quick scenarios/`: each shipped file's own bounds at its coarse resolution.
    let out = scratch("shipped");
    let junit = out.join("junit.xml");
    let (code, stdout, stderr) =
        sdpd(&["test", "scenarios", "--quick", "--out", out.to_str().unwrap(), "--junit", junit.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let files = std::fs::read_dir("scenarios").unwrap().chain(std::fs::read_dir("scenarios/stress").unwrap());
    let shipped = files.filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "sdpd")).count();
    // Every shipped scenario carries an expect block.
    assert!(stdout.contains(&format!("{shipped} passed, 0 failed; 0 file(s) without")), "{stdout}");
}

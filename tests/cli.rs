//! The command line: exit codes (0 ok, 1 diagnostics, 2 usage) and `--set`.

mod common;

use common::sdpd;

fn all_scenarios() -> Vec<String> {
    let mut v = Vec::new();
    for dir in ["scenarios", "scenarios/stress"] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "sdpd") {
                v.push(p.display().to_string());
            }
        }
    }
    v.sort();
    v
}

#[test]
fn check_accepts_every_scenario() {
    let files = all_scenarios();
    let mut args = vec!["check"];
    args.extend(files.iter().map(String::as_str));
    let (code, out, err) = sdpd(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out.lines().filter(|l| l.ends_with(": ok")).count(), files.len());
}

#[test]
fn diagnostics_exit_with_1_and_name_the_code() {
    let (code, out, err) =
        sdpd(&["--color", "never", "check", "tests/invalid/unknown_phase.sdpd", "scenarios/poiseuille.sdpd"]);
    assert_eq!(code, 1);
    assert!(err.contains("sdpd::check::unknown_phase"), "{err}");
    assert!(err.contains("did you mean `water`?"), "{err}");
    assert!(out.contains("scenarios/poiseuille.sdpd: ok"), "the other file is still checked: {out}");
}

#[test]
fn usage_errors_exit_with_2() {
    assert_eq!(sdpd(&["frobnicate"]).0, 2);
    assert_eq!(sdpd(&["check"]).0, 2);
    assert_eq!(sdpd(&["--set", "novalue", "check", "scenarios/poiseuille.sdpd"]).0, 2);
}

#[test]
fn set_changes_a_binding_from_the_command_line() {
    let (code, out, err) = sdpd(&["lower", "scenarios/poiseuille.sdpd", "--set", "spacing=L / 20"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("particles 520: 400 fluid + 120 wall"), "{out}");
    let (code, _, err) = sdpd(&["--color", "never", "lower", "scenarios/poiseuille.sdpd", "--set", "spacing=1 s"]);
    assert_eq!(code, 1);
    assert!(err.contains("sdpd::check::dimension_mismatch"), "{err}");
}

#[test]
fn a_missing_file_is_a_diagnostic_not_a_panic() {
    let (code, _, err) = sdpd(&["--color", "never", "check", "no/such/file.sdpd"]);
    assert_eq!(code, 1);
    assert!(err.contains("cannot read"), "{err}");
}

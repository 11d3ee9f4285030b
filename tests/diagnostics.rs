//! Every diagnostic kind: an invalid scenario whose header names the code it must produce. The test
//! asserts the codes (all of them, in order) before snapshotting the rendered report, so a wrong
//! error can never pass as a changed snapshot.

mod common;

use sdpd::{Code, LowerOptions, Scenario};
use std::collections::BTreeSet;
use std::path::Path;

#[test]
fn invalid_scenarios_report_their_codes() {
    insta::glob!("invalid/*.sdpd", |path| {
        let rel = common::relative(path);
        let text = std::fs::read_to_string(path).unwrap();
        let expected = common::expected_codes(&text);
        assert!(!expected.is_empty(), "{} has no `# expect:` header", rel.display());
        let diags = match common::pipeline(&rel, &LowerOptions::default()) {
            Ok((_, warnings)) => warnings,
            Err(d) => d,
        };
        assert_eq!(diags.codes(), expected, "{}", rel.display());
        insta::assert_snapshot!(diags.render_plain());
    });
}

#[test]
fn three_independent_errors_are_all_reported() {
    let d = common::pipeline(Path::new("tests/invalid/three_errors.sdpd"), &LowerOptions::default()).unwrap_err();
    assert_eq!(d.items.iter().filter(|d| d.is_error()).count(), 3);
}

#[test]
fn every_code_in_the_catalogue_has_a_test() {
    // Codes covered by files under tests/invalid, plus those only reachable from code (below).
    let mut covered = BTreeSet::new();
    for entry in std::fs::read_dir("tests/invalid").unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "sdpd") {
            covered.extend(common::expected_codes(&std::fs::read_to_string(&p).unwrap()));
        }
    }
    // Tested from code: here (not_utf8, too_large, unknown_set, out_of_memory), in tests/solver.rs
    // (the run guard), in tests/stiff.rs (implicit_unconverged), in tests/golden.rs (output_failed)
    // and in tests/expect.rs (expectation_failed).
    for c in [
        "sdpd::parse::not_utf8",
        "sdpd::parse::too_large",
        "sdpd::check::unknown_set",
        "sdpd::lower::out_of_memory",
        "sdpd::run::non_finite",
        "sdpd::run::density_out_of_range",
        "sdpd::run::wall_penetration",
        "sdpd::run::momentum_drift",
        "sdpd::run::implicit_unconverged",
        "sdpd::run::output_failed",
        "sdpd::run::expectation_failed",
    ] {
        covered.insert(c.to_string());
    }
    let missing: Vec<&str> = Code::ALL.iter().map(|c| c.as_str()).filter(|c| !covered.contains(*c)).collect();
    assert!(missing.is_empty(), "codes without a test: {missing:?}");
}

const GOOD: &str = r#"scenario "ok" {
  let spacing = 50 um
  space 2d { box (0, 0) to (1 mm, 1 mm)   periodic x y }
  particles { spacing spacing }
  phase water { density 1000 kg/m^3   viscosity 1e-3 Pa*s   eos linear { sound_speed 1e-3 m/s } }
  fill water { everywhere }
  run { until 1 s }
}"#;

#[test]
fn not_utf8_is_reported() {
    // A relative path under target/, so the rendered report names the same file on every machine.
    let dir = std::path::PathBuf::from(format!("target/sdpd-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("binary.sdpd");
    std::fs::write(&f, b"scenario \"x\" { \xff\xfe }").unwrap();
    let d = Scenario::load(&f).unwrap_err();
    assert_eq!(d.codes(), ["sdpd::parse::not_utf8"]);
    let text = d.render_plain().replace(&dir.display().to_string(), "DIR");
    assert!(text.contains("offset 15"));
    insta::assert_snapshot!("not_utf8", text);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn too_large_is_reported_before_parsing() {
    let big = format!("{GOOD}\n#{}", "x".repeat(2 << 20));
    let d = Scenario::parse("big.sdpd", &big).unwrap_err();
    assert_eq!(d.codes(), ["sdpd::parse::too_large"]);
    let text = d.render_plain();
    assert!(text.len() < 4000, "the report quotes the start of the file, not all of it");
    insta::assert_snapshot!("too_large", text);
}

#[test]
fn set_overrides_a_binding_and_is_checked_like_the_file() {
    let l =
        Scenario::parse("ok.sdpd", GOOD).unwrap().set("spacing", "100 um").unwrap().check().unwrap().lower().unwrap();
    assert_eq!(l.len(), 100);
    let d = Scenario::parse("ok.sdpd", GOOD).unwrap().set("spacing", "3 s").unwrap().check().unwrap_err();
    assert_eq!(d.codes(), ["sdpd::check::dimension_mismatch"]);
    insta::assert_snapshot!("set_dimension_mismatch", d.render_plain());
    let d = Scenario::parse("ok.sdpd", GOOD).unwrap().set("spacng", "25 um").unwrap().check().unwrap_err();
    assert_eq!(d.codes(), ["sdpd::check::unknown_set"]);
    insta::assert_snapshot!("set_unknown", d.render_plain());
    let d = Scenario::parse("ok.sdpd", GOOD).unwrap().set("spacing", "25 um +").unwrap_err();
    assert_eq!(d.codes(), ["sdpd::parse::syntax"]);
}

#[test]
fn memory_cap_refuses_with_estimate() {
    let opts = LowerOptions { max_particles: 1_000_000, max_memory: 20_000 };
    let d = Scenario::parse("ok.sdpd", GOOD).unwrap().check().unwrap().lower_with(&opts).unwrap_err();
    assert_eq!(d.codes(), ["sdpd::lower::out_of_memory"]);
    let text = d.render_plain();
    assert!(text.contains("--max-memory"), "{text}");
    insta::assert_snapshot!("out_of_memory", text);
}

#[test]
fn the_readme_lists_every_code() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let missing: Vec<&str> =
        Code::ALL.iter().map(|c| c.as_str()).filter(|c| !readme.contains(&format!("`{c}`"))).collect();
    assert!(missing.is_empty(), "README.md lacks {missing:?}");
}

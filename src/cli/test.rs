//! `sdpd test [PATHS...]`: every scenario with an `expect` block run and checked, in parallel, with
//! a test runner's summary, JUnit XML for CI systems and a Markdown table for the docs.

use crate::expect::Verdict;
use crate::{Diagnostics, LowerOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What `sdpd test` was asked.
pub struct TestOptions<'a> {
    /// Files or folders (empty: `scenarios`).
    pub paths: &'a [PathBuf],
    /// The quick runs.
    pub quick: bool,
    /// Store the outputs `matches` compares against.
    pub bless: bool,
    /// JUnit XML report.
    pub junit: Option<&'a Path>,
    /// Markdown table on stdout.
    pub markdown: bool,
    /// Output folder.
    pub out: &'a Path,
    /// Scenarios at once (0: one per core).
    pub jobs: usize,
    /// Every verdict, not only the failed ones.
    pub verbose: bool,
}

/// One scenario's test.
struct Case {
    file: PathBuf,
    /// The verdicts; empty with `error` when the scenario did not check, lower or run.
    verdicts: Vec<Verdict>,
    error: Option<String>,
    seconds: f64,
}

impl Case {
    fn passed(&self) -> bool {
        self.error.is_none() && self.verdicts.iter().all(|v| v.passed)
    }
}

/// The `.sdpd` files under `paths`, sorted within each folder.
fn scenario_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out)?;
            } else if p.extension().is_some_and(|e| e == "sdpd") {
                out.push(p);
            }
        }
        Ok(())
    }
    let default = [PathBuf::from("scenarios")];
    let paths = if paths.is_empty() { &default[..] } else { paths };
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut out)?;
        } else if p.exists() {
            out.push(p.clone());
        } else {
            return Err(format!("{}: no such file or folder", p.display()));
        }
    }
    Ok(out)
}

/// Whether the file has an `expect` block (a file that does not parse is a test that fails).
fn has_expect(file: &Path) -> bool {
    match crate::Scenario::load(file) {
        Ok(s) => s.ast().statements.iter().any(|st| matches!(st.kind, crate::lang::ast::StatementKind::Expect(_))),
        Err(_) => true,
    }
}

fn run_case(
    file: &Path,
    t: &TestOptions,
    sets: &[(String, String)],
    opts: &LowerOptions,
    threads: usize,
    report: &(dyn Fn(&Diagnostics) + Sync),
) -> Case {
    let began = Instant::now();
    let mut case = Case { file: file.to_path_buf(), verdicts: Vec::new(), error: None, seconds: 0.0 };
    let fail = |mut c: Case, d: &Diagnostics| {
        report(d);
        c.error = Some(d.items.iter().find(|d| d.is_error()).map_or("did not check".into(), |d| d.message.clone()));
        c.seconds = began.elapsed().as_secs_f64();
        c
    };
    let (sets, until) = match super::quick_sets(file, sets, t.quick) {
        Ok(v) => v,
        Err(d) => return fail(case, &d),
    };
    let lowered = match super::pipeline(file, &sets, opts) {
        Ok((l, _)) => l,
        Err(d) => return fail(case, &d),
    };
    // `scenarios/stress/kilometre.sdpd` runs in `OUT/stress_kilometre`.
    let stem = file.with_extension("");
    let parts: Vec<String> = stem
        .components()
        .filter_map(|c| match c {
            std::path::Component::Normal(p) => Some(p.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect();
    let name = parts[parts.len().saturating_sub(2)..].join("_");
    let out = t.out.join(name);
    let ro = crate::run::RunOptions {
        out: out.clone(),
        threads,
        progress: false,
        snapshots: true,
        file: file.display().to_string(),
        until,
        resume: false,
        started: None,
        quick: t.quick,
    };
    let expect = match &lowered {
        crate::AnyLowered::D2(l) => l.expect.clone(),
        crate::AnyLowered::D3(l) => l.expect.clone(),
    };
    match crate::run::run(&lowered, &ro) {
        Ok(outcome) => {
            case.verdicts = outcome.report.expectations.clone();
            if let (true, Some(e)) = (t.bless, &expect) {
                for m in e.matches(t.quick) {
                    let stored = m.path.parent().map_or(Ok(()), std::fs::create_dir_all);
                    if let Err(err) = stored.and_then(|_| std::fs::copy(out.join(m.output()), &m.path).map(|_| ())) {
                        case.error = Some(format!("cannot store {}: {err}", m.path.display()));
                    }
                }
                case.verdicts = crate::expect::evaluate(e, &outcome.report, &out, t.quick);
            }
        }
        Err(d) => case.error = Some(d.message),
    }
    case.seconds = began.elapsed().as_secs_f64();
    case
}

/// Runs the tests; exit 0 when every one passes, 3 when an expectation fails, 1 when a scenario
/// does not check or run.
pub fn test(
    t: &TestOptions,
    sets: &[(String, String)],
    opts: &LowerOptions,
    report: &(dyn Fn(&Diagnostics) + Sync),
) -> ExitCode {
    let files = match scenario_files(t.paths) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let (tests, without): (Vec<PathBuf>, Vec<PathBuf>) = files.into_iter().partition(|f| has_expect(f));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = if t.jobs > 0 { t.jobs } else { cores }.clamp(1, tests.len().max(1));
    // Each scenario on its share of the cores: runs are bit-identical for any thread count.
    let threads = (cores / jobs).max(1);
    let mode = if t.quick { "quick" } else { "full" };
    eprintln!("running {} scenarios ({mode}, {jobs} at once, {threads} thread(s) each)", tests.len());
    let began = Instant::now();
    let next = AtomicUsize::new(0);
    let cases: Mutex<Vec<Case>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(file) = tests.get(i) else { break };
                let case = run_case(file, t, sets, opts, threads, report);
                print_case(&case, t.verbose);
                if let Ok(mut c) = cases.lock() {
                    c.push(case);
                }
            });
        }
    });
    let mut cases = cases.into_inner().unwrap_or_default();
    cases.sort_by(|a, b| a.file.cmp(&b.file));
    let passed = cases.iter().filter(|c| c.passed()).count();
    let failed = cases.len() - passed;
    let seconds = began.elapsed().as_secs_f64();
    if t.markdown {
        outln!("{}", markdown(&cases));
    }
    if let Some(path) = t.junit {
        if let Err(e) = crate::io::write_atomic(path, &junit(&cases, seconds)) {
            eprintln!("error: cannot write {}: {e}", path.display());
        }
    }
    if !without.is_empty() && t.verbose {
        for f in &without {
            outln!("no expect block: {}", f.display());
        }
    }
    outln!(
        "test result: {}. {passed} passed, {failed} failed; {} file(s) without an expect block; {seconds:.1} s",
        if failed == 0 { "ok" } else { "FAILED" },
        without.len()
    );
    if cases.iter().any(|c| c.error.is_some()) {
        ExitCode::from(1)
    } else if failed > 0 {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    }
}

fn print_case(c: &Case, verbose: bool) {
    let status = if c.passed() { "ok" } else { "FAILED" };
    let mut text = format!("test {} ... {status} ({:.1} s)\n", c.file.display(), c.seconds);
    if let Some(e) = &c.error {
        text.push_str(&format!("    error: {e}\n"));
    }
    for v in c.verdicts.iter().filter(|v| verbose || !v.passed) {
        text.push_str(&format!("    {}\n", v.line()));
    }
    out!("{text}");
}

fn markdown(cases: &[Case]) -> String {
    let mut o = String::from("| scenario | expectation | found | | wall s |\n|---|---|---|---|---|\n");
    for c in cases {
        let name = c.file.display();
        if let Some(e) = &c.error {
            o.push_str(&format!("| `{name}` | runs | {} | **error** | {:.1} |\n", e.replace('|', "\\|"), c.seconds));
        }
        for (k, v) in c.verdicts.iter().enumerate() {
            let wall = if k == 0 { format!("{:.1}", c.seconds) } else { String::new() };
            let status = match (v.skipped, v.passed) {
                (true, _) => "skipped",
                (false, true) => "ok",
                (false, false) => "**FAILED**",
            };
            o.push_str(&format!(
                "| `{name}` | `{}` | {} | {status} | {wall} |\n",
                v.expectation.replace('|', "\\|"),
                v.found.replace('|', "\\|")
            ));
        }
    }
    o
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn junit(cases: &[Case], seconds: f64) -> String {
    let tests: usize = cases.iter().map(|c| c.verdicts.len().max(1)).sum();
    let failures: usize = cases.iter().map(|c| c.verdicts.iter().filter(|v| !v.passed).count()).sum();
    let errors = cases.iter().filter(|c| c.error.is_some()).count();
    let mut o = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"sdpd test\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{seconds:.3}\">\n"
    );
    for c in cases {
        let name = xml(&c.file.display().to_string());
        let n = c.verdicts.len().max(1);
        let f = c.verdicts.iter().filter(|v| !v.passed).count();
        o.push_str(&format!(
            "  <testsuite name=\"{name}\" tests=\"{n}\" failures=\"{f}\" errors=\"{}\" time=\"{:.3}\">\n",
            usize::from(c.error.is_some()),
            c.seconds
        ));
        if let Some(e) = &c.error {
            o.push_str(&format!(
                "    <testcase classname=\"{name}\" name=\"runs\"><error message=\"{}\"/></testcase>\n",
                xml(e)
            ));
        }
        for v in &c.verdicts {
            let case = format!("    <testcase classname=\"{name}\" name=\"{}\"", xml(&v.expectation));
            if v.skipped {
                o.push_str(&format!("{case}><skipped message=\"{}\"/></testcase>\n", xml(&v.found)));
            } else if v.passed {
                o.push_str(&format!("{case}/>\n"));
            } else {
                o.push_str(&format!("{case}><failure message=\"{}\"/></testcase>\n", xml(&v.found)));
            }
        }
        o.push_str("  </testsuite>\n");
    }
    o.push_str("</testsuites>\n");
    o
}

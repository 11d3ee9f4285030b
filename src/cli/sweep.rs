//! `sdpd sweep`: one scenario at several values of a binding, with error, cost and observed order.

use super::pipeline;
use crate::run::{run, RunOptions};
use crate::{Diagnostics, LowerOptions};
use std::fmt::Write;
use std::path::Path;
use std::process::ExitCode;

/// Splits `NAME=[a, b, c]` at top-level commas.
pub fn parse_vary(vary: &str) -> Option<(String, Vec<String>)> {
    let (name, list) = vary.split_once('=')?;
    let list = list.trim().strip_prefix('[')?.strip_suffix(']')?;
    let mut items = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for c in list.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            _ => {}
        }
        if c == ',' && depth == 0 {
            items.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(c);
        }
    }
    if !cur.trim().is_empty() {
        items.push(cur.trim().to_string());
    }
    let name = name.trim().to_string();
    (!name.is_empty() && !items.is_empty()).then_some((name, items))
}

/// One run of a sweep: its values of each varied binding, spacing and report.
struct Row {
    values: Vec<String>,
    spacing: f64,
    report: crate::io::report::Report,
}

/// Every combination of the `--vary` lists, the first varying slowest.
fn combinations(lists: &[(String, Vec<String>)]) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vec![Vec::new()];
    for (_, values) in lists {
        out = out
            .iter()
            .flat_map(|prefix| values.iter().map(move |v| [prefix.clone(), vec![v.clone()]].concat()))
            .collect();
    }
    out
}

/// A peer's figures from `--peers FILE`: CSV lines `name, wall time in s, relative error` (a
/// header line and `#` comments skipped), one series per name.
pub fn read_peers(text: &str) -> Result<Vec<crate::io::plot::WorkSeries>, String> {
    let mut series: Vec<crate::io::plot::WorkSeries> = Vec::new();
    let mut first = true;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let header = std::mem::replace(&mut first, false);
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let nums = (f.len() >= 3).then(|| (f[1].parse::<f64>(), f[2].parse::<f64>()));
        let (wall, err) = match nums {
            Some((Ok(w), Ok(e))) if w > 0.0 && e > 0.0 && w.is_finite() && e.is_finite() => (w, e),
            // The first line may name the columns.
            _ if header => continue,
            _ => {
                return Err(format!(
                    "line {}: expected `name, wall time (s), relative error` with positive numbers, got `{line}`",
                    n + 1
                ))
            }
        };
        let label = f.get(3).map(|s| s.to_string()).unwrap_or_default();
        let k = series_index(&mut series, f[0], true);
        series[k].points.push((wall, err, label));
    }
    Ok(series)
}

/// The index of the series called `name`, appended (empty) if there is none yet.
fn series_index(series: &mut Vec<crate::io::plot::WorkSeries>, name: &str, peer: bool) -> usize {
    series.iter().position(|s| s.name == name).unwrap_or_else(|| {
        series.push(crate::io::plot::WorkSeries { name: name.to_string(), points: Vec::new(), peer });
        series.len() - 1
    })
}

/// What `sdpd sweep` was asked.
pub(super) struct SweepOptions<'a> {
    pub file: &'a Path,
    pub vary: &'a [String],
    pub out: &'a Path,
    pub threads: usize,
    pub until: Option<f64>,
    pub peers: Option<&'a Path>,
}

pub(super) fn sweep(
    o: &SweepOptions<'_>,
    sets: &[(String, String)],
    opts: &LowerOptions,
    report: &dyn Fn(&Diagnostics),
) -> ExitCode {
    let mut lists = Vec::new();
    for v in o.vary {
        let Some(parsed) = parse_vary(v) else {
            eprintln!("error: --vary expects NAME=[V1, V2, ...], e.g. --vary 'spacing=[L/20, L/40, L/80]', got `{v}`");
            return ExitCode::from(2);
        };
        lists.push(parsed);
    }
    let peers = match o.peers.map(|p| (p, std::fs::read_to_string(p))) {
        None => Vec::new(),
        Some((p, Err(e))) => {
            eprintln!("error: cannot read the peers file {}: {e}", p.display());
            return ExitCode::from(2);
        }
        Some((p, Ok(text))) => match read_peers(&text) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {}: {e}", p.display());
                return ExitCode::from(2);
            }
        },
    };
    let names: Vec<String> = lists.iter().map(|l| l.0.clone()).collect();
    let mut rows = Vec::new();
    for (k, values) in combinations(&lists).into_iter().enumerate() {
        let mut s: Vec<(String, String)> = sets.to_vec();
        s.extend(names.iter().cloned().zip(values.iter().cloned()));
        let what: Vec<String> = names.iter().zip(&values).map(|(n, v)| format!("{n} = {v}")).collect();
        let what = what.join(", ");
        let lowered = match pipeline(o.file, &s, opts) {
            Ok((l, _)) => l,
            Err(d) => {
                report(&d);
                return ExitCode::from(1);
            }
        };
        let spacing = match &lowered {
            crate::AnyLowered::D2(l) => l.spacing,
            crate::AnyLowered::D3(l) => l.spacing,
        };
        let ro = RunOptions {
            out: o.out.join(format!("run{k}")),
            threads: o.threads,
            progress: false,
            snapshots: false,
            file: o.file.display().to_string(),
            until: o.until,
            resume: false,
            started: None,
            quick: false,
        };
        let outcome = match run(&lowered, &ro) {
            Ok(o) => o,
            Err(d) => {
                eprintln!("{}: {}", d.code.as_str(), d.message);
                return ExitCode::from(1);
            }
        };
        if let Some(d) = &outcome.failure {
            eprintln!("{what}: {}: {}", d.code.as_str(), d.message);
        }
        let r = outcome.report;
        eprintln!("{what}: {} particles, {} steps, {:.2} s", r.particles.total, r.steps, r.wall_time_s);
        rows.push(Row { values, spacing, report: r });
    }
    let (table, csv, mut series) = tables(&names, &rows, o.file);
    out!("{table}");
    series.extend(peers);
    if std::fs::create_dir_all(o.out).is_err()
        || std::fs::write(o.out.join("sweep.csv"), csv).is_err()
        || crate::io::plot::work_precision(&o.out.join("work_precision.svg"), "error against wall time", &series)
            .is_err()
    {
        eprintln!("error: cannot write the sweep outputs in {}", o.out.display());
        return ExitCode::from(1);
    }
    outln!("wrote {}/sweep.csv and {}/work_precision.svg", o.out.display(), o.out.display());
    let last = names.last().cloned().unwrap_or_default();
    let flat: Vec<(String, f64, crate::io::report::Report)> =
        rows.iter().map(|r| (r.values.join(", "), r.spacing, r.report.clone())).collect();
    if rows.iter().any(|r| r.report.thermal.is_some()) && thermal_table(&last, &flat, o.out).is_err() {
        eprintln!("error: cannot write the thermal sweep outputs in {}", o.out.display());
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

/// The table, the CSV and the work-precision series: one series per combination of all but the
/// last varied binding, its points labelled by the last one's value; the observed order between
/// consecutive points of a series from their spacings.
fn tables(names: &[String], rows: &[Row], file: &Path) -> (String, String, Vec<crate::io::plot::WorkSeries>) {
    let mut table = String::new();
    let mut csv = names.join(",") + ",spacing,particles,steps,dt,wall_s,l2_rel,max_rel,order\n";
    let head: String = names.iter().map(|n| format!("{n:<12} ")).collect();
    let _ = writeln!(
        table,
        "{head}{:>10} {:>9} {:>8} {:>10} {:>8} {:>10} {:>9} {:>6}",
        "spacing m", "particles", "steps", "dt s", "wall s", "L2 error", "max err", "order"
    );
    let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut series: Vec<crate::io::plot::WorkSeries> = Vec::new();
    let mut prev: Option<(usize, f64, f64)> = None;
    for r in rows {
        let (key, label) = r.values.split_at(r.values.len().saturating_sub(1));
        let key = if key.is_empty() { stem.clone() } else { key.join(", ") };
        let k = series_index(&mut series, &key, false);
        let rep = &r.report;
        let e = rep.final_error.as_ref().and_then(|e| e.l2_rel);
        let order = match (prev, e) {
            (Some((pk, pdx, pe)), Some(e)) if pk == k && e > 0.0 && pe > 0.0 && pdx != r.spacing => {
                Some((pe / e).ln() / (pdx / r.spacing).ln())
            }
            _ => None,
        };
        if let Some(e) = e {
            prev = Some((k, r.spacing, e));
            series[k].points.push((rep.wall_time_s, e, label.join(", ")));
        }
        let f = |x: Option<f64>, p: usize| x.map(|x| format!("{x:.p$}")).unwrap_or_else(|| "-".into());
        let vals: String = r.values.iter().map(|v| format!("{v:<12} ")).collect();
        let _ = writeln!(
            table,
            "{vals}{:>10.3e} {:>9} {:>8} {:>10.3e} {:>8.2} {:>9}% {:>8}% {:>6}",
            r.spacing,
            rep.particles.total,
            rep.steps,
            rep.time_step.min,
            rep.wall_time_s,
            f(e.map(|x| 100.0 * x), 4),
            f(rep.final_error.as_ref().map(|e| 100.0 * e.max_rel), 3),
            f(order, 2)
        );
        let _ = writeln!(
            csv,
            "{},{:e},{},{},{:e},{},{},{},{}",
            r.values.join(","),
            r.spacing,
            rep.particles.total,
            rep.steps,
            rep.time_step.min,
            rep.wall_time_s,
            e.map(|x| x.to_string()).unwrap_or_default(),
            rep.final_error.as_ref().map(|e| e.max_rel.to_string()).unwrap_or_default(),
            order.map(|x| x.to_string()).unwrap_or_default()
        );
    }
    (table, csv, series)
}

/// With `thermal`: the kinetic temperature, the velocity distribution's moments and the mean
/// squared speed per run (`thermal.csv`), and `T_kin/T` against the step (`thermal.svg`).
fn thermal_table(name: &str, rows: &[(String, f64, crate::io::report::Report)], out: &Path) -> Result<(), String> {
    let mut table = String::new();
    let mut csv = String::from("value,spacing,mass,dt,t_kin_ratio,t_kin_ratio_error,variance_ratio,excess_kurtosis,mean_square_speed,density_mode_ratio\n");
    let _ = writeln!(
        table,
        "{:<12} {:>10} {:>10} {:>10} {:>16} {:>9} {:>11} {:>12}",
        name, "mass kg", "dt s", "T_kin/T", "<u_x^2> m/kT", "kurtosis", "<|u|^2>", "density mode"
    );
    let mut points = Vec::new();
    for (v, dx, r) in rows {
        let Some(t) = &r.thermal else { continue };
        let mass = t.particle_mass;
        let density = t.modes.iter().find(|m| m.kind == "density" && m.n == 1).map_or(f64::NAN, |m| m.variance_ratio);
        let _ = writeln!(
            table,
            "{:<12} {:>10.3e} {:>10.3e} {:>8.4} ± {:.4} {:>9.4} {:>11.4} {:>11.3e} {:>12.3}",
            v,
            mass,
            r.time_step.max,
            t.t_kin_ratio,
            t.t_kin_ratio_error,
            t.variance_ratio[0],
            t.excess_kurtosis[0],
            t.mean_square_speed,
            density
        );
        let _ = writeln!(
            csv,
            "{v},{dx:e},{mass:e},{:e},{},{},{},{},{:e},{}",
            r.time_step.max,
            t.t_kin_ratio,
            t.t_kin_ratio_error,
            t.variance_ratio[0],
            t.excess_kurtosis[0],
            t.mean_square_speed,
            density
        );
        points.push((r.time_step.max, t.t_kin_ratio));
    }
    out!("{table}");
    std::fs::write(out.join("thermal.csv"), csv).map_err(|e| e.to_string())?;
    let span =
        (points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min), points.iter().map(|p| p.0).fold(0.0, f64::max));
    crate::io::plot::lines(
        &out.join("thermal.svg"),
        "time-averaged kinetic temperature against the time step",
        "dt (s)",
        "T_kin / T",
        &[("sdpd".into(), points), ("T".into(), vec![(span.0, 1.0), (span.1, 1.0)])],
    )?;
    outln!("wrote {}/thermal.csv and {}/thermal.svg", out.display(), out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn vary_lists_split_at_top_level_commas() {
        let (n, v) = super::parse_vary("spacing=[L/20, L/40, (1 mm, 2 mm)]").unwrap();
        assert_eq!(n, "spacing");
        assert_eq!(v, ["L/20", "L/40", "(1 mm, 2 mm)"]);
        assert!(super::parse_vary("spacing=L/20").is_none());
    }

    #[test]
    fn combinations_vary_the_last_list_fastest() {
        let lists = vec![
            ("integrator".to_string(), vec!["verlet".to_string(), "splitting".to_string()]),
            ("spacing".to_string(), vec!["L/20".to_string(), "L/40".to_string()]),
        ];
        let c = super::combinations(&lists);
        assert_eq!(c, [["verlet", "L/20"], ["verlet", "L/40"], ["splitting", "L/20"], ["splitting", "L/40"]]);
    }

    #[test]
    fn peers_read_one_series_per_name_and_refuse_bad_lines() {
        let text = "# measured on 2 cores\nname,wall_s,error\nLAMMPS RHEO, 12, 5.3e-4, L/40\nLAMMPS SPH, 1.2, 0.087\nLAMMPS RHEO, 40, 2e-4\n";
        let s = super::read_peers(text).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].name, "LAMMPS RHEO");
        assert_eq!(s[0].points, [(12.0, 5.3e-4, "L/40".to_string()), (40.0, 2e-4, String::new())]);
        assert!(s.iter().all(|s| s.peer));
        let e = super::read_peers("a, 1, 0.1\nb, fast, 0.2\n").unwrap_err();
        assert!(e.starts_with("line 2:"), "{e}");
    }
}

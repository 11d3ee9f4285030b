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

#[allow(clippy::too_many_arguments)]
pub(super) fn sweep(
    file: &Path,
    vary: &str,
    out: &Path,
    threads: usize,
    until: Option<f64>,
    sets: &[(String, String)],
    opts: &LowerOptions,
    report: &dyn Fn(&Diagnostics),
) -> ExitCode {
    let Some((name, values)) = parse_vary(vary) else {
        eprintln!("error: --vary expects NAME=[V1, V2, ...], e.g. --vary 'spacing=[L/20, L/40, L/80]'");
        return ExitCode::from(2);
    };
    let mut rows = Vec::new();
    for (k, v) in values.iter().enumerate() {
        let mut s: Vec<(String, String)> = sets.to_vec();
        s.push((name.clone(), v.clone()));
        let lowered = match pipeline(file, &s, opts) {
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
            out: out.join(format!("run{k}")),
            threads,
            progress: false,
            snapshots: false,
            file: file.display().to_string(),
            until,
        };
        let outcome = match run(&lowered, &ro) {
            Ok(o) => o,
            Err(d) => {
                eprintln!("{}: {}", d.code.as_str(), d.message);
                return ExitCode::from(1);
            }
        };
        if let Some(d) = &outcome.failure {
            eprintln!("{name} = {v}: {}: {}", d.code.as_str(), d.message);
        }
        let r = outcome.report;
        eprintln!("{name} = {v}: {} particles, {} steps, {:.2} s", r.particles.total, r.steps, r.wall_time_s);
        rows.push((v.clone(), spacing, r));
    }
    let mut table = String::new();
    let mut csv = String::from("value,spacing,particles,steps,dt,wall_s,l2_rel,max_rel,order\n");
    let _ = writeln!(
        table,
        "{:<12} {:>10} {:>9} {:>8} {:>10} {:>8} {:>10} {:>9} {:>6}",
        name, "spacing m", "particles", "steps", "dt s", "wall s", "L2 error", "max err", "order"
    );
    let mut prev: Option<(f64, f64)> = None;
    let mut points = Vec::new();
    for (v, dx, r) in &rows {
        let e = r.final_error.as_ref().and_then(|e| e.l2_rel);
        let order = match (prev, e) {
            (Some((pdx, pe)), Some(e)) if e > 0.0 && pe > 0.0 => Some((pe / e).ln() / (pdx / dx).ln()),
            _ => None,
        };
        if let Some(e) = e {
            prev = Some((*dx, e));
            points.push((r.wall_time_s, e));
        }
        let f = |x: Option<f64>, p: usize| x.map(|x| format!("{x:.p$}")).unwrap_or_else(|| "-".into());
        let _ = writeln!(
            table,
            "{:<12} {:>10.3e} {:>9} {:>8} {:>10.3e} {:>8.2} {:>9}% {:>8}% {:>6}",
            v,
            dx,
            r.particles.total,
            r.steps,
            r.time_step.min,
            r.wall_time_s,
            f(e.map(|x| 100.0 * x), 4),
            f(r.final_error.as_ref().map(|e| 100.0 * e.max_rel), 3),
            f(order, 2)
        );
        let _ = writeln!(
            csv,
            "{},{:e},{},{},{:e},{},{},{},{}",
            v,
            dx,
            r.particles.total,
            r.steps,
            r.time_step.min,
            r.wall_time_s,
            e.map(|x| x.to_string()).unwrap_or_default(),
            r.final_error.as_ref().map(|e| e.max_rel.to_string()).unwrap_or_default(),
            order.map(|x| x.to_string()).unwrap_or_default()
        );
    }
    out!("{table}");
    if std::fs::create_dir_all(out).is_err()
        || std::fs::write(out.join("sweep.csv"), csv).is_err()
        || crate::io::plot::loglog(
            &out.join("work_precision.svg"),
            "error against wall time",
            "wall time (s)",
            "relative L2 error",
            true,
            plotters::prelude::SeriesLabelPosition::UpperRight,
            &[(file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(), points)],
        )
        .is_err()
    {
        eprintln!("error: cannot write the sweep outputs in {}", out.display());
        return ExitCode::from(1);
    }
    outln!("wrote {}/sweep.csv and {}/work_precision.svg", out.display(), out.display());
    if rows.iter().any(|r| r.2.thermal.is_some()) && thermal_table(&name, &rows, out).is_err() {
        eprintln!("error: cannot write the thermal sweep outputs in {}", out.display());
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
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
}

//! `sdpd compare A B`: field-by-field comparison of two outputs (HDF5 snapshot files or JSON
//! reports), saying where they differ.

use std::path::Path;

/// The first differences found (at most `limit`), or an empty list when the outputs agree.
pub fn compare(a: &Path, b: &Path, rtol: f64, atol: f64, limit: usize) -> Result<Vec<String>, String> {
    let ext = |p: &Path| p.extension().and_then(|e| e.to_str()).unwrap_or("").to_string();
    match (ext(a).as_str(), ext(b).as_str()) {
        ("json", "json") => compare_json(a, b, rtol, atol, limit),
        ("h5", "h5") => compare_h5(a, b, rtol, atol, limit),
        (x, y) => Err(format!("cannot compare .{x} with .{y}: give two .h5 snapshot files or two .json reports")),
    }
}

fn close(x: f64, y: f64, rtol: f64, atol: f64) -> bool {
    x == y || (x - y).abs() <= atol + rtol * x.abs().max(y.abs()) || (x.is_nan() && y.is_nan())
}

/// Fields that measure the machine, not the simulation (and the verdicts, which a `matches`
/// expectation writes after comparing).
const VOLATILE: &[&str] =
    &["wall_time_s", "step_loop_s", "startup_s", "particle_steps_per_s", "wall_s", "threads", "file", "expectations"];

fn compare_json(a: &Path, b: &Path, rtol: f64, atol: f64, limit: usize) -> Result<Vec<String>, String> {
    let read = |p: &Path| -> Result<serde_json::Value, String> {
        let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        serde_json::from_str(&t).map_err(|e| format!("{}: {e}", p.display()))
    };
    let (va, vb) = (read(a)?, read(b)?);
    let mut out = Vec::new();
    walk(&va, &vb, "", rtol, atol, limit, &mut out);
    Ok(out)
}

fn walk(
    a: &serde_json::Value,
    b: &serde_json::Value,
    path: &str,
    rtol: f64,
    atol: f64,
    limit: usize,
    out: &mut Vec<String>,
) {
    use serde_json::Value;
    if out.len() >= limit {
        return;
    }
    let key = path.rsplit('.').next().unwrap_or("");
    if VOLATILE.contains(&key) {
        return;
    }
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => walk(u, v, &p, rtol, atol, limit, out),
                    _ if VOLATILE.contains(&k.as_str()) => {}
                    _ => out.push(format!("{p}: present in only one file")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                out.push(format!("{path}: {} entries vs {}", x.len(), y.len()));
                return;
            }
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                walk(u, v, &format!("{path}[{i}]"), rtol, atol, limit, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN));
            if !close(x, y, rtol, atol) {
                out.push(format!("{path}: {x:e} vs {y:e}"));
            }
        }
        (x, y) if x != y => out.push(format!("{path}: {x} vs {y}")),
        _ => {}
    }
}

#[cfg(feature = "hdf5")]
fn compare_h5(a: &Path, b: &Path, rtol: f64, atol: f64, limit: usize) -> Result<Vec<String>, String> {
    let sa = super::hdf5::read(a).map_err(|e| format!("{}: {e}", a.display()))?;
    let sb = super::hdf5::read(b).map_err(|e| format!("{}: {e}", b.display()))?;
    let mut out = Vec::new();
    if sa.len() != sb.len() {
        out.push(format!("{} steps vs {}", sa.len(), sb.len()));
    }
    for ((ga, ta, fa), (gb, tb, fb)) in sa.iter().zip(&sb) {
        if ga != gb {
            out.push(format!("step names differ: {ga} vs {gb}"));
        }
        if !close(*ta, *tb, rtol, atol) {
            out.push(format!("{ga}: TimeValue {ta:e} vs {tb:e}"));
        }
        for ((na, va), (nb, vb)) in fa.iter().zip(fb) {
            if out.len() >= limit {
                return Ok(out);
            }
            if na != nb {
                out.push(format!("{ga}: datasets differ: {na} vs {nb}"));
                continue;
            }
            if va.len() != vb.len() {
                out.push(format!("{ga}/{na}: {} values vs {}", va.len(), vb.len()));
                continue;
            }
            let bad: Vec<usize> = (0..va.len()).filter(|&i| !close(va[i], vb[i], rtol, atol)).collect();
            if let Some(&i) = bad.first() {
                out.push(format!(
                    "{ga}/{na}: {} of {} values differ; first at row {i}: {:e} vs {:e}",
                    bad.len(),
                    va.len(),
                    va[i],
                    vb[i]
                ));
            }
        }
        if fa.len() != fb.len() {
            out.push(format!("{ga}: {} datasets vs {}", fa.len(), fb.len()));
        }
    }
    out.truncate(limit);
    Ok(out)
}

#[cfg(not(feature = "hdf5"))]
fn compare_h5(_: &Path, _: &Path, _: f64, _: f64, _: usize) -> Result<Vec<String>, String> {
    Err("this build has no HDF5 support (built without the `hdf5` feature)".to_string())
}

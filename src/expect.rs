//! Evaluates a scene's `expect` block against its run: each bound on the report's figures (at the
//! end, or at every output of its window), the run's outcome, and the stored outputs it must
//! match. One [`Verdict`] per entry, in the report and on the command line.

use crate::io::report::{ErrorPoint, ProfileIntegral, Report};
use crate::lang::expect::{Bound, Expect, Measure, When};
use crate::solver::measure::DropShape;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The outcome of one expectation.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Verdict {
    /// The entry as written (`error < 0.5 % from 0.2 s`, `completes`, `matches "..."`).
    pub expectation: String,
    /// Whether the run shows it.
    pub passed: bool,
    /// The deciding value (the worst over a window), SI.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measured: Option<f64>,
    /// When it was measured, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at: Option<f64>,
    /// What was found, in the bound's unit, or why it could not be decided.
    pub found: String,
    /// Not evaluated in this run (a window past the end of a quick run).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub skipped: bool,
}

impl Verdict {
    /// `ok`/`FAILED`/`skipped` and the finding, for a line of output.
    pub fn line(&self) -> String {
        let status = match (self.skipped, self.passed) {
            (true, _) => "skipped",
            (false, true) => "ok",
            (false, false) => "FAILED",
        };
        format!("{}: {status} ({})", self.expectation, self.found)
    }
}

/// Every expectation of `e` for a run that wrote `report` (and its outputs in `out`); `quick`:
/// the quick run's bounds and stored outputs.
pub fn evaluate(e: &Expect, report: &Report, out: &Path, quick: bool) -> Vec<Verdict> {
    let mut v = vec![outcome(e, report)];
    for b in e.bounds(quick) {
        v.push(bound(b, report, quick));
    }
    for m in e.matches(quick) {
        let ours = out.join(m.output());
        let text = format!("matches \"{}\"", m.written);
        let verdict = |passed: bool, found: String| Verdict {
            expectation: text.clone(),
            passed,
            measured: None,
            at: None,
            found,
            skipped: false,
        };
        v.push(if !m.path.exists() {
            verdict(false, format!("{} is not stored yet: `sdpd test --bless` stores this run's", m.path.display()))
        } else {
            match crate::io::compare::compare(&ours, &m.path, m.rtol, m.atol, 3) {
                Ok(d) if d.is_empty() => verdict(true, format!("rtol {}, atol {}", m.rtol, m.atol)),
                Ok(d) => verdict(false, d.join("; ")),
                Err(err) => verdict(false, err),
            }
        });
    }
    v
}

fn outcome(e: &Expect, r: &Report) -> Verdict {
    let found = match (&r.failure_code, r.status.as_str()) {
        (Some(c), _) => format!("stopped with {c} at t = {:.4e} s", r.simulated_time),
        (None, s) => format!("{s} at t = {:.4e} s", r.simulated_time),
    };
    let (expectation, passed) = match &e.stops_with {
        Some((code, _)) => (format!("stops_with {code}"), r.failure_code.as_deref() == Some(code.as_str())),
        None => ("completes".to_string(), r.status == "completed"),
    };
    Verdict { expectation, passed, measured: None, at: Some(r.simulated_time), found, skipped: false }
}

/// A measure's value at every output, as `(t, value)`, from what the run records.
pub(crate) fn series(
    m: Measure,
    errors: &[ErrorPoint],
    interface: &[DropShape],
    integrals: &[ProfileIntegral],
    energy: &[crate::io::report::EnergyRatio],
) -> Vec<(f64, f64)> {
    let drop = |f: fn(&DropShape) -> f64| interface.iter().map(|s| (s.t, f(s))).collect();
    // A drop off the wall at an output has no cap: NaN there, which fails any bound.
    let sessile = |f: fn(&crate::solver::measure::Sessile) -> f64| {
        interface.iter().map(|s| (s.t, s.sessile.as_ref().map_or(f64::NAN, f))).collect()
    };
    match m {
        Measure::Error => errors.iter().filter_map(|e| e.l2_rel.map(|v| (e.t, v))).collect(),
        Measure::MaxError => errors.iter().map(|e| (e.t, e.max_rel)).collect(),
        Measure::LaplaceRatio => drop(|s| s.laplace_ratio),
        Measure::Deformation => drop(|s| s.deformation),
        Measure::RadiusSpread => drop(|s| s.radius_spread),
        Measure::SpuriousSpeed => drop(|s| s.spurious_speed),
        Measure::Drops => drop(|s| s.components as f64),
        Measure::ContactAngleError => sessile(|c| (c.contact_angle_deg - c.target_deg).abs().to_radians()),
        Measure::CapHeightError => sessile(|c| (c.height / c.exact_height - 1.0).abs()),
        Measure::CapBaseError => sessile(|c| (c.base / c.exact_base - 1.0).abs()),
        Measure::FluxMismatch => flux_mismatch(integrals),
        Measure::KineticEnergyRatio => energy.iter().filter_map(|e| e.ratio.map(|r| (e.t, r))).collect(),
        _ => Vec::new(),
    }
}

/// The largest relative difference of one value from their mean (NaN for a zero mean).
fn spread(values: &[f64]) -> f64 {
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let worst = values.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
    if mean != 0.0 {
        worst / mean.abs()
    } else {
        f64::NAN
    }
}

/// The largest deviation from Ghia's tables of the window's averaged flow, and the outputs averaged.
fn mean_centreline(c: &[crate::io::report::Centreline], when: &When) -> Option<(f64, usize)> {
    let inside: Vec<&crate::io::report::Centreline> = c.iter().filter(|p| when.covers(p.t)).collect();
    let first = inside.first()?;
    let mut worst: f64 = 0.0;
    for k in 0..first.deviation.len() {
        let values: Option<Vec<f64>> = inside.iter().map(|p| p.deviation.get(k).copied().flatten()).collect();
        let Some(values) = values else { return Some((f64::NAN, inside.len())) };
        worst = worst.max((values.iter().sum::<f64>() / values.len() as f64).abs());
    }
    Some((worst, inside.len()))
}

/// The velocity profiles' integrals (their sections' fluxes).
fn fluxes(integrals: &[ProfileIntegral]) -> impl Iterator<Item = &ProfileIntegral> {
    integrals.iter().filter(|p| p.profile.starts_with("profile_u."))
}

/// At each output time with two or more velocity profiles: the spread of their section fluxes.
fn flux_mismatch(integrals: &[ProfileIntegral]) -> Vec<(f64, f64)> {
    let integrals: Vec<&ProfileIntegral> = fluxes(integrals).collect();
    let mut out = Vec::new();
    for group in integrals.chunk_by(|a, b| a.t == b.t) {
        if group.len() >= 2 {
            let q: Vec<f64> = group.iter().map(|p| p.section_flux()).collect();
            out.push((group[0].t, spread(&q)));
        }
    }
    out
}

/// Each velocity profile's section flux averaged over the outputs `when` covers, their spread, and
/// the number of outputs.
fn mean_flux_mismatch(integrals: &[ProfileIntegral], when: &When) -> Option<(f64, usize)> {
    let mut sums: Vec<(&str, f64, usize)> = Vec::new();
    for p in fluxes(integrals).filter(|p| when.covers(p.t)) {
        match sums.iter_mut().find(|s| s.0 == p.profile) {
            Some(s) => {
                s.1 += p.section_flux();
                s.2 += 1;
            }
            None => sums.push((&p.profile, p.section_flux(), 1)),
        }
    }
    if sums.len() < 2 {
        return None;
    }
    let means: Vec<f64> = sums.iter().map(|s| s.1 / s.2 as f64).collect();
    Some((spread(&means), sums[0].2))
}

fn at_end(m: Measure, r: &Report) -> Option<f64> {
    let inv = &r.invariants;
    let thermal = r.thermal.as_ref();
    match m {
        Measure::Error => r.final_error.as_ref().and_then(|e| e.l2_rel),
        Measure::MassChange => Some(inv.mass_change.abs()),
        Measure::Momentum => Some(inv.momentum.iter().map(|p| p * p).sum::<f64>().sqrt()),
        Measure::MaxDensityError => Some(inv.max_density_error),
        Measure::KineticEnergy => Some(inv.kinetic_energy),
        Measure::EnergyDrift => r.energy_drift,
        Measure::TKinRatio => thermal.map(|t| t.t_kin_ratio),
        Measure::ExcessKurtosis => thermal.map(|t| t.excess_kurtosis.iter().map(|k| k.abs()).fold(0.0, f64::max)),
        Measure::DensityVarianceRatio => thermal.map(|t| t.density_variance_ratio),
        Measure::DropletsLeft => Some(r.droplets.as_ref().map_or(0, |d| d.left) as f64),
        // No droplet reached the outlet: nothing measured, which fails the bound.
        Measure::DropletVolumeChange => Some(r.droplets.as_ref().and_then(|d| d.max_volume_change).unwrap_or(f64::NAN)),
        Measure::Steps => Some(r.steps as f64),
        Measure::SimulatedTime => Some(r.simulated_time),
        _ => series(m, &r.errors, &r.interface, &r.profile_integrals, &r.kinetic_energy_ratio).last().map(|p| p.1),
    }
}

/// The bound's value in its own unit.
pub(crate) fn show(b: &Bound, v: f64) -> String {
    if b.measure.is_count() && v.is_finite() {
        return format!("{v:.0}");
    }
    let (factor, unit) = &b.shown;
    let x = v / factor;
    let number = if x == 0.0 || (1e-3..1e4).contains(&x.abs()) { format!("{x:.4}") } else { format!("{x:.4e}") };
    if unit.is_empty() {
        number
    } else {
        format!("{number} {unit}")
    }
}

/// The worst point of `points` for `b` (NaN first: it never holds).
pub(crate) fn worst(b: &Bound, points: &[(f64, f64)]) -> Option<(f64, f64)> {
    points.iter().copied().fold(None, |w: Option<(f64, f64)>, p| match w {
        Some(w) if w.1.is_nan() => Some(w),
        _ if p.1.is_nan() => Some(p),
        None => Some(p),
        Some(w) => Some(if (b.above && p.1 < w.1) || (!b.above && p.1 > w.1) { p } else { w }),
    })
}

fn bound(b: &Bound, r: &Report, quick: bool) -> Verdict {
    // The deciding value, when it was taken, and what to say of it.
    let decided = match b.when {
        When::End => at_end(b.measure, r).map(|x| (x, r.simulated_time, format!("{} at the end", show(b, x)))),
        When::Window { .. } if b.measure == Measure::MeanMaxError => mean_centreline(&r.centreline, &b.when)
            .map(|(x, n)| (x, r.simulated_time, format!("{} for the flow averaged over {n} output(s)", show(b, x)))),
        When::Window { .. } if b.measure == Measure::MeanFluxMismatch => {
            mean_flux_mismatch(&r.profile_integrals, &b.when).map(|(x, n)| {
                (x, r.simulated_time, format!("{} between the fluxes averaged over {n} output(s)", show(b, x)))
            })
        }
        When::Window { .. } => {
            let points: Vec<(f64, f64)> =
                series(b.measure, &r.errors, &r.interface, &r.profile_integrals, &r.kinetic_energy_ratio)
                    .into_iter()
                    .filter(|p| b.when.covers(p.0))
                    .collect();
            worst(b, &points).map(|(t, x)| {
                let which = if b.above { "smallest" } else { "largest" };
                (x, t, format!("{which} {} at t = {t:.4e} s, over {} output(s)", show(b, x), points.len()))
            })
        }
    };
    let mut v = Verdict {
        expectation: b.text.clone(),
        passed: false,
        measured: None,
        at: None,
        found: String::new(),
        skipped: false,
    };
    match (decided, b.when) {
        (Some((x, at, found)), _) => {
            v.measured = Some(x);
            v.at = Some(at);
            v.passed = b.holds(x);
            v.found = found;
        }
        (None, When::Window { from, .. }) if quick && from > r.simulated_time => {
            v.skipped = true;
            v.passed = true;
            v.found = format!("the quick run ends at t = {:.4e} s, before the window", r.simulated_time);
        }
        (None, When::Window { .. }) => v.found = "no output in the window".into(),
        (None, When::End) => v.found = "not measured in this run".into(),
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integral(profile: &str, t: f64, flux: f64) -> ProfileIntegral {
        ProfileIntegral { profile: profile.into(), t, integral: 0.0, flux: Some(flux) }
    }

    /// Two sections whose fluxes oscillate out of phase by ±2% around the same mean: each output
    /// differs by 2%, their time averages agree.
    #[test]
    fn the_mean_flux_mismatch_averages_the_sections_over_the_window() {
        let mut v = Vec::new();
        for k in 0..10 {
            let t = 0.1 * k as f64;
            let s = if k % 2 == 0 { 0.02 } else { -0.02 };
            v.push(integral("profile_u.x_y", t, 1.0 + s));
            v.push(integral("profile_u.x_y_2", t, 1.0 - s));
            // Not a velocity profile: not a flux.
            v.push(ProfileIntegral { profile: "profile_rho_x".into(), t, integral: 5.0, flux: None });
        }
        let each = flux_mismatch(&v);
        assert!(each.iter().all(|p| (p.1 - 0.02).abs() < 1e-12), "{each:?}");
        let (m, n) = mean_flux_mismatch(&v, &When::Window { from: 0.0, to: 0.9 }).unwrap();
        assert_eq!(n, 10);
        assert!(m < 1e-12, "{m}");
        // An odd count of outputs leaves one oscillation unpaired: 2% / 3 outputs.
        let (m, n) = mean_flux_mismatch(&v, &When::Window { from: 0.0, to: 0.2 }).unwrap();
        assert_eq!(n, 3);
        assert!((m - 0.02 / 3.0).abs() < 1e-12, "{m}");
        assert!(mean_flux_mismatch(&v, &When::Window { from: 2.0, to: 3.0 }).is_none());
        // A window to the end (`from T`): only the outputs from T on.
        let (_, n) = mean_flux_mismatch(&v, &When::Window { from: 0.5, to: f64::INFINITY }).unwrap();
        assert_eq!(n, 5);
    }
}

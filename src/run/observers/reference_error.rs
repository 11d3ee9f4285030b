//! The flow's error against its exact solution at every output: the instantaneous profile, or,
//! with thermal noise, the rows' time average (see [`measure::AveragedProfileError`]).

use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::physics::reference::{self, peak_speed, ReferenceKind};
use crate::run::observer::{decode, encode, Ctx, Observer};
use crate::run::record::Record;
use crate::solver::{measure, Simulation};

/// The error against a reference flow.
pub(crate) struct ReferenceError {
    kind: ReferenceKind,
    averaged: Option<measure::AveragedProfileError>,
}

impl ReferenceError {
    /// Against `kind`; averaged over time from `average_from` (s) where the flow is noisy.
    /// `sim`: the whole state at the start, which an averaged error needs (`average_from`).
    pub(crate) fn new<V: Vector>(sim: Option<&Simulation<V>>, kind: ReferenceKind, average_from: Option<f64>) -> Self {
        // An exact field is compared particle by particle, noisy or not.
        let average_from = average_from.filter(|_| !matches!(kind, ReferenceKind::Exact { .. }));
        let averaged = average_from.and_then(|from| sim.map(|s| measure::AveragedProfileError::new(s, from)));
        ReferenceError { kind, averaged }
    }
}

impl<V: Vector> Observer<V> for ReferenceError {
    fn samples_steps(&self) -> bool {
        self.averaged.is_some()
    }

    fn on_step(&mut self, sim: &Simulation<V>, _record: &Record, _stepping_s: f64) {
        if let Some(a) = self.averaged.as_mut() {
            a.sample(sim, &self.kind);
        }
    }

    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        if let ReferenceKind::Ghia { reynolds, lid_speed, size } = self.kind {
            // Against the tables: the largest deviation over the lid speed (`max_error`) and
            // their RMS (`error`) at this output; the samples kept for window averages.
            let samples = measure::ghia_samples(sim, reynolds, size);
            let deviation = reference::ghia_deviation(reynolds, lid_speed, &samples);
            let (max, rms) = reference::largest_and_rms(&deviation);
            cx.record.push_error(
                measure::ProfileError { t: sim.time, l2_rel: Some(rms), max_rel: max },
                "not measurable (no fluid at a table point)",
            );
            cx.record.centreline.push(crate::io::report::Centreline { t: sim.time, deviation });
            return Ok(());
        }
        if let ReferenceKind::Exact { velocity, .. } = &self.kind {
            let ratio = measure::energy_ratio(sim, velocity);
            cx.record.energy_ratio.push(crate::io::report::EnergyRatio { t: sim.time, ratio });
        }
        let err = match &self.averaged {
            // With noise, the rows' time average against the exact flow, once there is one.
            Some(a) => peak_speed(&self.kind).and_then(|p| a.error(sim.time, p)),
            None => measure::profile_error(sim, &self.kind),
        };
        if let Some(e) = err {
            cx.record.push_error(e, "not measurable (no fluid near the profile)");
        }
        Ok(())
    }

    fn save(&self) -> Result<Vec<u8>, String> {
        encode(&self.averaged)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.averaged = decode(bytes)?;
        Ok(())
    }
}

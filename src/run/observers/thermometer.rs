//! With thermal noise: the kinetic temperature sampled every step, its running average against
//! the bath's `T` (the reference error of an `equipartition` scene), the velocity distribution,
//! and `temperature.csv`, `velocities.csv` and their plots at the end.

use crate::io::{plot, Snapshot};
use crate::lang::diagnostics::Diagnostic;
use crate::lower::Plot;
use crate::math::Vector;
use crate::run::observer::{decode, encode, output_error, write_file, Ctx, Observer};
use crate::run::record::Record;
use crate::solver::fluctuations::Thermometer as Gauge;
use crate::solver::{measure, Simulation};

/// The thermometer.
pub(crate) struct Thermometer {
    gauge: Gauge,
    /// Whether the temperature is the scene's reference (an `equipartition` reference).
    is_reference: bool,
}

impl Thermometer {
    /// Against `temperature` (K) up to `until` (s).
    pub(crate) fn new<V: Vector>(sim: &Simulation<V>, temperature: f64, until: f64, is_reference: bool) -> Self {
        Thermometer { gauge: Gauge::new(sim, temperature, until), is_reference }
    }

    /// When the averages begin, s.
    pub(crate) fn warmup(&self) -> f64 {
        self.gauge.warmup()
    }
}

impl<V: Vector> Observer<V> for Thermometer {
    fn samples_steps(&self) -> bool {
        true
    }

    fn on_step(&mut self, sim: &Simulation<V>, _record: &Record, _stepping_s: f64) {
        self.gauge.sample(sim);
    }

    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let point = self.gauge.output(sim.time);
        // The running average's deviation from T, once there is one.
        if self.is_reference && point.average.is_finite() {
            let e = (self.gauge.ratio() - 1.0).abs();
            cx.record
                .push_error(measure::ProfileError { t: sim.time, l2_rel: Some(e), max_rel: e }, "not measurable yet");
        }
        cx.record.thermal = Some(self.gauge.report(sim));
        Ok(())
    }

    /// The files come from the report of the last output (the thermometer is not sampled after it).
    fn finish(&mut self, _sim: &Simulation<V>, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let Some(report) = cx.record.thermal.clone() else { return Ok(()) };
        let (l, out, origin) = (cx.l, cx.out, cx.l.run.origin);
        let mut csv = String::from("t,t_kin,average\n");
        for p in &report.series {
            csv.push_str(&format!("{:.10e},{:.10e},{:.10e}\n", p.t, p.t_kin, p.average));
        }
        write_file(out, "temperature.csv", &csv, origin)?;
        cx.record.outputs.push("temperature.csv".into());
        let hist = self.gauge.histogram();
        let mut csv = String::from("u_over_thermal_speed,measured,maxwell_boltzmann\n");
        for (x, m, mb) in &hist {
            csv.push_str(&format!("{x:.6e},{m:.10e},{mb:.10e}\n"));
        }
        write_file(out, "velocities.csv", &csv, origin)?;
        cx.record.outputs.push("velocities.csv".into());
        if l.output.plots.contains(&Plot::Temperature) {
            let path = out.join("temperature.svg");
            let t = report.temperature;
            let span = (report.series.first().map_or(0.0, |p| p.t), report.series.last().map_or(0.0, |p| p.t));
            plot::lines(
                &path,
                &format!("{}: kinetic temperature (average from t = {:.3e} s)", l.name, report.averaged_from),
                "t (s)",
                "T (K)",
                &[
                    ("T_kin".into(), report.series.iter().map(|p| (p.t, p.t_kin)).collect()),
                    ("running average".into(), report.series.iter().map(|p| (p.t, p.average)).collect()),
                    ("T".into(), vec![(span.0, t), (span.1, t)]),
                ],
            )
            .map_err(|e| output_error(&path, e, origin))?;
            cx.record.outputs.push("temperature.svg".into());
        }
        if l.output.plots.contains(&Plot::Velocities) {
            let path = out.join("velocities.svg");
            plot::lines(
                &path,
                &format!("{}: velocity components (excess kurtosis {:.3})", l.name, report.excess_kurtosis[0]),
                "u / sqrt(k_B T / m)",
                "probability density",
                &[
                    ("sdpd".into(), hist.iter().map(|h| (h.0, h.1)).collect()),
                    ("Maxwell-Boltzmann".into(), hist.iter().map(|h| (h.0, h.2)).collect()),
                ],
            )
            .map_err(|e| output_error(&path, e, origin))?;
            cx.record.outputs.push("velocities.svg".into());
        }
        Ok(())
    }

    fn save(&self) -> Result<Vec<u8>, String> {
        encode(&self.gauge)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.gauge = decode(bytes)?;
        Ok(())
    }
}

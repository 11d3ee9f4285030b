//! `plot energy`: the energy budget at every output (`energy.csv`, `energy.svg`) and its drift in
//! the report.

use crate::io::{plot, Snapshot};
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{output_error, write_file, Ctx, Observer};
use crate::solver::energy::EnergyPoint;
use crate::solver::Simulation;

/// The energy budget (the simulation tracks it; this output records and draws it).
pub(crate) struct Energy;

impl<V: Vector> Observer<V> for Energy {
    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        if let Some(e) = sim.energy_point() {
            cx.record.energy.push(e);
            write_file(cx.out, "energy.csv", &csv(&cx.record.energy), cx.l.run.origin)?;
        }
        Ok(())
    }

    fn finish(&mut self, _sim: &Simulation<V>, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let points = &cx.record.energy;
        let Some(e0) = points.first() else { return Ok(()) };
        let path = cx.out.join("energy.svg");
        let series = |name: &str, f: &dyn Fn(&EnergyPoint) -> f64| {
            (name.to_string(), points.iter().map(|e| (e.t, f(e))).collect::<Vec<_>>())
        };
        let (pot0, tot0) = (e0.potential, e0.total);
        let unit = if V::DIM == 2 { "J/m" } else { "J" };
        plot::lines(
            &path,
            &format!("{}: energy budget", cx.l.name),
            "t (s)",
            &format!("energy ({unit})"),
            &[
                series("kinetic", &|e| e.kinetic),
                series("potential - initial", &|e| e.potential - pot0),
                series("compression", &|e| e.compression),
                series("dissipated", &|e| e.dissipated),
                series("wall work", &|e| e.wall_work),
                series("density diffusion", &|e| e.diffused),
                series("total - initial", &|e| e.total - tot0),
            ],
        )
        .map_err(|e| output_error(&path, e, cx.l.run.origin))?;
        cx.record.outputs.push("energy.csv".into());
        cx.record.outputs.push("energy.svg".into());
        Ok(())
    }
}

fn csv(points: &[EnergyPoint]) -> String {
    let mut o = String::from("t,kinetic,potential,compression,dissipated,wall_work,diffused,total\n");
    for e in points {
        o.push_str(&format!(
            "{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e},{:.10e}\n",
            e.t, e.kinetic, e.potential, e.compression, e.dissipated, e.wall_work, e.diffused, e.total
        ));
    }
    o
}

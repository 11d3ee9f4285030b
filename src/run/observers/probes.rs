//! `probe QUANTITY at POINT`: the kernel-weighted value at a point at every output
//! (`probe<k>_<q>.csv`; an empty value where no particle is near).

use crate::io::{profile, Snapshot};
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{decode, encode, write_file, Ctx, Observer};
use crate::solver::Simulation;

/// Every probe of the scene.
pub(crate) struct Probes {
    texts: Vec<String>,
}

impl Probes {
    /// `count` probes.
    pub(crate) fn new(count: usize) -> Self {
        Probes { texts: vec!["t,value,count\n".to_string(); count] }
    }
}

impl<V: Vector> Observer<V> for Probes {
    fn on_output(&mut self, _sim: &Simulation<V>, snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let period = cx.l.periods();
        for (k, (p, text)) in cx.l.output.probes.iter().zip(self.texts.iter_mut()).enumerate() {
            let (v, n) = profile::probe(snap, p.quantity, p.at, &cx.l.kernel, period);
            let value = if v.is_nan() { String::new() } else { format!("{v:.10e}") };
            text.push_str(&format!("{:.10e},{value},{n}\n", snap.time));
            write_file(cx.out, &format!("probe{k}_{}.csv", p.quantity), text, p.origin)?;
        }
        Ok(())
    }

    fn finish(&mut self, _sim: &Simulation<V>, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        for (k, p) in cx.l.output.probes.iter().enumerate() {
            cx.record.outputs.push(format!("probe{k}_{}.csv", p.quantity));
        }
        Ok(())
    }

    fn save(&self) -> Result<Vec<u8>, String> {
        encode(&self.texts)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.texts = decode(bytes)?;
        Ok(())
    }
}

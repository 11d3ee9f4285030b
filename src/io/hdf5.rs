//! HDF5 snapshots in the H5Part layout that ParaView and h5py read: one group `Step#N` per output with
//! datasets `x y [z] vx vy [vz] rho p mass id kind phase` and the attribute `TimeValue` (s), plus
//! `position` and `velocity` as `[N, d]` arrays for the XDMF sidecar. Phase names are a root attribute.

use super::Snapshot;
use hdf5::types::VarLenUnicode;
use std::path::Path;

/// An open snapshot file.
pub struct H5Writer {
    file: hdf5::File,
    steps: usize,
}

fn err(e: hdf5::Error) -> String {
    e.to_string()
}

impl H5Writer {
    /// Creates (truncates) the file and writes the phase names.
    pub fn create(path: &Path, phase_names: &[String]) -> Result<Self, String> {
        let file = hdf5::File::create(path).map_err(err)?;
        let names: Vec<VarLenUnicode> = phase_names.iter().filter_map(|n| n.parse().ok()).collect();
        file.new_attr::<VarLenUnicode>()
            .shape(names.len())
            .create("phase_names")
            .and_then(|a| a.write_raw(&names))
            .map_err(err)?;
        Ok(H5Writer { file, steps: 0 })
    }

    /// Appends one snapshot as `Step#N` and flushes, so the file is valid after every output.
    pub fn write(&mut self, s: &Snapshot) -> Result<(), String> {
        let g = self.file.create_group(&format!("Step#{}", self.steps)).map_err(err)?;
        g.new_attr::<f64>().create("TimeValue").and_then(|a| a.write_scalar(&s.time)).map_err(err)?;
        let n = s.len();
        for (name, data) in s.float_fields() {
            g.new_dataset::<f64>().shape(n).create(name).and_then(|d| d.write_raw(data)).map_err(err)?;
        }
        for (name, data) in s.int_fields() {
            g.new_dataset::<i32>().shape(n).create(name).and_then(|d| d.write_raw(data)).map_err(err)?;
        }
        let interleave = |cols: &[Vec<f64>]| -> Vec<f64> {
            let mut v = Vec::with_capacity(n * s.dim);
            for i in 0..n {
                for c in cols {
                    v.push(c[i]);
                }
            }
            v
        };
        g.new_dataset::<f64>()
            .shape((n, s.dim))
            .create("position")
            .and_then(|d| d.write_raw(&interleave(&s.pos)))
            .map_err(err)?;
        g.new_dataset::<f64>()
            .shape((n, s.dim))
            .create("velocity")
            .and_then(|d| d.write_raw(&interleave(&s.vel)))
            .map_err(err)?;
        self.file.flush().map_err(err)?;
        self.steps += 1;
        Ok(())
    }

    /// Steps written so far.
    pub fn steps(&self) -> usize {
        self.steps
    }
}

/// Reads every step of a snapshot file: `(group name, time, [(dataset, values)])`, datasets in name
/// order, integer datasets converted to f64.
pub type Steps = Vec<(String, f64, Vec<(String, Vec<f64>)>)>;

/// Reads a snapshot file back (for `sdpd compare`).
pub fn read(path: &Path) -> Result<Steps, String> {
    let file = hdf5::File::open(path).map_err(err)?;
    let mut names = file.member_names().map_err(err)?;
    names.retain(|n| n.starts_with("Step#"));
    names.sort_by_key(|n| n.trim_start_matches("Step#").parse::<u64>().unwrap_or(u64::MAX));
    let mut out = Vec::new();
    for n in names {
        let g = file.group(&n).map_err(err)?;
        let t = g.attr("TimeValue").and_then(|a| a.read_scalar::<f64>()).map_err(err)?;
        let mut ds_names = g.member_names().map_err(err)?;
        ds_names.sort();
        let mut fields = Vec::new();
        for d in ds_names {
            let ds = g.dataset(&d).map_err(err)?;
            let v = if ds.dtype().map_err(err)?.is::<i32>() {
                ds.read_raw::<i32>().map_err(err)?.into_iter().map(f64::from).collect()
            } else {
                ds.read_raw::<f64>().map_err(err)?
            };
            fields.push((d, v));
        }
        out.push((n, t, fields));
    }
    Ok(out)
}

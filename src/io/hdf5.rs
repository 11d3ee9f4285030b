//! HDF5 snapshots in the H5Part layout that ParaView and h5py read: one group `Step#N` per output with
//! datasets `x y [z] vx vy [vz] rho p mass id kind phase` and the attribute `TimeValue` (s), plus
//! `position` and `velocity` as `[N, d]` arrays for the XDMF sidecar. Phase names are a root attribute.
//! The root attribute `steps_complete` counts the steps written whole: it is raised after each
//! step's flush, so a run killed while writing leaves a file whose last step reads as absent, not
//! as complete (readers here skip it; a resumed run removes it).

//!
//! A decomposed run writes the one file from every rank together, through HDF5's MPI-IO driver
//! (feature `mpi`): each rank writes its rows of each dataset ([`SnapshotPart`]), and the layout is
//! the single-process file's.

use super::SnapshotPart;
use crate::solver::comm::Comm;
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

/// A file opened by one process, or by every rank of `comm` together (collectively: every rank
/// makes the same calls on the file, each with its own rows).
fn options(#[cfg_attr(not(feature = "mpi"), allow(unused_variables))] comm: &dyn Comm) -> hdf5::FileBuilder {
    #[cfg_attr(not(feature = "mpi"), allow(unused_mut))]
    let mut b = hdf5::File::with_options();
    #[cfg(feature = "mpi")]
    if let Some(raw) = comm.raw() {
        b.with_fapl(|p| p.mpio(raw, None));
    }
    b
}

impl H5Writer {
    /// Creates (truncates) the file and writes the phase names (every rank of `comm` calls it).
    pub fn create(path: &Path, phase_names: &[String], comm: &dyn Comm) -> Result<Self, String> {
        let file = options(comm).create(path).map_err(err)?;
        let names: Vec<VarLenUnicode> = phase_names.iter().filter_map(|n| n.parse().ok()).collect();
        file.new_attr::<VarLenUnicode>()
            .shape(names.len())
            .create("phase_names")
            .and_then(|a| a.write_raw(&names))
            .map_err(err)?;
        file.new_attr::<u64>().create("steps_complete").and_then(|a| a.write_scalar(&0u64)).map_err(err)?;
        Ok(H5Writer { file, steps: 0 })
    }

    /// Reopens a resumed run's file with its first `steps` steps, removing any written after them
    /// (every rank of `comm` calls it).
    pub fn reopen(path: &Path, steps: usize, comm: &dyn Comm) -> Result<Self, String> {
        let file = options(comm).open_rw(path).map_err(err)?;
        let complete = complete_steps(&file)?;
        if complete < steps {
            return Err(format!("it holds {complete} complete steps, the checkpoint {steps}"));
        }
        for name in file.member_names().map_err(err)? {
            if let Some(i) = name.strip_prefix("Step#").and_then(|i| i.parse::<usize>().ok()) {
                if i >= steps {
                    file.unlink(&name).map_err(err)?;
                }
            }
        }
        file.attr("steps_complete").and_then(|a| a.write_scalar(&(steps as u64))).map_err(err)?;
        file.flush().map_err(err)?;
        Ok(H5Writer { file, steps })
    }

    /// Appends one snapshot as `Step#N` and flushes, so the file is valid after every output: the
    /// whole of it, or on each rank of a shared file that rank's rows.
    pub fn write(&mut self, part: &SnapshotPart) -> Result<(), String> {
        let (s, at, total) = (&part.snap, part.offset, part.total);
        let g = self.file.create_group(&format!("Step#{}", self.steps)).map_err(err)?;
        g.new_attr::<f64>().create("TimeValue").and_then(|a| a.write_scalar(&s.time)).map_err(err)?;
        let n = s.len();
        let rows = at..at + n;
        // One dataset of `total` rows, of which this writer's are `rows`.
        fn column<T: hdf5::H5Type>(
            g: &hdf5::Group,
            name: &str,
            total: usize,
            rows: &std::ops::Range<usize>,
            data: &[T],
        ) -> Result<(), String> {
            let d = g.new_dataset::<T>().shape(total).create(name).map_err(err)?;
            if !rows.is_empty() {
                d.write_slice(data, rows.clone()).map_err(err)?;
            }
            Ok(())
        }
        for (name, data) in s.float_fields() {
            column(&g, name, total, &rows, data)?;
        }
        for (name, data) in s.int_fields() {
            column(&g, name, total, &rows, data)?;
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
        for (name, cols) in [("position", &s.pos), ("velocity", &s.vel)] {
            let d = g.new_dataset::<f64>().shape((total, s.dim)).create(name).map_err(err)?;
            if n > 0 {
                let v = interleave(cols);
                let view = ndarray::ArrayView2::from_shape((n, s.dim), &v).map_err(|e| e.to_string())?;
                d.write_slice(view, ndarray::s![rows.clone(), ..]).map_err(err)?;
            }
        }
        self.file.flush().map_err(err)?;
        self.steps += 1;
        self.file.attr("steps_complete").and_then(|a| a.write_scalar(&(self.steps as u64))).map_err(err)?;
        self.file.flush().map_err(err)?;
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

/// The steps written whole (every step, for a file without the attribute).
fn complete_steps(file: &hdf5::File) -> Result<usize, String> {
    match file.attr("steps_complete") {
        Ok(a) => a.read_scalar::<u64>().map(|n| n as usize).map_err(err),
        Err(_) => Ok(usize::MAX),
    }
}

/// Reads a snapshot file back (for `sdpd compare`): its complete steps.
pub fn read(path: &Path) -> Result<Steps, String> {
    let file = hdf5::File::open(path).map_err(err)?;
    let complete = complete_steps(&file)?;
    let mut names = file.member_names().map_err(err)?;
    names.retain(|n| n.strip_prefix("Step#").and_then(|i| i.parse::<usize>().ok()).is_some_and(|i| i < complete));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::Snapshot;

    fn snap(t: f64) -> Snapshot {
        Snapshot {
            time: t,
            dim: 2,
            depth: 1.0,
            pos: vec![vec![0.0, 1.0], vec![2.0, 3.0]],
            vel: vec![vec![t, t], vec![0.0, 0.0]],
            rho: vec![1.0; 2],
            p: vec![0.0; 2],
            mass: vec![1.0; 2],
            id: vec![0, 1],
            kind: vec![0, 0],
            phase: vec![0, 0],
        }
    }

    /// A step beyond `steps_complete` (a write the run was killed in) reads as absent, and a
    /// resumed writer removes it and writes its own in its place.
    #[test]
    fn only_complete_steps_read_and_a_reopened_file_replaces_the_rest() {
        let dir = std::env::temp_dir().join(format!("sdpd-h5-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.h5");
        let one = crate::solver::comm::Serial;
        let whole = |s: Snapshot| SnapshotPart { total: s.len(), snap: s, offset: 0 };
        let mut w = H5Writer::create(&path, &["water".into()], &one).unwrap();
        for t in [0.0, 1.0, 2.0] {
            w.write(&whole(snap(t))).unwrap();
        }
        // As if killed after writing Step#2's data but before raising the count.
        w.file.attr("steps_complete").unwrap().write_scalar(&2u64).unwrap();
        drop(w);
        let steps = read(&path).unwrap();
        assert_eq!(steps.iter().map(|s| s.1).collect::<Vec<_>>(), [0.0, 1.0]);
        assert!(H5Writer::reopen(&path, 3, &one).is_err(), "more steps than are complete");
        let mut w = H5Writer::reopen(&path, 2, &one).unwrap();
        w.write(&whole(snap(5.0))).unwrap();
        drop(w);
        let steps = read(&path).unwrap();
        assert_eq!(steps.iter().map(|s| s.1).collect::<Vec<_>>(), [0.0, 1.0, 5.0]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! The snapshot files open in real readers: h5py for the HDF5 file, VTK's XDMF reader (ParaView's)
//! for the `.xmf`. Needs the Python environment that `./setup` creates in `.venv` (or a Python with
//! h5py and vtk named by `SDPD_PYTHON`).

// These tests read and write HDF5 snapshots: they need the `hdf5` feature (on by default).
#![cfg(feature = "hdf5")]

use std::path::PathBuf;
use std::process::Command;

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("SDPD_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = PathBuf::from(".venv/bin/python");
    assert!(
        venv.exists(),
        "the reader test needs h5py and vtk: run ./setup (it creates .venv), or point SDPD_PYTHON at a Python that has them"
    );
    venv
}

#[test]
fn h5py_and_the_vtk_xdmf_reader_open_the_snapshots() {
    let py = python();
    for (name, file, sets) in [
        ("2d", "scenarios/poiseuille.sdpd", vec!["--set", "spacing=L / 20", "--until", "0.1"]),
        ("3d", "scenarios/poiseuille_3d.sdpd", vec!["--set", "spacing=L / 10", "--until", "0.02"]),
    ] {
        let out = std::env::temp_dir().join(format!("sdpd-readers-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let mut args = vec!["run", file, "--out", out.to_str().unwrap(), "--quiet"];
        args.extend(sets);
        let run = Command::new(env!("CARGO_BIN_EXE_sdpd")).args(&args).output().unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        let check = Command::new(&py).arg("tests/readers.py").arg(&out).output().unwrap();
        let text = format!("{}{}", String::from_utf8_lossy(&check.stdout), String::from_utf8_lossy(&check.stderr));
        assert!(check.status.success(), "{name}: {text}");
        assert!(text.contains("readers: ok"), "{text}");
        eprintln!("{text}");
        std::fs::remove_dir_all(&out).unwrap();
    }
}

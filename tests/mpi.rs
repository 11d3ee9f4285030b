//! Domain decomposition over MPI (feature `mpi`): `mpiexec -n K sdpd run` gives the single-process
//! run's `snapshots.h5` bit for bit (`sdpd compare`, zero tolerance) for K = 1, 2, 3, on the seed
//! Poiseuille channel (walls, the renormalised viscous operator, the transport velocity), a
//! two-phase drop (surface tension), the Taylor-Green vortex (the evolved pressure; particles that
//! change rank), a thermal box (the implicit step's conjugate gradients, the noise) and a Stokes
//! layer under the splitting integrator (BiCGSTAB with the walls inside); two ranks of two threads
//! give the bits of one thread; a run with one of its two ranks killed mid-way resumes on one rank
//! and still matches; a fault on either of two ranks stops both with one process's diagnostic; an
//! open channel whose flow crosses the ranks' slabs, and the T-junction (2D and 3D), match too, and
//! the open channel stopped on two ranks resumes on one (and the reverse) to the same snapshots.
//! Three ranks oversubscribe two cores, and MPICH's ranks poll while they wait: the runs are short.
#![cfg(all(feature = "mpi", feature = "hdf5"))]

mod common;

use common::simulated_time;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sdpd-mpi-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `sdpd ARGS` on `ranks` MPI ranks (`None`: no `mpiexec`), one thread each.
fn run(ranks: Option<usize>, args: &[&str], out: &Path) -> (i32, String) {
    run_threads(ranks, 1, args, out)
}

/// [`run`] with `threads` rayon threads in each rank.
fn run_threads(ranks: Option<usize>, threads: usize, args: &[&str], out: &Path) -> (i32, String) {
    let exe = env!("CARGO_BIN_EXE_sdpd");
    let mut cmd = match ranks {
        Some(n) => {
            let mut c = Command::new("mpiexec");
            c.args(["-n", &n.to_string(), exe]);
            c
        }
        None => Command::new(exe),
    };
    cmd.args(args).args(["--out", &out.display().to_string(), "--quiet", "--threads", &threads.to_string()]);
    let o = cmd.output().expect("mpiexec (MPICH: ./setup --mpi)");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr),
    )
}

fn same(a: &Path, b: &Path) {
    let exe = env!("CARGO_BIN_EXE_sdpd");
    let o = Command::new(exe)
        .args(["compare", &a.display().to_string(), &b.display().to_string()])
        .output()
        .expect("sdpd compare");
    let text = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && text.contains("agree (rtol 0, atol 0)"),
        "{} vs {}: {text}",
        a.display(),
        b.display()
    );
}

/// The scene on one process, then on each rank count: the same snapshots.
fn bit_for_bit(name: &str, args: &[&str], ranks: &[usize]) {
    let runs: Vec<(usize, usize)> = ranks.iter().map(|&n| (n, 1)).collect();
    bit_for_bit_with(name, args, &runs, |_, _| {});
}

/// The scene on one process (one thread), then on each `(ranks, threads)`: the same snapshots,
/// a report that says how many ranks, and whatever `check` asserts of it.
fn bit_for_bit_with(name: &str, args: &[&str], runs: &[(usize, usize)], check: impl Fn(usize, &serde_json::Value)) {
    let one = scratch(&format!("{name}-serial"));
    let (code, out) = run(None, args, &one);
    assert_eq!(code, 0, "{out}");
    for &(n, threads) in runs {
        let dir = scratch(&format!("{name}-{n}-{threads}"));
        let (code, out) = run_threads(Some(n), threads, args, &dir);
        assert_eq!(code, 0, "{n} ranks: {out}");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
        assert_eq!(report["ranks"].as_u64(), Some(n as u64), "{report}");
        check(n, &report);
        same(&one.join("snapshots.h5"), &dir.join("snapshots.h5"));
        let _ = std::fs::remove_dir_all(&dir);
    }
    let _ = std::fs::remove_dir_all(&one);
}

#[test]
fn poiseuille_is_the_same_on_one_two_and_three_ranks() {
    let args = ["run", "scenarios/poiseuille.sdpd", "--until", "0.012"];
    bit_for_bit_with("poiseuille", &args, &[(1, 1), (2, 1), (3, 1)], |n, report| {
        // Its profiles and error read every particle: rank 0 holds them at each output.
        if n > 1 {
            assert!(report["halo"]["gathers"].as_u64().unwrap() >= 2, "{}", report["halo"]);
        }
    });
}

/// The particle arrays of a `checkpoint.bin`: what follows its magic line, header length and header.
fn checkpoint_arrays(dir: &Path) -> Vec<u8> {
    let b = std::fs::read(dir.join("checkpoint.bin")).unwrap();
    let m = b"sdpd checkpoint 5\n".len();
    assert!(b.starts_with(b"sdpd checkpoint 5\n"), "{}", dir.display());
    let head = u64::from_le_bytes(b[m..m + 8].try_into().unwrap()) as usize;
    b[m + 8 + head..].to_vec()
}

#[test]
fn rank_0_holds_the_whole_particle_set_only_for_the_outputs_that_read_it() {
    // Snapshots and the report only: every rank writes its part of `snapshots.h5` and of
    // `checkpoint.bin`, and sums its part of the report's totals; rank 0 never gathers every
    // particle. The files are the single-process ones.
    // The vortex moves particles across the slabs; the channel's walls are loaded.
    let report = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap()
    };
    for (name, scene, until) in [
        ("vortex", "tests/mpi/vortex_snapshots.sdpd", "1.3e-3"),
        ("channel", "tests/mpi/channel_snapshots.sdpd", "0.1"),
    ] {
        let args = ["run", scene, "--until", until];
        let one = scratch(&format!("{name}-serial"));
        let (code, out) = run(None, &args, &one);
        assert_eq!(code, 0, "{out}");
        for n in [2, 3] {
            let dir = scratch(&format!("{name}-{n}"));
            let (code, out) = run(Some(n), &args, &dir);
            assert_eq!(code, 0, "{name}, {n} ranks: {out}");
            let r = report(&dir);
            assert_eq!(r["halo"]["gathers"].as_u64(), Some(0), "{name}: {}", r["halo"]);
            same(&one.join("snapshots.h5"), &dir.join("snapshots.h5"));
            assert!(
                checkpoint_arrays(&one) == checkpoint_arrays(&dir),
                "{name}, {n} ranks: the checkpoint's arrays differ"
            );
            for key in ["invariants", "particles", "wall_loads"] {
                assert_eq!(report(&one)[key], r[key], "{name}, {n} ranks: {key}");
            }
            let _ = std::fs::remove_dir_all(&dir);
        }
        let _ = std::fs::remove_dir_all(&one);
    }
}

#[test]
fn ranks_with_threads_give_the_bits_of_one_thread() {
    bit_for_bit_with("hybrid", &["run", "scenarios/square_drop.sdpd", "--until", "0.1e-3"], &[(2, 2)], |_, _| {});
}

#[test]
fn a_two_phase_drop_is_the_same_on_two_and_three_ranks() {
    bit_for_bit("drop", &["run", "scenarios/square_drop.sdpd", "--until", "0.2e-3"], &[2, 3]);
}

#[test]
fn a_thermal_box_is_the_same_on_two_and_three_ranks() {
    bit_for_bit("thermal", &["run", "tests/mpi/thermal_box.sdpd", "--until", "20e-6"], &[2, 3]);
}

#[test]
fn the_splitting_integrator_is_the_same_on_two_ranks() {
    bit_for_bit("stokes", &["run", "tests/mpi/stokes_second.sdpd", "--until", "8e-3"], &[2]);
}

#[test]
fn particles_that_change_rank_keep_the_taylor_green_vortex_the_same() {
    let args = ["run", "tests/mpi/taylor_green.sdpd", "--until", "0.7e-3"];
    // On three ranks the slabs' boundaries cross the vortex's flow: particles migrate.
    bit_for_bit_with("taylor-green", &args, &[(2, 1), (3, 1)], |n, report| {
        if n == 3 {
            assert!(report["halo"]["migrated"].as_u64().unwrap() > 0, "{}", report["halo"]);
        }
    });
}

#[test]
fn a_fault_on_any_rank_stops_every_rank_with_the_diagnostic_of_one_process() {
    let args = ["run", "tests/mpi/unstable.sdpd"];
    // The diagnostic's own lines (the summary line holds timings).
    let diagnostic =
        |out: &str| out.lines().filter(|l| l.contains("sdpd::run::") || l.contains('×')).collect::<Vec<_>>().join("\n");
    let one = scratch("unstable-serial");
    let (code, out_one) = run(None, &args, &one);
    assert_eq!(code, 1, "{out_one}");
    assert!(out_one.contains("sdpd::run::density_out_of_range"), "{out_one}");
    let dir = scratch("unstable-2");
    let (code, out_two) = run(Some(2), &args, &dir);
    assert_eq!(code, 1, "{out_two}");
    assert_eq!(diagnostic(&out_one), diagnostic(&out_two));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&one);
}

/// The last `open_boundaries` entry of `opening` in a report: (mass in, mass out).
fn through(report: &serde_json::Value, opening: &str) -> (f64, f64) {
    let last = report["open_boundaries"].as_array().unwrap().iter().rev().find(|p| p["opening"] == opening).unwrap();
    (last["mass_in"].as_f64().unwrap(), last["mass_out"].as_f64().unwrap())
}

#[test]
fn an_open_channel_across_the_slabs_is_the_same_on_two_and_three_ranks() {
    // Upright, the channel's flow crosses the slabs' boundaries: particles enter through the
    // inlet and leave through the outlet, the buffers make new particles (with new ids) and
    // remove the ones that left, and particles change rank.
    let check = |n: usize, report: &serde_json::Value| {
        assert!(through(report, "feed").0 > 0.0 && through(report, "drain").1 > 0.0, "{n} ranks: {report}");
        assert!(report["halo"]["migrated"].as_u64().unwrap() > 0, "{}", report["halo"]);
        // Its outputs (snapshots, the report, the fluxes and the mass inside) read no whole state.
        assert_eq!(report["halo"]["gathers"].as_u64(), Some(0), "{}", report["halo"]);
    };
    bit_for_bit_with("open", &["run", "tests/mpi/open_channel.sdpd"], &[(2, 1)], check);
    // Three ranks oversubscribe the two cores: a shorter run, past the first outflow.
    bit_for_bit_with("open-3", &["run", "tests/mpi/open_channel.sdpd", "--until", "8e-3"], &[(3, 1)], check);
}

#[test]
fn an_open_channel_stopped_on_two_ranks_resumes_on_one_and_the_reverse() {
    // The checkpoint carries the openings' state (the fluxes, the next id, the outlets' running
    // means) from the ranks to one process and back: the resumed runs are the uninterrupted one.
    let scene = "tests/mpi/open_channel.sdpd";
    let report = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("report.json")).unwrap()).unwrap()
    };
    let one = scratch("open-resume-serial");
    let (code, out) = run(None, &["run", scene], &one);
    assert_eq!(code, 0, "{out}");
    for (first, then) in [(Some(2), None), (None, Some(2))] {
        let dir = scratch("open-resume");
        let (code, out) = run(first, &["run", scene, "--until", "10e-3"], &dir);
        assert_eq!(code, 0, "{out}");
        let (code, out) = run(then, &["run", scene, "--resume"], &dir);
        assert_eq!(code, 0, "{out}");
        same(&one.join("snapshots.h5"), &dir.join("snapshots.h5"));
        assert_eq!(report(&one)["open_boundaries"], report(&dir)["open_boundaries"]);
        let _ = std::fs::remove_dir_all(&dir);
    }
    let _ = std::fs::remove_dir_all(&one);
}

#[test]
fn the_t_junction_is_the_same_on_two_ranks() {
    // Inlets along both axes and an outlet, with surface tension: the buffers' values and the
    // outlet's colour continued from the first fluid row across the whole opening, in 2D and 3D.
    bit_for_bit("t-junction", &["run", "scenarios/t_junction.sdpd", "--until", "20e-6"], &[2]);
    bit_for_bit("t-junction-3d", &["run", "scenarios/t_junction_3d.sdpd", "--until", "5e-6"], &[2]);
}

#[test]
fn a_run_with_a_rank_killed_resumes_on_another_rank_count() {
    let args = ["run", "scenarios/poiseuille.sdpd", "--until", "0.1"];
    let one = scratch("kill-serial");
    let (code, out) = run(None, &args, &one);
    assert_eq!(code, 0, "{out}");
    let dir = scratch("kill");
    let exe = env!("CARGO_BIN_EXE_sdpd");
    let mut child = Command::new("mpiexec")
        .args(["-n", "2", exe])
        .args(args)
        .args(["--out", &dir.display().to_string(), "--quiet", "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while simulated_time(&dir) < 0.05 {
        std::thread::sleep(Duration::from_millis(20));
        assert!(child.try_wait().unwrap().is_none(), "the run ended before a rank could be killed");
        assert!(start.elapsed() < Duration::from_secs(300), "no progress");
    }
    // One rank, SIGKILL: the launcher then stops the other. The ranks are the processes whose
    // command line names the output folder, other than the launcher.
    let found = Command::new("pgrep").args(["-f", &dir.display().to_string()]).output().unwrap();
    let launcher = child.id().to_string();
    let pids = String::from_utf8_lossy(&found.stdout).into_owned();
    let pid = pids.split_whitespace().rfind(|p| *p != launcher).expect("a rank's pid").to_string();
    assert!(Command::new("kill").args(["-9", &pid]).status().unwrap().success());
    let _ = child.wait();
    let report = std::fs::read_to_string(dir.join("report.json")).unwrap();
    assert!(report.contains("\"status\": \"running\""), "{report}");
    let mut resume: Vec<&str> = args.to_vec();
    resume.push("--resume");
    let (code, out) = run(Some(1), &resume, &dir);
    assert_eq!(code, 0, "{out}");
    same(&one.join("snapshots.h5"), &dir.join("snapshots.h5"));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&one);
}

"""Opens sdpd's outputs with real readers: h5py for the H5Part file and VTK's XDMF reader (the one
behind ParaView's) for the .xmf sidecar. Usage: python readers.py OUTPUT_DIR. Exits non-zero with a
message on the first mismatch."""
import json
import sys
from pathlib import Path

import h5py
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

out = Path(sys.argv[1])
report = json.loads((out / "report.json").read_text())
n = report["particles"]["total"]
dim = report["dimension"]


def fail(msg):
    print("readers: " + msg, file=sys.stderr)
    sys.exit(1)


with h5py.File(out / "snapshots.h5", "r") as f:
    steps = sorted((k for k in f.keys() if k.startswith("Step#")), key=lambda k: int(k[5:]))
    if not steps:
        fail("no Step# groups")
    names = [s.decode() if isinstance(s, bytes) else str(s) for s in f.attrs["phase_names"]]
    times = []
    for s in steps:
        g = f[s]
        times.append(float(g.attrs["TimeValue"]))
        fields = ["x", "y", "z"][:dim] + ["vx", "vy", "vz"][:dim] + ["rho", "p", "mass", "id", "kind", "phase"]
        for k in fields:
            if k not in g:
                fail(f"{s} lacks {k}")
            if g[k].shape != (n,):
                fail(f"{s}/{k} has shape {g[k].shape}, expected ({n},)")
        if sorted(g["id"][:].tolist()) != list(range(n)):
            fail(f"{s}: ids are not 0..{n - 1}")
        if int((g["kind"][:] == 0).sum()) != report["particles"]["fluid"]:
            fail(f"{s}: fluid count differs from the report")
        if not np.array_equal(g["position"][:, 0], g["x"][:]):
            fail(f"{s}: position[:, 0] differs from x")
        if np.any(g["rho"][g["kind"][:] == 0] <= 0):
            fail(f"{s}: non-positive fluid density")
    if abs(times[-1] - report["simulated_time"]) > 1e-12 * max(1.0, times[-1]):
        fail(f"last TimeValue {times[-1]} differs from the report's {report['simulated_time']}")
    print(f"h5py: {len(steps)} steps, {n} particles, phases {names}, t = {times[0]} .. {times[-1]} s")

reader = vtk.vtkXdmfReader()
reader.SetFileName(str(out / "snapshots.xmf"))
reader.UpdateInformation()
info = reader.GetOutputInformation(0)
key = vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()
vtimes = list(info.Get(key)) if info.Has(key) else []
if len(vtimes) != len(times) or any(abs(a - b) > 1e-12 * max(1.0, abs(b)) for a, b in zip(vtimes, times)):
    fail(f"XDMF time steps {vtimes} differ from the HDF5 TimeValues {times}")
reader.UpdateTimeStep(vtimes[-1])
data = reader.GetOutputDataObject(0)
if data.GetNumberOfPoints() != n:
    fail(f"XDMF grid has {data.GetNumberOfPoints()} points, expected {n}")
pd = data.GetPointData()
for name in ["velocity", "rho", "p", "mass", "id", "kind", "phase"]:
    if pd.GetArray(name) is None:
        fail(f"XDMF grid lacks point array {name}")
vel = vtk_to_numpy(pd.GetArray("velocity"))
with h5py.File(out / "snapshots.h5", "r") as f:
    vx = f[steps[-1]]["vx"][:]
if not np.allclose(vel[:, 0], vx, rtol=0, atol=0):
    fail("XDMF velocity differs from the HDF5 vx of the last step")
pts = vtk_to_numpy(data.GetPoints().GetData())
print(f"vtkXdmfReader: {len(vtimes)} time steps, {data.GetNumberOfPoints()} points, points shape {pts.shape}")
print("readers: ok")

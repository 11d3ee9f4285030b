"""The sheared drop of docs/cases/sheared_drop.sdpd, from its snapshots: the water's centroid and
speed along the floor, its contact lines (the water's outermost particles in the first row), and
the angles through the water at the advancing (downstream, +x) and receding (upstream) sides.

Each side's angle is that of a circle (Kasa's algebraic least squares) fitted to the interface on
that side of the centroid, clear of the floor's band (3 spacings): the midpoints of the pairs of
water and oil particles closer than 1.5 spacings, as the solver's sessile measurement takes them;
the angle through the water is acos(-y_c / R).

    python3 docs/cases/sheared_drop_measure.py OUT/snapshots.h5 [spacing_um]
"""
import math
import os
import shutil
import sys
import tempfile

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
import h5py  # noqa: E402
import numpy as np  # noqa: E402

dx = float(sys.argv[2]) * 1e-6 if len(sys.argv) > 2 else 20e-6


def circle_angle(px, py):
    """The angle through the water where the circle through (px, py) meets y = 0."""
    if len(px) < 5:
        return float("nan")
    a = np.column_stack([px, py, np.ones_like(px)])
    sol = np.linalg.lstsq(a, px**2 + py**2, rcond=None)[0]
    xc, yc = sol[0] / 2, sol[1] / 2
    r = math.sqrt(sol[2] + xc**2 + yc**2)
    return math.degrees(math.acos(max(-1.0, min(1.0, -yc / r))))


with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, "s.h5")
    shutil.copy(sys.argv[1], path)
    with h5py.File(path, "r") as f:
        last = None
        for k in sorted(f.keys(), key=lambda k: int(k.split("#")[1])):
            g = f[k]
            t = g.attrs["TimeValue"]
            x, y, phase, kind = g["x"][:], g["y"][:], g["phase"][:], g["kind"][:]
            water, oil = (phase == 0) & (kind == 0), (phase == 1) & (kind == 0)
            xw, yw, xo, yo = x[water], y[water], x[oil], y[oil]
            area = (g["mass"][:] / g["rho"][:])[water]
            cx = (xw * area).sum() / area.sum()
            foot = yw < dx
            lo, hi = xw[foot].min(), xw[foot].max()
            near = (xo > xw.min() - 2 * dx) & (xo < xw.max() + 2 * dx) & (yo < yw.max() + 2 * dx)
            xo, yo = xo[near], yo[near]
            d2 = (xw[:, None] - xo[None, :]) ** 2 + (yw[:, None] - yo[None, :]) ** 2
            iw, io = np.nonzero(d2 < (1.5 * dx) ** 2)
            mx, my = 0.5 * (xw[iw] + xo[io]), 0.5 * (yw[iw] + yo[io])
            clear = my > 3 * dx
            up, down = clear & (mx < cx), clear & (mx >= cx)
            speed = (cx - last[1]) / (t - last[0]) if last else 0.0
            last = (t, cx)
            print(f"t {t * 1e3:6.2f} ms  centroid {cx * 1e6:8.1f} um  speed {speed * 1e3:6.2f} mm/s  "
                  f"contact lines {lo * 1e6:7.1f} {hi * 1e6:7.1f} um  receding {circle_angle(mx[up], my[up]):5.1f}  "
                  f"advancing {circle_angle(mx[down], my[down]):5.1f} deg")

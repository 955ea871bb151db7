"""Check the ejection-time windows of a weighted file and its fits against the ejecta file,
reading everything with h5py alone.

usage: check_time_windows.py EJECTA.h5 WEIGHTED.h5 FITS.h5

From the ejecta file: per impact speed, the bed ejecta (not the rebound) recorded at the
primary height whose time since first contact lies in each window, each weighted by its cell's
normalised impact-angle weight / the cell's injections (the shipped per-injection weighting,
exponential in the impact angle with the config's a and b). Their number, weights, v* and
v_z* must be the weighted file's; every window and variable must have its tail fits in the
fits file, ranked 1..n by AIC, with the cut-off inside the sample.
"""
import sys

import h5py
import numpy as np


if not __debug__:
    # The checks below are assert statements, which `python -O` and PYTHONOPTIMIZE strip: the
    # script would print its success line having checked nothing.
    sys.exit("FAIL: run without -O / PYTHONOPTIMIZE: the checks are assert statements")

ej_path, w_path, f_path = sys.argv[1:4]
ej = h5py.File(ej_path, "r")
wf = h5py.File(w_path, "r")
ff = h5py.File(f_path, "r")

inj = ej["injections"]
e = ej["ejecta"]
speed = inj["speed"][:]
angle = inj["angle"][:]
row = e["injection"][:]
keep = (e["height_index"][:] == 0) & (e["is_rebound"][:] == 0)
t = e["t_contact"][:]
sp = e["speed"][:]
vz = e["vz"][:]

tw = wf["time_windows"]
ts = wf["time_window_samples"]
edges = sorted(set(tw["t_lo"][:]) | set(tw["t_hi"][:]))
speeds = np.unique(speed)
a_w, b_w = 7.4, 36.3  # [weighting] a, b of data/paper.toml
checked = 0
for r in range(len(tw["speed_index"])):
    k = int(tw["speed_index"][r])
    lo, hi = tw["t_lo"][r], tw["t_hi"][r]
    v = speeds[k]
    at_v = speed == v
    angles = np.unique(angle[at_v])
    cw = np.exp(-angles / b_w) / a_w
    cw /= cw.sum()
    n_cell = {a: np.sum(at_v & (angle == a)) for a in angles}
    m = keep & at_v[row] & (t >= lo) & (t < hi)
    w = np.array([cw[np.searchsorted(angles, angle[i])] / n_cell[angle[i]] for i in row[m]])
    mine = ts["row"][:] == r
    assert int(tw["n_ejecta"][r]) == m.sum() == mine.sum(), (r, tw["n_ejecta"][r], m.sum())
    mean = np.sum(w * sp[m]) / np.sum(w)
    mean_vz = np.sum(w * vz[m]) / np.sum(w)
    assert np.isclose(tw["mean_speed"][r], mean, rtol=1e-12), (r, tw["mean_speed"][r], mean)
    assert np.isclose(tw["mean_vz"][r], mean_vz, rtol=1e-9), (r, tw["mean_vz"][r], mean_vz)
    assert np.allclose(ts["weight"][:][mine], w, rtol=1e-12)
    assert np.allclose(ts["v_star"][:][mine], sp[m] / mean, rtol=1e-12)
    assert np.allclose(ts["vz_star"][:][mine], vz[m] / mean_vz, rtol=1e-9)
    g = ff[f"speed_{k}/time_window_{int(tw['window'][r])}"]
    # The stored values (checked above to round-off): the cut-off is one of them.
    for var, xs in [("vstar", ts["v_star"][:][mine]), ("vzstar", ts["vz_star"][:][mine])]:
        fits = [g[n] for n in g if n.startswith(var + "_")]
        assert len(fits) >= 3, (r, var, list(g))
        ranks = sorted(int(x.attrs["aic_rank"]) for x in fits)
        assert ranks == list(range(1, len(fits) + 1)), ranks
        aics = {int(x.attrs["aic_rank"]): float(x.attrs["aic"]) for x in fits}
        assert all(aics[i] <= aics[i + 1] for i in range(1, len(fits)))
        x_min = float(fits[0].attrs["x_min"])
        assert xs.min() <= x_min <= xs.max()
        n_above = int(np.sum(xs >= x_min))
        assert all(int(x.attrs["n_used"]) == n_above for x in fits), (n_above, var)
        checked += 1
assert len(speeds) > 0, "no impact speed in the ejecta file: nothing was checked"
assert checked == 2 * len(tw["speed_index"]) == 2 * 3 * len(speeds), checked
print(f"time windows: {len(tw['speed_index'])} windows x 2 variables checked")

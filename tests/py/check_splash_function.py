"""Reads a splash-function file and its CSV and JSON companions with h5py, csv and json (no
splash), and checks that they agree: every cell and figure, every law's coefficients, the
units, and that each 95 % interval is value +- 1.96 standard errors.

Usage: check_splash_function.py SF.h5 SF.csv SF.json N_CELLS
"""
import csv
import json
import math
import sys

import h5py
import numpy as np


if not __debug__:
    # The checks below are assert statements, which `python -O` and PYTHONOPTIMIZE strip: the
    # script would print its success line having checked nothing.
    sys.exit("FAIL: run without -O / PYTHONOPTIMIZE: the checks are assert statements")

h5_path, csv_path, json_path, n_cells = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
f = h5py.File(h5_path, "r")
assert f.attrs["kind"] == "splash-function", f.attrs["kind"]
cells = f["cells"]
assert cells["speed"].shape == (n_cells,), cells["speed"].shape
assert cells["speed"].attrs["units"] == "m/s"
assert cells["angle"].attrs["units"] == "deg"

doc = json.load(open(json_path))
assert doc["kind"] == "splash-function"
assert doc["h5_content_sha256"] == f.attrs["content_sha256"], "JSON names another HDF5 file"
figures = [c["name"] for c in doc["figures"]]
units = {c["name"]: c["units"] for c in doc["figures"]}
assert len(doc["cells"]) == n_cells

rows = list(csv.DictReader(open(csv_path)))
assert len(rows) == n_cells, len(rows)


def same(a, b):
    if a is None or (isinstance(a, float) and math.isnan(a)):
        return b is None or (isinstance(b, float) and math.isnan(b))
    return b is not None and float(a) == float(b)


for i in range(n_cells):
    row, jc = rows[i], doc["cells"][i]
    assert float(row["speed [m/s]"]) == cells["speed"][i] == jc["speed"]
    assert float(row["angle [deg]"]) == cells["angle"][i] == jc["angle"]
    assert int(row["injections [1]"]) == cells["injections"][i] == jc["injections"]
    for name in figures:
        u = units[name]
        assert cells[name].attrs["units"] == u, (name, cells[name].attrs["units"], u)
        for col, key in ((name, "value"), (name + "_se", "se")):
            h = float(cells[col][i])
            c = row[f"{col} [{u}]"]
            c = float(c) if c != "" else float("nan")
            j = jc["figures"][name][key]
            assert same(h, c) and same(h, j), (i, col, h, c, j)

laws = {(l["law"], l["group_key"]): l for l in doc["laws"]}
n_fitted = 0
for law in f["laws"]:
    for group in f["laws"][law]:
        g = f["laws"][law][group]
        jl = laws[(law, group)]
        assert g.attrs["formula"] == jl["formula"]
        if "error" in g.attrs:
            assert jl["error"] == g.attrs["error"]
            continue
        n_fitted += 1
        for p in jl["params"]:
            d = g[p["name"]]
            assert d.attrs["units"] == p["units"]
            v, se = float(d[0]), float(d.attrs["std_error"])
            assert v == p["value"] and se == p["std_error"], (law, group, p)
            assert abs(d.attrs["ci_low"] - (v - 1.959963984540054 * se)) <= 1e-12 * max(1, abs(v))
            assert abs(d.attrs["ci_high"] - (v + 1.959963984540054 * se)) <= 1e-12 * max(1, abs(v))
            assert p["ci_low"] < v < p["ci_high"], (law, group, p)
assert n_fitted > 0, "no law was fitted"
assert n_cells > 0 and len(figures) > 0, (n_cells, figures)
assert len(f["histograms"]) > 0, "no histogram to check"
for k in f["histograms"]:
    h = f["histograms"][k]
    e, d = h["ejection_speed_edges"][:], h["ejection_speed_density"][:]
    assert h["ejection_speed_density"].attrs["units"] == "s/m"
    assert abs(np.sum(d * np.diff(e)) - 1.0) < 1e-9 or np.sum(d) == 0
print(f"ok: {n_cells} cells, {n_fitted} fitted laws")

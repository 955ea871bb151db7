"""Open a weighted and a fits file written by splash with h5py and check their layout.

Usage: check_analysis.py WEIGHTED.h5 FITS.h5 N_SPEEDS
Checks the kinds and standard root attributes, that every dataset has a non-empty `units`
attribute, the histogram groups and their normalisation attributes, that the angle density
integrates to 1, the sample table, and per speed the fit groups with their parameter datasets
and attributes. Prints OK on success, exits non-zero with a message otherwise.
"""

import sys

import h5py
import numpy as np


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def all_units(f, name):
    bad = []

    def visit(path, obj):
        if isinstance(obj, h5py.Dataset):
            u = obj.attrs.get("units")
            if u is None or (isinstance(u, (bytes, str)) and len(u) == 0):
                bad.append(path)

    f.visititems(visit)
    if bad:
        fail(f"{name}: datasets without units: {bad[:5]}")


def root(f, kind):
    for a in ["kind", "format_version", "splash_version", "created", "config", "inputs",
              "content_sha256"]:
        if a not in f.attrs:
            fail(f"{kind}: root attribute {a} missing")
    k = f.attrs["kind"]
    k = k.decode() if isinstance(k, bytes) else k
    if k != kind:
        fail(f"kind {k!r}, expected {kind!r}")


def main():
    wpath, fpath, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    if n < 1:
        fail(f"N_SPEEDS = {n}: no speed group would be checked")
    with h5py.File(wpath, "r") as w:
        root(w, "weighted")
        all_units(w, "weighted")
        for k in range(n):
            for pop in ["all", "rebound", "bed"]:
                g = w[f"/speed_{k}/{pop}"]
                for a in ["speed", "angle_normalisation", "vstar_normalisation", "n_ejecta"]:
                    if a not in g.attrs:
                        fail(f"/speed_{k}/{pop}: attribute {a} missing")
                e = g["angle_edges"][()]
                d = g["angle_density"][()]
                if e.shape[0] != d.shape[0] + 1:
                    fail("angle_edges must be one longer than angle_density")
                if pop == "all" and abs(float(np.sum(d * np.diff(e))) - 1.0) > 1e-9:
                    fail("angle density does not integrate to 1")
                if g["angle_density"].attrs["units"] not in ("1/deg", b"1/deg"):
                    fail("angle_density units")
        if f"/speed_{n}" in w:
            fail(f"{wpath} has more than {n} speeds")
        s = w["/samples"]
        m = s["angle"].shape[0]
        if m == 0:
            fail("/samples is empty")
        for c in ["impact", "speed", "is_rebound", "weight", "v_star"]:
            if s[c].shape[0] != m:
                fail(f"/samples/{c} length")
    with h5py.File(fpath, "r") as f:
        root(f, "fits")
        all_units(f, "fits")
        for k in range(n):
            g = f[f"/speed_{k}/all/angle_exp_ls"]
            for a in ["family", "method", "range_lo", "range_hi", "normalisation", "chi2"]:
                if a not in g.attrs:
                    fail(f"angle_exp_ls: attribute {a} missing")
            b = g["B"]
            if b.attrs["units"] not in ("deg", b"deg"):
                fail("B units")
            for a in ["std_error", "ci_low", "ci_high", "bootstrap_std_error"]:
                if a not in b.attrs:
                    fail(f"B: attribute {a} missing")
            for pop in ["all", "rebound", "bed"]:
                fg = f[f"/speed_{k}/{pop}/figures"]
                for name, units in [("per_impact", "1"), ("mean_speed", "m/s"),
                                    ("backward_fraction", "1")]:
                    d = fg[name]
                    if d.attrs["units"] not in (units, units.encode()):
                        fail(f"figures/{name}: units {d.attrs['units']!r}, not {units}")
                    if d.shape != (1,):
                        fail(f"figures/{name}: shape {d.shape}")
            w = f[f"/speed_{k}/bed/figures/backward_fraction"][0]
            if not (np.isnan(w) or 0.0 <= w <= 1.0):
                fail(f"backward_fraction {w} outside [0, 1]")
            r = f[f"/speed_{k}/all/vstar_lognormal_ml"]
            if "aic_rank" not in r.attrs or "aic" not in r.attrs:
                fail("vstar_lognormal_ml: aic / aic_rank missing")
        if f["/table1/speed"].shape[0] != n + 1:
            fail("/table1 must have one row per speed plus the reference row")
    print("OK")


if __name__ == "__main__":
    main()

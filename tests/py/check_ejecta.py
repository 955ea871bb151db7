"""Open an ejecta file written by `splash inject` with h5py and check its layout: the columns of
/injections and /ejecta with their units, equal lengths, consistent cross references, and the
root attributes. Prints OK on success; usage: check_ejecta.py EJECTA.h5 N_INJECTIONS N_BEDS."""
import sys

import h5py
import numpy as np


if not __debug__:
    # The checks below are assert statements, which `python -O` and PYTHONOPTIMIZE strip: the
    # script would print its success line having checked nothing.
    sys.exit("FAIL: run without -O / PYTHONOPTIMIZE: the checks are assert statements")

path, n_inj, n_beds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
UNITS_INJ = {
    "index": "1", "speed": "m/s", "angle": "deg", "cell": "1", "k": "1", "x0": "m",
    "seed": "1", "bed": "1", "n_bed_ejecta": "1", "rebound": "1", "rebound_speed": "m/s",
    "rebound_angle": "deg", "duration": "s", "steps": "1", "stop_reason": "1",
    "ejecta_energy": "J", "first_contact": "s",
}
UNITS_EJ = {
    "injection": "1", "grain": "1", "d": "m", "m": "kg", "is_rebound": "1", "vx": "m/s",
    "vz": "m/s", "speed": "m/s", "angle": "deg", "t": "s", "x": "m", "after_rebound": "1",
    "height_index": "1", "lift_t": "s", "lift_vx": "m/s", "lift_vz": "m/s", "t_contact": "s",
}


def units(ds):
    u = ds.attrs["units"]
    return u.decode() if isinstance(u, bytes) else str(u)


with h5py.File(path, "r") as f:
    kind = f.attrs["kind"]
    kind = kind.decode() if isinstance(kind, bytes) else str(kind)
    assert kind == "ejecta", kind
    for a in ["mode", "total_injections", "bed_content_sha256", "content_sha256", "config"]:
        assert a in f.attrs, f"root attribute {a} missing"
    beds = f.attrs["bed_content_sha256"]
    beds = beds.decode() if isinstance(beds, bytes) else str(beds)
    assert len(beds.split(",")) == n_beds, beds
    inj, ej = f["injections"], f["ejecta"]
    for group, want in [(inj, UNITS_INJ), (ej, UNITS_EJ)]:
        for name, u in want.items():
            assert name in group, f"{group.name}/{name} missing"
            ds = group[name]
            assert ds.ndim == 1, f"{ds.name}: {ds.shape}"
            assert units(ds) == u, f"{ds.name}: units {units(ds)!r}, want {u!r}"
    assert inj["index"].shape == (n_inj,), inj["index"].shape
    n = {len(inj[c]) for c in UNITS_INJ}
    assert n == {n_inj}, n
    m = {len(ej[c]) for c in UNITS_EJ}
    assert len(m) == 1, m
    # Canonical order, cross references, and the derived columns.
    assert np.all(np.diff(inj["index"][:]) > 0)
    rows = ej["injection"][:]
    # The checks of the ejecta below hold vacuously for none: a file without ejecta is no test.
    assert n_inj > 0 and len(rows) > 0, f"{n_inj} injections, {len(rows)} ejecta: nothing to check"
    assert np.all(np.diff(rows) >= 0) and rows.max() < n_inj
    bed_rows = rows[ej["is_rebound"][:] == 0]
    counts = np.bincount(bed_rows, minlength=n_inj)
    assert np.array_equal(counts, inj["n_bed_ejecta"][:]), (counts, inj["n_bed_ejecta"][:])
    assert np.array_equal(inj["bed"][:], inj["k"][:] % n_beds)
    speed = np.hypot(ej["vx"][:], ej["vz"][:])
    assert np.allclose(speed, ej["speed"][:], rtol=1e-12, atol=0)
    assert np.all(ej["vz"][:] > 0)
    # The heights (the default: the published 1 mean diameter) and the lift-off: no later than
    # the crossing, and from there a free flight (v_x unchanged, v_z less g t).
    heights = f["heights"][:]
    assert units(f["heights"]) == "mean diameters above z_b"
    assert len(heights) >= 1 and np.all(ej["height_index"][:] < len(heights)), heights
    t, lt = ej["t"][:], ej["lift_t"][:]
    assert np.all(lt <= t) and np.all(lt >= 0)
    assert np.array_equal(ej["vx"][:], ej["lift_vx"][:])
    assert np.allclose(ej["vz"][:], ej["lift_vz"][:] - 9.81 * (t - lt), rtol=0, atol=1e-9)
    assert np.all(ej["t_contact"][:] > 0)
print("OK", n_inj, "injections", len(rows), "ejecta")

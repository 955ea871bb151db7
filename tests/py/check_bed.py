"""Open a bed file written by splash with h5py and check its layout.

Usage: check_bed.py BED.h5 N_GRAINS N_FLOOR N_CONTACTS [synthetic]
Checks datasets, shapes, dtypes, that every dataset has a non-empty `units` attribute, and the
standard root attributes; prints OK on success, exits non-zero with a message otherwise.
"""

import sys

import h5py
import numpy as np


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def main():
    path = sys.argv[1]
    n, nf, nc = (int(a) for a in sys.argv[2:5])
    expected = {
        "/grains/x": ("f8", n, "m"),
        "/grains/z": ("f8", n, "m"),
        "/grains/vx": ("f8", n, "m/s"),
        "/grains/vz": ("f8", n, "m/s"),
        "/grains/ax": ("f8", n, "m/s^2"),
        "/grains/az": ("f8", n, "m/s^2"),
        "/grains/ax_prev": ("f8", n, "m/s^2"),
        "/grains/az_prev": ("f8", n, "m/s^2"),
        "/grains/d": ("f8", n, "m"),
        "/grains/m": ("f8", n, "kg"),
        "/floor/x": ("f8", nf, "m"),
        "/floor/z": ("f8", nf, "m"),
        "/floor/d": ("f8", nf, "m"),
        "/contacts/i": ("u4", nc, "1"),
        "/contacts/j": ("u4", nc, "1"),
        "/contacts/delta_t": ("f8", nc, "m"),
        "/contacts/f_damp": ("f8", nc, "N"),
        "/contacts/f_t": ("f8", nc, "N"),
    }
    seen = []

    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: seen.append("/" + name) if isinstance(obj, h5py.Dataset) else None)
        for name in seen:
            ds = f[name]
            if "units" not in ds.attrs:
                fail(f"{name} has no units attribute")
            units = ds.attrs["units"]
            if isinstance(units, bytes):
                units = units.decode()
            if not isinstance(units, str) or units == "":
                fail(f"{name} units {units!r} is not a non-empty string")
            if ds.chunks is not None and any(c > 65535 for c in ds.chunks):
                fail(f"{name} chunk {ds.chunks} exceeds 65535")
            data = ds[()]
            if name in expected:
                dtype, length, want_units = expected[name]
                if ds.dtype != np.dtype("<" + dtype):
                    fail(f"{name} dtype {ds.dtype}, expected {dtype}")
                if ds.shape != (length,):
                    fail(f"{name} shape {ds.shape}, expected ({length},)")
                if units != want_units:
                    fail(f"{name} units {units!r}, expected {want_units!r}")
                if len(data) != length:
                    fail(f"{name} read {len(data)} values")
        if n < 1:
            fail(f"{n} grains: a bed without grains checks no grain dataset")
        missing = sorted(set(expected) - set(seen))
        if missing:
            fail(f"missing datasets {missing}")

        for key in ("kind", "splash_version", "created", "config", "inputs", "content_sha256"):
            v = f.attrs.get(key)
            if not isinstance(v, str):
                fail(f"root attribute {key} = {v!r} is not a str (variable-length string)")
        if f.attrs["kind"] != "bed":
            fail(f"kind {f.attrs['kind']!r}")
        if int(f.attrs["format_version"]) != 1:
            fail("format_version")
        if len(f.attrs["content_sha256"]) != 64:
            fail("content_sha256 is not 64 hex digits")
        st = f["/state"].attrs
        for key in ("t", "dt", "z_b", "kinetic_energy", "max_speed", "steps", "at_rest"):
            if key not in st:
                fail(f"/state attribute {key} missing")
        if len(sys.argv) > 5 and sys.argv[5] == "synthetic":
            check_synthetic(f, st, n)
    print("OK")


def check_synthetic(f, st, n):
    """Bit-exact values of the synthetic bed the Rust test writes (five grains, x[1] = 0.1 + 0.2
    and x[2] = -0.0)."""
    if n < 3:
        fail(f"the synthetic bed has {n} grains: x[1] and x[2] cannot be checked")
    if float(st["t"]) != 0.1 + 0.2:
        fail(f"/state t = {st['t']!r} not bit-exact")
    x = f["/grains/x"][()]
    if x[1] != 0.1 + 0.2:
        fail(f"/grains/x[1] = {x[1]!r}, expected 0.1 + 0.2 exactly")
    if not (x[2] == 0.0 and np.signbit(x[2])):
        fail("/grains/x[2] is not -0.0")


if __name__ == "__main__":
    main()

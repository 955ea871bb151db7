//! Interoperability: a bed file written here must open in h5py with the expected datasets,
//! shapes, dtypes and `units` attributes (checked by `tests/py/check_bed.py`).
//!
//! Uses `$SPLASH_PYTHON` or `python3`. Without Python or h5py the test is skipped with a
//! message, except when `CI=true`, where it fails.

use crate::util;

use splash::dem::{BedState, Contact, Floor, Grains};
use splash::io::{write_bed, BedFile, BedInfo};
use std::path::Path;
use std::process::Command;

#[test]
fn h5py_reads_bed_file() {
    let Some(python) = util::h5py_python("h5py_reads_bed_file") else {
        return;
    };

    let mut g = Grains::default();
    let xs = [1e-4, 0.1 + 0.2, -0.0, 5e-324, 2.5e-3];
    for (k, &x) in xs.iter().enumerate() {
        g.push(x, 1e-4 * k as f64, 0.0, -0.1, 9.81, 2e-4, 1e-8);
    }
    let state = BedState {
        grains: g,
        floor: Floor::uniform(8, 1e-4, 8e-4),
        contacts: vec![
            Contact {
                i: 0,
                j: 1,
                delta_t: 1e-9,
                f_damp: 1.0e-7,
                f_t: -2.0e-8,
                m_roll: 0.0,
            },
            Contact {
                i: 1,
                j: 4,
                delta_t: -0.0,
                f_damp: 1.0e-7,
                f_t: -2.0e-8,
                m_roll: 0.0,
            },
        ],
        floor_contacts: vec![],
        t: 0.1 + 0.2,
        steps: 300,
    };
    let info = BedInfo::from_state(&state, 1e-6, false);
    let bed = BedFile {
        state,
        config_toml: "[bed]\nseed = 1\n".into(),
        inputs: vec![("config".into(), "0".repeat(64))],
        info,
    };
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bed.h5");
    write_bed(&p, &bed).unwrap();

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_bed.py");
    let out = Command::new(&python)
        .arg(&script)
        .arg(&p)
        .args(["5", "8", "2", "synthetic"])
        .output()
        .expect("run the check script");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stdout.trim_end().ends_with("OK"),
        "check_bed.py failed:\n{stdout}\n{stderr}"
    );
}

/// The shipped prepared bed opens in h5py with every dataset, shape and unit.
#[test]
fn h5py_reads_shipped_bed() {
    let Some(python) = util::h5py_python("h5py_reads_shipped_bed") else {
        return;
    };
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/beds/paper_seed1.h5");
    let bed = splash::io::read_bed(&p).unwrap();
    let out = Command::new(&python)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_bed.py"))
        .arg(&p)
        .arg(bed.state.grains.len().to_string())
        .arg(bed.state.floor.x.len().to_string())
        .arg(bed.state.contacts.len().to_string())
        .output()
        .expect("run the check script");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.trim_end().ends_with("OK"),
        "check_bed.py failed on the shipped bed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A table longer than 65535 rows (h5py's chunk-dimension limit) written with the generic table
/// helper reads back in h5py with its units.
#[test]
fn h5py_reads_long_table() {
    use splash::io::{FileKind, H5Writer, Table};
    let Some(python) = util::h5py_python("h5py_reads_long_table") else {
        return;
    };
    let n = 70_000usize;
    let mut t = Table::new();
    t.push(
        "speed",
        "m/s",
        (0..n).map(|k| k as f64 * 0.5).collect::<Vec<_>>(),
    )
    .push("seed", "1", (0..n as u64).collect::<Vec<_>>())
    .push("rebound", "1", vec![true; n].as_slice());
    let mut w = H5Writer::new(FileKind::Ejecta, 1, "", &[]);
    w.table("/ejecta", &t);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ejecta.h5");
    w.write(&p).unwrap();
    let code = "import sys, h5py\n\
        if not __debug__: sys.exit('FAIL: run without -O / PYTHONOPTIMIZE: the checks are asserts')\n\
        f = h5py.File(sys.argv[1], 'r')\n\
        g = f['ejecta']\n\
        assert g.attrs['rows'] == 70000\n\
        for k in ('speed', 'seed', 'rebound'):\n\
        \x20   d = g[k]\n\
        \x20   assert d.shape == (70000,), d.shape\n\
        \x20   assert d.chunks is None or max(d.chunks) <= 65535\n\
        \x20   assert d.attrs['units'] in ('m/s', '1')\n\
        assert g['speed'][69999] == 69999 * 0.5\n\
        assert g['seed'].dtype == 'uint64'\n\
        print('OK')\n";
    let out = Command::new(&python)
        .args(["-c", code])
        .arg(&p)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.trim_end().ends_with("OK"),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

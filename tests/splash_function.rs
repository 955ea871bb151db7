//! `splash splash-function` on the shipped study's ejecta (`results/paper/ejecta.h5`): the
//! HDF5 file verifies, and its CSV and JSON companions agree with it cell by cell and law by
//! law when read without splash (h5py, `csv`, `json`: `tests/py/check_splash_function.py`).
//!
//! Uses `$SPLASH_PYTHON` or `python3`. Without Python or h5py the Python part is skipped with a
//! message, except when `CI=true`, where it fails.

mod common;

use std::path::Path;
use std::process::Command;

fn splash(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(args)
        .output()
        .expect("run splash");
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "splash {args:?} failed: {err}");
    String::from_utf8_lossy(&o.stdout).to_string() + &err
}

#[test]
fn splash_function_of_the_shipped_study_reads_back_without_splash() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ejecta = root.join("results/paper/ejecta.h5");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("splash_function.h5");
    let msg = splash(&[
        "splash-function",
        "--ejecta",
        ejecta.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(msg.contains("72 cells"), "{msg}");
    let (csv, json) = (out.with_extension("csv"), out.with_extension("json"));
    assert!(csv.is_file() && json.is_file());
    splash(&["verify", out.to_str().unwrap()]);
    let shown = splash(&["inspect", out.to_str().unwrap()]);
    for law in [
        "restitution_sine",
        "ejecta_threshold",
        "speed_power",
        "could not be fitted",
    ] {
        assert!(shown.contains(law), "inspect does not show {law}: {shown}");
    }
    // The same inputs give the same file, bit for bit (the bootstrap is seeded).
    let again = dir.path().join("again.h5");
    splash(&[
        "splash-function",
        "--ejecta",
        ejecta.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    let hash = |p: &Path| {
        let v = splash(&["verify", p.to_str().unwrap()]);
        v.split("sha256 ").nth(1).unwrap().trim().to_string()
    };
    assert_eq!(hash(&out), hash(&again));
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        std::fs::read(again.with_extension("csv")).unwrap()
    );
    let Some(python) = common::h5py_python(
        "splash_function_of_the_shipped_study_reads_back_without_splash (its h5py part)",
    ) else {
        return;
    };
    let o = Command::new(&python)
        .arg(root.join("tests/py/check_splash_function.py"))
        .args([&out, &csv, &json])
        .arg("72")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "check_splash_function.py failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The shipped splash function of the single-impact sweep (`results/paper/sweeps/single-impact/`)
/// is the stage's output for `results/paper/sweeps/single.h5` in single-impact mode, and its
/// CSV and JSON agree with it when read without splash.
#[test]
fn the_shipped_single_impact_splash_function_reads_back_without_splash() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("results/paper/sweeps/single-impact");
    let h5 = dir.join("splash_function.h5");
    splash(&["verify", h5.to_str().unwrap()]);
    let shown = splash(&["inspect", h5.to_str().unwrap()]);
    assert!(
        shown.contains("single.h5 (content 4f4ccb4e"),
        "not made from the shipped single-impact sweep: {shown}"
    );
    let mode = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args([
            "inspect",
            root.join("results/paper/sweeps/single.h5")
                .to_str()
                .unwrap(),
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&mode.stdout).contains("single-impact"));
    let Some(python) = common::h5py_python(
        "the_shipped_single_impact_splash_function_reads_back_without_splash (its h5py part)",
    ) else {
        return;
    };
    let o = Command::new(&python)
        .arg(root.join("tests/py/check_splash_function.py"))
        .args([
            &h5,
            &dir.join("splash_function.csv"),
            &dir.join("splash_function.json"),
        ])
        .arg("72")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "check_splash_function.py failed on the single-impact files:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

//! Ejecta by ejection time (`[weighting] time_windows`) on the shipped study's ejecta
//! (`results/paper/ejecta.h5`): without windows `splash weight` writes the shipped weighted file
//! bit for bit; with them it stores each window's bed ejecta, which an independent reader
//! (h5py, `tests/py/check_time_windows.py`) recounts from the ejecta file, weights and all;
//! `splash fit` fits every window with the tail families ranked by AIC, and `splash plot` draws
//! them.
//!
//! Uses `$SPLASH_PYTHON` or `python3`. Without Python or h5py the Python part is skipped with a
//! message, except when `CI=true`, where it fails.

use crate::util::{self, splash_text, verified_hash};

use std::path::Path;
use std::process::Command;

#[test]
fn time_windows_are_weighted_fitted_and_drawn() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ejecta = root.join("results/paper/ejecta.h5");
    let d = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();

    // Without windows: the shipped weighted file, bit for bit.
    let plain = d.path().join("plain.h5");
    splash_text(&["weight", "--ejecta", &s(&ejecta), "--out", &s(&plain)]);
    assert_eq!(
        verified_hash(&plain),
        verified_hash(&root.join("results/paper/weighted.h5"))
    );

    let cfg = d.path().join("tw.toml");
    let text = std::fs::read_to_string(root.join("data/paper.toml")).unwrap();
    let text = text.replacen(
        "[weighting]",
        "[weighting]\ntime_windows = [0.002, 0.005]",
        1,
    );
    // The edit took, in the [weighting] section (a first "[weighting]" elsewhere, or none, would
    // leave the windows out or put them in another section).
    let edited = splash::config::Config::from_toml(&text, "tw.toml").unwrap();
    assert_eq!(edited.weighting.time_windows, [0.002, 0.005]);
    std::fs::write(&cfg, text).unwrap();
    let (w, f, figs) = (
        d.path().join("weighted.h5"),
        d.path().join("fits.h5"),
        d.path().join("figures"),
    );
    splash_text(&[
        "weight",
        "--ejecta",
        &s(&ejecta),
        "--config",
        &s(&cfg),
        "--out",
        &s(&w),
    ]);
    splash_text(&["fit", "--weighted", &s(&w), "--out", &s(&f)]);
    splash_text(&[
        "plot",
        "--fits",
        &s(&f),
        "--weighted",
        &s(&w),
        "--ejecta",
        &s(&ejecta),
        "--out-dir",
        &s(&figs),
    ]);
    assert!(figs.join("vstar_time_windows.png").is_file());
    assert!(figs.join("vstar_time_windows.svg").is_file());
    let Some(python) =
        util::h5py_python("time_windows_are_weighted_fitted_and_drawn (its h5py part)")
    else {
        return;
    };
    let o = Command::new(&python)
        .arg(root.join("tests/py/check_time_windows.py"))
        .args([&ejecta, &w, &f])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "check_time_windows.py failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

//! `splash splash-function` on the shipped study's ejecta (`results/paper/ejecta.h5`): the
//! HDF5 file verifies, and its CSV and JSON companions agree with it cell by cell and law by
//! law when read without splash (h5py, `csv`, `json`: `tests/py/check_splash_function.py`).
//!
//! Uses `$SPLASH_PYTHON` or `python3`. Without Python or h5py the Python part is skipped with a
//! message, except when `CI=true`, where it fails.

use crate::util::{self, splash_text, verified_hash};

use std::path::Path;
use std::process::Command;

#[test]
fn splash_function_of_the_shipped_study_reads_back_without_splash() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ejecta = root.join("results/paper/ejecta.h5");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("splash_function.h5");
    let msg = splash_text(&[
        "splash-function",
        "--ejecta",
        ejecta.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(msg.contains("72 cells"), "{msg}");
    let (csv, json) = (out.with_extension("csv"), out.with_extension("json"));
    assert!(csv.is_file() && json.is_file());
    splash_text(&["verify", out.to_str().unwrap()]);
    let shown = splash_text(&["inspect", out.to_str().unwrap()]);
    for law in [
        "restitution_sine",
        "ejecta_threshold",
        "speed_power",
        "could not be fitted",
        // What format 3 adds.
        "mode            study",
        "P(N = k) for k = 0..",
        "joint law       bed_ejecta",
        "capacity = 1",
        "impacts         7200 recorded",
    ] {
        assert!(shown.contains(law), "inspect does not show {law}: {shown}");
    }
    // The same inputs give the same file, bit for bit (the bootstrap is seeded).
    let again = dir.path().join("again.h5");
    splash_text(&[
        "splash-function",
        "--ejecta",
        ejecta.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(verified_hash(&out), verified_hash(&again));
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        std::fs::read(again.with_extension("csv")).unwrap()
    );
    let Some(python) = util::h5py_python(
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
    splash_text(&["verify", h5.to_str().unwrap()]);
    let shown = splash_text(&["inspect", h5.to_str().unwrap()]);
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
    let Some(python) = util::h5py_python(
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

/// What the files say of their own figures (the shipped study's ejecta with `data/paper.toml`):
/// the CSV's header line gives the counting mode; the restitution has one default, at lift-off,
/// named apart from the one at z0 in every file; a law that is not ranked has no AIC rank (null,
/// never 0); a power law's prefactor has the units (m/s)^(1-p); and every law fitted to the
/// cells weighted over angles carries its impact-angle weights, which sum to 1 over the impact
/// angles of each speed.
#[test]
fn the_files_name_their_definitions_units_and_weights() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("splash_function.h5");
    splash_text(&[
        "splash-function",
        "--ejecta",
        root.join("results/paper/ejecta.h5").to_str().unwrap(),
        "--config",
        root.join("data/paper.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(out.with_extension("csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("# mode: study"), "{}", &csv[..200]);
    assert_eq!(
        lines.next(),
        Some("# default restitution: restitution_liftoff")
    );
    // Then the sweep's facts, one comment line each, before the header.
    let mut lines = lines.skip_while(|l| l.starts_with('#'));
    for fact in [
        "# d_mean [m]: 0.00024",
        "# density [kg/m^3]: 2500",
        "# gravity [m/s^2]: 9.81",
        "# model: published model (no rotation)",
    ] {
        assert!(csv.lines().any(|l| l == fact), "no line {fact}");
    }
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "restitution_liftoff [1]",
        "restitution_z_liftoff [1]",
        "restitution_z0 [1]",
        "restitution_z_z0 [1]",
        "rebound_angle_liftoff [deg]",
        "rebound_angle_z0 [deg]",
    ] {
        assert!(head.contains(&col), "no column {col}: {head:?}");
    }
    for col in [
        "restitution [1]",
        "restitution_z [1]",
        "rebound_angle [deg]",
    ] {
        assert!(!head.contains(&col), "{col}: at lift-off or at z0?");
    }
    let weighted_laws = [
        "rebound_probability",
        "ejecta_threshold",
        "ejecta_energy",
        "speed_power",
        "speed_constant",
    ];
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 72);
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    for law in weighted_laws {
        let (wc, sc) = (col(&format!("weight_{law} [1]")), col("speed [m/s]"));
        let mut sums = std::collections::BTreeMap::<String, f64>::new();
        for r in &rows {
            *sums.entry(r[sc].to_string()).or_default() += r[wc].parse::<f64>().unwrap();
        }
        assert_eq!(sums.len(), 4);
        for (v, s) in sums {
            assert!(
                (s - 1.0).abs() < 1e-12,
                "{law} at {v} m/s: weights sum to {s}"
            );
        }
    }

    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.with_extension("json")).unwrap())
            .unwrap();
    assert_eq!(doc["mode"], "study");
    assert_eq!(doc["default_restitution"], "restitution_liftoff");
    let mut weighted = 0;
    for l in doc["laws"].as_array().unwrap() {
        let (law, group) = (l["law"].as_str().unwrap(), l["group_key"].as_str().unwrap());
        if law == "restitution_sine" {
            assert_eq!(l["figure"], "restitution_liftoff", "{law} {group}");
        }
        if l.get("params").is_some() {
            let rank = &l["aic_rank"];
            if law.starts_with("speed_") {
                assert!(
                    rank.as_u64().is_some_and(|r| r >= 1),
                    "{law} {group}: {rank}"
                );
            } else {
                assert!(rank.is_null(), "{law} {group}: aic_rank {rank}, not null");
            }
            for p in l["params"].as_array().unwrap() {
                let want = match (law, p["name"].as_str().unwrap()) {
                    ("speed_power", "k") => "(m/s)^(1-p)",
                    ("rebound_probability", "v_r")
                    | ("ejecta_threshold", "v_c")
                    | ("speed_constant", "c") => "m/s",
                    ("ejecta_threshold", "a") => "s/m",
                    _ => "1",
                };
                assert_eq!(p["units"], want, "{law} {group} {}", p["name"]);
            }
        }
        if group == "weighted" {
            weighted += 1;
            let w = &l["weights"];
            assert_eq!(w["column"], format!("weight_{law}").as_str(), "{law}");
            assert_eq!(w["sum"], 1.0);
            assert_eq!(w["over"], "impact angles of each speed");
        } else {
            assert!(l.get("weights").is_none(), "{law} {group}");
        }
    }
    assert_eq!(weighted, weighted_laws.len());
}

//! Gold hashes: a change that alters any bit of a result fails here.
//!
//! `tests/gold/gold.toml` (257 grains, 2 speeds x 2 angles x 1 injection) is generated and
//! relaxed into a bed, and its sweep run in each of the six computations: exact, active set,
//! active set with the free-flight skip, in study and in single-impact mode. Every file's
//! content hash (SHA-256 over its datasets and attributes, `splash verify`'s) must equal the
//! value recorded below. A deliberate change of results updates them in the same commit and
//! says why in its message. History: the beds' values were recorded at commit 908fda4, the
//! ejecta's there too and again for ejecta format 2 (lift-off velocity and time, time since the
//! first contact, ejection heights: new datasets only; every dataset and attribute of format 1
//! compared bit-identical with 908fda4's files of the same six sweeps, through h5py).

use crate::util::{content, relaxed_bed, s, splash};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The recorded content hashes: (file, sha256).
const GOLD: [(&str, &str); 8] = [
    (
        "bed_raw",
        "944490a7b1d8168f76ad9c3dbe223e7c958355bef7aa797a176a921a887d53e4",
    ),
    (
        "bed",
        "91cfa4768a5828ba1874ec5b7b3cfe1b4a45fa7ae44992772705bcd5d3a48d34",
    ),
    (
        "study exact",
        "3ef765ff42c7af5eb3dc7d0bc515016a8cf0f1c7978daccd2ff067d47aa98e5e",
    ),
    (
        "study active",
        "96d8df2554e034935c2128a3b0495ee53ee4d8e1a2093511d00c9610b7d16d37",
    ),
    (
        "study active free-flight",
        "e1ccf50c0e4072135ec0cb1c3d4ddd50e399e9007f7fe0e398ae5a58c8b5eaeb",
    ),
    (
        "single-impact exact",
        "ea165fbaf25bbf894771257479d2c66aba2904855058379c9767729e4057ee1e",
    ),
    (
        "single-impact active",
        "ff5f4f34dadbdcd887309813ffc8671bdbbb15357eeef9bf4f1a2746df5fbad1",
    ),
    (
        "single-impact active free-flight",
        "4c05c57eb9faa5e4ab596100c509ddd71f40cfe6a041448533e78efd30d59464",
    ),
];

const CONFIG: &str = include_str!("../gold/gold.toml");

fn gold(name: &str) -> &'static str {
    GOLD.iter().find(|(n, _)| *n == name).unwrap().1
}

fn check(name: &str, file: &Path) {
    let got = content(file);
    // The stored hash is the recomputed one (the file is what it says).
    splash(&["verify", s(file)]);
    assert_eq!(
        got,
        gold(name),
        "{name}: content hash changed from the recorded gold value; if this change of results \
         is deliberate, record the new value here and say why in the commit"
    );
}

/// The bed, generated and relaxed once for all tests: (folder, relaxed bed).
fn bed() -> &'static (tempfile::TempDir, PathBuf) {
    static B: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    B.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let (_, bed) = relaxed_bed(dir.path(), "gold.toml", CONFIG);
        (dir, bed)
    })
}

/// The three marked [sweep] lines of the gold config.
const MARKERS: [&str; 3] = ["# gold: mode", "# gold: active_set", "# gold: free_flight"];

/// The gold config with the three marked [sweep] lines set. Each marker must be there exactly
/// once (a missing one would leave its line at the config's value, and the sweep would run
/// another computation than its name says), none after, and the config must then read back
/// with the values asked for.
fn variant(mode: &str, active_set: bool, free_flight: bool) -> String {
    for m in MARKERS {
        assert_eq!(
            CONFIG.matches(m).count(),
            1,
            "tests/gold/gold.toml must hold the marker `{m}` exactly once"
        );
    }
    let mut out = String::new();
    for line in CONFIG.lines() {
        let line = if line.contains("# gold: mode") {
            format!("mode = \"{mode}\"")
        } else if line.contains("# gold: active_set") {
            format!("active_set = {active_set}")
        } else if line.contains("# gold: free_flight") {
            format!("free_flight = {free_flight}")
        } else {
            line.to_string()
        };
        out.push_str(&line);
        out.push('\n');
    }
    assert_eq!(out.matches("gold:").count(), 0, "the markers were replaced");
    let cfg = splash::config::Config::from_toml(&out, "gold variant").unwrap();
    assert_eq!(
        (
            cfg.sweep.mode.as_str(),
            cfg.sweep.active_set,
            cfg.sweep.free_flight
        ),
        (mode, active_set, free_flight),
        "the gold variant does not run the computation asked for"
    );
    out
}

/// Every variant sets its three lines (fast: no run).
#[test]
fn every_variant_sets_the_marked_lines() {
    for mode in ["study", "single-impact"] {
        for (active_set, free_flight) in [(false, false), (true, false), (true, true)] {
            variant(mode, active_set, free_flight);
        }
    }
}

fn sweep(name: &str, mode: &str, active_set: bool, free_flight: bool) {
    let (dir, bed) = bed();
    let tag = name.replace(' ', "_");
    let cfg = dir.path().join(format!("{tag}.toml"));
    std::fs::write(&cfg, variant(mode, active_set, free_flight)).unwrap();
    let out = dir.path().join(format!("{tag}.h5"));
    splash(&[
        "inject",
        "--bed",
        s(bed),
        "--config",
        s(&cfg),
        "--out",
        s(&out),
        "--threads",
        "1",
    ]);
    check(name, &out);
}

#[test]
fn beds() {
    let (dir, bed) = bed();
    check("bed_raw", &dir.path().join("bed_raw.h5"));
    check("bed", bed);
}

#[test]
fn study_exact() {
    sweep("study exact", "study", false, false);
}

#[test]
fn study_active() {
    sweep("study active", "study", true, false);
}

#[test]
fn study_active_free_flight() {
    sweep("study active free-flight", "study", true, true);
}

#[test]
fn single_impact_exact() {
    sweep("single-impact exact", "single-impact", false, false);
}

#[test]
fn single_impact_active() {
    sweep("single-impact active", "single-impact", true, false);
}

#[test]
fn single_impact_active_free_flight() {
    sweep(
        "single-impact active free-flight",
        "single-impact",
        true,
        true,
    );
}

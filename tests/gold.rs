//! Gold hashes: a change that alters any bit of a result fails here.
//!
//! `tests/gold/gold.toml` (257 grains, 2 speeds x 2 angles x 1 injection) is generated and
//! relaxed into a bed, and its sweep run in each of the six computations: exact, active set,
//! active set with the free-flight skip, in study and in single-impact mode. Every file's
//! content hash (SHA-256 over its datasets and attributes, `splash verify`'s) must equal the
//! value recorded below. The values were recorded at commit 908fda4. A deliberate change of
//! results updates them in the same commit and says why in its message.

use std::path::{Path, PathBuf};
use std::process::Command;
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
        "bf6b6ab494eb39d604eb037ec8ac6d9a80b1e452daddfd3030f685501793204d",
    ),
    (
        "study active",
        "eed9d30b011bf52820b9399a0ea38a1a9041c737aa5cabcd7f9cb871c0fb9ff7",
    ),
    (
        "study active free-flight",
        "5b8655961772622ca5cf8ed968f3496bf87c55e79ed78677cf34acd82079e9b4",
    ),
    (
        "single-impact exact",
        "256cc1bcb1cbc21b3ee23221e7f022e159c783cee0b32cd4abd556c96fec105b",
    ),
    (
        "single-impact active",
        "a239b6c5721121bdfeaa0f44d6911593f800ed456dda7c02455f44043cb48851",
    ),
    (
        "single-impact active free-flight",
        "d0997f4fb21f064132e80e8865b8abd51005f8f600b58cc150ee0688c09cf9df",
    ),
];

const CONFIG: &str = include_str!("gold/gold.toml");

fn splash(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(args)
        .output()
        .expect("run splash");
    assert!(
        o.status.success(),
        "splash {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn content(p: &Path) -> String {
    splash::io::H5File::open(p)
        .unwrap()
        .attr_str("/", "content_sha256")
        .unwrap()
}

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
        let cfg = dir.path().join("gold.toml");
        std::fs::write(&cfg, CONFIG).unwrap();
        let raw = dir.path().join("bed_raw.h5");
        let bed = dir.path().join("bed.h5");
        splash(&["generate", "--config", s(&cfg), "--out", s(&raw)]);
        splash(&["relax", "--bed", s(&raw), "--out", s(&bed)]);
        (dir, bed)
    })
}

/// The gold config with the three marked [sweep] lines set.
fn variant(mode: &str, active_set: bool, free_flight: bool) -> String {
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
    out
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

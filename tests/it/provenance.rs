//! What a stage reads is what its provenance records: every leaf field of the config, changed
//! alone on a copy of one tiny full run (257 grains, 2 injections in study mode on a prepared
//! bed, the active set and the free-flight skip on), reruns exactly the stages that read it and,
//! downstream, those whose inputs changed; a field the prepared bed must share is refused with
//! nothing rewritten.
//!
//! The fields are enumerated from the config's own structs (`splash::config::fields()`), so a
//! field added to the config fails here until it has a row in [`CHANGES`]: the value it is
//! changed to and the stages that read it (read off the code, not off the provenance check).

use crate::util::{content, s, splash_output, text};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// What a change of one field does in `splash run`.
#[derive(Clone, Copy, Debug)]
enum Expect {
    /// These stages read the field (the others rerun only if their inputs changed).
    Reads(&'static [&'static str]),
    /// The prepared bed must share the field's section: the run is refused.
    Refused,
    /// The config is refused with this message.
    Error(&'static str),
}
use Expect::*;

const INJECT: &[&str] = &["inject"];
const WEIGHT: &[&str] = &["weight"];
const WEIGHTS: &[&str] = &["weight", "splash-function"];
const FIT: &[&str] = &["fit"];
const BOOT: &[&str] = &["fit", "splash-function"];
const NONE: &[&str] = &[];

/// Every leaf field: the TOML value it is changed to, and what that does.
const CHANGES: &[(&str, &str, Expect)] = &[
    ("material.density", "2600.0", Refused),
    ("material.gravity", "9.8", Refused),
    ("contact.kn", "500.0", Refused),
    ("contact.kt", "400.0", Refused),
    ("contact.eta_n", "0.0001", Refused),
    ("contact.eta_t", "0.0001", Refused),
    ("contact.mu", "0.31", Refused),
    ("contact.eta_floor", "0.0001", Refused),
    ("contact.clamp_normal", "true", Refused),
    ("contact.rotation", "true", Refused),
    (
        "contact.rolling_friction",
        "0.1",
        Error("must be 0 without rotation"),
    ),
    ("contact.rolling_stiffness", "3.0", Refused),
    ("contact.rolling_damping", "0.2", Refused),
    ("box.length", "0.007", Refused),
    ("box.floor_diameter", "1.2e-4", Refused),
    // The time step and the skin come from the smallest diameter of the config's recipe.
    (
        "bed.diameters",
        "[150e-6, 200e-6, 240e-6, 280e-6, 320e-6]",
        Reads(INJECT),
    ),
    ("bed.counts", "[26, 51, 103, 51, 27]", Reads(NONE)),
    ("bed.area_fraction", "0.3", Reads(NONE)),
    ("bed.seed", "2", Reads(NONE)),
    // The ordered placement packs equal grains: alone, on the five-size recipe, it is refused.
    ("bed.structure", "\"hexagonal\"", Error("one size class")),
    ("integration.steps_per_contact", "25.0", Refused),
    ("integration.skin_fraction", "0.3", Refused),
    // The free-flight skip's rest speed.
    ("relax.max_speed", "2e-5", Reads(INJECT)),
    ("relax.require_contact", "false", Reads(NONE)),
    ("relax.max_force_imbalance", "2e-4", Reads(NONE)),
    ("relax.check_every", "500", Reads(NONE)),
    ("relax.max_time", "2.0", Reads(NONE)),
    ("sweep.speeds", "[2.0]", Reads(INJECT)),
    ("sweep.angles", "[20.0, 45.0]", Reads(INJECT)),
    ("sweep.injections_per_cell", "2", Reads(INJECT)),
    ("sweep.seed", "2", Reads(INJECT)),
    ("sweep.mode", "\"single-impact\"", Reads(INJECT)),
    ("sweep.max_time", "0.5", Reads(INJECT)),
    ("sweep.energy_fraction", "5e-3", Reads(INJECT)),
    ("sweep.airborne", "\"none\"", Reads(INJECT)),
    ("sweep.free_flight", "false", Reads(INJECT)),
    ("sweep.active_set", "false", Reads(INJECT)),
    ("sweep.sleep_speed", "5e-4", Reads(INJECT)),
    ("sweep.sleep_acceleration", "50.0", Reads(INJECT)),
    ("sweep.wake_speed", "2e-3", Reads(INJECT)),
    ("sweep.wake_acceleration", "200.0", Reads(INJECT)),
    ("sweep.quiet_checks", "4", Reads(INJECT)),
    ("sweep.heights", "[1.0, 1.5]", Reads(INJECT)),
    ("sweep.incident_diameter", "200e-6", Reads(INJECT)),
    ("weighting.kind", "\"table\"", Reads(WEIGHTS)),
    ("weighting.a", "8.0", Reads(WEIGHTS)),
    ("weighting.b", "40.0", Reads(WEIGHTS)),
    ("weighting.per_injection", "false", Reads(WEIGHT)),
    ("weighting.angle_bin_width", "10.0", Reads(WEIGHT)),
    ("weighting.angle_max", "90.0", Reads(WEIGHT)),
    ("weighting.vstar_bin_width", "0.2", Reads(WEIGHT)),
    ("weighting.vstar_max", "4.0", Reads(WEIGHT)),
    // The table is read only with kind = "table" (the base run's kind is "exponential").
    ("weighting.table.speeds", "[3.5]", Reads(NONE)),
    ("weighting.table.angles", "[20.0, 45.0]", Reads(NONE)),
    ("weighting.table.weights", "[[1.0, 2.0]]", Reads(NONE)),
    ("weighting.height", "2.0", Reads(WEIGHT)),
    ("weighting.velocity", "\"lift-off\"", Reads(WEIGHT)),
    ("weighting.bed", "0", Reads(WEIGHT)),
    ("weighting.time_windows", "[0.002]", Reads(WEIGHT)),
    ("fit.angle_min", "30.0", Reads(FIT)),
    ("fit.angle_max", "170.0", Reads(FIT)),
    ("fit.bootstrap_resamples", "30", Reads(BOOT)),
    ("fit.seed", "2", Reads(BOOT)),
    (
        "fit.angle_normalisation",
        "\"fraction-per-bin\"",
        Reads(FIT),
    ),
    ("fit.angle_errors", "\"unweighted\"", Reads(FIT)),
    // A copy of the same bed: stages depend on its content, not on its name.
    ("run.bed", "COPY", Reads(NONE)),
    ("run.beds", "BEDS", Error("names both `bed` and `beds`")),
];

/// The stages of `splash run` after the prepared bed, in order.
const STAGES: [&str; 5] = ["inject", "weight", "fit", "splash-function", "plot"];

/// The tiny run's config; `BED` is replaced by the prepared bed's path.
const BASE: &str = "[box]\nlength = 0.006\n[bed]\ncounts = [26, 51, 103, 51, 26]\n\
[sweep]\nspeeds = [3.0]\nangles = [20.0, 40.0]\ninjections_per_cell = 1\nmode = \"study\"\n\
active_set = true\nfree_flight = true\nheights = [1.0, 2.0]\n\
[weighting.table]\nspeeds = [3.0]\nangles = [20.0, 40.0]\nweights = [[1.0, 1.0]]\n\
[fit]\nbootstrap_resamples = 20\n[run]\nbed = \"BED\"\n";

/// `splash ARGS`: whether it succeeded, and what it printed (stdout then stderr).
fn splash(args: &[&str]) -> (bool, String) {
    let o = splash_output(args);
    (o.status.success(), text(&o))
}

/// Content hash of an HDF5 output, or the figures' stamp.
fn hash(p: &Path) -> String {
    if p.is_dir() {
        return fs::read_to_string(p.join(".splash-run-stamp")).unwrap();
    }
    content(p)
}

fn output(stage: &str) -> &'static str {
    match stage {
        "inject" => "ejecta.h5",
        "weight" => "weighted.h5",
        "fit" => "fits.h5",
        "splash-function" => "splash_function.h5",
        "plot" => "figures",
        _ => unreachable!("{stage}"),
    }
}

/// The outputs' hashes, by stage.
fn hashes(out: &Path) -> BTreeMap<&'static str, String> {
    STAGES
        .iter()
        .map(|&st| (st, hash(&out.join(output(st)))))
        .collect()
}

/// The base run: (its folder, the bed, its config text, its outputs' hashes).
struct Base {
    dir: tempfile::TempDir,
    bed: PathBuf,
    config: toml::Table,
    hashes: BTreeMap<&'static str, String>,
}

fn base() -> &'static Base {
    static B: OnceLock<Base> = OnceLock::new();
    B.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let gen = dir.path().join("gen.toml");
        fs::write(&gen, BASE.split("[sweep]").next().unwrap()).unwrap();
        let prep = dir.path().join("prep");
        let (ok, msg) = splash(&[
            "run",
            "--config",
            s(&gen),
            "--out-dir",
            s(&prep),
            "--until",
            "relax",
        ]);
        assert!(ok, "preparing the bed: {msg}");
        let bed = prep.join("bed.h5");
        let text = BASE.replace("BED", s(&bed));
        let cfg = dir.path().join("base.toml");
        fs::write(&cfg, &text).unwrap();
        let out = dir.path().join("out");
        let (ok, msg) = splash(&["run", "--config", s(&cfg), "--out-dir", s(&out)]);
        assert!(ok, "the base run: {msg}");
        for st in STAGES {
            assert!(
                msg.contains(&format!("run: {st:<8} running")),
                "{st}: {msg}"
            );
        }
        let (ok, msg) = splash(&["run", "--config", s(&cfg), "--out-dir", s(&out)]);
        assert!(ok && msg.contains("everything was up to date"), "{msg}");
        Base {
            hashes: hashes(&out),
            config: toml::from_str(&text).unwrap(),
            bed,
            dir,
        }
    })
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let t = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &t);
        } else {
            fs::copy(e.path(), &t).unwrap();
        }
    }
}

/// The base config with `field` ("section.key" or "section.table.key") set to `value`.
fn changed(b: &Base, field: &str, value: toml::Value) -> toml::Table {
    let mut t = b.config.clone();
    let path: Vec<&str> = field.split('.').collect();
    let mut at = &mut t;
    for p in &path[..path.len() - 1] {
        at = at
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .unwrap();
    }
    let key = path[path.len() - 1];
    assert_ne!(
        at.get(key),
        Some(&value),
        "{field}: the value is not a change"
    );
    at.insert(key.to_string(), value);
    t
}

/// The stages a run reports as running.
fn ran(msg: &str) -> Vec<&'static str> {
    STAGES
        .iter()
        .copied()
        .filter(|st| msg.contains(&format!("run: {st:<8} running")))
        .collect()
}

/// Change `field` alone on a copy of the base run and check what reruns; the failure, if any.
fn check(field: &str) -> Result<(), String> {
    let b = base();
    let &(_, value, expect) = CHANGES
        .iter()
        .find(|(f, _, _)| *f == field)
        .unwrap_or_else(|| panic!("{field}: no row in CHANGES; add what a change of it does"));
    let dir = b.dir.path().join(field);
    let out = dir.join("out");
    copy_dir(&b.dir.path().join("out"), &out);
    let value: toml::Value = match value {
        "COPY" => {
            let copy = dir.join("same_bed.h5");
            fs::copy(&b.bed, &copy).unwrap();
            toml::Value::String(s(&copy).into())
        }
        "BEDS" => toml::Value::Array(vec![toml::Value::String(s(&b.bed).into())]),
        v => toml::from_str::<toml::Table>(&format!("v = {v}")).unwrap()["v"].clone(),
    };
    let cfg = dir.join("changed.toml");
    let text = toml::to_string(&changed(b, field, value)).unwrap();
    let parse = |t: &str| splash::config::Config::from_toml(t, field).ok();
    if parse(&text).is_some() {
        let base = toml::to_string(&b.config).unwrap();
        assert_ne!(
            parse(&text),
            parse(&base),
            "{field}: the value is its default"
        );
    }
    fs::write(&cfg, text).unwrap();
    let (ok, msg) = splash(&["run", "--config", s(&cfg), "--out-dir", s(&out)]);
    let after = hashes(&out);
    match expect {
        Refused | Error(_) => {
            if ok {
                return Err(format!("{field}: the run was not refused"));
            }
            let want = match expect {
                Error(m) => m.to_string(),
                _ => format!(
                    "was made with another [{}] section",
                    field.split('.').next().unwrap()
                ),
            };
            if !msg.contains(&want) {
                return Err(format!("{field}: not refused as expected: {msg}"));
            }
            assert_eq!(after, b.hashes, "{field}: a refused run rewrote an output");
        }
        Reads(readers) => {
            if !ok {
                return Err(format!("{field}: the run failed: {msg}"));
            }
            // A stage must run when it reads the field or when one of its inputs changed.
            let changed = |st: &str| after[st] != b.hashes[st];
            let want: Vec<&str> = STAGES
                .iter()
                .copied()
                .filter(|&st| {
                    readers.contains(&st)
                        || match st {
                            "weight" => changed("inject"),
                            "fit" => changed("weight"),
                            "splash-function" => changed("inject"),
                            "plot" => changed("inject") || changed("weight") || changed("fit"),
                            _ => false,
                        }
                })
                .collect();
            if ran(&msg) != want {
                return Err(format!(
                    "{field}: ran {:?}, should have run {want:?}",
                    ran(&msg)
                ));
            }
            // And again: everything is up to date.
            let (ok, msg) = splash(&["run", "--config", s(&cfg), "--out-dir", s(&out)]);
            if !(ok && msg.contains("everything was up to date")) {
                return Err(format!("{field}: a second run was not up to date: {msg}"));
            }
        }
    }
    Ok(())
}

/// Every field of the config's sections `sections`, each checked; all failures reported.
fn each(sections: &[&str]) {
    let mut n = 0;
    let mut failed = Vec::new();
    for f in splash::config::fields() {
        if sections.iter().any(|s| f.split('.').next() == Some(s)) {
            if let Err(e) = check(f) {
                failed.push(e);
            }
            n += 1;
        }
    }
    assert!(n > 0, "no field in {sections:?}");
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

#[test]
fn the_test_has_a_row_for_every_field_and_no_other() {
    let fields = splash::config::fields();
    for f in fields {
        assert!(
            CHANGES.iter().any(|(c, _, _)| c == f),
            "{f}: no row in CHANGES; add what a change of it does"
        );
    }
    for (c, _, _) in CHANGES {
        assert!(fields.contains(c), "{c}: not a field of the config");
    }
}

#[test]
fn the_physics_a_prepared_bed_shares_is_refused() {
    each(&["material", "contact", "box", "integration"]);
}

#[test]
fn the_recipe_and_relax_fields_rerun_what_reads_them() {
    each(&["bed", "relax", "run"]);
}

#[test]
fn the_sweep_fields_rerun_inject() {
    each(&["sweep"]);
}

#[test]
fn the_analysis_fields_rerun_what_reads_them() {
    each(&["weighting", "fit"]);
}

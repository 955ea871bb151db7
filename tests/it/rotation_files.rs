//! The rotation option through the stages (docs/model.md §2.10, docs/formats.md): a small bed
//! generated and relaxed with rotation is written in bed format 2 with its spins; a sweep with
//! rotation injects into it and records every grain's spin at the crossing and at lift-off, read
//! back by an independent reader (the file's own datasets); a sweep without rotation refuses
//! that bed, saying to relax the bed with the sweep's setting, even with --allow-bed-mismatch;
//! and the published model's files keep format 1 and no spin columns.

use crate::util::{relaxed_bed, s, splash, splash_output, text};
use splash::io::{read_bed, read_ejecta, H5File};
use std::path::{Path, PathBuf};

/// tests/gold/gold.toml with rotation and one cell in single-impact mode.
fn config(rotation: bool) -> String {
    let gold = include_str!("../gold/gold.toml")
        .replace("speeds = [2.0, 4.0]", "speeds = [3.0]")
        .replace("angles = [15.0, 60.0]", "angles = [15.0]")
        .replace("mode = \"study\"", "mode = \"single-impact\"");
    if rotation {
        format!("{gold}\n[contact]\nrotation = true\n")
    } else {
        gold
    }
}

/// `splash inject` of `cfg` into `bed`, one thread, beside the bed: the ejecta file.
fn inject(cfg: &Path, bed: &Path) -> PathBuf {
    let out = bed.with_file_name("ejecta.h5");
    splash(&[
        "inject",
        "--config",
        s(cfg),
        "--bed",
        s(bed),
        "--out",
        s(&out),
        "--threads",
        "1",
    ]);
    out
}

#[test]
fn a_rotating_bed_and_sweep_carry_their_spins() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, bed) = relaxed_bed(dir.path(), "rot.toml", &config(true));
    let f = H5File::open(&bed).unwrap();
    assert_eq!(f.attr_u64("/", "format_version").unwrap(), 2);
    let w = f.read::<f64>("/grains/w").unwrap();
    assert!(
        w.iter().any(|&w| w != 0.0),
        "a relaxed rotating bed with no spin at all"
    );
    let b = read_bed(&bed).unwrap();
    assert_eq!(b.state.grains.w, w);

    let out = inject(&cfg, &bed);
    let f = H5File::open(&out).unwrap();
    let (w, lift_w) = (
        f.read::<f64>("/ejecta/w").unwrap(),
        f.read::<f64>("/ejecta/lift_w").unwrap(),
    );
    assert!(!w.is_empty(), "no grain crossed z0");
    assert!(w.iter().all(|w| w.is_finite()) && lift_w.iter().all(|w| w.is_finite()));
    // The incident grain at least comes back up spinning (friction at its impact).
    assert!(
        w.iter().any(|&w| w.abs() > 1.0),
        "spins at the crossing {w:?}"
    );
    let e = read_ejecta(&out).unwrap();
    let read: Vec<f64> = e
        .records
        .iter()
        .flat_map(|r| r.result.ejecta.iter().map(|x| x.w))
        .collect();
    assert_eq!(read, w);

    // A sweep of the published model refuses the rotating bed, whatever is allowed.
    let plain = dir.path().join("plain.toml");
    std::fs::write(&plain, config(false)).unwrap();
    let no = dir.path().join("no.h5");
    for extra in [&[][..], &["--allow-bed-mismatch"][..]] {
        let mut args = vec![
            "inject",
            "--config",
            s(&plain),
            "--bed",
            s(&bed),
            "--out",
            s(&no),
        ];
        args.extend_from_slice(extra);
        let o = splash_output(&args);
        assert!(!o.status.success());
        let msg = text(&o);
        assert!(
            msg.contains("rotation = true")
                && msg.contains("relax the bed with the sweep's setting"),
            "{msg}"
        );
        assert!(!no.exists());
    }
}

#[test]
fn the_published_model_writes_no_spin() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, bed) = relaxed_bed(dir.path(), "plain.toml", &config(false));
    let f = H5File::open(&bed).unwrap();
    assert_eq!(f.attr_u64("/", "format_version").unwrap(), 1);
    assert!(f.read::<f64>("/grains/w").is_err());
    let stored = f.attr_str("/", "config").unwrap();
    assert!(
        !stored.contains("rotation") && !stored.contains("rolling"),
        "{stored}"
    );
    let out = inject(&cfg, &bed);
    let f = H5File::open(&out).unwrap();
    assert!(f.read::<f64>("/ejecta/w").is_err());
    assert!(f.read::<f64>("/ejecta/vx").is_ok());
}

//! `scripts/sensitivity.sh` end to end on the quick preset cut down (2 speeds x 3 angles x 2
//! injections, 2 bootstrap resamples) on the shipped beds: the extra sweeps, every variant's
//! files, `sensitivity.md` with every choice and both speeds, and the bed-variation report.

use splash::io::analysis_file::read_weighted;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// data/quick.toml with the cells cut down, a few resamples, and `[run]` replaced by `run`.
fn config(run: &str) -> String {
    let q = std::fs::read_to_string(root().join("data/quick.toml")).unwrap();
    let mut out = String::new();
    for line in q.lines() {
        let l = if line.starts_with("speeds = ") {
            "speeds = [2.0, 4.0]".to_string()
        } else if line.starts_with("angles = ") {
            "angles = [20.0, 50.0, 80.0]".to_string()
        } else if line.starts_with("injections_per_cell = ") {
            "injections_per_cell = 2".to_string()
        } else if line.starts_with("bootstrap_resamples = ") {
            "bootstrap_resamples = 2".to_string()
        } else if line.starts_with("[run]") {
            break;
        } else {
            line.to_string()
        };
        out.push_str(&l);
        out.push('\n');
    }
    out + "[run]\n" + run + "\n"
}

fn ok(c: &mut Command) -> String {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{c:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn sensitivity_script_measures_every_choice() {
    let exe = env!("CARGO_BIN_EXE_splash");
    let dir = tempfile_dir();
    let bed = |k: u32| root().join(format!("data/beds/paper_seed{k}.h5"));
    let cfg = dir.join("quick.toml");
    std::fs::write(&cfg, config(&format!("bed = {:?}", bed(1)))).unwrap();
    let beds_cfg = dir.join("beds.toml");
    std::fs::write(
        &beds_cfg,
        config(&format!("beds = [{:?}, {:?}]", bed(1), bed(2))),
    )
    .unwrap();
    let study = dir.join("study");
    ok(Command::new(exe)
        .args(["run", "--config"])
        .arg(&cfg)
        .arg("--out-dir")
        .arg(&study));
    ok(Command::new("bash")
        .arg(root().join("scripts/sensitivity.sh"))
        .arg("all")
        .arg(&study)
        .env("SPLASH", exe)
        .env("CONFIG", &cfg)
        .env("BED", bed(1))
        .env("PER_CELL", "2")
        .env("BEDS_CONFIG", &beds_cfg)
        .env("BEDS_DIR", dir.join("beds")));
    let md = std::fs::read_to_string(study.join("sensitivity.md")).unwrap();
    for label in [
        "**default** (35–180°",
        "35–90°",
        "unweighted line through ln(histogram)",
        "maximum likelihood",
        "paper's normalisation: fraction per 5° bin at bin centres",
        "unweighted least squares on the linear histogram",
        "2.5° bins",
        "10° bins",
        "weighting per cell",
        "single-impact counting",
        "velocity at lift-off",
        "h = 1 (heights sweep)",
        "h = 0.5",
        "h = 2",
        "eight beds pooled",
    ] {
        for v in ["| 2 | ", "| 4 | "] {
            assert!(
                md.lines().any(|l| l.starts_with(v) && l.contains(label)),
                "sensitivity.md has no row {label:?} at v_i {v}:\n{md}"
            );
        }
    }
    // The heights sweep's h = 1 against the study's same injections (all of them here).
    assert!(md.contains("| bed ejecta per impact |"), "{md}");
    // The default row's B and A per bin are Table 1's (the study's table1.csv, written by
    // `splash fit`), B in the third column, A per bin beside it.
    let csv = std::fs::read_to_string(study.join("table1.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (cs, cb, ca) = (col("speed"), col("B"), col("A_per_bin"));
    assert!(
        md.contains("| B (deg) | A per bin | exp(mu) |"),
        "sensitivity.md has no A per bin beside B:\n{md}"
    );
    let mut checked = 0;
    for row in csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
    {
        let (Ok(v), Ok(b), Ok(a)) = (
            row[cs].parse::<f64>(),
            row[cb].parse::<f64>(),
            row[ca].parse::<f64>(),
        ) else {
            continue;
        };
        let start = format!("| {v} | **default** (35–180°");
        let line = md.lines().find(|l| l.starts_with(&start)).unwrap();
        let cell = line.split('|').nth(3).unwrap().trim();
        assert!(
            cell.starts_with(&format!("{b:.1}")),
            "B {b} at {v} m/s in table1.csv, {cell:?} in sensitivity.md"
        );
        let cell = line.split('|').nth(4).unwrap().trim();
        assert!(
            cell.starts_with(&format!("{a:.2} [")),
            "A per bin {a} at {v} m/s in table1.csv, {cell:?} in sensitivity.md"
        );
        // The fit made per bin gives A per bin itself, close to the density fit's A / width
        // (the curve at the bin centres instead of averaged over each bin); the maximum-
        // likelihood A normalises the curve on the fit range only and has none.
        let a_of = |label: &str| -> String {
            let start = format!("| {v} | {label}");
            let line = md.lines().find(|l| l.starts_with(&start)).unwrap();
            line.split('|').nth(4).unwrap().trim().to_string()
        };
        let per_bin: f64 = a_of("paper's normalisation")
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (per_bin / a - 1.0).abs() < 0.2,
            "A per bin at {v} m/s: {per_bin} fitted per bin, {a} from the density fit"
        );
        assert_eq!(a_of("maximum likelihood"), "–");
        checked += 1;
    }
    assert!(checked > 0, "no B in table1.csv:\n{csv}");
    // The heights are analysed apart: a grain that rises to 2 d̄ above z_b passed 0.5 d̄
    // first, so h = 0.5 has at least the ejecta of h = 2, and more at some speed.
    let per_impact = |v: &str, label: &str| -> f64 {
        let start = format!("| {v} | {label}");
        let line = md.lines().find(|l| l.starts_with(&start)).unwrap();
        let cell = line.split('|').nth(7).unwrap().trim();
        cell.split(' ').next().unwrap().parse().unwrap()
    };
    let pairs: Vec<(f64, f64)> = ["2", "4"]
        .iter()
        .map(|v| (per_impact(v, "h = 0.5"), per_impact(v, "h = 2")))
        .collect();
    assert!(
        pairs.iter().all(|(lo, hi)| lo >= hi) && pairs.iter().any(|(lo, hi)| lo > hi),
        "bed ejecta per impact at h = 0.5 and h = 2: {pairs:?}\n{md}"
    );
    // Each bed alone holds its half of the injections of the pooled sweep.
    let sens = study.join("sensitivity");
    let n = |p: &Path| -> usize {
        read_weighted(p)
            .unwrap()
            .speeds
            .iter()
            .map(|s| s.impacts.len())
            .sum()
    };
    let pooled = n(&dir.join("beds/weighted.h5"));
    assert_eq!(pooled, 12);
    assert_eq!(n(&sens.join("bed_0.weighted.h5")), 6);
    assert_eq!(n(&sens.join("bed_1.weighted.h5")), 6);
    let beds = std::fs::read_to_string(dir.join("beds/beds.md")).unwrap();
    for s in [
        "paper_seed1.h5",
        "paper_seed2.h5",
        "all beds pooled",
        "one-bed study",
    ] {
        assert!(beds.contains(s), "beds.md lacks {s}:\n{beds}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn tempfile_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("splash-sensitivity-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

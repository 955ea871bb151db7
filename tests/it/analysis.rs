//! End to end on synthetic ejecta: an ejecta file built from random draws with known
//! exponential ejection angles (B = 30 deg) and log-normal speeds (sigma = 0.5) goes through
//! `splash weight`, `splash fit` and `splash plot`; the fitted B and sigma are near the truth,
//! Table 1 (CSV and Markdown) has one row per speed plus the wind-tunnel row, and every
//! figure exists as PNG and SVG (Fig 1 from a synthetic trajectory), h5py reads the weighted
//! and fits files, and `splash inspect` summarises them.

use crate::util::{self, ejectum, s, splash, splash_output, stdout};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use splash::config::Config;
use splash::inject::{InjectionRecord, InjectionResult, StopReason};
use splash::io::analysis_file::{read_fits, read_weighted};
use splash::io::trajectory_file::{write_trajectory, Trajectory};
use splash::io::{write_ejecta, EjectaFile};
use splash::stats::{ContinuousDistribution, LogNormal};
use std::path::Path;
use std::process::Command;

fn synthetic(speeds: &[f64], angles: &[f64], per_cell: u64) -> EjectaFile {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let ln = LogNormal::density(0.0, 0.5).unwrap();
    let mut records = Vec::new();
    let mut cfg = Config::default();
    cfg.sweep.speeds = speeds.to_vec();
    cfg.sweep.angles = angles.to_vec();
    cfg.sweep.injections_per_cell = per_cell;
    cfg.fit.bootstrap_resamples = 40;
    let mut index = 0;
    for &v in speeds {
        for (c, &a) in angles.iter().enumerate() {
            for k in 0..per_cell {
                let n = rng.random_range(2..9);
                let ejecta = (0..n)
                    .map(|j| {
                        // Exponential angle, B = 30 deg, folded into [0, 180).
                        let th = (-30.0 * (1.0 - rng.random::<f64>()).ln()) % 180.0;
                        let sp = 0.1 * v * ln.sample(&mut rng);
                        ejectum(j as u32, j == 0, sp, th)
                    })
                    .collect();
                records.push(InjectionRecord {
                    index,
                    cell: c as u64,
                    k,
                    seed: index,
                    result: InjectionResult {
                        speed: v,
                        angle: a,
                        x0: 0.01,
                        ejecta,
                        other_heights: vec![],
                        first_contact: 0.0,
                        duration: 0.01,
                        steps: 100,
                        stop: StopReason::Settled,
                    },
                });
                index += 1;
            }
        }
    }
    EjectaFile {
        config_toml: cfg.to_toml(),
        bed_hash: "synthetic".into(),
        mode: "study".into(),
        total: index,
        shard: None,
        heights: vec![1.0],
        cells: splash::inject::cell_summary(&records),
        records,
    }
}

#[test]
fn weight_fit_plot_on_synthetic_ejecta() {
    // SPLASH_KEEP_DIR=folder keeps the files for a look.
    let dir = tempfile::tempdir().unwrap();
    let keep = std::env::var_os("SPLASH_KEEP_DIR").map(std::path::PathBuf::from);
    if let Some(k) = &keep {
        std::fs::create_dir_all(k).unwrap();
    }
    let d = keep.as_deref().unwrap_or(dir.path());
    let ej = d.join("ejecta.h5");
    let speeds = [2.0, 4.0];
    write_ejecta(&ej, &synthetic(&speeds, &[10.0, 30.0, 60.0], 150)).unwrap();
    let w = d.join("weighted.h5");
    let f = d.join("fits.h5");
    let t = d.join("table1.csv");
    let figs = d.join("figures");
    splash(&["weight", "--ejecta", s(&ej), "--out", s(&w)]);
    splash(&["fit", "--weighted", s(&w), "--out", s(&f), "--table", s(&t)]);
    // A synthetic trajectory for Fig 1: a bed row, an incident grain, one ejected grain.
    let n = 30;
    let mut tr = Trajectory {
        config_toml: String::new(),
        inputs: vec![],
        speed: 2.0,
        angle: 30.0,
        x0: 0.01,
        z0: 1.0e-3,
        box_length: 0.025,
        d: vec![2.4e-4; n],
        role: (0..n)
            .map(|i| {
                if i == 0 {
                    1
                } else if i == 1 {
                    2
                } else {
                    0
                }
            })
            .collect(),
        t: vec![0.0, 1e-3, 2e-3],
        x: vec![],
        z: vec![],
        ejecta: vec![],
    };
    for f in 0..3 {
        for i in 0..n {
            let fi = f as f64;
            let (x, z) = match i {
                0 => (0.01 + 3e-4 * fi, 1.0e-3 - 2e-4 * fi),
                1 => (0.0102 - 2e-4 * fi, 6e-4 + 4e-4 * fi),
                _ => (0.0085 + 1.2e-4 * i as f64, 6e-4),
            };
            tr.x.push(x);
            tr.z.push(z);
        }
    }
    let traj = d.join("traj.h5");
    write_trajectory(&traj, &tr).unwrap();
    splash(&[
        "plot",
        "--trajectory",
        s(&traj),
        "--fits",
        s(&f),
        "--weighted",
        s(&w),
        "--ejecta",
        s(&ej),
        "--out-dir",
        s(&figs),
    ]);
    let wf = read_weighted(&w).unwrap();
    assert_eq!(wf.speeds.len(), 2);
    let all = &wf.speeds[0].populations[0];
    assert_eq!(all.population, "all");
    let dens: f64 = all
        .angle
        .density
        .iter()
        .zip(all.angle.edges.windows(2))
        .map(|(p, e)| p * (e[1] - e[0]))
        .sum();
    assert!(
        (dens - 1.0).abs() < 1e-9,
        "angle density integrates to {dens}"
    );

    let ff = read_fits(&f).unwrap();
    for k in 0..2 {
        let get = |pop: &str, name: &str| {
            ff.fits
                .iter()
                .find(|x| x.speed_index == k && x.population == pop && x.name == name)
                .unwrap_or_else(|| panic!("no fit {pop}/{name} at speed {k}"))
        };
        let b = get("all", "angle_exp_ls").param("B").unwrap().clone();
        assert!((b.value - 30.0).abs() < 4.0, "B = {b:?}");
        assert!(b.ci_low < b.value && b.value < b.ci_high, "{b:?}");
        let bml = get("all", "angle_exp_ml").value("B");
        assert!((bml - 30.0).abs() < 3.0, "ML B = {bml}");
        let sg = get("all", "vstar_lognormal_ls").value("sigma");
        assert!((sg - 0.5).abs() < 0.06, "sigma = {sg}");
        let sml = get("all", "vstar_lognormal_ml")
            .param("sigma")
            .unwrap()
            .clone();
        assert!((sml.value - 0.5).abs() < 0.04, "ML sigma = {sml:?}");
        assert!(sml.ci_low.is_finite() && sml.ci_high > sml.ci_low);
        // Log-normal data: the log-normal ranks first by AIC.
        assert_eq!(get("all", "vstar_lognormal_ml").attr_f64("aic_rank"), 1.0);
        assert!(get("bed", "angle_exp_ls").value("B").is_finite());
        // The log-linear reading of the published fit, beside the Poisson LS one.
        let (ll, ls) = (get("all", "angle_exp_loglin"), get("all", "angle_exp_ls"));
        assert_eq!(
            ll.attr_str("method"),
            "unweighted straight line through ln(histogram)"
        );
        let (bll, bls) = (ll.value("B"), ls.value("B"));
        assert!(
            (bll - bls).abs() < 0.2 * bls,
            "log-linear B {bll}, LS B {bls}"
        );
        assert!(ll.params.iter().find(|p| p.name == "B").unwrap().ci_high > bll);
    }
    let csv = std::fs::read_to_string(&t).unwrap();
    assert_eq!(csv.lines().count(), 1 + speeds.len() + 1, "{csv}");
    assert!(csv.lines().last().unwrap().starts_with("wind tunnel"));
    let md = std::fs::read_to_string(d.join("table1.md")).unwrap();
    assert!(
        md.contains("| wind tunnel |") && md.contains("| 2 |"),
        "{md}"
    );
    // The study's Table 1 beside every speed, from the reference values; edited in a copy of
    // data/reference.toml, the table follows.
    assert!(
        md.contains("| 2 published | 0.830 | 0.830 | 17.300 (Δ = "),
        "{md}"
    );
    assert!(
        md.contains("| 4 published | 2.600 | 2.600 | 28.600 (Δ = "),
        "{md}"
    );
    let column = |csv: &str, name: &str| -> Vec<String> {
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let j = head
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name}"));
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(j).unwrap().to_string())
            .collect()
    };
    assert_eq!(column(&csv, "B_published"), ["17.3000", "28.6000", ""]);
    let dev: f64 = column(&csv, "B_dev")[0].parse().unwrap();
    let (b, boot_se): (f64, f64) = (
        column(&csv, "B")[0].parse().unwrap(),
        column(&csv, "B_boot_se")[0].parse().unwrap(),
    );
    // (The CSV rounds to 4 decimals.)
    let close = |x: f64, y: f64| (x - y).abs() < 1e-3 * (1.0 + y.abs());
    assert!(close(dev, (b - 17.3) / boot_se), "{dev} {b} {boot_se}");
    let edited = d.join("reference.toml");
    std::fs::write(
        &edited,
        splash::reference::BUILTIN.replace("[14.6, 17.3, 25.8, 28.6]", "[14.6, 99.9, 25.8, 28.6]"),
    )
    .unwrap();
    let t2 = d.join("table1_edited.csv");
    let f2 = d.join("fits_edited.h5");
    splash(&[
        "fit",
        "--weighted",
        s(&w),
        "--out",
        s(&f2),
        "--table",
        s(&t2),
        "--reference",
        s(&edited),
    ]);
    let csv2 = std::fs::read_to_string(&t2).unwrap();
    assert_eq!(column(&csv2, "B_published"), ["99.9000", "28.6000", ""]);
    let dev2: f64 = column(&csv2, "B_dev")[0].parse().unwrap();
    assert!(close(dev2, (b - 99.9) / boot_se), "{dev2}");
    assert_eq!(column(&csv2, "B_dev")[1], column(&csv, "B_dev")[1]);
    for stem in [
        "fig2_ejection_angle",
        "fig3_vstar_v2",
        "fig3_vstar_v4_log",
        "fig4_angle_speed_v2",
        "splash_function",
        "fig1_collision",
    ] {
        for ext in ["png", "svg"] {
            let p = figs.join(format!("{stem}.{ext}"));
            let n = std::fs::metadata(&p)
                .unwrap_or_else(|_| panic!("{} missing", p.display()))
                .len();
            assert!(n > 5000, "{} is only {n} bytes", p.display());
        }
    }
    h5py_check(&w, &f, speeds.len());

    // One clear line for a wrong input file and for a weight table that misses a cell.
    let o = splash_output(&["fit", "--weighted", s(&ej), "--out", s(&d.join("x.h5"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("weighted") && err.lines().count() == 1,
        "{err}"
    );
    let bad = d.join("bad.toml");
    std::fs::write(
        &bad,
        "[weighting]\nkind = \"table\"\n[weighting.table]\nspeeds = [2.0]\nangles = [10.0]\nweights = [[1.0]]\n",
    )
    .unwrap();
    let o = splash_output(&[
        "weight",
        "--ejecta",
        s(&ej),
        "--config",
        s(&bad),
        "--out",
        s(&d.join("x.h5")),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("weighting.table") && err.lines().count() == 1,
        "{err}"
    );
    let out = stdout(&splash(&["inspect", s(&w)]));
    assert!(out.contains("weighted"), "{out}");
    let out = stdout(&splash(&["inspect", s(&f)]));
    assert!(out.contains("fits"), "{out}");
}

/// h5py reads the weighted and fits files (tests/py/check_analysis.py). Uses `$SPLASH_PYTHON`
/// or `python3`; skipped with a message without Python or h5py, except when `CI=true`.
fn h5py_check(w: &Path, f: &Path, n: usize) {
    let Some(python) = util::h5py_python("weight_fit_plot_on_synthetic_ejecta (its h5py part)")
    else {
        return;
    };
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_analysis.py");
    let o = Command::new(&python)
        .arg(&script)
        .arg(w)
        .arg(f)
        .arg(n.to_string())
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("OK"),
        "h5py: {out} {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `[weighting] height` picks the records of one ejection height: on a file whose second height
/// holds every ejectum at half its speed, the weighted mean speeds halve; `velocity` picks the
/// lift-off velocity; a height the sweep did not record is refused, naming the heights it did.
#[test]
fn weight_analyses_the_chosen_height() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut e = synthetic(&[2.0], &[10.0, 60.0], 20);
    e.heights = vec![1.0, 0.5];
    let mut cfg = Config::from_toml(&e.config_toml, "synthetic").unwrap();
    cfg.sweep.heights = e.heights.clone();
    e.config_toml = cfg.to_toml();
    for r in &mut e.records {
        for x in &mut r.result.ejecta {
            (x.lift_vx, x.lift_vz) = (2.0 * x.vx, 2.0 * x.vz);
        }
        r.result.other_heights = r
            .result
            .ejecta
            .iter()
            .map(|x| {
                let mut y = x.clone();
                y.height_index = 1;
                (y.vx, y.vz, y.speed) = (0.5 * x.vx, 0.5 * x.vz, 0.5 * x.speed);
                y
            })
            .collect();
    }
    let ej = d.join("ejecta.h5");
    write_ejecta(&ej, &e).unwrap();
    let mean = |height: &str| -> f64 {
        let c = d.join(format!("h{}.toml", height.replace(' ', "_")));
        let mut text = e.config_toml.clone();
        let (h, v) = height.split_once(' ').unwrap_or((height, "crossing"));
        text = text.replace(
            "[weighting]\n",
            &format!("[weighting]\nheight = {h}\nvelocity = \"{v}\"\n"),
        );
        std::fs::write(&c, text).unwrap();
        let w = d.join(format!("w{}.h5", height.replace(' ', "_")));
        splash(&[
            "weight",
            "--ejecta",
            s(&ej),
            "--config",
            s(&c),
            "--out",
            s(&w),
        ]);
        let f = splash::io::analysis_file::read_weighted(&w).unwrap();
        f.speeds[0].populations[0].mean_speed
    };
    let (one, half) = (mean("1.0"), mean("0.5"));
    assert!((half - 0.5 * one).abs() < 1e-12 * one, "{one} {half}");
    // `[weighting] velocity = "lift-off"` analyses the lift-off velocities (twice the crossing
    // ones here).
    let lift = mean("1.0 lift-off");
    assert!((lift - 2.0 * one).abs() < 1e-12 * one, "{one} {lift}");
    let c = d.join("h2.toml");
    std::fs::write(
        &c,
        e.config_toml
            .replace("[weighting]\n", "[weighting]\nheight = 2.0\n"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(["weight", "--ejecta", s(&ej), "--config", s(&c), "--out"])
        .arg(d.join("w2.h5"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("[1.0, 0.5]"), "{err}");
    assert!(err.contains("height = 2 is not among them"), "{err}");
}

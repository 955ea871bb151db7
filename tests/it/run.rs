//! `splash run` end to end on a tiny config (257 grains, 2 speeds x 2 angles x 1 injection,
//! single-impact, `--until inject`): every stage runs; a second run finds every stage up to date
//! and changes nothing; a changed [sweep] reruns inject only; a run killed during inject and rerun
//! gives the same ejecta as an uninterrupted run; and the Makefile path (`make -j2`, two shards)
//! gives the same ejecta as `splash run`; each config section changed alone reruns exactly the
//! stages after it.

use crate::util::{self, content, s, splash_output};

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant, SystemTime};

const TINY: &str = "[box]\nlength = 0.006\n[bed]\ncounts = [26, 51, 103, 51, 26]\n\
[sweep]\nspeeds = [2.0, 3.0]\nangles = [10.0, 30.0]\ninjections_per_cell = 1\n\
mode = \"single-impact\"\n";

fn run(cfg: &Path, out: &Path) -> Output {
    let args = ["run", "--config", s(cfg), "--out-dir", s(out)];
    splash_output(&[&args[..], &["--until", "inject", "--threads", "1"]].concat())
}

fn ok_run(cfg: &Path, out: &Path) -> String {
    let o = run(cfg, out);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "splash run failed: {err}");
    String::from_utf8_lossy(&o.stdout).to_string() + &err
}

fn mtime(p: &Path) -> SystemTime {
    fs::metadata(p).unwrap().modified().unwrap()
}

fn tiny(dir: &Path) -> PathBuf {
    let cfg = dir.join("tiny.toml");
    fs::write(&cfg, TINY).unwrap();
    cfg
}

/// One uninterrupted run, shared by the tests: (its folder, the ejecta's content hash).
fn reference() -> &'static (tempfile::TempDir, String) {
    static R: OnceLock<(tempfile::TempDir, String)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let cfg = tiny(dir.path());
        let out = dir.path().join("out");
        let msg = ok_run(&cfg, &out);
        for st in ["generate", "relax", "inject"] {
            assert!(msg.contains(&format!("run: {st:<8} running")), "{msg}");
        }
        let h = content(&out.join("ejecta.h5"));
        (dir, h)
    })
}

#[test]
fn second_run_is_up_to_date_and_a_sweep_change_reruns_inject_only() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny(dir.path());
    let out = dir.path().join("out");
    let msg = ok_run(&cfg, &out);
    for st in ["generate", "relax", "inject"] {
        assert!(msg.contains(&format!("run: {st:<8} running")), "{msg}");
    }
    for f in ["bed_raw.h5", "bed.h5", "ejecta.h5"] {
        assert!(
            msg.contains(s(&out.join(f))),
            "output {f} not listed: {msg}"
        );
    }
    let files: Vec<PathBuf> = ["bed_raw.h5", "bed.h5", "ejecta.h5"]
        .iter()
        .map(|f| out.join(f))
        .collect();
    let before: Vec<(SystemTime, String)> = files.iter().map(|f| (mtime(f), content(f))).collect();
    assert_eq!(before[2].1, reference().1, "run is not deterministic");

    let msg = ok_run(&cfg, &out);
    for st in ["generate", "relax", "inject"] {
        assert!(msg.contains(&format!("run: {st:<8} up to date")), "{msg}");
    }
    let after: Vec<(SystemTime, String)> = files.iter().map(|f| (mtime(f), content(f))).collect();
    assert_eq!(before, after, "an up-to-date run changed a file");

    // Same values, other spelling: still up to date (sections compare canonically).
    assert_eq!(TINY.matches("[2.0, 3.0]").count(), 1, "the respelled line");
    fs::write(&cfg, TINY.replace("[2.0, 3.0]", "[ 2.0 , 3.0 ] # m/s")).unwrap();
    let msg = ok_run(&cfg, &out);
    assert!(msg.contains("run: inject   up to date"), "{msg}");

    fs::write(&cfg, format!("{TINY}seed = 7\n")).unwrap();
    let msg = ok_run(&cfg, &out);
    assert!(msg.contains("run: generate up to date"), "{msg}");
    assert!(msg.contains("run: relax    up to date"), "{msg}");
    assert!(
        msg.contains("run: inject   running (its parameters changed: plan.seed)"),
        "{msg}"
    );
    assert_eq!(mtime(&files[1]), before[1].0, "the bed was rewritten");
    assert_ne!(content(&files[2]), before[2].1, "the ejecta did not change");
}

#[test]
fn run_killed_during_inject_resumes_to_identical_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny(dir.path());
    let out = dir.path().join("out");
    let journal = out.join("ejecta.h5.journal");
    let mut child = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(["run", "--config", s(&cfg), "--out-dir", s(&out)])
        .args(["--until", "inject", "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once the journal holds at least one injection (it grew past its header).
    let t0 = Instant::now();
    let mut header_len = None;
    loop {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "inject never started"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "run ended before the kill"
        );
        if let Ok(m) = fs::metadata(&journal) {
            match header_len {
                None => header_len = Some(m.len()),
                Some(h) if m.len() > h => break,
                _ => {}
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(!out.join("ejecta.h5").exists(), "killed too late");

    let msg = ok_run(&cfg, &out);
    assert!(msg.contains("run: relax    up to date"), "{msg}");
    assert!(
        !msg.contains("(0 from the journal"),
        "did not resume: {msg}"
    );
    assert_eq!(content(&out.join("ejecta.h5")), reference().1);
    let (rdir, _) = reference();
    assert_eq!(
        content(&out.join("bed.h5")),
        content(&rdir.path().join("out/bed.h5"))
    );
}

#[test]
fn makefile_with_two_shards_equals_splash_run() {
    if let Err(e) = Command::new("make").arg("--version").output() {
        util::skip_or_fail(
            "makefile_with_two_shards_equals_splash_run",
            &format!("cannot run `make`: {e}"),
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cfg = tiny(dir.path());
    let out = dir.path().join("mk");
    let pipeline = Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline");
    let make = |target: &str| {
        let o = Command::new("make")
            .arg("-C")
            .arg(&pipeline)
            .args(["-j2", target, "BED=", "SHARDS=2"])
            .arg(format!("CONFIG={}", s(&cfg)))
            .arg(format!("OUT={}", s(&out)))
            .arg(format!("SPLASH={}", env!("CARGO_BIN_EXE_splash")))
            .output()
            .unwrap();
        let text =
            String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "make failed: {text}");
        text
    };
    make("ejecta");
    assert_eq!(content(&out.join("ejecta.h5")), reference().1);
    let again = make("ejecta");
    assert!(again.contains("Nothing to be done"), "{again}");
}

/// One field of each section of the config changed alone reruns exactly the stages that read it
/// and, downstream, those whose inputs changed, through plot; the reference values changed alone
/// rerun fit, the splash function and plot. The sections are `splash::config::sections()`, read
/// off the `Config` struct: a new section fails this test until it is given a case here. (Every
/// field of every section: tests/it/provenance.rs.)
#[test]
fn each_section_changed_alone_reruns_exactly_the_stages_after_it() {
    const STAGES: [&str; 7] = [
        "generate",
        "relax",
        "inject",
        "weight",
        "fit",
        "splash-function",
        "plot",
    ];
    const ALL: &[&str] = &STAGES;
    const FROM_RELAX: &[&str] = STAGES.split_at(1).1;
    // (section, base lines, changed line, the stages that rerun).
    let cases: [(&str, &str, &str, &[&str]); 10] = [
        ("material", "", "gravity = 9.80", ALL),
        // The friction coefficient is not used to place the grains: relaxation reads it first.
        ("contact", "", "mu = 0.31", FROM_RELAX),
        ("box", "length = 0.006", "floor_diameter = 1.2e-4", ALL),
        ("bed", "counts = [26, 51, 103, 51, 26]", "seed = 2", ALL),
        // Nor the Verlet skin.
        ("integration", "", "skin_fraction = 0.3", FROM_RELAX),
        (
            "relax",
            "max_speed = 1e-3\nmax_force_imbalance = 1e-2",
            "check_every = 500",
            FROM_RELAX,
        ),
        (
            "sweep",
            "speeds = [2.0, 3.0]\nangles = [10.0, 30.0]\ninjections_per_cell = 1\n\
             mode = \"single-impact\"",
            "seed = 7",
            STAGES.split_at(2).1,
        ),
        // The splash function does not read the histograms' bins.
        (
            "weighting",
            "",
            "angle_bin_width = 10.0",
            &["weight", "fit", "plot"],
        ),
        (
            "fit",
            "bootstrap_resamples = 10",
            "seed = 2",
            &["fit", "splash-function", "plot"],
        ),
        ("run", "", "beds = [\"@BED@\"]", &[]),
    ];
    let names: Vec<&str> = cases.iter().map(|c| c.0).collect();
    assert_eq!(
        names,
        splash::config::sections(),
        "a section has no case here"
    );
    let text = |changed: Option<&str>, bed: &Path| -> String {
        let mut t = String::new();
        for (name, base, change, _) in &cases {
            t.push_str(&format!("[{name}]\n{base}\n"));
            if changed == Some(*name) {
                t.push_str(&change.replace("@BED@", s(bed)));
                t.push('\n');
            }
        }
        t
    };
    let splash_run = |cfg: &Path, out: &Path, extra: &[&str]| -> String {
        let o = Command::new(env!("CARGO_BIN_EXE_splash"))
            .args([
                "run",
                "--config",
                s(cfg),
                "--out-dir",
                s(out),
                "--threads",
                "1",
            ])
            .args(extra)
            .output()
            .expect("run splash");
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(o.status.success(), "splash run failed: {err}");
        err
    };
    let ran = |msg: &str| -> Vec<&'static str> {
        STAGES
            .iter()
            .copied()
            .filter(|st| {
                let running = msg.contains(&format!("run: {st:<8} running"));
                let current = msg.contains(&format!("run: {st:<8} up to date"))
                    || (matches!(*st, "generate" | "relax")
                        && msg.contains("using the prepared bed"));
                assert!(running != current, "stage {st}: {msg}");
                !current
            })
            .collect()
    };
    let copy_dir = |from: &Path, to: &Path| {
        fs::create_dir_all(to).unwrap();
        for e in fs::read_dir(from).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_dir() {
                let sub = to.join(e.file_name());
                fs::create_dir_all(&sub).unwrap();
                for f in fs::read_dir(e.path()).unwrap() {
                    let f = f.unwrap();
                    fs::copy(f.path(), sub.join(f.file_name())).unwrap();
                }
            } else {
                fs::copy(e.path(), to.join(e.file_name())).unwrap();
            }
        }
    };

    let dir = tempfile::tempdir().unwrap();
    let base_out = dir.path().join("base");
    let base_cfg = dir.path().join("base.toml");
    fs::write(&base_cfg, text(None, Path::new(""))).unwrap();
    assert_eq!(ran(&splash_run(&base_cfg, &base_out, &[])), STAGES);
    assert!(ran(&splash_run(&base_cfg, &base_out, &[])).is_empty());

    let reference = dir.path().join("reference.toml");
    assert_eq!(
        splash::reference::BUILTIN.matches("value = 40.6").count(),
        1,
        "the edited reference value"
    );
    fs::write(
        &reference,
        splash::reference::BUILTIN.replace("value = 40.6", "value = 41.0"),
    )
    .unwrap();
    std::thread::scope(|scope| {
        let mut jobs = Vec::new();
        for (name, _, _, want) in &cases {
            let (out, cfg) = (
                dir.path().join(name),
                dir.path().join(format!("{name}.toml")),
            );
            let (base_out, text, splash_run, ran, copy_dir) =
                (&base_out, &text, &splash_run, &ran, &copy_dir);
            jobs.push(scope.spawn(move || {
                copy_dir(base_out, &out);
                fs::write(&cfg, text(Some(name), &out.join("bed.h5"))).unwrap();
                let msg = splash_run(&cfg, &out, &[]);
                assert_eq!(ran(&msg), *want, "[{name}] changed alone: {msg}");
            }));
        }
        let (base_cfg, base_out, reference) = (&base_cfg, &base_out, &reference);
        let root = dir.path();
        jobs.push(scope.spawn(move || {
            let out = root.join("reference");
            copy_dir(base_out, &out);
            let msg = splash_run(base_cfg, &out, &["--reference", s(reference)]);
            // Fit, the splash function (whose figures draw the measured laws) and plot.
            assert_eq!(
                ran(&msg),
                ["fit", "splash-function", "plot"],
                "reference changed: {msg}"
            );
            let table = fs::read_to_string(out.join("table1.csv")).unwrap();
            assert!(table.contains(",41.0000,"), "{table}");
        }));
        for j in jobs {
            j.join().unwrap();
        }
    });
}

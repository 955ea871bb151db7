//! The command line end to end: generate, relax (with a mid-fall stop and resume through files),
//! inspect and verify; and bad input giving one clear line, a non-zero exit, no panic, and no
//! damage to an existing output.

use crate::util::{s, splash_output, splash_text};
use splash::io::{read_bed, FileKind, H5Writer};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

const TINY: &str = "[box]\nlength = 0.006\n[bed]\ncounts = [26, 51, 103, 51, 26]\nseed = 3\n";

fn tiny_raw(dir: &Path) -> PathBuf {
    let cfg = dir.join("tiny.toml");
    fs::write(&cfg, TINY).unwrap();
    let raw = dir.join("raw.h5");
    splash_text(&["generate", "--config", s(&cfg), "--out", s(&raw)]);
    raw
}

#[test]
fn relax_stopped_mid_fall_and_resumed_equals_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let raw = tiny_raw(d);
    let (a, b, c) = (d.join("a.h5"), d.join("b.h5"), d.join("c.h5"));
    // 300,000 + 30,000 steps in two runs (the first stops 27 ms into the fall, as grains land
    // and pile up), against 330,000 in one.
    let msg = splash_text(&[
        "relax",
        "--bed",
        s(&raw),
        "--out",
        s(&a),
        "--max-steps",
        "300000",
    ]);
    assert!(msg.contains("not at rest"), "{msg}");
    splash_text(&[
        "relax",
        "--bed",
        s(&a),
        "--out",
        s(&b),
        "--max-steps",
        "30000",
    ]);
    splash_text(&[
        "relax",
        "--bed",
        s(&raw),
        "--out",
        s(&c),
        "--max-steps",
        "330000",
    ]);
    let (mid, resumed, straight) = (
        read_bed(&a).unwrap(),
        read_bed(&b).unwrap(),
        read_bed(&c).unwrap(),
    );
    assert!(
        !mid.info.at_rest && mid.info.max_speed > 0.01,
        "not mid-fall"
    );
    assert!(
        mid.state
            .contacts
            .iter()
            .filter(|c| c.delta_t != 0.0)
            .count()
            > 20
    );
    assert_eq!(resumed.state.steps, 330_000);
    assert!(
        resumed.state == straight.state,
        "resumed state differs from the uninterrupted one"
    );
}

#[test]
fn full_tiny_pipeline_relaxes_and_inspects() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let raw = tiny_raw(d);
    let bed = d.join("bed.h5");
    let cp = d.join("checkpoint.h5");
    let msg = splash_text(&[
        "relax",
        "--bed",
        s(&raw),
        "--out",
        s(&bed),
        "--checkpoint",
        s(&cp),
        "--checkpoint-every",
        "200000",
    ]);
    assert!(msg.contains("at rest after"), "{msg}");
    assert!(cp.exists(), "no checkpoint written");
    let b = read_bed(&bed).unwrap();
    assert!(b.info.at_rest);
    assert!((b.info.floor_force_over_weight.unwrap() - 1.0).abs() < 1e-3);
    let text = splash_text(&["inspect", s(&bed)]);
    for needle in [
        "splash bed file",
        "at rest         yes",
        "z_b",
        "floor / weight",
        "content sha256",
        "raw.h5",
    ] {
        assert!(text.contains(needle), "inspect lacks {needle:?}:\n{text}");
    }
    assert!(splash_text(&["verify", s(&bed)]).contains("OK"));
    // The provenance names inputs by file name, never by folder.
    let provenance: Vec<&str> = text.lines().skip(1).collect();
    assert!(
        !provenance.join("\n").contains(s(d)),
        "a folder path in the provenance:\n{text}"
    );
}

/// A failing command: exit code 1, one line on stderr naming `needle`, no panic, and the
/// existing output file untouched.
fn refused(args: &[&str], needle: &str, existing: &Path) {
    let before = fs::read(existing).unwrap();
    let out = splash_output(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "splash {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "{needle:?} not in: {err}");
    assert_eq!(
        fs::read(existing).unwrap(),
        before,
        "existing output changed"
    );
}

#[test]
fn bad_input_gives_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let existing = d.join("existing.h5");
    fs::write(&existing, b"precious results").unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/beds/paper_seed1.h5");
    let bytes = fs::read(&shipped).unwrap();

    let truncated = d.join("truncated.h5");
    fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    refused(
        &["relax", "--bed", s(&truncated), "--out", s(&existing)],
        "truncated.h5",
        &existing,
    );
    refused(&["inspect", s(&truncated)], "truncated.h5", &existing);

    let random = d.join("random.h5");
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let noise: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u8
        })
        .collect();
    fs::write(&random, noise).unwrap();
    refused(
        &["relax", "--bed", s(&random), "--out", s(&existing)],
        "not an HDF5 file",
        &existing,
    );
    refused(&["bench", "--bed", s(&random)], "random.h5", &existing);

    let other = d.join("ejecta.h5");
    let mut w = H5Writer::new(FileKind::Ejecta, 1, "", &[]);
    w.dataset("/injections/speed", "m/s", vec![1.0f64]);
    w.write(&other).unwrap();
    refused(
        &["relax", "--bed", s(&other), "--out", s(&existing)],
        "its kind is 'ejecta'",
        &existing,
    );

    let neg = d.join("neg.toml");
    fs::write(&neg, "[contact]\nkn = -1.0e4\n").unwrap();
    refused(
        &["generate", "--config", s(&neg), "--out", s(&existing)],
        "contact.kn",
        &existing,
    );

    let unknown = d.join("unknown.toml");
    fs::write(&unknown, "[contact]\nstiffness = 1.0\n").unwrap();
    refused(
        &["generate", "--config", s(&unknown), "--out", s(&existing)],
        "unknown field `stiffness`",
        &existing,
    );

    // [run] naming both one bed and a list of beds.
    let both = d.join("both.toml");
    fs::write(
        &both,
        format!(
            "[run]\nbed = \"{}\"\nbeds = [\"{}\"]\n",
            shipped.display(),
            shipped.display()
        ),
    )
    .unwrap();
    let out_dir = d.join("out");
    refused(
        &["run", "--config", s(&both), "--out-dir", s(&out_dir)],
        "both `bed` and `beds`",
        &existing,
    );
    // A bed list whose second file is not a bed.
    let list = d.join("list.toml");
    fs::write(
        &list,
        format!(
            "[run]\nbeds = [\"{}\", \"{}\"]\n",
            shipped.display(),
            random.display()
        ),
    )
    .unwrap();
    refused(
        &["run", "--config", s(&list), "--out-dir", s(&out_dir)],
        "random.h5",
        &existing,
    );

    let missing = d.join("nope.toml");
    refused(
        &["generate", "--config", s(&missing), "--out", s(&existing)],
        "nope.toml",
        &existing,
    );
}

#[test]
fn inject_refuses_a_bed_of_another_model_unless_told() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/beds/paper_seed1.h5");
    let sweep = "[sweep]\nspeeds = [2.0]\nangles = [30.0]\ninjections_per_cell = 1\n\
                 mode = \"single-impact\"\nmax_time = 2e-4\n";
    let other = d.join("other.toml");
    fs::write(&other, format!("[contact]\nkn = 2.0e4\n{sweep}")).unwrap();
    let existing = d.join("ejecta.h5");
    fs::write(&existing, b"precious").unwrap();
    refused(
        &[
            "inject",
            "--bed",
            s(&shipped),
            "--config",
            s(&other),
            "--out",
            s(&existing),
        ],
        "another [contact] section",
        &existing,
    );
    let out = d.join("forced.h5");
    splash_text(&[
        "inject",
        "--bed",
        s(&shipped),
        "--config",
        s(&other),
        "--out",
        s(&out),
        "--allow-bed-mismatch",
    ]);
    assert!(out.exists());
    // A config of the same model with its own sweep is accepted as it is.
    let same = d.join("same.toml");
    fs::write(&same, sweep).unwrap();
    let out2 = d.join("same.h5");
    splash_text(&[
        "inject",
        "--bed",
        s(&shipped),
        "--config",
        s(&same),
        "--out",
        s(&out2),
    ]);
}

/// Without --out-dir, `splash run` writes to results/<the config file's name>.
#[test]
fn run_writes_to_results_named_after_the_config() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("tiny.toml"), TINY).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_splash"))
        .current_dir(dir.path())
        .args(["run", "--config", "tiny.toml", "--until", "generate"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.path().join("results/tiny/bed_raw.h5").exists());
}

/// Output read by a reader that has stopped (`splash inspect bed.h5 | head -0`) ends splash
/// quietly, as a Unix tool: ended by SIGPIPE at its first line, nothing on stderr, no panic.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_inspect_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let bed = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/beds/paper_seed1.h5");
    // A pipe whose reading end is closed before splash starts (so that splash cannot print
    // before it closes): the stdin of a process that has already ended.
    let mut reader = Command::new(env!("CARGO_BIN_EXE_splash"))
        .arg("--version")
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("run splash");
    let pipe = reader.stdin.take().unwrap();
    assert!(reader.wait().unwrap().success());
    let out = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(["inspect", s(&bed)])
        .stdout(Stdio::from(pipe))
        .stderr(Stdio::piped())
        .output()
        .expect("run splash");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.is_empty(), "not quiet: {err}");
    assert_eq!(
        out.status.signal(),
        Some(libc::SIGPIPE),
        "not ended by the closed pipe ({}): {err}",
        out.status
    );
}

/// Without a terminal (here: stderr is a pipe), relax and inject print progress lines at the
/// interval of `--progress-every`: relax its elapsed time and state, inject done / total, rate
/// and ETA.
#[test]
fn batch_logs_get_progress_lines_at_the_set_interval() {
    let dir = tempfile::tempdir().unwrap();
    let raw = tiny_raw(dir.path());
    let bed = dir.path().join("bed.h5");
    let out = splash_output(&[
        "--progress-every",
        "0.05",
        "relax",
        "--bed",
        s(&raw),
        "--out",
        s(&bed),
    ]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("relax: ")).collect();
    let progress = lines
        .iter()
        .filter(|l| l.contains(" elapsed, t = "))
        .count();
    assert!(progress >= 2, "{err}");
    let cfg = dir.path().join("sweep.toml");
    fs::write(
        &cfg,
        format!(
            "{TINY}[sweep]\nspeeds = [2.0]\nangles = [30.0]\ninjections_per_cell = 2\n\
             mode = \"single-impact\"\n"
        ),
    )
    .unwrap();
    let out = splash_output(&[
        "inject",
        "--progress-every",
        "0.01",
        "--bed",
        s(&bed),
        "--config",
        s(&cfg),
        "--out",
        s(&dir.path().join("ejecta.h5")),
        "--threads",
        "1",
    ]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.lines()
            .any(|l| l.starts_with("inject: 0 / 2 injections (0.0 %), ") && l.contains("ETA")),
        "{err}"
    );
    // A bad interval is refused with one line.
    let out = splash_output(&[
        "--progress-every",
        "0",
        "relax",
        "--bed",
        s(&raw),
        "--out",
        s(&bed),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--progress-every 0"));
}

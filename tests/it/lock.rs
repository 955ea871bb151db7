//! One writer per output: a second `splash inject` on the output of a running one is refused at
//! once, naming the lock file and the running one's PID, and damages nothing; the first then
//! finishes as if alone. A run killed with SIGKILL leaves its lock file behind; a rerun is not
//! blocked by it and resumes from the journal. On a tiny bed (257 grains, from `splash generate`
//! and `splash relax`) with 8 single-impact injections.

use crate::util::{content, relaxed_bed, s, splash};
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const TINY: &str = "[box]\nlength = 0.006\n[bed]\ncounts = [26, 51, 103, 51, 26]\n\
[sweep]\nspeeds = [2.0, 3.0]\nangles = [10.0, 30.0]\ninjections_per_cell = 2\n\
mode = \"single-impact\"\n";

/// The "did not hang" bound of every wait.
const PATIENCE: Duration = Duration::from_secs(300);

struct Fixture {
    dir: tempfile::TempDir,
    config: PathBuf,
    bed: PathBuf,
    /// The content hash of an uninterrupted inject of the sweep.
    reference: String,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let (config, bed) = relaxed_bed(dir.path(), "tiny.toml", TINY);
        let r = dir.path().join("reference.h5");
        splash(&["inject", "--bed", s(&bed), "--out", s(&r), "--threads", "2"]);
        let reference = content(&r);
        Fixture {
            dir,
            config,
            bed,
            reference,
        }
    })
}

/// `splash inject` of the sweep into `out` on one thread, its stderr to `err`.
fn inject(out: &Path, err: &Path) -> Command {
    let f = fixture();
    let mut c = Command::new(env!("CARGO_BIN_EXE_splash"));
    c.args(["inject", "--bed", s(&f.bed), "--config", s(&f.config)])
        .args(["--out", s(out), "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(fs::File::create(err).unwrap());
    c
}

/// A child process that is killed (SIGKILL) if still there when dropped, so a failed assertion
/// leaves no process behind, not even a stopped one.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Wait for the child to end (at most [`PATIENCE`]).
fn wait(child: &mut Child, what: &str) -> ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(
            t0.elapsed() < PATIENCE,
            "{what} did not end in {PATIENCE:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The number of injections the journal holds.
fn frames(journal: &Path) -> usize {
    fs::read(journal)
        .ok()
        .and_then(|b| splash::io::journal::parse(journal, &b).ok())
        .map_or(0, |(_, rec, _, _)| rec.records.len())
}

/// Wait until the run has journaled an injection while still running and before writing its
/// output: it is mid-run.
fn wait_mid_run(child: &mut Child, journal: &Path, out: &Path) {
    let t0 = Instant::now();
    while frames(journal) == 0 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was caught mid-run"
        );
        assert!(
            t0.elapsed() < PATIENCE,
            "no injection finished in {PATIENCE:?}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(child.try_wait().unwrap().is_none(), "the run ended");
    assert!(!out.exists(), "the output is there: the run is not mid-run");
}

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(pid.to_string())
        .status()
        .expect("run kill(1)")
        .success();
    assert!(ok, "kill -{sig} {pid} failed");
}

fn beside(out: &Path, ext: &str) -> PathBuf {
    let mut p = out.as_os_str().to_owned();
    p.push(ext);
    PathBuf::from(p)
}

#[test]
fn a_second_writer_is_refused_at_once_and_the_first_finishes() {
    let f = fixture();
    let out = f.dir.path().join("twice.h5");
    let (journal, lock) = (beside(&out, ".journal"), beside(&out, ".lock"));
    let first_err = f.dir.path().join("twice.first.err");
    let mut first = Running(inject(&out, &first_err).spawn().unwrap());
    let pid = first.0.id();
    wait_mid_run(&mut first.0, &journal, &out);
    // Freeze the first mid-run: however loaded the machine, it cannot end while the second
    // runs, and whatever the journal gains meanwhile is the second's doing.
    signal(pid, "STOP");
    assert!(first.0.try_wait().unwrap().is_none());
    assert!(!out.exists());
    let journal_before = fs::read(&journal).unwrap();

    let second_err = f.dir.path().join("twice.second.err");
    let t0 = Instant::now();
    let mut second = Running(inject(&out, &second_err).spawn().unwrap());
    let status = wait(&mut second.0, "the second run");
    let secs = t0.elapsed().as_secs_f64();
    let err = fs::read_to_string(&second_err).unwrap();
    eprintln!("second run: {status} after {secs:.2} s: {err}");
    assert!(
        !status.success(),
        "the second run on the same --out was not refused ({status}): {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.starts_with("splash: error: "), "{err}");
    assert!(err.contains(s(&lock)), "the lock file is not named: {err}");
    assert!(
        err.contains(&format!("PID {pid}")),
        "the first's PID {pid} is not named: {err}"
    );
    assert!(err.contains("wait for it"), "no advice: {err}");
    // It did nothing: no injection journaled, no output, the first's lock in place.
    assert_eq!(
        fs::read(&journal).unwrap(),
        journal_before,
        "the refused run changed the journal"
    );
    assert!(!out.exists(), "the refused run wrote the output");
    assert!(lock.exists(), "the refused run removed the lock");

    signal(pid, "CONT");
    let status = wait(&mut first.0, "the first run");
    let err = fs::read_to_string(&first_err).unwrap();
    assert!(status.success(), "the first run failed ({status}): {err}");
    assert_eq!(content(&out), f.reference, "{err}");
    assert!(!lock.exists(), "the lock is left behind");
    assert!(!journal.exists(), "the journal is left behind");
}

#[test]
fn a_lock_left_by_a_killed_run_does_not_block_the_rerun() {
    use std::os::unix::process::ExitStatusExt;
    let f = fixture();
    let out = f.dir.path().join("killed.h5");
    let (journal, lock) = (beside(&out, ".journal"), beside(&out, ".lock"));
    let err = f.dir.path().join("killed.err");
    let mut run = Running(inject(&out, &err).spawn().unwrap());
    let pid = run.0.id();
    wait_mid_run(&mut run.0, &journal, &out);
    run.0.kill().unwrap(); // SIGKILL: no cleanup runs
    let status = run.0.wait().unwrap();
    assert_eq!(
        status.signal(),
        Some(9),
        "the run ended before the kill ({status})"
    );
    assert!(!out.exists(), "killed after writing the output");
    assert!(lock.exists(), "SIGKILL left no lock file behind");
    let held = fs::read_to_string(&lock).unwrap();
    assert!(held.contains(&pid.to_string()), "{held}");

    let o = splash(&[
        "inject",
        "--bed",
        s(&f.bed),
        "--config",
        s(&f.config),
        "--out",
        s(&out),
        "--threads",
        "2",
    ]);
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(
        !msg.contains("(0 from the journal"),
        "did not resume: {msg}"
    );
    assert_eq!(content(&out), f.reference, "{msg}");
    assert!(!lock.exists(), "the lock is left behind");
    assert!(!journal.exists(), "the journal is left behind");
}

/// The output's lock held by this test process; the refusal of `args` names it and this PID.
fn refused_while_held(out: &Path, args: &[&str]) -> String {
    let lock = splash::io::lock::OutputLock::acquire(out).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        !o.status.success(),
        "splash {args:?} was not refused: {err}"
    );
    assert!(err.contains(s(lock.path())), "the lock is not named: {err}");
    let me = format!("PID {}", std::process::id());
    assert!(err.contains(&me), "the holder {me} is not named: {err}");
    assert!(lock.path().exists(), "the refused run removed the lock");
    drop(lock);
    assert!(!beside(out, ".lock").exists());
    err
}

#[test]
fn merge_is_refused_while_the_output_is_locked() {
    let f = fixture();
    let out = f.dir.path().join("merged.h5");
    let shard = f.dir.path().join("no_such_shard.h5");
    refused_while_held(&out, &["merge", "--out", s(&out), s(&shard)]);
    assert!(!out.exists());
}

/// `splash run` takes the lock of its ejecta before it removes a journal of another sweep: a
/// refused run leaves that journal alone; once the lock is free, it removes it and injects.
#[test]
fn run_removes_a_journal_of_another_sweep_only_under_the_lock() {
    let f = fixture();
    let config = f.dir.path().join("run.toml");
    fs::write(&config, format!("{TINY}[run]\nbed = \"bed.h5\"\n")).unwrap();
    let out_dir = f.dir.path().join("run_out");
    fs::create_dir_all(&out_dir).unwrap();
    let ejecta = out_dir.join("ejecta.h5");
    let journal = beside(&ejecta, ".journal");
    fs::write(&journal, b"the journal of some other sweep").unwrap();
    let args = [
        "run",
        "--config",
        s(&config),
        "--out-dir",
        s(&out_dir),
        "--until",
        "inject",
        "--threads",
        "2",
    ];
    refused_while_held(&ejecta, &args);
    assert_eq!(
        fs::read(&journal).unwrap(),
        b"the journal of some other sweep",
        "the refused run touched the journal"
    );
    assert!(!ejecta.exists());
    let o = splash(&args);
    let msg = String::from_utf8_lossy(&o.stderr);
    assert!(msg.contains("the journal of another sweep"), "{msg}");
    assert!(ejecta.exists() && !journal.exists(), "{msg}");
    assert!(!beside(&ejecta, ".lock").exists());
}

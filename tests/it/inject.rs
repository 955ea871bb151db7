//! The inject and merge stages end to end on a small bed (256 grains, 6 mm box): thread count,
//! shards, kills and torn or corrupt journals must not change the output; merge refuses shards
//! of another bed; and one injection's records obey the crossing rule.

use crate::util::{self, content, splash, splash_output};

use splash::config::{Config, SweepMode};
use splash::dem::Simulation;
use splash::inject::{inject, InjectParams, Launch};
use splash::io::bed_file::{write_bed, BedFile, BedInfo};
use splash::io::{read_ejecta, H5File};
use splash::prep;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const SWEEP: &str = r#"
[box]
length = 0.006

[bed]
counts = [26, 51, 103, 51, 26]

[sweep]
speeds = [2.0, 3.0]
angles = [30.0, 60.0]
injections_per_cell = 2
mode = "single-impact"
max_time = 0.02
active_set = false        # the exact computation (the default is the validated active set)
free_flight = false
"#;

struct Fixture {
    dir: PathBuf,
    cfg: Config,
    bed: PathBuf,
    other_bed: PathBuf,
    config: PathBuf,
    state: splash::dem::BedState,
}

fn launch(speed: f64, angle_deg: f64, x0: f64, mode: SweepMode) -> Launch {
    Launch {
        speed,
        angle_deg,
        x0,
        mode,
    }
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let cfg = Config::from_toml(SWEEP, "test").unwrap();
        let st = prep::generate(&prep::GenerateParams::of(&cfg), 1).unwrap();
        let mut sim = Simulation::new(cfg.sim_params(), st).unwrap();
        let stop = prep::relax(&mut sim, &cfg.relax, None, |_| {});
        assert_eq!(stop, prep::RelaxStop::AtRest);
        let state = sim.state();
        let write = |name: &str, state: &splash::dem::BedState| {
            let p = dir.join(name);
            let bf = BedFile {
                state: state.clone(),
                config_toml: cfg.to_toml(),
                inputs: vec![],
                info: BedInfo::from_state(state, cfg.sim_params().dt, true),
            };
            write_bed(&p, &bf).unwrap();
            p
        };
        let bed = write("bed.h5", &state);
        let mut other = state.clone();
        other.grains.vx[0] += 1e-9;
        let other_bed = write("other.h5", &other);
        let config = dir.join("sweep.toml");
        std::fs::write(&config, SWEEP).unwrap();
        Fixture {
            dir,
            cfg,
            bed,
            other_bed,
            config,
            state,
        }
    })
}

/// The test sweep with one line changed, written to the fixture's folder as `name`.
fn sweep_variant(name: &str, from: &str, to: &str) -> PathBuf {
    assert!(SWEEP.contains(from), "the test sweep has no `{from}`");
    let path = fixture().dir.join(name);
    std::fs::write(&path, SWEEP.replace(from, to)).unwrap();
    path
}

fn run_inject(bed: &Path, out: &Path, extra: &[&str]) -> Output {
    run_inject_with(&fixture().config, bed, out, extra)
}

fn run_inject_with(config: &Path, bed: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut a = vec![
        "inject",
        "--bed",
        bed.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    a.extend_from_slice(extra);
    splash(&a)
}

/// The uninterrupted single-thread run every other run is compared with.
fn reference() -> &'static PathBuf {
    static R: OnceLock<PathBuf> = OnceLock::new();
    R.get_or_init(|| {
        let f = fixture();
        let out = f.dir.join("ref.h5");
        run_inject(&f.bed, &out, &["--threads", "1"]);
        out
    })
}

#[test]
fn threads_shards_and_merge_agree() {
    let f = fixture();
    let r = reference();
    let e = read_ejecta(r).unwrap();
    assert_eq!(e.records.len(), 8);
    assert_eq!(e.total, 8);
    assert!(!f.dir.join("ref.h5.journal").exists());
    let two = f.dir.join("two.h5");
    run_inject(&f.bed, &two, &["--threads", "2"]);
    assert_eq!(content(&two), content(r));
    assert_eq!(read_ejecta(&two).unwrap(), e);
    let s0 = f.dir.join("s0.h5");
    let s1 = f.dir.join("s1.h5");
    run_inject(&f.bed, &s0, &["--shard", "0/2", "--threads", "1"]);
    run_inject(&f.bed, &s1, &["--shard", "1/2", "--threads", "1"]);
    let merged = f.dir.join("merged.h5");
    splash(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        s1.to_str().unwrap(),
        s0.to_str().unwrap(),
    ]);
    assert_eq!(content(&merged), content(r));
    assert_eq!(read_ejecta(&merged).unwrap(), e);
    // An incomplete set is refused.
    let o = splash_output(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        s0.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
    // A shard of another bed is refused.
    let o1 = f.dir.join("other_s1.h5");
    run_inject(&f.other_bed, &o1, &["--shard", "1/2", "--threads", "1"]);
    let o = splash_output(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        s0.to_str().unwrap(),
        o1.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("another bed"), "{err}");
    // inspect reads it.
    let o = splash(&["inspect", r.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("ejecta"));
}

/// With the active set on, runs are as deterministic as exact ones: 1 and 2 threads and two
/// merged shards give identical files; and the splash differs from the exact one only slightly
/// (same rebounds).
#[test]
fn active_set_sweeps_are_deterministic() {
    let f = fixture();
    let cfg = sweep_variant("active.toml", "active_set = false", "active_set = true");
    let run = |out: &Path, extra: &[&str]| run_inject_with(&cfg, &f.bed, out, extra);
    let one = f.dir.join("act1.h5");
    let two = f.dir.join("act2.h5");
    run(&one, &["--threads", "1"]);
    run(&two, &["--threads", "2"]);
    assert_eq!(content(&one), content(&two));
    let (s0, s1) = (f.dir.join("act_s0.h5"), f.dir.join("act_s1.h5"));
    run(&s0, &["--shard", "0/2", "--threads", "1"]);
    run(&s1, &["--shard", "1/2", "--threads", "1"]);
    let merged = f.dir.join("act_merged.h5");
    splash(&[
        "merge",
        "--out",
        merged.to_str().unwrap(),
        s0.to_str().unwrap(),
        s1.to_str().unwrap(),
    ]);
    assert_eq!(content(&merged), content(&one));
    let a = read_ejecta(&one).unwrap();
    let e = read_ejecta(reference()).unwrap();
    assert_eq!(a.records.len(), e.records.len());
    let rebounds = |x: &splash::io::EjectaFile| {
        x.records
            .iter()
            .filter(|r| r.result.rebound().is_some())
            .count()
    };
    // (Some rebounds, so that equal counts say something.)
    assert!(rebounds(&e) > 0, "no rebound in the exact sweep");
    assert_eq!(rebounds(&a), rebounds(&e));
}

/// `bench --sweep --out` keeps the benchmark's injections: the file is the one `inject` writes
/// for the config with injections_per_cell = --per-cell.
#[test]
fn sweep_benchmark_writes_the_inject_file() {
    let f = fixture();
    let one = sweep_variant(
        "one_per_cell.toml",
        "injections_per_cell = 2",
        "injections_per_cell = 1",
    );
    let by_inject = f.dir.join("inject_1.h5");
    run_inject_with(&one, &f.bed, &by_inject, &["--threads", "1"]);
    // bench --sweep --per-cell 1 on 2 threads with CONFIG, keeping the sample in OUT.
    let bench = |config: &Path, out: &Path, extra: &[&str]| -> String {
        let (bed, config, out) = (f.bed.to_str(), config.to_str(), out.to_str());
        let mut args = vec!["bench", "--sweep", "--bed", bed.unwrap()];
        args.extend([
            "--config",
            config.unwrap(),
            "--per-cell",
            "1",
            "--threads",
            "2",
        ]);
        args.extend(["--out", out.unwrap()]);
        args.extend(extra);
        String::from_utf8_lossy(&splash(&args).stdout).into_owned()
    };
    // With the step profile: the same injections, and its bands hold every step and grain-step.
    let by_bench = f.dir.join("bench_1.h5");
    let text = bench(&f.config, &by_bench, &["--by-awake"]);
    assert!(text.contains("projected full study"), "{text}");
    assert_eq!(content(&by_bench), content(&by_inject));
    assert_eq!(
        read_ejecta(&by_bench).unwrap(),
        read_ejecta(&by_inject).unwrap()
    );
    let number = |line: Option<&str>, field: usize| -> u64 {
        line.and_then(|l| l.split_whitespace().nth(field))
            .and_then(|w| w.parse().ok())
            .unwrap_or_else(|| panic!("field {field} missing: {text}"))
    };
    let all = text.lines().find(|l| l.trim_start().starts_with("all "));
    let integrated = text.lines().find(|l| l.contains(" grain-steps integrated"));
    let steps: u64 = read_ejecta(&by_bench)
        .unwrap()
        .records
        .iter()
        .map(|r| r.result.steps)
        .sum();
    assert_eq!(number(all, 1), steps, "{text}");
    assert_eq!(number(all, 2), number(integrated, 0), "{text}");
    let bands = text
        .lines()
        .skip_while(|l| !l.contains("awake grains   steps (%)"))
        .skip(1)
        .take_while(|l| !l.trim_start().starts_with("all "));
    let share: f64 = bands
        .map(|l| l.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap())
        .sum();
    assert!(
        (share - 100.0).abs() < 0.6,
        "step shares sum to {share}: {text}"
    );
    // --exact: a config with the active set, run exactly, gives the exact injections.
    let active = sweep_variant(
        "active_for_exact.toml",
        "active_set = false",
        "active_set = true",
    );
    let by_exact = f.dir.join("bench_exact_1.h5");
    let text = bench(&active, &by_exact, &["--exact"]);
    assert!(text.contains("exact (every grain"), "{text}");
    let exact = read_ejecta(&by_exact).unwrap();
    assert_eq!(exact.records, read_ejecta(&by_inject).unwrap().records);
    // The grain-steps it reports are those of the file: every grain of the bed and the incident
    // one in every step, less, in single-impact mode, each recorded grain for the steps after
    // the one in which it left (k = t / dt).
    let grains = splash::io::bed_file::read_bed(&f.bed)
        .unwrap()
        .state
        .grains
        .len() as u64
        + 1;
    let dt = Config::from_toml(&exact.config_toml, "file")
        .unwrap()
        .sim_params()
        .dt;
    let want: u64 = exact
        .records
        .iter()
        .map(|r| {
            let steps = r.result.steps;
            let gone: u64 = r
                .result
                .ejecta
                .iter()
                .map(|e| steps - (e.t / dt).round() as u64)
                .sum();
            steps * grains - gone
        })
        .sum();
    let reported: u64 = text
        .lines()
        .find_map(|l| l.split_once(" grain-steps integrated"))
        .and_then(|(n, _)| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no grain-steps line: {text}"));
    assert_eq!(reported, want, "{text}");
    assert!(text.contains("x the exact engine's"), "{text}");
}

/// A run killed (SIGKILL) in mid-sweep, once its journal holds two injections, and rerun
/// resumes from the journal and writes the file of an uninterrupted run. The kill must come
/// mid-run: the child still running and no output written yet, else the test fails.
#[test]
fn killed_run_resumes_identically() {
    let f = fixture();
    let r = reference();
    let out = f.dir.join("killed.h5");
    let j = f.dir.join("killed.h5.journal");
    let mut child = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args([
            "inject",
            "--bed",
            f.bed.to_str().unwrap(),
            "--config",
            f.config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "the journal never held two injections"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "inject ended before the kill"
        );
        let frames = std::fs::read(&j)
            .ok()
            .and_then(|b| splash::io::journal::parse(&j, &b).ok())
            .map_or(0, |(_, rec, _, _)| rec.records.len());
        if frames >= 2 {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    // Killed by the signal, not ended on its own between the last look and the kill.
    assert!(!status.success(), "inject ended ({status}) before the kill");
    assert!(!out.exists(), "killed too late: the output was written");
    let o = run_inject(&f.bed, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains("(0 from the journal"),
        "did not resume: {err}"
    );
    assert_eq!(content(&out), content(r));
}

#[test]
fn torn_and_corrupt_journals_are_recovered() {
    let f = fixture();
    let r = reference();
    let out = f.dir.join("kept.h5");
    run_inject(&f.bed, &out, &["--keep-journal", "--threads", "2"]);
    let j = f.dir.join("kept.h5.journal");
    let bytes = std::fs::read(&j).unwrap();
    // Torn final frame: cut 5 bytes.
    std::fs::write(&j, &bytes[..bytes.len() - 5]).unwrap();
    let o = run_inject(&f.bed, &out, &["--keep-journal"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("torn frame"), "{err}");
    assert!(err.contains("7 from the journal"), "{err}");
    assert_eq!(content(&out), content(r));
    // Corrupt final frame: flip a payload byte.
    let mut b = std::fs::read(&j).unwrap();
    let n = b.len();
    b[n - 3] ^= 0x55;
    std::fs::write(&j, &b).unwrap();
    let o = run_inject(&f.bed, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("corrupt frame"), "{err}");
    assert_eq!(content(&out), content(r));
    assert!(!j.exists());
    // A journal of another sweep is refused with a clear message.
    std::fs::write(&j, &bytes).unwrap();
    let o = splash_output(&[
        "inject",
        "--bed",
        f.other_bed.to_str().unwrap(),
        "--config",
        f.config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("another sweep"), "{err}");
}

/// Two beds: injection k of every cell runs on bed k mod 2, so every record of the two-bed
/// sweep equals the record of the same injection in the one-bed sweep on its bed.
#[test]
fn several_beds_alternate_by_k() {
    let f = fixture();
    let on_other = f.dir.join("on_other.h5");
    run_inject(&f.other_bed, &on_other, &["--threads", "2"]);
    let both = f.dir.join("both.h5");
    run_inject(
        &f.bed,
        &both,
        &["--bed", f.other_bed.to_str().unwrap(), "--threads", "2"],
    );
    let one = read_ejecta(reference()).unwrap();
    let other = read_ejecta(&on_other).unwrap();
    let two = read_ejecta(&both).unwrap();
    assert_eq!(
        two.bed_hash,
        format!("{},{}", content(&f.bed), content(&f.other_bed))
    );
    assert_eq!(two.records.len(), one.records.len());
    let mut differ = 0;
    for (i, r) in two.records.iter().enumerate() {
        let want = if r.k % 2 == 0 { &one } else { &other };
        assert_eq!(r, &want.records[i], "injection {}", r.index);
        differ += (one.records[i] != other.records[i]) as usize;
    }
    // The two beds do give different injections, so the test can tell them apart.
    assert!(differ > 0);
    let beds = H5File::open(&both)
        .unwrap()
        .read_table("/injections")
        .unwrap();
    let col = beds.u64("bed").unwrap().to_vec();
    let ks = beds.u64("k").unwrap().to_vec();
    assert!(col.iter().zip(&ks).all(|(b, k)| *b == k % 2));
}

/// A grain's upward crossing of z0, found by stepping the engine itself.
#[derive(Debug)]
struct Crossing {
    /// Index in the simulation (the bed in spatial order, the incident grain last).
    sim_index: usize,
    /// The step (1, 2, ...) after which z >= z0 with z < z0 before it, and the time since the
    /// launch after it.
    step: u64,
    t: f64,
    z_before: f64,
    z_after: f64,
    x: f64,
    vx: f64,
    vz: f64,
    /// Lift-off: time since the launch and velocity after the last step in which the grain went
    /// from contact (acceleration other than free fall) to none; the crossing's own values when
    /// it is in contact after the crossing step; the launch's for a grain never in contact.
    lift: (f64, f64, f64),
    /// Time since the launch of the incident grain's first contact.
    first_contact: f64,
}

/// The injection `inject` runs (bed in spatial order, the incident grain launched at
/// (x0, z0) with the impact velocity), stepped `steps` times with the engine directly; after each
/// step the grains not yet recorded whose z went from below z0 to z0 or above with v_z > 0 (the
/// incident grain only once its acceleration was other than free fall) are recorded, and in
/// single-impact mode taken out. Returns the crossings in order and the time since the launch.
#[allow(clippy::too_many_arguments)]
fn crossings_by_stepping(
    p: &splash::dem::SimParams,
    bed: &splash::dem::BedState,
    cfg: &Config,
    speed: f64,
    angle: f64,
    x0: f64,
    mode: SweepMode,
    steps: u64,
) -> (Vec<Crossing>, Vec<u32>, f64) {
    use splash::inject::{in_spatial_order, D_MEAN};
    let z0 = bed.z_top() + D_MEAN;
    let th = angle.to_radians();
    let (vx, vz) = (speed * libm::cos(th), -speed * libm::sin(th));
    let (mut state, mut bed_index) = in_spatial_order(bed);
    let m = cfg.mass(cfg.sweep.incident_diameter);
    state
        .grains
        .push(x0, z0, vx, vz, p.gravity, cfg.sweep.incident_diameter, m);
    let inc = state.grains.len() - 1;
    bed_index.push(inc as u32);
    let mut sim = Simulation::new(*p, state).unwrap();
    let t_start = sim.t;
    let n = sim.grains.len();
    let (mut recorded, mut touched) = (vec![false; n], false);
    let in_contact = |g: &splash::dem::Grains, i: usize| g.ax[i] != 0.0 || g.az[i] != -p.gravity;
    let mut contact: Vec<bool> = (0..n).map(|i| in_contact(&sim.grains, i)).collect();
    let mut lift: Vec<(f64, f64, f64)> = (0..n)
        .map(|i| (0.0, sim.grains.vx[i], sim.grains.vz[i]))
        .collect();
    let mut first_contact = f64::NAN;
    let mut found = Vec::new();
    for step in 1..=steps {
        let z_before = sim.grains.z.clone();
        sim.step();
        if !touched && in_contact(&sim.grains, inc) {
            touched = true;
            first_contact = sim.t - t_start;
        }
        for i in 0..n {
            let now = in_contact(&sim.grains, i);
            if contact[i] && !now {
                lift[i] = (sim.t - t_start, sim.grains.vx[i], sim.grains.vz[i]);
            }
            contact[i] = now;
        }
        let mut leaving = Vec::new();
        for i in 0..n {
            let (zb, za) = (z_before[i], sim.grains.z[i]);
            let crossed = zb < z0 && za >= z0;
            if !crossed || recorded[i] || sim.removed[i] || sim.grains.vz[i] <= 0.0 {
                continue;
            }
            if i == inc && !touched {
                continue;
            }
            recorded[i] = true;
            found.push(Crossing {
                sim_index: i,
                step,
                t: sim.t - t_start,
                z_before: zb,
                z_after: za,
                x: sim.grains.x[i],
                vx: sim.grains.vx[i],
                vz: sim.grains.vz[i],
                lift: if contact[i] {
                    (sim.t - t_start, sim.grains.vx[i], sim.grains.vz[i])
                } else {
                    lift[i]
                },
                first_contact,
            });
            if mode == SweepMode::SingleImpact {
                leaving.push(i);
            }
        }
        for i in leaving {
            sim.remove(i);
        }
    }
    (found, bed_index, sim.t - t_start)
}

/// One injection (both modes) records each grain once, at its first upward crossing of z0:
/// the same injection stepped with the engine directly finds the same grains crossing, in the
/// same order, and each record's time, x and velocity are those after the step in which the
/// grain's z went from below z0 to z0 or above (a record holds no z: its height is checked on
/// the stepped run).
#[test]
fn one_injection_obeys_the_crossing_rule() {
    let f = fixture();
    let mut cfg = f.cfg.clone();
    cfg.sweep.max_time = 0.05;
    let p = InjectParams::of(&cfg);
    let z0 = f.state.z_top() + splash::inject::D_MEAN;
    let (v, a, x0) = (3.0, 30.0, 0.001);
    for mode in [SweepMode::SingleImpact, SweepMode::Study] {
        let r = inject(&p, &f.state, &launch(v, a, x0, mode)).unwrap();
        eprintln!(
            "{mode:?}: {} bed ejecta, rebound {:?}, {} steps, {:.4} s, {:?}",
            r.n_bed_ejecta(),
            r.rebound().map(|e| (e.speed, e.angle)),
            r.steps,
            r.duration,
            r.stop
        );
        assert!(!r.ejecta.is_empty(), "{mode:?}: nothing recorded");
        let mut grains: Vec<u32> = r.ejecta.iter().map(|e| e.grain).collect();
        grains.sort();
        grains.dedup();
        assert_eq!(grains.len(), r.ejecta.len(), "a grain recorded twice");
        for e in &r.ejecta {
            assert!(e.vz > 0.0, "{e:?}");
            assert!(e.angle > 0.0 && e.angle < 180.0, "{e:?}");
            assert!(e.t > 0.0);
            assert!(e.is_rebound == (e.grain as usize == f.state.grains.len()));
            // Records name grains by their index in the bed (the bed is simulated in
            // spatial order).
            if !e.is_rebound {
                let g = &f.state.grains;
                assert_eq!((e.d, e.m), (g.d[e.grain as usize], g.m[e.grain as usize]));
            }
        }
        assert!(z0 > 0.0);
        // The crossings themselves, from the same injection stepped as many steps.
        let (found, bed_index, t_end) =
            crossings_by_stepping(&p.sim, &f.state, &cfg, v, a, x0, mode, r.steps);
        assert_eq!(
            t_end.to_bits(),
            r.duration.to_bits(),
            "{mode:?}: not the same run"
        );
        assert_eq!(
            found.len(),
            r.ejecta.len(),
            "{mode:?}: {} upward crossings of z0, {} records",
            found.len(),
            r.ejecta.len()
        );
        for (e, c) in r.ejecta.iter().zip(&found) {
            assert_eq!(e.grain, bed_index[c.sim_index], "{mode:?}: {e:?} {c:?}");
            // Its height: below z0 before the step, at or above z0 after it.
            assert!(c.z_before < z0 && c.z_after >= z0, "{mode:?}: {c:?}");
            // Its time: that after the step in which it crossed, step x dt up to the
            // round-off of summing dt onto the bed's clock (far below half a step).
            assert_eq!(e.t.to_bits(), c.t.to_bits(), "{mode:?}: {e:?} {c:?}");
            let steps = e.t / p.sim.dt;
            assert!(
                (steps - c.step as f64).abs() < 0.01,
                "{mode:?}: {steps} {c:?}"
            );
            // Where and how fast it was then.
            assert_eq!(
                [e.x, e.vx, e.vz].map(f64::to_bits),
                [c.x, c.vx, c.vz].map(f64::to_bits),
                "{mode:?}: {e:?} {c:?}"
            );
            assert_eq!(e.speed, (e.vx * e.vx + e.vz * e.vz).sqrt());
            // Its lift-off and the time since the first contact, as the stepping found them.
            assert_eq!(
                [e.lift_t, e.lift_vx, e.lift_vz].map(f64::to_bits),
                [c.lift.0, c.lift.1, c.lift.2].map(f64::to_bits),
                "{mode:?}: lift-off {e:?} {c:?}"
            );
            assert_eq!(e.t_contact.to_bits(), (c.t - c.first_contact).to_bits());
            assert!(e.t_contact > 0.0 && e.lift_t <= e.t, "{e:?}");
            // From lift-off to the crossing it flew free: v_x unchanged to the bit (no force),
            // v_z less g (t - t_lift) up to the round-off of the steps.
            assert_eq!(e.vx.to_bits(), e.lift_vx.to_bits(), "{mode:?}: {e:?}");
            let vz = e.lift_vz - p.sim.gravity * (e.t - e.lift_t);
            assert!(
                (e.vz - vz).abs() < 1e-9,
                "{mode:?}: v_z {} vs {vz}: {e:?}",
                e.vz
            );
        }
        // Some ejecta did leave contact on the way up (not all lift off at the crossing).
        assert!(r.ejecta.iter().any(|e| e.lift_t < e.t), "{mode:?}");
        assert!(r.first_contact > 0.0 && r.first_contact < r.ejecta[0].t);
    }
}

/// Several ejection heights (`[sweep] heights = [1.0, 0.5, 2.0]`): each grain is recorded once
/// per height, a grain recorded at 2 d_bar crossed 1 d_bar no later; the primary height's
/// records contain, bit for bit and in order, every record of the one-height run (the physics is
/// the same; the stop, which waits for the lowest height, comes no earlier); in single-impact
/// mode a grain leaves at the first listed height. The records survive the ejecta file.
#[test]
fn several_heights_record_each_crossing_once_per_height() {
    let f = fixture();
    let mut cfg = f.cfg.clone();
    cfg.sweep.max_time = 0.05;
    let p = InjectParams::of(&cfg);
    let (v, a, x0) = (3.0, 30.0, 0.001);
    let mut multi_cfg = cfg.clone();
    multi_cfg.sweep.heights = vec![1.0, 0.5, 2.0];
    let multi = InjectParams::of(&multi_cfg);
    for mode in [SweepMode::Study, SweepMode::SingleImpact] {
        let one = inject(&p, &f.state, &launch(v, a, x0, mode)).unwrap();
        let r = inject(&multi, &f.state, &launch(v, a, x0, mode)).unwrap();
        assert!(one.other_heights.is_empty());
        // Every check below is over the records: with none they would hold vacuously.
        assert!(
            !one.ejecta.is_empty(),
            "{mode:?}: nothing recorded at 1 d_bar"
        );
        assert!(r.steps >= one.steps, "{mode:?}");
        assert_eq!(&r.ejecta[..one.ejecta.len()], &one.ejecta[..], "{mode:?}");
        for k in 0..3u32 {
            let at = r.at_height(k);
            assert!(at.iter().all(|e| e.height_index == k));
            let mut g: Vec<u32> = at.iter().map(|e| e.grain).collect();
            g.sort();
            g.dedup();
            assert_eq!(g.len(), at.len(), "{mode:?}: a grain twice at height {k}");
        }
        let (half, double) = (r.at_height(1), r.at_height(2));
        assert!(!half.is_empty(), "{mode:?}: nothing at 0.5 d_bar");
        for e in &double {
            let low = r.ejecta.iter().find(|x| x.grain == e.grain);
            if mode == SweepMode::Study {
                let low = low.unwrap_or_else(|| panic!("{e:?} not recorded at 1 d_bar"));
                assert!(low.t <= e.t, "{low:?} {e:?}");
            }
        }
        if mode == SweepMode::SingleImpact {
            // A grain leaves at 1 d_bar: it is never recorded at 2 d_bar, and at 0.5 d_bar
            // only before it left.
            assert!(double.is_empty(), "{double:?}");
            let mut both = 0;
            for e in &half {
                if let Some(p) = r.ejecta.iter().find(|x| x.grain == e.grain) {
                    assert!(e.t <= p.t, "{e:?} after {p:?}");
                    both += 1;
                }
            }
            // A grain that left at 1 d_bar rose through 0.5 d_bar first: the order was checked.
            assert!(both > 0, "no grain recorded at both 0.5 and 1 d_bar");
        } else {
            assert!(!double.is_empty(), "nothing reached 2 d_bar");
        }
        // Through the file.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("heights.h5");
        let rec = splash::inject::InjectionRecord {
            index: 0,
            cell: 0,
            k: 0,
            seed: 1,
            result: r,
        };
        let file = splash::io::EjectaFile {
            config_toml: multi_cfg.to_toml(),
            bed_hash: "test".into(),
            mode: mode.as_str().into(),
            total: 1,
            shard: None,
            heights: multi.heights.clone(),
            cells: splash::inject::cell_summary(std::slice::from_ref(&rec)),
            records: vec![rec],
        };
        splash::io::write_ejecta(&path, &file).unwrap();
        assert_eq!(read_ejecta(&path).unwrap(), file);
    }
}

/// The stopping rule loses nothing: each injection (both modes) is run on past the rule's stop,
/// to twice its stop time and at least 50 ms more, and nothing comes up to z0 after the stop;
/// up to the stop the probe records exactly what `inject` records. The rule is not exact: at
/// x0 = 4 mm the 4 m/s, 60 deg injection of this small bed records a slow grain (0.056 m/s)
/// 4 ms after the stop; how often that happens on the paper's bed is measured by the
/// validation in docs/validation.md (`splash check-stop`), not here.
#[test]
fn stopping_rule_loses_no_ejecta() {
    use splash::inject::{probe_stop, StopReason};
    let f = fixture();
    let mut cfg = f.cfg.clone();
    cfg.sweep.max_time = 0.5;
    let p = InjectParams::of(&cfg);
    for (mode, v, a, x0) in [
        (SweepMode::SingleImpact, 3.0, 30.0, 0.002),
        (SweepMode::SingleImpact, 4.0, 60.0, 0.005),
        (SweepMode::Study, 2.0, 20.0, 0.003),
    ] {
        let r = inject(&p, &f.state, &launch(v, a, x0, mode)).unwrap();
        let probe = probe_stop(&p, &f.state, &launch(v, a, x0, mode), &[], 2.0, 0.05).unwrap();
        let t = probe.rule.t.expect("the rule held");
        eprintln!(
            "{mode:?} {v} m/s {a} deg: stop after {t:.4} s ({} steps), probed to {:.4} s, {} recorded",
            r.steps,
            probe.extended.duration,
            r.ejecta.len()
        );
        assert_eq!(r.stop, StopReason::Settled);
        assert_eq!(probe.rule.steps, Some(r.steps));
        assert!((r.duration - t).abs() < 1e-12);
        assert!(probe.extended.duration >= (2.0 * t).max(t + 0.05) - 1e-9);
        assert_eq!(probe.missed(&probe.rule), 0, "{:?}", probe.extended.ejecta);
        assert_eq!(probe.extended.ejecta, r.ejecta);
    }
}

/// The free-flight skip (`sweep.free_flight`, on in the study config) against stepping, both
/// with the active set (the skip is validated with it): one study-mode injection (4 m/s, 60 deg)
/// whose grains fly over a frozen bed long enough to be skipped, and whose later splash (three
/// bed grains ejected after the skip, by the landing) is recorded. The skip takes fewer steps
/// and gives the same ejecta: the same grains in the same order, those recorded before the skip
/// bit for bit, those after it within round-off.
///
/// Tolerances: a skipped flight is the parabola velocity Verlet follows exactly under constant
/// gravity (its drift and kick are exact for a constant acceleration), so only round-off
/// differs: the clock (one product n dt added instead of n additions of dt, within N ulp(t)/2,
/// about 0.16 dt for N = 1e6 steps at t = 0.15 s) and the positions and velocities at the end
/// of the flight (about n eps relative), which the landing's contacts amplify. A record must
/// come in the same step (|dt_record| < dt / 2; one step late is a full dt) with its speed
/// within 1e-7 m/s, its angle within 1e-5 deg and its x within 1e-10 m; one step of stepping
/// error would change v_z by g dt = 8.7e-7 m/s, the angle of these 0.08-0.12 m/s grains by
/// about 5e-4 deg and x by v_x dt, about 1e-8 m. (Seen: dt 2.6e-13 s, the clock's round-off;
/// speeds within 5.3e-10 m/s, angles within 1.2e-7 deg, x within 1.4e-12 m.)
/// (The exact computation, without the active set, is not compared record by record: the
/// active set itself moves the records by far more, and is equivalent to it only
/// statistically; docs/validation.md.)
#[test]
fn free_flight_skip_gives_the_ejecta_of_stepping() {
    use splash::inject::StopReason;
    let f = fixture();
    let mut cfg = f.cfg.clone();
    cfg.sweep.max_time = 0.5;
    cfg.sweep.active_set = true;
    let p = cfg.sim_params();
    let (v, a, x0) = (4.0, 60.0, 0.004);
    let run = |free_flight: bool| {
        let mut cfg = cfg.clone();
        cfg.sweep.free_flight = free_flight;
        inject(
            &InjectParams::of(&cfg),
            &f.state,
            &launch(v, a, x0, SweepMode::Study),
        )
        .unwrap()
    };
    let (skip, step) = (run(true), run(false));
    // Steps not integrated: the skip advances the clock, not the step count.
    let skipped =
        |r: &splash::inject::InjectionResult| (r.duration / p.dt).round() - r.steps as f64;
    eprintln!(
        "skip: {} steps ({} skipped), {:.4} s; stepping: {} steps, {:.4} s",
        skip.steps,
        skipped(&skip),
        skip.duration,
        step.steps,
        step.duration
    );
    assert_eq!(skipped(&step), 0.0);
    assert!(skipped(&skip) >= 1000.0, "no flight was skipped");
    assert!(skip.steps < step.steps, "{} !< {}", skip.steps, step.steps);
    assert_eq!(
        (skip.stop, step.stop),
        (StopReason::Settled, StopReason::Settled)
    );
    assert_eq!(skip.ejecta.len(), step.ejecta.len(), "{skip:?}\n{step:?}");
    // Up to the first skip the two runs are the same computation.
    let before = skip
        .ejecta
        .iter()
        .zip(&step.ejecta)
        .take_while(|(e, g)| e == g)
        .count();
    assert!(before >= 1, "the injection's own splash differs");
    assert!(
        before < skip.ejecta.len(),
        "nothing was recorded after a skip"
    );
    for (e, g) in skip.ejecta.iter().zip(&step.ejecta).skip(before) {
        let (dt, ds, da) = (e.t - g.t, e.speed - g.speed, e.angle - g.angle);
        eprintln!(
            "grain {}: t {:.5} s, dt {dt:.2e} s, dspeed {ds:.2e} m/s, dangle {da:.2e} deg, dx {:.2e} m",
            e.grain,
            e.t,
            e.x - g.x
        );
        assert_eq!(
            (e.grain, e.is_rebound, e.after_rebound, e.d, e.m),
            (g.grain, g.is_rebound, g.after_rebound, g.d, g.m)
        );
        assert!(dt.abs() < 0.5 * p.dt, "grain {}: dt {dt:e} s", e.grain);
        assert!(ds.abs() < 1e-7, "grain {}: dspeed {ds:e} m/s", e.grain);
        assert!(da.abs() < 1e-5, "grain {}: dangle {da:e} deg", e.grain);
        // One step moves these grains by v_x dt, about 1e-8 m.
        assert!(
            (e.x - g.x).abs() < 1e-10,
            "grain {}: dx {:e} m",
            e.grain,
            e.x - g.x
        );
    }
}

/// `splash compare`: a sweep against itself differs by nothing, and every row says so (no NaN
/// from the zero difference over its zero error); sweeps of different plans are refused.
#[test]
fn compare_a_sweep_with_itself_and_refuse_other_plans() {
    let f = fixture();
    let r = reference();
    let o = splash(&[
        "compare",
        "--reference",
        r.to_str().unwrap(),
        "--candidate",
        r.to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("bed ejecta per impact"), "{out}");
    // Three figures per speed (2 and 3 m/s) and over all injections.
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| quantity"))
        .collect();
    assert_eq!(rows.len(), 9, "{out}");
    assert_eq!(rows.iter().filter(|l| l.contains("| all |")).count(), 3);
    for row in rows {
        // Every paired difference is zero: no NaN figure (0 / 0), the row says so.
        assert!(!row.contains("NaN") && !row.contains("inf"), "{row}");
        assert!(row.contains("| no difference (se 0) |"), "{row}");
        assert!(row.contains("| [+0.0%, +0.0%] | yes |"), "{row}");
    }
    let shard = f.dir.join("compare_shard.h5");
    run_inject(&f.bed, &shard, &["--shard", "0/2", "--threads", "1"]);
    let o = splash_output(&[
        "compare",
        "--reference",
        r.to_str().unwrap(),
        "--candidate",
        shard.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("do not hold the same injections"), "{err}");
    // Pooling a sweep with itself is refused (the same injections twice), and nothing is written.
    let pooled = f.dir.join("pooled_twice.h5");
    let o = splash_output(&[
        "weight",
        "--ejecta",
        r.to_str().unwrap(),
        "--ejecta",
        r.to_str().unwrap(),
        "--out",
        pooled.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("in an earlier file too"), "{err}");
    assert!(!pooled.exists());
}

/// Interoperability: an ejecta file (here of two beds) opens in h5py with its columns, units
/// and cross references (tests/py/check_ejecta.py). Uses `$SPLASH_PYTHON` or `python3`; skipped
/// with a message without Python or h5py, except when `CI=true`.
#[test]
fn h5py_reads_ejecta_file() {
    let f = fixture();
    let Some(python) = util::h5py_python("h5py_reads_ejecta_file") else {
        return;
    };
    let both = f.dir.join("h5py_two_beds.h5");
    run_inject(
        &f.bed,
        &both,
        &["--bed", f.other_bed.to_str().unwrap(), "--threads", "2"],
    );
    let n = read_ejecta(&both).unwrap().records.len();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_ejecta.py");
    let o = Command::new(&python)
        .arg(&script)
        .arg(&both)
        .arg(n.to_string())
        .arg("2")
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.starts_with("OK"),
        "h5py: {out} {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

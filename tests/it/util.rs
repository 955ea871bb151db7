//! Helpers shared by the integration tests: running the `splash` binary, the content hash of a
//! file, the bits of a float slice, the shipped bed, a tiny bed made by the binary, an ejectum
//! with known velocity, and the rule for a test that cannot test here (`util/skip.rs`, shared
//! with the library's unit tests).

mod skip;

pub use skip::{skip_or_fail, skipped};

use splash::config::Config;
use splash::dem::{BedState, SimParams};
use splash::inject::Ejectum;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `splash ARGS` run to its end, whatever its exit status.
pub fn splash_output(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(args)
        .output()
        .expect("run splash")
}

/// `splash ARGS`, which must succeed (else the test fails with the arguments and the error
/// output): its output.
pub fn splash(args: &[&str]) -> Output {
    let o = splash_output(args);
    assert!(
        o.status.success(),
        "splash {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// `splash ARGS`, which must succeed: what it printed, stdout then stderr.
pub fn splash_text(args: &[&str]) -> String {
    text(&splash(args))
}

/// What a run printed on stdout.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// What a run printed, stdout then stderr.
pub fn text(o: &Output) -> String {
    stdout(o) + &String::from_utf8_lossy(&o.stderr)
}

/// A path as the `&str` of a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A file of the repository, `rel` from its root.
pub fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The content hash a splash HDF5 file records (`/` attribute `content_sha256`).
pub fn content(p: &Path) -> String {
    splash::io::H5File::open(p)
        .unwrap()
        .attr_str("/", "content_sha256")
        .unwrap()
}

/// The content hash `splash verify` recomputes from the file's datasets and attributes.
pub fn verified_hash(p: &Path) -> String {
    let v = splash_text(&["verify", s(p)]);
    v.split("sha256 ").nth(1).unwrap().trim().to_string()
}

/// The bit patterns of `v`, for comparisons that tell -0.0 from 0.0 and compare NaNs.
pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The shipped relaxed bed (`data/beds/paper_seed1.h5`): its config, the engine's parameters
/// and its state.
pub fn shipped_bed() -> (Config, SimParams, BedState) {
    let bed = splash::io::read_bed(&repo("data/beds/paper_seed1.h5")).unwrap();
    let cfg = Config::from_toml(&bed.config_toml, "bed").unwrap();
    let p = cfg.sim_params();
    (cfg, p, bed.state)
}

/// A bed made by the binary in `dir` from the config text `config` (written to `dir/name`):
/// `splash generate` to `bed_raw.h5`, then `splash relax` to `bed.h5`. The config's path and
/// the relaxed bed's.
pub fn relaxed_bed(dir: &Path, name: &str, config: &str) -> (PathBuf, PathBuf) {
    let cfg = dir.join(name);
    std::fs::write(&cfg, config).unwrap();
    let (raw, bed) = (dir.join("bed_raw.h5"), dir.join("bed.h5"));
    splash(&["generate", "--config", s(&cfg), "--out", s(&raw)]);
    splash(&["relax", "--bed", s(&raw), "--out", s(&bed)]);
    (cfg, bed)
}

/// An ejectum (grain `grain`, 240 µm, 1.8e-8 kg) crossing z0 at `speed` (m/s) and `angle`
/// (degrees) 1 ms after launch at x = 0, at the primary height, lifted off at launch; the
/// rebound if `is_rebound`.
pub fn ejectum(grain: u32, is_rebound: bool, speed: f64, angle: f64) -> Ejectum {
    let r = angle.to_radians();
    Ejectum {
        grain,
        d: 2.4e-4,
        m: 1.8e-8,
        is_rebound,
        vx: speed * r.cos(),
        vz: speed * r.sin(),
        speed,
        angle,
        t: 1e-3,
        x: 0.0,
        after_rebound: false,
        height_index: 0,
        lift_t: 0.0,
        lift_vx: 0.0,
        lift_vz: 0.0,
        t_contact: 0.0,
        w: 0.0,
        lift_w: 0.0,
    }
}

/// The Python interpreter with h5py and numpy that the interoperability checks run:
/// `$SPLASH_PYTHON`, or `python3`. Without one, `None` after printing why the calling test
/// (`who`) is skipped; under `CI=true` a missing one is a failure instead.
pub fn h5py_python(who: &str) -> Option<String> {
    let python = std::env::var("SPLASH_PYTHON").unwrap_or_else(|_| "python3".into());
    let why = match Command::new(&python)
        .args(["-c", "import h5py, numpy"])
        .output()
    {
        Err(e) => format!("cannot run `{python}`: {e}"),
        Ok(o) if !o.status.success() => format!(
            "`{python}` has no h5py/numpy: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
                .trim()
        ),
        Ok(_) => return Some(python),
    };
    skip_or_fail(who, &why);
    None
}

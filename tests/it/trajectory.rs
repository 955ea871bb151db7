//! `splash trajectory` shows the injection `splash inject` computes: on a small bed (the gold
//! bed's recipe, 257 grains) with the active set and the free-flight skip, in study mode, the
//! trajectory of one cell's launch (x0 of its injection k = 0) records the same ejecta, bit for
//! bit, as the sweep of that one cell, and its frames show each of them where its record says:
//! at or above z0 in the first frame after its crossing. The frame hook itself
//! (`inject_observed`): a frame every step shows each record's grain where the record says, at
//! its crossing, and the free-flight skips are filled with frames.

use crate::util::{relaxed_bed, s, splash};
use splash::config::Config;
use splash::inject::{
    inject, inject_observed, injection_seed, launch_x, Ejectum, Frame, InjectParams, Launch,
    Observer, D_MEAN,
};
use splash::io::{read_bed, read_ejecta, H5File};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The gold bed's recipe, one cell, study mode with the active set and the free-flight skip.
const CONFIG: &str = "[box]\nlength = 0.006\n[bed]\ncounts = [26, 51, 103, 51, 26]\nseed = 1\n\
[sweep]\nspeeds = [3.0]\nangles = [30.0]\ninjections_per_cell = 1\nseed = 3\n\
mode = \"study\"\nactive_set = true\nfree_flight = true\n";

/// The bed, generated and relaxed once for the tests: (folder, config, bed).
fn bed() -> &'static (tempfile::TempDir, PathBuf, PathBuf) {
    static B: OnceLock<(tempfile::TempDir, PathBuf, PathBuf)> = OnceLock::new();
    B.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let (cfg, bed) = relaxed_bed(dir.path(), "one_cell.toml", CONFIG);
        (dir, cfg, bed)
    })
}

#[test]
fn trajectory_records_the_ejecta_of_the_sweep_and_shows_them() {
    let (_, cfg, bed) = bed();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ej = d.join("ejecta.h5");
    splash(&[
        "inject",
        "--bed",
        s(bed),
        "--config",
        s(cfg),
        "--out",
        s(&ej),
        "--threads",
        "1",
    ]);
    let traj = d.join("traj.h5");
    splash(&[
        "trajectory",
        "--bed",
        s(bed),
        "--config",
        s(cfg),
        "--speed",
        "3.0",
        "--angle",
        "30.0",
        "--frames",
        "400",
        "--out",
        s(&traj),
    ]);
    splash(&["verify", s(&traj)]);

    let sweep = read_ejecta(&ej).unwrap();
    assert_eq!(sweep.records.len(), 1);
    let res = &sweep.records[0].result;
    let want = &res.ejecta;
    assert!(
        want.iter().filter(|e| !e.is_rebound).count() >= 2,
        "the test needs bed ejecta: {want:?}"
    );

    let f = H5File::open(&traj).unwrap();
    let x0 = f.attr_f64("/", "x0").unwrap();
    assert_eq!(x0.to_bits(), res.x0.to_bits(), "x0 of injection k = 0");
    let z0 = f.attr_f64("/", "z0").unwrap();
    let role = f.read::<u8>("/grains/role").unwrap();
    let n = role.len();
    let t = f.read::<f64>("/frames/t").unwrap();
    let z = f.read::<f64>("/frames/z").unwrap();
    assert_eq!(t.len(), 400);
    assert_eq!(z.len(), t.len() * n);

    // Every recorded grain has its role, and the frames show it above z0 just after its
    // crossing (within a quarter of its rise time, while it still climbs).
    let g = 9.81;
    let mut seen = 0;
    for e in want {
        let i = e.grain as usize;
        assert_eq!(role[i], if e.is_rebound { 1 } else { 2 }, "grain {i}");
        let Some(fr) = t.iter().position(|&tf| tf >= e.t) else {
            continue;
        };
        if t[fr] - e.t > 0.25 * e.vz / g {
            continue;
        }
        seen += 1;
        let zf = z[fr * n + i];
        assert!(
            zf >= z0,
            "grain {i}, recorded crossing z0 = {z0} at t = {} s (vz {} m/s), is at z = {zf} in \
             the frame at t = {} s",
            e.t,
            e.vz,
            t[fr]
        );
    }
    assert!(seen >= 2, "too few ejecta checked in the frames: {seen}");

    // The trajectory's own run recorded the sweep's ejecta, bit for bit.
    let grain = f.read::<u32>("/ejecta/grain").unwrap();
    let te = f.read::<f64>("/ejecta/t").unwrap();
    let vx = f.read::<f64>("/ejecta/vx").unwrap();
    let vz = f.read::<f64>("/ejecta/vz").unwrap();
    assert_eq!(grain.len(), want.len(), "number of ejecta");
    for (k, e) in want.iter().enumerate() {
        assert_eq!(grain[k], e.grain, "ejectum {k}: grain");
        assert_eq!(te[k].to_bits(), e.t.to_bits(), "ejectum {k}: t");
        assert_eq!(vx[k].to_bits(), e.vx.to_bits(), "ejectum {k}: vx");
        assert_eq!(vz[k].to_bits(), e.vz.to_bits(), "ejectum {k}: vz");
    }
}

/// Asks for a frame every step up to `dense_until`, every 10 steps after; checks each frame
/// at a record's crossing time against the record.
struct Watch {
    dt: f64,
    dense_until: f64,
    z0: f64,
    want: Vec<Ejectum>,
    prev: Option<(f64, Vec<f64>)>,
    frames: usize,
    max_gap: f64,
    matched: usize,
}

impl Observer for Watch {
    fn next_time(&self) -> f64 {
        match &self.prev {
            None => 0.0,
            Some((t, _)) if *t < self.dense_until => t + self.dt,
            Some((t, _)) => t + 10.0 * self.dt,
        }
    }

    fn frame(&mut self, f: &Frame<'_>) {
        self.frames += 1;
        assert_eq!(f.x.len(), f.z.len());
        if let Some((t, _)) = &self.prev {
            assert!(f.t > *t, "frame times go back: {t} then {}", f.t);
            self.max_gap = self.max_gap.max(f.t - t);
        }
        for e in self.want.iter().filter(|e| e.t.to_bits() == f.t.to_bits()) {
            let i = e.grain as usize;
            assert_eq!(
                f.x[i].to_bits(),
                e.x.to_bits(),
                "grain {i}: x at its crossing"
            );
            assert!(f.z[i] >= self.z0, "grain {i} below z0 at its crossing");
            let (_, zp) = self.prev.as_ref().expect("a frame before the crossing");
            assert!(
                zp[i] < self.z0,
                "grain {i} at z0 a step before its crossing"
            );
            assert!(f.ejecta.contains(e), "grain {i}: not among the records yet");
            self.matched += 1;
        }
        self.prev = Some((f.t, f.z.to_vec()));
    }
}

#[test]
fn the_frame_hook_shows_the_records_and_fills_the_skips() {
    let (_, cfg_path, bed_path) = bed();
    let cfg = Config::load(cfg_path).unwrap();
    let bed = read_bed(bed_path).unwrap();
    let ip = InjectParams::of(&cfg);
    let params = ip.sim;
    let launch = Launch {
        speed: 3.0,
        angle_deg: 30.0,
        x0: launch_x(
            injection_seed(cfg.sweep.seed, 3.0, 30.0, 0),
            cfg.box_.length,
        ),
        mode: cfg.sweep.mode,
    };
    let plain = inject(&ip, &bed.state, &launch).unwrap();
    let last = plain.ejecta.iter().map(|e| e.t).fold(0.0, f64::max);
    assert!(plain.ejecta.len() >= 2, "{plain:?}");
    let dt = params.dt;
    // The run skips free flights: far fewer steps integrated than its time holds.
    assert!(
        (plain.steps as f64) < 0.9 * plain.duration / dt,
        "no free-flight skip to test: {} steps in {} s",
        plain.steps,
        plain.duration
    );
    let mut w = Watch {
        dt,
        dense_until: 1.5 * last,
        z0: bed.state.z_top() + D_MEAN,
        want: plain.ejecta.clone(),
        prev: None,
        frames: 0,
        max_gap: 0.0,
        matched: 0,
    };
    let seen = inject_observed(&ip, &bed.state, &launch, &mut w).unwrap();
    // Watching changes nothing.
    assert_eq!(format!("{seen:?}"), format!("{plain:?}"));
    assert_eq!(
        w.matched,
        plain.ejecta.len(),
        "records seen at their crossing"
    );
    // Frames every 10 steps through the skips too.
    assert!(
        w.max_gap < 10.5 * dt,
        "a gap of {} steps between frames",
        w.max_gap / dt
    );
    let (t_end, _) = w.prev.as_ref().unwrap();
    assert!(plain.duration - t_end < 10.5 * dt);
    assert!(w.frames as f64 > 0.09 * plain.duration / dt);
}

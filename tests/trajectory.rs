//! `splash trajectory` shows the injection `splash inject` computes: on a small bed (the gold
//! bed's recipe, 257 grains) with the active set and the free-flight skip, in study mode, the
//! trajectory of one cell's launch (x0 of its injection k = 0) records the same ejecta, bit for
//! bit, as the sweep of that one cell, and its frames show each of them where its record says:
//! at or above z0 in the first frame after its crossing.

use splash::io::{read_ejecta, H5File};
use std::path::Path;
use std::process::Command;

/// The gold bed's recipe, one cell, study mode with the active set and the free-flight skip.
const CONFIG: &str = "[box]\nlength = 0.006\n[bed]\ncounts = [26, 51, 103, 51, 26]\nseed = 1\n\
[sweep]\nspeeds = [3.0]\nangles = [30.0]\ninjections_per_cell = 1\nseed = 3\n\
mode = \"study\"\nactive_set = true\nfree_flight = true\n";

fn splash(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_splash"))
        .args(args)
        .output()
        .expect("run splash");
    assert!(
        o.status.success(),
        "splash {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn trajectory_records_the_ejecta_of_the_sweep_and_shows_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = d.join("one_cell.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    let (raw, bed) = (d.join("bed_raw.h5"), d.join("bed.h5"));
    splash(&["generate", "--config", s(&cfg), "--out", s(&raw)]);
    splash(&["relax", "--bed", s(&raw), "--out", s(&bed)]);
    let ej = d.join("ejecta.h5");
    splash(&[
        "inject",
        "--bed",
        s(&bed),
        "--config",
        s(&cfg),
        "--out",
        s(&ej),
        "--threads",
        "1",
    ]);
    let traj = d.join("traj.h5");
    splash(&[
        "trajectory",
        "--bed",
        s(&bed),
        "--config",
        s(&cfg),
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

//! Bed files: bit-exact round trip, a content hash that ignores the time of writing, and clear
//! errors (never a panic) for damaged, foreign or inconsistent files.

use crate::util::bits;
use rand::{RngCore, SeedableRng};
use splash::dem::{BedState, Contact, Floor, FloorContact, Grains};
use splash::io::{read_bed, verify, write_bed, BedFile, BedInfo, FileKind, H5Writer, IoError};
use std::path::Path;

/// A small bed with awkward floating-point values.
fn sample_state() -> BedState {
    let mut g = Grains::default();
    let awkward = [
        0.1 + 0.2,
        -0.0,
        f64::MIN_POSITIVE / 3.0, // subnormal
        5e-324,                  // smallest subnormal
        1.0 / 3.0,
        -2.5e-4,
        f64::MAX,
    ];
    for k in 0..7 {
        let a = awkward[k];
        let b = awkward[(k + 3) % 7];
        g.push(
            1e-3 * k as f64 + a,
            2e-4 + b,
            a,
            -b,
            9.81 + a,
            2e-4 + 1e-6 * k as f64,
            1e-8 * (1.0 + a.abs().min(1.0)),
        );
        g.ax[k] = b * 0.5;
        g.ax_prev[k] = -b;
    }
    BedState {
        grains: g,
        floor: Floor::uniform(10, 1e-4, 1e-3),
        contacts: vec![
            Contact {
                i: 0,
                j: 1,
                delta_t: 0.1 + 0.2,
                f_damp: 1.0e-7,
                f_t: -2.0e-8,
                m_roll: 0.0,
            },
            Contact {
                i: 0,
                j: 6,
                delta_t: -0.0,
                f_damp: 1.0e-7,
                f_t: -2.0e-8,
                m_roll: 0.0,
            },
            Contact {
                i: 2,
                j: 3,
                delta_t: f64::MIN_POSITIVE / 7.0,
                f_damp: 1.0e-7,
                f_t: -2.0e-8,
                m_roll: 0.0,
            },
        ],
        floor_contacts: vec![FloorContact {
            i: 4,
            k: 9,
            f_damp: -3.0e-6,
        }],
        t: 0.1 + 0.7,
        steps: 123_456_789_012,
    }
}

fn sample_bed() -> BedFile {
    let state = sample_state();
    let mut info = BedInfo::from_state(&state, 1e-6, true);
    info.packing_fraction = Some(0.81);
    info.floor_force_over_weight = Some(1.0 - 1e-9);
    BedFile {
        state,
        config_toml: "[bed]\nseed = 1\n# ünïcode comment\n".into(),
        inputs: vec![("config.bed".into(), "ab".repeat(32))],
        info,
    }
}

/// Every field of the state, bit for bit: every grain array, the floor, every contact's
/// history and every floor contact.
fn assert_bit_exact(a: &BedState, b: &BedState) {
    let (ga, gb) = (&a.grains, &b.grains);
    for (name, x, y) in [
        ("x", &ga.x, &gb.x),
        ("z", &ga.z, &gb.z),
        ("vx", &ga.vx, &gb.vx),
        ("vz", &ga.vz, &gb.vz),
        ("ax", &ga.ax, &gb.ax),
        ("az", &ga.az, &gb.az),
        ("ax_prev", &ga.ax_prev, &gb.ax_prev),
        ("az_prev", &ga.az_prev, &gb.az_prev),
        ("d", &ga.d, &gb.d),
        ("m", &ga.m, &gb.m),
        ("floor x", &a.floor.x, &b.floor.x),
    ] {
        assert_eq!(bits(x), bits(y), "{name}");
    }
    assert_eq!(a.floor.d.to_bits(), b.floor.d.to_bits());
    let contact = |c: &Contact| (c.i, c.j, [c.delta_t, c.f_damp, c.f_t].map(f64::to_bits));
    let ca: Vec<_> = a.contacts.iter().map(contact).collect();
    let cb: Vec<_> = b.contacts.iter().map(contact).collect();
    assert_eq!(ca, cb, "contacts");
    let floor = |c: &FloorContact| (c.i, c.k, c.f_damp.to_bits());
    let fa: Vec<_> = a.floor_contacts.iter().map(floor).collect();
    let fb: Vec<_> = b.floor_contacts.iter().map(floor).collect();
    assert_eq!(fa, fb, "floor contacts");
    assert_eq!(a.t.to_bits(), b.t.to_bits());
    assert_eq!(a.steps, b.steps);
}

#[test]
fn round_trip_is_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bed.h5");
    let bed = sample_bed();
    write_bed(&p, &bed).unwrap();
    let back = read_bed(&p).unwrap();
    assert_bit_exact(&bed.state, &back.state);
    assert_eq!(back.config_toml, bed.config_toml);
    assert_eq!(back.inputs, bed.inputs);
    assert_eq!(back.info, bed.info);
    // No temporary files left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("bed.h5")]);
}

#[test]
fn empty_contacts_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bed.h5");
    let mut bed = sample_bed();
    bed.state.contacts.clear();
    write_bed(&p, &bed).unwrap();
    assert!(read_bed(&p).unwrap().state.contacts.is_empty());
}

#[test]
fn hash_is_stable_across_writes_and_sensitive_to_data() {
    let dir = tempfile::tempdir().unwrap();
    let (p1, p2, p3) = (
        dir.path().join("a.h5"),
        dir.path().join("b.h5"),
        dir.path().join("c.h5"),
    );
    let bed = sample_bed();
    let h1 = write_bed(&p1, &bed).unwrap();
    // Cross a second boundary so `created` differs.
    std::thread::sleep(std::time::Duration::from_millis(1100));
    let h2 = write_bed(&p2, &bed).unwrap();
    assert_eq!(h1, h2);
    let created = |p: &Path| {
        splash::io::H5File::open(p)
            .unwrap()
            .provenance()
            .unwrap()
            .created
    };
    assert_ne!(created(&p1), created(&p2));
    let (stored, recomputed) = verify(&p2).unwrap();
    assert_eq!(
        (stored.as_str(), recomputed.as_str()),
        (h2.as_str(), h2.as_str())
    );

    // One flipped value (here the sign of a zero) changes the hash.
    let mut other = bed.clone();
    other.state.grains.x[1] = -other.state.grains.x[1];
    other.state.contacts[1].delta_t = 0.0;
    let h3 = write_bed(&p3, &other).unwrap();
    assert_ne!(h1, h3);
}

#[test]
fn damaged_data_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bed.h5");
    let mut bed = sample_bed();
    let marker = 1.234_567_890_123_456_7e-3;
    bed.state.grains.vx[4] = marker;
    write_bed(&p, &bed).unwrap();
    let mut bytes = std::fs::read(&p).unwrap();
    let needle = marker.to_le_bytes();
    let at = bytes
        .windows(8)
        .position(|w| w == needle)
        .expect("marker value in the file");
    bytes[at] ^= 0x01;
    std::fs::write(&p, &bytes).unwrap();
    let (stored, recomputed) = verify(&p).unwrap();
    assert_ne!(stored, recomputed);
    let e = read_bed(&p).unwrap_err().to_string();
    assert!(e.contains("content hash mismatch"), "{e}");
    assert!(e.contains("bed.h5"), "{e}");
    assert!(e.contains("splash relax"), "{e}");
}

fn expect_clear_error(p: &Path) -> String {
    let e = read_bed(p).expect_err("a damaged file must be refused");
    let msg = e.to_string();
    assert!(msg.contains(&p.display().to_string()), "{msg}");
    assert!(!msg.contains('\n'), "one line: {msg}");
    msg
}

#[test]
fn truncated_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.h5");
    write_bed(&good, &sample_bed()).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let n = bytes.len();
    let mut cuts: Vec<usize> = vec![1, 4, 8, 16, 40, 100, 200, 512, n / 2, n - 100, n - 8, n - 1];
    cuts.extend((1..40).map(|k| k * n / 40));
    let p = dir.path().join("cut.h5");
    for cut in cuts {
        if cut == 0 || cut >= n {
            continue;
        }
        std::fs::write(&p, &bytes[..cut]).unwrap();
        let msg = expect_clear_error(&p);
        assert!(
            msg.contains("truncated or damaged")
                || msg.contains("not an HDF5 file")
                || msg.contains("missing"),
            "cut at {cut}: {msg}"
        );
    }
}

#[test]
fn random_bytes_and_empty_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("junk.h5");
    std::fs::write(&p, b"").unwrap();
    let msg = expect_clear_error(&p);
    assert!(msg.contains("empty file"), "{msg}");

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for len in [1usize, 7, 8, 100, 4096, 50_000] {
        let mut junk = vec![0u8; len];
        rng.fill_bytes(&mut junk);
        std::fs::write(&p, &junk).unwrap();
        let msg = expect_clear_error(&p);
        assert!(msg.contains("not an HDF5 file (bad signature)"), "{msg}");
    }

    // Random bytes behind a valid signature and superblock start.
    let good = dir.path().join("good.h5");
    write_bed(&good, &sample_bed()).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    for keep in [8usize, 24, 48, 96] {
        let mut b = bytes[..keep].to_vec();
        let mut tail = vec![0u8; bytes.len() - keep];
        rng.fill_bytes(&mut tail);
        b.extend(tail);
        std::fs::write(&p, &b).unwrap();
        expect_clear_error(&p);
    }
}

#[test]
fn byte_flips_never_panic_or_pass_silently() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.h5");
    let bed = sample_bed();
    write_bed(&good, &bed).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let p = dir.path().join("flip.h5");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for _ in 0..300 {
        let mut b = bytes.clone();
        let at = (rng.next_u64() % b.len() as u64) as usize;
        b[at] ^= 1 << (rng.next_u32() % 8);
        std::fs::write(&p, &b).unwrap();
        // Either refused with a message, or (a flip in unused bytes) exactly the same bed.
        match read_bed(&p) {
            Ok(back) => assert_bit_exact(&bed.state, &back.state),
            Err(e) => assert!(e.to_string().contains("flip.h5"), "{e}"),
        }
    }
}

#[test]
fn other_kinds_and_versions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ejecta.h5");
    let mut w = H5Writer::new(FileKind::Ejecta, 1, "", &[]);
    w.dataset("/ejecta/vx", "m/s", vec![1.0]);
    w.write(&p).unwrap();
    let msg = expect_clear_error(&p);
    assert!(
        msg.contains("is this a bed file? its kind is 'ejecta'"),
        "{msg}"
    );

    let p = dir.path().join("future.h5");
    H5Writer::new(FileKind::Bed, 99, "", &[]).write(&p).unwrap();
    let msg = expect_clear_error(&p);
    assert!(
        matches!(read_bed(&p), Err(IoError::FormatVersion { .. })),
        "{msg}"
    );
    assert!(msg.contains("format_version 99"), "{msg}");

    let p = dir.path().join("hollow.h5");
    H5Writer::new(FileKind::Bed, 1, "", &[]).write(&p).unwrap();
    let msg = expect_clear_error(&p);
    assert!(msg.contains("dataset /grains/x missing"), "{msg}");
    assert!(msg.contains("regenerate it with `splash relax`"), "{msg}");
}

/// A bed-kind file written field by field, so a reader check can be hit on its own.
fn write_raw_bed(p: &Path, tweak: impl FnOnce(&mut H5Writer, &BedState)) {
    let s = sample_state();
    let g = &s.grains;
    let mut w = H5Writer::new(FileKind::Bed, 1, "", &[]);
    tweak(&mut w, &s);
    for (name, v, u) in [
        ("z", &g.z, "m"),
        ("vx", &g.vx, "m/s"),
        ("vz", &g.vz, "m/s"),
        ("ax", &g.ax, "m/s^2"),
        ("az", &g.az, "m/s^2"),
        ("ax_prev", &g.ax_prev, "m/s^2"),
        ("az_prev", &g.az_prev, "m/s^2"),
        ("d", &g.d, "m"),
        ("m", &g.m, "kg"),
    ] {
        w.dataset(&format!("/grains/{name}"), u, v.clone());
    }
    w.dataset("/contacts/f_damp", "N", vec![0.0])
        .dataset("/contacts/f_t", "N", vec![0.0])
        .dataset("/floor_contacts/i", "1", Vec::<u32>::new())
        .dataset("/floor_contacts/k", "1", Vec::<u32>::new())
        .dataset("/floor_contacts/f_damp", "N", Vec::<f64>::new());
    let nf = s.floor.x.len();
    w.dataset("/floor/z", "m", vec![0.0; nf])
        .dataset("/floor/d", "m", vec![s.floor.d; nf])
        .dataset("/contacts/j", "1", vec![1u32])
        .dataset("/contacts/delta_t", "m", vec![0.0]);
    for (k, v) in [("t", 0.0), ("dt", 1e-6), ("z_b", 0.0)] {
        w.group_attr("/state", k, v);
    }
    for (k, v) in [("kinetic_energy", 0.0), ("max_speed", 0.0)] {
        w.group_attr("/state", k, v);
    }
    w.group_attr("/state", "steps", 0u64)
        .group_attr("/state", "at_rest", true);
    w.write(p).unwrap();
}

#[test]
fn inconsistent_contents_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("raw.h5");

    // The raw writer itself produces a valid bed.
    write_raw_bed(&p, |w, s| {
        w.dataset("/grains/x", "m", s.grains.x.clone())
            .dataset("/floor/x", "m", s.floor.x.clone())
            .dataset("/contacts/i", "1", vec![0u32]);
    });
    read_bed(&p).unwrap();

    write_raw_bed(&p, |w, s| {
        w.dataset("/grains/x", "m", s.grains.x[..3].to_vec())
            .dataset("/floor/x", "m", s.floor.x.clone())
            .dataset("/contacts/i", "1", vec![0u32]);
    });
    let msg = expect_clear_error(&p);
    assert!(
        msg.contains("/grains/z has 7 entries but /grains/x has 3"),
        "{msg}"
    );

    write_raw_bed(&p, |w, s| {
        w.dataset("/grains/x", "m", s.grains.x.clone())
            .dataset("/floor/x", "m", s.floor.x.clone())
            .dataset("/contacts/i", "1", vec![1u32]);
    });
    let msg = expect_clear_error(&p);
    assert!(msg.contains("need i < j < 7"), "{msg}");

    write_raw_bed(&p, |w, s| {
        w.dataset("/grains/x", "m", s.grains.x.clone())
            .dataset("/floor/x", "m", s.floor.x.clone())
            .dataset("/contacts/i", "1", vec![0u64]);
    });
    let msg = expect_clear_error(&p);
    assert!(
        msg.contains("dataset /contacts/i has type u64, expected u32"),
        "{msg}"
    );
}

#[test]
fn write_refuses_inconsistent_beds() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bed.h5");
    let mut bed = sample_bed();
    bed.state.contacts[0] = Contact {
        i: 3,
        j: 2,
        delta_t: 0.0,
        f_damp: 1.0e-7,
        f_t: -2.0e-8,
        m_roll: 0.0,
    };
    let e = write_bed(&p, &bed).unwrap_err().to_string();
    assert!(e.contains("need i < j"), "{e}");
    let mut bed = sample_bed();
    bed.state.floor.x.clear();
    assert!(write_bed(&p, &bed).is_err());
    let mut bed = sample_bed();
    bed.state.grains.m.pop();
    assert!(write_bed(&p, &bed).is_err());
    let mut bed = sample_bed();
    bed.info.steps += 1;
    assert!(write_bed(&p, &bed).is_err());
    assert!(!p.exists());
}

#[test]
fn failed_write_leaves_existing_target_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bed.h5");
    write_bed(&p, &sample_bed()).unwrap();
    let before = std::fs::read(&p).unwrap();

    // Refused before writing.
    let mut bad = sample_bed();
    bad.state.grains.z.pop();
    assert!(write_bed(&p, &bad).is_err());
    assert_eq!(std::fs::read(&p).unwrap(), before);

    // Refused by the operating system at the rename: the target is a non-empty folder.
    let folder = dir.path().join("taken.h5");
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join("keep"), b"x").unwrap();
    let e = write_bed(&folder, &sample_bed()).unwrap_err();
    assert!(matches!(e, IoError::Os { .. }), "{e}");
    assert_eq!(std::fs::read(folder.join("keep")).unwrap(), b"x");

    // A folder that does not exist.
    let e = write_bed(&dir.path().join("nope/bed.h5"), &sample_bed()).unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");

    // Nothing but the two targets remains: no temporary files.
    let mut names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["bed.h5", "taken.h5"]);
    assert_eq!(std::fs::read(&p).unwrap(), before);
    read_bed(&p).unwrap();
}

//! The bed file (`kind = "bed"`): a relaxed bed's full [`BedState`], enough to continue or
//! inject into it bit for bit, plus the summary attributes of `/state`.
//!
//! Layout:
//! - `/grains/{x,z,vx,vz,ax,az,d,m}` (f64; m, m, m/s, m/s, m/s^2, m/s^2, m, kg)
//! - `/floor/{x,z,d}` (f64, m; z is 0 and d the same for every floor grain)
//! - `/grains/{ax_prev,az_prev}` (m/s^2): the acceleration one step earlier (velocity predictor)
//! - `/contacts/{i,j}` (u32, grain indices, i < j < n, sorted), `/contacts/delta_t` (f64, m,
//!   tangential spring), `/contacts/f_damp` and `/contacts/f_t` (f64, N, last normal dashpot
//!   and tangential forces)
//! - `/floor_contacts/{i,k}` (u32: grain, floor grain) and `/floor_contacts/f_damp` (f64, N)
//! - format 2 only, a bed whose grains spin (the rotation option): `/grains/{w,aw,aw_prev}`
//!   (f64; rad/s, rad/s^2, rad/s^2: spin, angular acceleration now and one step earlier) and
//!   `/contacts/m_roll` (f64, N m, the rolling-resistance spring torque on i). A bed without
//!   spin is written in format 1, as before the option existed, and a format 1 file reads with
//!   every spin zero.
//! - `/state` attributes: `t` (s), `steps`, `dt` (s), `z_b` (m), `kinetic_energy` (J),
//!   `max_speed` (m/s), `at_rest`, `n_grains`, `n_floor`, `n_contacts`, and when known
//!   `packing_fraction`, `coordination_number`, `floor_force_over_weight`.

use super::h5::{Attr, FileKind, H5File, H5Writer};
use super::IoError;
use crate::dem::{BedState, Contact, Floor, FloorContact, Grains};
use std::path::Path;

/// Version of the bed layout of a bed without spin; bump when it changes incompatibly.
pub const BED_FORMAT_VERSION: u64 = 1;

/// Version of the bed layout of a bed whose grains spin (the rotation option): format 1 plus
/// the spin datasets.
pub const BED_FORMAT_VERSION_SPIN: u64 = 2;

/// Whether `s` holds any spin, angular acceleration or rolling torque (then it is written in
/// [`BED_FORMAT_VERSION_SPIN`]).
pub fn spins(s: &BedState) -> bool {
    let g = &s.grains;
    let nonzero = |v: &[f64]| v.iter().any(|&x| x != 0.0);
    nonzero(&g.w)
        || nonzero(&g.aw)
        || nonzero(&g.aw_prev)
        || s.contacts.iter().any(|c| c.m_roll != 0.0)
}

/// What to do with a bed file that cannot be used.
const BED_HINT: &str = "regenerate it with `splash relax`";

/// The `/state` attributes: how the bed got here and what it looks like.
#[derive(Clone, Debug, PartialEq)]
pub struct BedInfo {
    /// Physical time since the start of the generation (s); equals `BedState::t`.
    pub t: f64,
    /// Steps taken; equals `BedState::steps`.
    pub steps: u64,
    /// Time step (s).
    pub dt: f64,
    /// Bed surface height max(z + d/2) (m).
    pub z_b: f64,
    /// Total kinetic energy of the moving grains (J).
    pub kinetic_energy: f64,
    /// Largest grain speed (m/s).
    pub max_speed: f64,
    /// Whether relaxation met its at-rest criterion.
    pub at_rest: bool,
    /// Area fraction of the packed bed.
    pub packing_fraction: Option<f64>,
    /// Mean number of contacts per moving grain.
    pub coordination_number: Option<f64>,
    /// Total floor force over the grains' total weight (1 for a bed at rest).
    pub floor_force_over_weight: Option<f64>,
}

impl BedInfo {
    /// The summary of `state` computed from it (optional fields `None`).
    pub fn from_state(state: &BedState, dt: f64, at_rest: bool) -> BedInfo {
        BedInfo {
            t: state.t,
            steps: state.steps,
            dt,
            z_b: state.z_top(),
            kinetic_energy: state.kinetic_energy(),
            max_speed: state.max_speed(),
            at_rest,
            packing_fraction: None,
            coordination_number: None,
            floor_force_over_weight: None,
        }
    }
}

/// Everything a bed file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct BedFile {
    pub state: BedState,
    /// The full TOML configuration the bed was made with.
    pub config_toml: String,
    /// (name, content hash) of each input.
    pub inputs: Vec<(String, String)>,
    pub info: BedInfo,
}

/// The rules a bed obeys, checked on write and on read; the message names what is wrong.
fn check_state(s: &BedState) -> Result<(), String> {
    let g = &s.grains;
    let n = g.len();
    for (name, len) in [
        ("z", g.z.len()),
        ("vx", g.vx.len()),
        ("vz", g.vz.len()),
        ("ax", g.ax.len()),
        ("az", g.az.len()),
        ("ax_prev", g.ax_prev.len()),
        ("az_prev", g.az_prev.len()),
        ("d", g.d.len()),
        ("m", g.m.len()),
        ("w", g.w.len()),
        ("aw", g.aw.len()),
        ("aw_prev", g.aw_prev.len()),
    ] {
        if len != n {
            return Err(format!(
                "/grains/{name} has {len} entries but /grains/x has {n}"
            ));
        }
    }
    if s.floor.x.is_empty() {
        return Err("the floor (/floor/x) is empty".into());
    }
    for (k, c) in s.contacts.iter().enumerate() {
        if !(c.i < c.j && (c.j as usize) < n) {
            return Err(format!(
                "contact {k} joins grains ({}, {}); need i < j < {n}",
                c.i, c.j
            ));
        }
        if k > 0 {
            let p = &s.contacts[k - 1];
            if (p.i, p.j) >= (c.i, c.j) {
                return Err(format!(
                    "contacts not sorted by (i, j): ({}, {}) before ({}, {})",
                    p.i, p.j, c.i, c.j
                ));
            }
        }
    }
    let nf = s.floor.x.len();
    for (k, c) in s.floor_contacts.iter().enumerate() {
        if !((c.i as usize) < n && (c.k as usize) < nf) {
            return Err(format!(
                "floor contact {k} joins grain {} and floor grain {}; need grain < {n} and floor grain < {nf}",
                c.i, c.k
            ));
        }
    }
    Ok(())
}

/// Write `bed` to `path` atomically; returns its content hash.
pub fn write_bed(path: &Path, bed: &BedFile) -> Result<String, IoError> {
    let s = &bed.state;
    let info = &bed.info;
    let spinning = spins(s);
    let mut w = H5Writer::new(
        FileKind::Bed,
        if spinning {
            BED_FORMAT_VERSION_SPIN
        } else {
            BED_FORMAT_VERSION
        },
        &bed.config_toml,
        &bed.inputs,
    );
    if let Err(e) = check_state(s) {
        w.refuse(e);
    }
    if info.t.to_bits() != s.t.to_bits() || info.steps != s.steps {
        w.refuse(format!(
            "BedInfo (t = {}, steps = {}) disagrees with the state (t = {}, steps = {})",
            info.t, info.steps, s.t, s.steps
        ));
    }
    let g = &s.grains;
    w.dataset("/grains/x", "m", g.x.clone())
        .dataset("/grains/z", "m", g.z.clone())
        .dataset("/grains/vx", "m/s", g.vx.clone())
        .dataset("/grains/vz", "m/s", g.vz.clone())
        .dataset("/grains/ax", "m/s^2", g.ax.clone())
        .dataset("/grains/az", "m/s^2", g.az.clone())
        .dataset("/grains/ax_prev", "m/s^2", g.ax_prev.clone())
        .dataset("/grains/az_prev", "m/s^2", g.az_prev.clone())
        .dataset("/grains/d", "m", g.d.clone())
        .dataset("/grains/m", "kg", g.m.clone());
    if spinning {
        w.dataset("/grains/w", "rad/s", g.w.clone())
            .dataset("/grains/aw", "rad/s^2", g.aw.clone())
            .dataset("/grains/aw_prev", "rad/s^2", g.aw_prev.clone())
            .dataset(
                "/contacts/m_roll",
                "N m",
                s.contacts.iter().map(|c| c.m_roll).collect::<Vec<f64>>(),
            );
    }
    let nf = s.floor.x.len();
    w.dataset("/floor/x", "m", s.floor.x.clone())
        .dataset("/floor/z", "m", vec![0.0; nf])
        .dataset("/floor/d", "m", vec![s.floor.d; nf]);
    w.dataset(
        "/contacts/i",
        "1",
        s.contacts.iter().map(|c| c.i).collect::<Vec<u32>>(),
    )
    .dataset(
        "/contacts/j",
        "1",
        s.contacts.iter().map(|c| c.j).collect::<Vec<u32>>(),
    )
    .dataset(
        "/contacts/delta_t",
        "m",
        s.contacts.iter().map(|c| c.delta_t).collect::<Vec<f64>>(),
    )
    .dataset(
        "/contacts/f_damp",
        "N",
        s.contacts.iter().map(|c| c.f_damp).collect::<Vec<f64>>(),
    )
    .dataset(
        "/contacts/f_t",
        "N",
        s.contacts.iter().map(|c| c.f_t).collect::<Vec<f64>>(),
    )
    .dataset(
        "/floor_contacts/i",
        "1",
        s.floor_contacts.iter().map(|c| c.i).collect::<Vec<u32>>(),
    )
    .dataset(
        "/floor_contacts/k",
        "1",
        s.floor_contacts.iter().map(|c| c.k).collect::<Vec<u32>>(),
    )
    .dataset(
        "/floor_contacts/f_damp",
        "N",
        s.floor_contacts
            .iter()
            .map(|c| c.f_damp)
            .collect::<Vec<f64>>(),
    );
    w.group_attr("/state", "t", info.t)
        .group_attr("/state", "steps", info.steps)
        .group_attr("/state", "dt", info.dt)
        .group_attr("/state", "z_b", info.z_b)
        .group_attr("/state", "kinetic_energy", info.kinetic_energy)
        .group_attr("/state", "max_speed", info.max_speed)
        .group_attr("/state", "at_rest", info.at_rest)
        .group_attr("/state", "n_grains", g.len())
        .group_attr("/state", "n_floor", nf)
        .group_attr("/state", "n_contacts", s.contacts.len());
    for (name, v) in [
        ("packing_fraction", info.packing_fraction),
        ("coordination_number", info.coordination_number),
        ("floor_force_over_weight", info.floor_force_over_weight),
    ] {
        if let Some(v) = v {
            w.group_attr("/state", name, v);
        }
    }
    w.write(path)
}

/// Read and check the bed file at `path`: kind, format version, content hash, array lengths,
/// contact indices, non-empty floor. Any problem is one message naming the file.
pub fn read_bed(path: &Path) -> Result<BedFile, IoError> {
    read_bed_inner(path).map_err(|e| e.with_hint(BED_HINT))
}

fn read_bed_inner(path: &Path) -> Result<BedFile, IoError> {
    let (f, prov, version) = H5File::open_checked_versions(
        path,
        FileKind::Bed,
        BED_FORMAT_VERSION,
        BED_FORMAT_VERSION_SPIN,
        None,
    )?;
    let n = f.read::<f64>("/grains/x")?.len();
    let spin = |name: &str| -> Result<Vec<f64>, IoError> {
        if version >= BED_FORMAT_VERSION_SPIN {
            f.read::<f64>(name)
        } else {
            Ok(vec![0.0; n])
        }
    };
    let grains = Grains {
        x: f.read::<f64>("/grains/x")?,
        z: f.read::<f64>("/grains/z")?,
        vx: f.read::<f64>("/grains/vx")?,
        vz: f.read::<f64>("/grains/vz")?,
        ax: f.read::<f64>("/grains/ax")?,
        az: f.read::<f64>("/grains/az")?,
        ax_prev: f.read::<f64>("/grains/ax_prev")?,
        az_prev: f.read::<f64>("/grains/az_prev")?,
        d: f.read::<f64>("/grains/d")?,
        m: f.read::<f64>("/grains/m")?,
        w: spin("/grains/w")?,
        aw: spin("/grains/aw")?,
        aw_prev: spin("/grains/aw_prev")?,
    };
    let fx = f.read::<f64>("/floor/x")?;
    let fz = f.read::<f64>("/floor/z")?;
    let fd = f.read::<f64>("/floor/d")?;
    if fz.len() != fx.len() || fd.len() != fx.len() {
        return Err(f.invalid(format!(
            "/floor/x, /floor/z, /floor/d have {}, {}, {} entries",
            fx.len(),
            fz.len(),
            fd.len()
        )));
    }
    if let Some(k) = fz.iter().position(|&z| z != 0.0) {
        return Err(f.invalid(format!(
            "/floor/z[{k}] = {} but floor centres are at 0",
            fz[k]
        )));
    }
    let floor_d = fd.first().copied().unwrap_or(0.0);
    if let Some(k) = fd.iter().position(|d| d.to_bits() != floor_d.to_bits()) {
        return Err(f.invalid(format!(
            "/floor/d[{k}] = {} differs from /floor/d[0] = {floor_d}; floor grains share one \
             diameter",
            fd[k]
        )));
    }
    let ci = f.read::<u32>("/contacts/i")?;
    let cj = f.read::<u32>("/contacts/j")?;
    let cd = f.read::<f64>("/contacts/delta_t")?;
    let cf = f.read::<f64>("/contacts/f_damp")?;
    let ct = f.read::<f64>("/contacts/f_t")?;
    let cr = if version >= BED_FORMAT_VERSION_SPIN {
        f.read::<f64>("/contacts/m_roll")?
    } else {
        vec![0.0; ci.len()]
    };
    if [cj.len(), cd.len(), cf.len(), ct.len(), cr.len()]
        .iter()
        .any(|&l| l != ci.len())
    {
        return Err(f.invalid(format!(
            "/contacts/i, j, delta_t, f_damp, f_t, m_roll have {}, {}, {}, {}, {}, {} entries",
            ci.len(),
            cj.len(),
            cd.len(),
            cf.len(),
            ct.len(),
            cr.len()
        )));
    }
    let contacts = (0..ci.len())
        .map(|k| Contact {
            i: ci[k],
            j: cj[k],
            delta_t: cd[k],
            f_damp: cf[k],
            f_t: ct[k],
            m_roll: cr[k],
        })
        .collect();
    let fi = f.read::<u32>("/floor_contacts/i")?;
    let fk = f.read::<u32>("/floor_contacts/k")?;
    let ff = f.read::<f64>("/floor_contacts/f_damp")?;
    if fk.len() != fi.len() || ff.len() != fi.len() {
        return Err(f.invalid(format!(
            "/floor_contacts/i, /floor_contacts/k, /floor_contacts/f_damp have {}, {}, {} entries",
            fi.len(),
            fk.len(),
            ff.len()
        )));
    }
    let floor_contacts = (0..fi.len())
        .map(|k| FloorContact {
            i: fi[k],
            k: fk[k],
            f_damp: ff[k],
        })
        .collect();

    let info = BedInfo {
        t: f.attr_f64("/state", "t")?,
        steps: f.attr_u64("/state", "steps")?,
        dt: f.attr_f64("/state", "dt")?,
        z_b: f.attr_f64("/state", "z_b")?,
        kinetic_energy: f.attr_f64("/state", "kinetic_energy")?,
        max_speed: f.attr_f64("/state", "max_speed")?,
        at_rest: f.attr_bool("/state", "at_rest")?,
        packing_fraction: opt_f64(&f, "packing_fraction")?,
        coordination_number: opt_f64(&f, "coordination_number")?,
        floor_force_over_weight: opt_f64(&f, "floor_force_over_weight")?,
    };
    let state = BedState {
        grains,
        floor: Floor { x: fx, d: floor_d },
        contacts,
        floor_contacts,
        t: info.t,
        steps: info.steps,
    };
    check_state(&state).map_err(|e| f.invalid(e))?;
    Ok(BedFile {
        state,
        config_toml: prov.config,
        inputs: prov.inputs,
        info,
    })
}

fn opt_f64(f: &H5File, name: &str) -> Result<Option<f64>, IoError> {
    match f.attr_opt("/state", name)? {
        None => Ok(None),
        Some(Attr::F64(v)) => Ok(Some(v)),
        Some(_) => f.attr_f64("/state", name).map(Some),
    }
}

//! The ejecta file (`kind = "ejecta"`): the results of an injection sweep or of one shard of it.
//!
//! Layout (every dataset 1-D with a `units` attribute, rows in canonical order (speed, angle, k)):
//! - `/injections/*`, one row per injection: `index` (canonical position), `speed` (m/s),
//!   `angle` (deg), `cell`, `k`, `x0` (m), `seed`, `bed` (which of the sweep's beds: k mod their
//!   number), `n_bed_ejecta`, `rebound` (0/1),
//!   `rebound_speed` (m/s), `rebound_angle` (deg) (NaN without rebound), `duration` (s),
//!   `steps`, `stop_reason` (0 settled, 1 time cap), `ejecta_energy` (J, bed ejecta only);
//! - `/ejecta/*`, one row per recorded grain: `injection` (row in `/injections`), `grain`,
//!   `d` (m), `m` (kg), `is_rebound`, `vx`, `vz`, `speed` (m/s), `angle` (deg), `t` (s since
//!   launch), `x` (m), `after_rebound` (all at the upward crossing of z0), `height_index` (which
//!   of `/heights`; an injection's rows at the primary height 0 come first), `lift_t` (s since
//!   launch), `lift_vx`, `lift_vz` (m/s) at the grain's last lift-off before the crossing, and
//!   `t_contact` (s since the incident grain's first contact); and in a sweep with the rotation
//!   option only (`[contact] rotation = true` in its config), `w` and `lift_w` (rad/s, spin at
//!   the crossing and at that lift-off, counter-clockwise positive with x to the right: a new
//!   column of the same format version, read as zero where absent);
//! - `/heights`: the ejection heights of the sweep, in mean diameters above z_b (the first is
//!   the primary one, the published 1.0 by default);
//! - `/cells/*`: the per-cell summary of the primary height's records.
//!
//! `/injections` also holds `first_contact` (s since launch of the incident grain's first
//! contact, NaN if it never touched).
//!
//! Root attributes beyond the standard ones: `mode`, `total_injections` (of the whole sweep),
//! `bed_content_sha256` (with several beds, their hashes in order, comma-separated), and for a
//! shard `shard` = "I/N". `inputs` is `bed=<content hash(es)>`.

use super::h5::{Column, FileKind, H5File, H5Writer};
use super::table::Table;
use super::IoError;
use crate::inject::{Ejectum, InjectionRecord, InjectionResult, StopReason};
use crate::stats::{CellSummary, Estimate};
use std::path::Path;

/// Version of the ejecta layout.
/// 2: lift-off velocity and time, time since first contact, ejection heights.
pub const EJECTA_FORMAT_VERSION: u64 = 2;

const EJECTA_HINT: &str = "regenerate it with `splash inject`";

/// Everything an ejecta file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct EjectaFile {
    /// The full TOML configuration of the sweep.
    pub config_toml: String,
    /// Content hash of the bed the injections were made in; with several beds, their hashes in
    /// order, comma-separated (injection k used bed k mod their number).
    pub bed_hash: String,
    /// "study" or "single-impact".
    pub mode: String,
    /// Injections of the whole sweep (a shard holds fewer).
    pub total: u64,
    /// (I, N) for shard I of N; None for a complete sweep.
    pub shard: Option<(u64, u64)>,
    /// The ejection heights (mean diameters above z_b), the primary first.
    pub heights: Vec<f64>,
    /// Sorted by index.
    pub records: Vec<InjectionRecord>,
    /// The per-cell summary of the records (`crate::inject::cell_summary`), stored as `/cells`.
    pub cells: Vec<CellSummary>,
}

/// Write `e` to `path` atomically; returns the content hash.
pub fn write_ejecta(path: &Path, e: &EjectaFile) -> Result<String, IoError> {
    let mut w = H5Writer::new(
        FileKind::Ejecta,
        EJECTA_FORMAT_VERSION,
        &e.config_toml,
        &[("bed".to_string(), e.bed_hash.clone())],
    );
    w.root_attr("mode", e.mode.as_str())
        .root_attr("total_injections", e.total)
        .root_attr("bed_content_sha256", e.bed_hash.as_str());
    if let Some((i, n)) = e.shard {
        w.root_attr("shard", format!("{i}/{n}").as_str());
    }
    if e.records.windows(2).any(|p| p[0].index >= p[1].index) {
        w.refuse("injection records are not sorted by index without repeats");
    }
    let n_beds = e.bed_hash.split(',').count() as u64;
    w.table("/injections", &injections_table(&e.records, n_beds));
    w.table("/cells", &cells_table(&e.cells));
    w.dataset_attr("/injections/stop_reason", "codes", "0 settled, 1 time cap");
    // Every record with its injection's row: the primary height's first, then the others'.
    let rows: Vec<(u64, &Ejectum)> = e
        .records
        .iter()
        .enumerate()
        .flat_map(|(row, x)| {
            x.result
                .ejecta
                .iter()
                .chain(&x.result.other_heights)
                .map(move |e| (row as u64, e))
        })
        .collect();
    if rows
        .iter()
        .any(|(_, x)| x.height_index as usize >= e.heights.len())
    {
        w.refuse("a record names a height the sweep does not list");
    }
    w.table("/ejecta", &ejecta_table(&rows, rotates(&e.config_toml)));
    w.dataset("/heights", "mean diameters above z_b", e.heights.clone());
    w.write(path)
}

/// `/injections`: one row per injection record (`n_beds`: the sweep's number of beds).
fn injections_table(r: &[InjectionRecord], n_beds: u64) -> Table {
    let f = |g: &dyn Fn(&InjectionRecord) -> f64| -> Vec<f64> { r.iter().map(g).collect() };
    let u = |g: &dyn Fn(&InjectionRecord) -> u64| -> Vec<u64> { r.iter().map(g).collect() };
    let rebound: Vec<bool> = r.iter().map(|x| x.result.rebound().is_some()).collect();
    let mut inj = Table::new();
    inj.push("index", "1", u(&|x| x.index))
        .push("speed", "m/s", f(&|x| x.result.speed))
        .push("angle", "deg", f(&|x| x.result.angle))
        .push("cell", "1", u(&|x| x.cell))
        .push("k", "1", u(&|x| x.k))
        .push("x0", "m", f(&|x| x.result.x0))
        .push("seed", "1", u(&|x| x.seed))
        .push("bed", "1", u(&|x| x.k % n_beds))
        .push("n_bed_ejecta", "1", u(&|x| x.result.n_bed_ejecta()))
        .push("rebound", "1", Column::from_bools(&rebound))
        .push(
            "rebound_speed",
            "m/s",
            f(&|x| x.result.rebound().map_or(f64::NAN, |e| e.speed)),
        )
        .push(
            "rebound_angle",
            "deg",
            f(&|x| x.result.rebound().map_or(f64::NAN, |e| e.angle)),
        )
        .push("duration", "s", f(&|x| x.result.duration))
        .push("steps", "1", u(&|x| x.result.steps))
        .push(
            "stop_reason",
            "1",
            Column::U8(r.iter().map(|x| x.result.stop.code()).collect()),
        )
        .push("ejecta_energy", "J", f(&|x| x.result.ejecta_energy()))
        .push("first_contact", "s", f(&|x| x.result.first_contact));
    inj
}

/// `/cells`: the splash function per cell, each figure with its standard error.
fn cells_table(cells: &[CellSummary]) -> Table {
    let cf = |g: &dyn Fn(&CellSummary) -> f64| -> Vec<f64> { cells.iter().map(g).collect() };
    let mut ct = Table::new();
    ct.push("speed", "m/s", cf(&|c| c.speed))
        .push("angle", "deg", cf(&|c| c.angle))
        .push(
            "injections",
            "1",
            cells.iter().map(|c| c.injections).collect::<Vec<u64>>(),
        )
        .push("bed_ejecta", "1", cf(&|c| c.bed_ejecta.mean))
        .push("bed_ejecta_se", "1", cf(&|c| c.bed_ejecta.se))
        .push(
            "rebound_probability",
            "1",
            cf(&|c| c.rebound_probability.mean),
        )
        .push(
            "rebound_probability_se",
            "1",
            cf(&|c| c.rebound_probability.se),
        )
        .push("restitution", "1", cf(&|c| c.restitution.mean))
        .push("restitution_se", "1", cf(&|c| c.restitution.se))
        .push("ejecta_speed", "m/s", cf(&|c| c.ejecta_speed.mean))
        .push("ejecta_speed_se", "m/s", cf(&|c| c.ejecta_speed.se))
        .push("ejected_mass", "kg", cf(&|c| c.ejected_mass.mean))
        .push("ejected_mass_se", "kg", cf(&|c| c.ejected_mass.se));
    ct
}

/// Whether the sweep of the stored configuration `config_toml` has the rotation option.
fn rotates(config_toml: &str) -> bool {
    toml::from_str::<toml::Table>(config_toml)
        .ok()
        .and_then(|t| t.get("contact")?.get("rotation")?.as_bool())
        .unwrap_or(false)
}

/// `/ejecta`: one row per record, given with its injection's row in `/injections`; the spins
/// with `spin`.
fn ejecta_table(rows: &[(u64, &Ejectum)], spin: bool) -> Table {
    let ef = |g: &dyn Fn(&Ejectum) -> f64| -> Vec<f64> { rows.iter().map(|(_, e)| g(e)).collect() };
    let eb = |g: &dyn Fn(&Ejectum) -> bool| -> Column {
        Column::from_bools(&rows.iter().map(|(_, e)| g(e)).collect::<Vec<_>>())
    };
    let mut ej = Table::new();
    ej.push(
        "injection",
        "1",
        rows.iter().map(|(r, _)| *r).collect::<Vec<u64>>(),
    )
    .push(
        "grain",
        "1",
        Column::U32(rows.iter().map(|(_, e)| e.grain).collect()),
    )
    .push("d", "m", ef(&|e| e.d))
    .push("m", "kg", ef(&|e| e.m))
    .push("is_rebound", "1", eb(&|e| e.is_rebound))
    .push("vx", "m/s", ef(&|e| e.vx))
    .push("vz", "m/s", ef(&|e| e.vz))
    .push("speed", "m/s", ef(&|e| e.speed))
    .push("angle", "deg", ef(&|e| e.angle))
    .push("t", "s", ef(&|e| e.t))
    .push("x", "m", ef(&|e| e.x))
    .push("after_rebound", "1", eb(&|e| e.after_rebound))
    .push(
        "height_index",
        "1",
        Column::U32(rows.iter().map(|(_, e)| e.height_index).collect()),
    )
    .push("lift_t", "s", ef(&|e| e.lift_t))
    .push("lift_vx", "m/s", ef(&|e| e.lift_vx))
    .push("lift_vz", "m/s", ef(&|e| e.lift_vz))
    .push("t_contact", "s", ef(&|e| e.t_contact));
    if spin {
        ej.push("w", "rad/s", ef(&|e| e.w))
            .push("lift_w", "rad/s", ef(&|e| e.lift_w));
    }
    ej
}

/// The error of a dataset `/g/name` that is missing or not of type `ty`.
fn missing(f: &H5File, g: &str, name: &str, ty: &str) -> IoError {
    f.invalid(format!("/{g}/{name} missing or not of type {ty}"))
}

/// Column `name` of table `t` (the group `g` of file `f`) by the typed getter `get`, or return
/// the error naming it.
macro_rules! column {
    ($f:expr, $t:expr, $g:expr, $name:expr, $get:ident, $ty:expr) => {
        $t.$get($name).ok_or_else(|| missing(&$f, $g, $name, $ty))?
    };
}

/// Read and check an ejecta file: kind, format version, content hash, table shapes, row order,
/// codes and indices. Any problem is one message naming the file.
pub fn read_ejecta(path: &Path) -> Result<EjectaFile, IoError> {
    read_inner(path).map_err(|e| e.with_hint(EJECTA_HINT))
}

fn read_inner(path: &Path) -> Result<EjectaFile, IoError> {
    let (f, prov) = H5File::open_checked(path, FileKind::Ejecta, EJECTA_FORMAT_VERSION, None)?;
    let shard = read_shard(&f)?;
    let inj = f.read_table("/injections")?;
    let ej = f.read_table("/ejecta")?;
    let heights = f.read::<f64>("/heights")?;
    let mut records = read_records(&f, &inj)?;
    attach_ejecta(&f, &ej, heights.len(), &mut records)?;
    let n_bed = column!(f, inj, "injections", "n_bed_ejecta", u64, "u64");
    for (i, r) in records.iter().enumerate() {
        if r.result.n_bed_ejecta() != n_bed[i] {
            return Err(f.invalid(format!(
                "/injections/n_bed_ejecta[{i}] = {} but /ejecta holds {} bed ejecta for it",
                n_bed[i],
                r.result.n_bed_ejecta()
            )));
        }
    }
    let ct = f.read_table("/cells")?;
    let cells = read_cells(&f, &ct)?;
    let bed_hash = prov
        .inputs
        .iter()
        .find(|(n, _)| n == "bed")
        .map(|(_, h)| h.clone())
        .ok_or_else(|| f.invalid("root attribute inputs names no bed"))?;
    Ok(EjectaFile {
        config_toml: prov.config,
        bed_hash,
        mode: f.attr_str("/", "mode")?,
        total: f.attr_u64("/", "total_injections")?,
        shard,
        heights,
        records,
        cells,
    })
}

/// The root attribute `shard` = "I/N", if present.
fn read_shard(f: &H5File) -> Result<Option<(u64, u64)>, IoError> {
    Ok(match f.attr_opt("/", "shard")? {
        None => None,
        Some(_) => {
            let s = f.attr_str("/", "shard")?;
            let parsed = s
                .split_once('/')
                .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)));
            Some(parsed.ok_or_else(|| f.invalid(format!("root attribute shard = {s:?}")))?)
        }
    })
}

/// The records of `/injections`, without their ejecta; the indices must increase.
fn read_records(f: &H5File, inj: &Table) -> Result<Vec<InjectionRecord>, IoError> {
    let index = column!(f, inj, "injections", "index", u64, "u64");
    let speed = column!(f, inj, "injections", "speed", f64, "f64");
    let angle = column!(f, inj, "injections", "angle", f64, "f64");
    let cell = column!(f, inj, "injections", "cell", u64, "u64");
    let k = column!(f, inj, "injections", "k", u64, "u64");
    let x0 = column!(f, inj, "injections", "x0", f64, "f64");
    let seed = column!(f, inj, "injections", "seed", u64, "u64");
    let duration = column!(f, inj, "injections", "duration", f64, "f64");
    let steps = column!(f, inj, "injections", "steps", u64, "u64");
    let stop = column!(f, inj, "injections", "stop_reason", u8, "u8");
    let first_contact = column!(f, inj, "injections", "first_contact", f64, "f64");
    let mut records = Vec::with_capacity(inj.rows());
    for i in 0..inj.rows() {
        if i > 0 && index[i - 1] >= index[i] {
            return Err(f.invalid(format!(
                "/injections/index not increasing at row {i} ({} then {})",
                index[i - 1],
                index[i]
            )));
        }
        let stop = StopReason::from_code(stop[i])
            .ok_or_else(|| f.invalid(format!("/injections/stop_reason[{i}] = {}", stop[i])))?;
        records.push(InjectionRecord {
            index: index[i],
            cell: cell[i],
            k: k[i],
            seed: seed[i],
            result: InjectionResult {
                speed: speed[i],
                angle: angle[i],
                x0: x0[i],
                ejecta: Vec::new(),
                other_heights: Vec::new(),
                first_contact: first_contact[i],
                duration: duration[i],
                steps: steps[i],
                stop,
            },
        });
    }
    Ok(records)
}

/// The rows of `/ejecta` into their injections' records, each at its height (of `n_heights`);
/// the rows must come in the order of their injections.
fn attach_ejecta(
    f: &H5File,
    ej: &Table,
    n_heights: usize,
    records: &mut [InjectionRecord],
) -> Result<(), IoError> {
    let row = column!(f, ej, "ejecta", "injection", u64, "u64");
    let grain = column!(f, ej, "ejecta", "grain", u32, "u32");
    let d = column!(f, ej, "ejecta", "d", f64, "f64");
    let m = column!(f, ej, "ejecta", "m", f64, "f64");
    let vx = column!(f, ej, "ejecta", "vx", f64, "f64");
    let vz = column!(f, ej, "ejecta", "vz", f64, "f64");
    let sp = column!(f, ej, "ejecta", "speed", f64, "f64");
    let an = column!(f, ej, "ejecta", "angle", f64, "f64");
    let t = column!(f, ej, "ejecta", "t", f64, "f64");
    let x = column!(f, ej, "ejecta", "x", f64, "f64");
    let is_reb = ej
        .bools("is_rebound")
        .ok_or_else(|| missing(f, "ejecta", "is_rebound", "u8 0/1"))?;
    let after = ej
        .bools("after_rebound")
        .ok_or_else(|| missing(f, "ejecta", "after_rebound", "u8 0/1"))?;
    let hidx = column!(f, ej, "ejecta", "height_index", u32, "u32");
    let lift_t = column!(f, ej, "ejecta", "lift_t", f64, "f64");
    let lift_vx = column!(f, ej, "ejecta", "lift_vx", f64, "f64");
    let lift_vz = column!(f, ej, "ejecta", "lift_vz", f64, "f64");
    let t_contact = column!(f, ej, "ejecta", "t_contact", f64, "f64");
    let zeros = vec![0.0; ej.rows()];
    let w = ej.f64("w").unwrap_or(&zeros);
    let lift_w = ej.f64("lift_w").unwrap_or(&zeros);
    for j in 0..ej.rows() {
        let r = row[j] as usize;
        if r >= records.len() || (j > 0 && row[j - 1] > row[j]) {
            return Err(f.invalid(format!(
                "/ejecta/injection[{j}] = {r}: out of range or out of order"
            )));
        }
        if hidx[j] as usize >= n_heights {
            return Err(f.invalid(format!(
                "/ejecta/height_index[{j}] = {}: /heights lists {} heights",
                hidx[j], n_heights
            )));
        }
        let res = &mut records[r].result;
        let list = if hidx[j] == 0 {
            &mut res.ejecta
        } else {
            &mut res.other_heights
        };
        list.push(Ejectum {
            grain: grain[j],
            d: d[j],
            m: m[j],
            is_rebound: is_reb[j],
            vx: vx[j],
            vz: vz[j],
            speed: sp[j],
            angle: an[j],
            t: t[j],
            x: x[j],
            after_rebound: after[j],
            height_index: hidx[j],
            lift_t: lift_t[j],
            lift_vx: lift_vx[j],
            lift_vz: lift_vz[j],
            t_contact: t_contact[j],
            w: w[j],
            lift_w: lift_w[j],
        });
    }
    Ok(())
}

/// The `/cells` table back as the summaries it was written from.
fn read_cells(f: &H5File, ct: &Table) -> Result<Vec<CellSummary>, IoError> {
    let col = |name: &str| {
        ct.f64(name)
            .ok_or_else(|| f.invalid(format!("/cells/{name} missing or not of type f64")))
    };
    let est = |name: &str, i: usize| -> Result<Estimate, IoError> {
        Ok(Estimate {
            mean: col(name)?[i],
            se: col(&format!("{name}_se"))?[i],
        })
    };
    let n = ct
        .u64("injections")
        .ok_or_else(|| f.invalid("/cells/injections missing or not of type u64"))?;
    (0..ct.rows())
        .map(|i| {
            Ok(CellSummary {
                speed: col("speed")?[i],
                angle: col("angle")?[i],
                injections: n[i],
                bed_ejecta: est("bed_ejecta", i)?,
                rebound_probability: est("rebound_probability", i)?,
                restitution: est("restitution", i)?,
                ejecta_speed: est("ejecta_speed", i)?,
                ejected_mass: est("ejected_mass", i)?,
            })
        })
        .collect()
}

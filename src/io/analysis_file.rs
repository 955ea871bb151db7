//! The analysis files: the weighted distributions (`kind = "weighted"`, written by
//! `splash weight`) and the fits (`kind = "fits"`, written by `splash fit`).
//!
//! Weighted layout (every dataset 1-D with `units`):
//! - `/cells/*`, one row per (speed, impact angle) cell: `speed_index`, `speed` (m/s), `angle`
//!   (deg), `weight` (normalised over the angles of the speed), `n_injections`;
//! - `/injections/*`, one row per impact: `speed_index`, `cell` (index of the angle within the
//!   speed), `ejecta_row` (row in the ejecta file's `/injections`), `n_ejecta`;
//! - `/samples/*`, one row per ejectum: `impact` (row in `/injections`), `angle` (deg), `speed`
//!   (m/s), `is_rebound`, `weight` and `v_star` (both for the population "all", as
//!   `splash weight` computed them). These carry the injection of every ejectum, so
//!   `splash fit` bootstraps whole injections from this file alone, recomputing weights from
//!   the cells drawn;
//! - `/speed_K/{all,rebound,bed}/`: `angle_edges` (deg), `angle_counts` (weighted),
//!   `angle_sum_w2`, `angle_density` (1/deg), `vstar_edges`, `vstar_counts`, `vstar_sum_w2`,
//!   `vstar_density`, `mean_speed` (m/s, the weighted ⟨vₑ⟩ that v* divides by); group
//!   attributes `speed`, `angle_normalisation`, `vstar_normalisation`, `n_ejecta`,
//!   `effective_entries`. Root attributes `weight_kind`, `per_injection`;
//! - only with `[weighting] time_windows`: `/time_windows/*`, one row per (speed, ejection-time
//!   window): `speed_index`, `window`, `t_lo`, `t_hi` (s since the incident grain's first
//!   contact; the last window's `t_hi` is +inf), `mean_speed` and `mean_vz` (m/s, the weighted
//!   means v* and v_z* divide by), `n_ejecta`; and `/time_window_samples/*`, one row per bed
//!   ejectum of a window: `row` (in `/time_windows`), `v_star`, `vz_star`, `weight`.
//!
//! Fits layout: `/speed_K/POP/FIT/` per speed, population and fit (e.g. `angle_exp_ls`,
//! `vstar_lognormal_ml`) with attributes `family`, `method`, `variable`, `range_lo`,
//! `range_hi`, `normalisation`, `weighting`, `n_used`, `n_effective`, the goodness-of-fit
//! values present (`chi2`, `dof`, `chi2_per_dof`, `log_likelihood`, `aic`, `ks_distance`),
//! `aic_rank` for the ranked speed families, `bootstrap_resamples`; one length-1 dataset per
//! parameter (value, with `units`) with attributes `std_error`, `bootstrap_std_error`,
//! `ci_low`, `ci_high` (95% percentile interval, NaN where not bootstrapped), `derived`.
//! `/speed_K/POP/figures/` holds the weighted figures that are not fits, in the same form
//! (`per_impact` ejecta, `mean_speed` in m/s, `backward_fraction` with θₑ > 90°; `std_error`
//! NaN, the bootstrap's interval set). `/table1/*` repeats the study's Table 1 (also written
//! as CSV and Markdown).

use super::h5::{Attr, FileKind, H5File, H5Writer};
use super::table::Table;
use super::IoError;
use crate::weighting::{Eject, Impact};
use std::collections::BTreeMap;
use std::path::Path;

/// Version of the weighted layout.
pub const WEIGHTED_FORMAT_VERSION: u64 = 1;
/// Version of the fits layout.
pub const FITS_FORMAT_VERSION: u64 = 1;

/// A stored histogram: edges, weighted counts, Σw², and the density.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct StoredHist {
    pub edges: Vec<f64>,
    pub counts: Vec<f64>,
    pub sum_w2: Vec<f64>,
    pub density: Vec<f64>,
}

/// The distributions of one population at one speed.
#[derive(Clone, Debug, PartialEq)]
pub struct PopulationHists {
    /// "all", "rebound" or "bed".
    pub population: String,
    pub angle: StoredHist,
    pub vstar: StoredHist,
    /// Weighted mean ejection speed (m/s).
    pub mean_speed: f64,
    /// Number of ejecta.
    pub n_ejecta: u64,
    /// Kish effective entries of the angle histogram.
    pub effective_entries: f64,
}

/// Everything about one impact speed.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedSpeed {
    pub speed: f64,
    /// Impact angles of the cells (deg).
    pub angles: Vec<f64>,
    /// Normalised cell weights.
    pub cell_weights: Vec<f64>,
    /// The impacts with their ejecta.
    pub impacts: Vec<Impact>,
    /// Row of each impact in the ejecta file.
    pub ejecta_rows: Vec<u64>,
    /// The weight of every ejectum in the population "all", impacts in order and each impact's
    /// ejecta in order (`crate::weighting::weigh`).
    pub sample_weights: Vec<f64>,
    /// v* = vₑ / ⟨vₑ⟩ of every ejectum in the population "all", in the same order.
    pub sample_v_star: Vec<f64>,
    pub populations: Vec<PopulationHists>,
}

/// The bed ejecta of one impact speed that crossed z0 within one ejection-time window.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeWindowSample {
    pub speed_index: usize,
    /// Index of the window, 0 the earliest.
    pub window: usize,
    /// The window, in s since the incident grain's first contact: [t_lo, t_hi).
    pub t_lo: f64,
    pub t_hi: f64,
    /// Weighted mean speed and vertical speed of the window's ejecta (m/s).
    pub mean_speed: f64,
    pub mean_vz: f64,
    /// v* = vₑ / mean_speed, v_z* = v_z / mean_vz and the weight of every ejectum.
    pub v_star: Vec<f64>,
    pub vz_star: Vec<f64>,
    pub weights: Vec<f64>,
}

/// A weighted file.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedFile {
    pub config_toml: String,
    /// (name, content hash) of the ejecta file.
    pub inputs: Vec<(String, String)>,
    pub weight_kind: String,
    pub per_injection: bool,
    pub speeds: Vec<WeightedSpeed>,
    /// Per speed and ejection-time window (empty without `[weighting] time_windows`).
    pub time_windows: Vec<TimeWindowSample>,
}

fn hist_datasets(w: &mut H5Writer, g: &str, name: &str, units: &str, dunits: &str, h: &StoredHist) {
    w.dataset(&format!("{g}/{name}_edges"), units, h.edges.clone())
        .dataset(&format!("{g}/{name}_counts"), "1", h.counts.clone())
        .dataset(&format!("{g}/{name}_sum_w2"), "1", h.sum_w2.clone())
        .dataset(&format!("{g}/{name}_density"), dunits, h.density.clone());
}

/// Write a weighted file atomically; returns its content hash.
pub fn write_weighted(path: &Path, f: &WeightedFile) -> Result<String, IoError> {
    let mut w = H5Writer::new(
        FileKind::Weighted,
        WEIGHTED_FORMAT_VERSION,
        &f.config_toml,
        &f.inputs,
    );
    w.root_attr("weight_kind", f.weight_kind.as_str())
        .root_attr("per_injection", f.per_injection);
    let cells = cells_table(&f.speeds);
    let (injections, samples) = impact_tables(path, &f.speeds)?;
    for (k, s) in f.speeds.iter().enumerate() {
        population_groups(&mut w, k, s);
    }
    w.table("/cells", &cells);
    w.table("/injections", &injections);
    w.table("/samples", &samples);
    if !f.time_windows.is_empty() {
        let (windows, window_samples) = time_window_tables(path, &f.time_windows)?;
        w.table("/time_windows", &windows);
        w.table("/time_window_samples", &window_samples);
    }
    w.write(path)
}

/// `/cells`: one row per (speed, impact angle) cell.
fn cells_table(speeds: &[WeightedSpeed]) -> Table {
    let (mut speed_index, mut speed, mut angle, mut weight, mut n_injections) =
        (vec![], vec![], vec![], vec![], vec![]);
    for (k, s) in speeds.iter().enumerate() {
        for (j, (&a, &cw)) in s.angles.iter().zip(&s.cell_weights).enumerate() {
            speed_index.push(k as u64);
            speed.push(s.speed);
            angle.push(a);
            weight.push(cw);
            n_injections.push(s.impacts.iter().filter(|i| i.cell == j).count() as u64);
        }
    }
    let mut t = Table::new();
    t.push("speed_index", "1", speed_index)
        .push("speed", "m/s", speed)
        .push("angle", "deg", angle)
        .push("weight", "1", weight)
        .push("n_injections", "1", n_injections);
    t
}

/// `/injections` (one row per impact) and `/samples` (one row per ejectum, naming its impact's
/// row); an error if a speed's sample weights or v* values do not match its ejecta.
fn impact_tables(path: &Path, speeds: &[WeightedSpeed]) -> Result<(Table, Table), IoError> {
    let (mut speed_index, mut cell, mut ejecta_row, mut n_ejecta) =
        (vec![], vec![], vec![], vec![]);
    let (mut impact, mut angle, mut speed, mut is_rebound, mut weight, mut v_star) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    for (k, s) in speeds.iter().enumerate() {
        let n_samples: usize = s.impacts.iter().map(|i| i.ejecta.len()).sum();
        if s.sample_weights.len() != n_samples || s.sample_v_star.len() != n_samples {
            return Err(IoError::Write {
                path: path.display().to_string(),
                detail: format!(
                    "speed {}: {} ejecta but {} weights and {} v* values given",
                    s.speed,
                    n_samples,
                    s.sample_weights.len(),
                    s.sample_v_star.len()
                ),
            });
        }
        let mut q = 0;
        for (i, imp) in s.impacts.iter().enumerate() {
            let row = speed_index.len() as u64;
            speed_index.push(k as u64);
            cell.push(imp.cell as u64);
            ejecta_row.push(s.ejecta_rows.get(i).copied().unwrap_or(u64::MAX));
            n_ejecta.push(imp.ejecta.len() as u64);
            for e in &imp.ejecta {
                impact.push(row);
                angle.push(e.angle);
                speed.push(e.speed);
                is_rebound.push(e.is_rebound);
                weight.push(s.sample_weights[q]);
                v_star.push(s.sample_v_star[q]);
                q += 1;
            }
        }
    }
    let mut injections = Table::new();
    injections
        .push("speed_index", "1", speed_index)
        .push("cell", "1", cell)
        .push("ejecta_row", "1", ejecta_row)
        .push("n_ejecta", "1", n_ejecta);
    let mut samples = Table::new();
    samples
        .push("impact", "1", impact)
        .push("angle", "deg", angle)
        .push("speed", "m/s", speed)
        .push("is_rebound", "1", super::Column::from_bools(&is_rebound))
        .push("weight", "1", weight)
        .push("v_star", "1", v_star);
    Ok((injections, samples))
}

/// `/speed_K/{all,rebound,bed}/`: the histograms and attributes of each population at speed
/// `k`, and the group's `speed` attribute.
fn population_groups(w: &mut H5Writer, k: usize, s: &WeightedSpeed) {
    let g = format!("/speed_{k}");
    w.group_attr(&g, "speed", s.speed);
    for p in &s.populations {
        let pg = format!("{g}/{}", p.population);
        hist_datasets(w, &pg, "angle", "deg", "1/deg", &p.angle);
        hist_datasets(w, &pg, "vstar", "1", "1", &p.vstar);
        w.dataset(&format!("{pg}/mean_speed"), "m/s", vec![p.mean_speed])
            .group_attr(&pg, "speed", s.speed)
            .group_attr(
                &pg,
                "angle_normalisation",
                crate::weighting::ANGLE_NORMALISATION,
            )
            .group_attr(
                &pg,
                "vstar_normalisation",
                crate::weighting::VSTAR_NORMALISATION,
            )
            .group_attr(&pg, "n_ejecta", p.n_ejecta)
            .group_attr(&pg, "effective_entries", p.effective_entries);
    }
}

/// `/time_windows` (one row per speed and window) and `/time_window_samples` (one row per bed
/// ejectum of a window); an error if a window's samples are of unequal lengths.
fn time_window_tables(path: &Path, tw: &[TimeWindowSample]) -> Result<(Table, Table), IoError> {
    let mut windows = Table::new();
    windows
        .push(
            "speed_index",
            "1",
            tw.iter().map(|x| x.speed_index as u64).collect::<Vec<_>>(),
        )
        .push(
            "window",
            "1",
            tw.iter().map(|x| x.window as u64).collect::<Vec<_>>(),
        )
        .push("t_lo", "s", tw.iter().map(|x| x.t_lo).collect::<Vec<_>>())
        .push("t_hi", "s", tw.iter().map(|x| x.t_hi).collect::<Vec<_>>())
        .push(
            "mean_speed",
            "m/s",
            tw.iter().map(|x| x.mean_speed).collect::<Vec<_>>(),
        )
        .push(
            "mean_vz",
            "m/s",
            tw.iter().map(|x| x.mean_vz).collect::<Vec<_>>(),
        )
        .push(
            "n_ejecta",
            "1",
            tw.iter().map(|x| x.v_star.len() as u64).collect::<Vec<_>>(),
        );
    let (mut row, mut vs, mut vzs, mut ws) = (vec![], vec![], vec![], vec![]);
    for (r, x) in tw.iter().enumerate() {
        if x.vz_star.len() != x.v_star.len() || x.weights.len() != x.v_star.len() {
            return Err(IoError::Write {
                path: path.display().to_string(),
                detail: format!("time window {r}: samples of unequal lengths"),
            });
        }
        row.extend(std::iter::repeat_n(r as u64, x.v_star.len()));
        vs.extend_from_slice(&x.v_star);
        vzs.extend_from_slice(&x.vz_star);
        ws.extend_from_slice(&x.weights);
    }
    let mut samples = Table::new();
    samples
        .push("row", "1", row)
        .push("v_star", "1", vs)
        .push("vz_star", "1", vzs)
        .push("weight", "1", ws);
    Ok((windows, samples))
}

fn read_hist(f: &H5File, g: &str, name: &str) -> Result<StoredHist, IoError> {
    Ok(StoredHist {
        edges: f.read::<f64>(&format!("{g}/{name}_edges"))?,
        counts: f.read::<f64>(&format!("{g}/{name}_counts"))?,
        sum_w2: f.read::<f64>(&format!("{g}/{name}_sum_w2"))?,
        density: f.read::<f64>(&format!("{g}/{name}_density"))?,
    })
}

/// Read and check a weighted file.
pub fn read_weighted(path: &Path) -> Result<WeightedFile, IoError> {
    let hint = Some("regenerate it with `splash weight`");
    let (f, prov) = H5File::open_checked(path, FileKind::Weighted, WEIGHTED_FORMAT_VERSION, hint)?;
    let mut speeds = read_impacts(&f)?;
    for (k, s) in speeds.iter_mut().enumerate() {
        s.populations = read_populations(&f, k)?;
    }
    let time_windows = if f.has_group("/time_windows") {
        read_time_windows(&f)?
    } else {
        Vec::new()
    };
    Ok(WeightedFile {
        config_toml: prov.config,
        inputs: prov.inputs,
        weight_kind: f.attr_str("/", "weight_kind")?,
        per_injection: f.attr_bool("/", "per_injection")?,
        speeds,
        time_windows,
    })
}

/// The error of a weighted file's dataset `g/n` that is missing or of the wrong type.
fn missing(f: &H5File, g: &str, n: &str) -> IoError {
    f.invalid(format!("{g}/{n} missing or of the wrong type"))
}

/// The f64 column `n` of table `t` (the group `g` of file `f`), or the error naming it.
fn f64_column<'t>(f: &H5File, t: &'t Table, g: &str, n: &str) -> Result<&'t [f64], IoError> {
    t.f64(n).ok_or_else(|| missing(f, g, n))
}

/// The speeds of a weighted file from `/cells`, `/injections` and `/samples`: angles, cell
/// weights, impacts with their ejecta, ejecta rows, sample weights and v* (no populations).
fn read_impacts(f: &H5File) -> Result<Vec<WeightedSpeed>, IoError> {
    let need = |g: &str, n: &str| missing(f, g, n);
    let cells = f.read_table("/cells")?;
    let inj = f.read_table("/injections")?;
    let smp = f.read_table("/samples")?;
    let c_si = cells
        .u64("speed_index")
        .ok_or_else(|| need("/cells", "speed_index"))?;
    let c_sp = cells.f64("speed").ok_or_else(|| need("/cells", "speed"))?;
    let c_an = cells.f64("angle").ok_or_else(|| need("/cells", "angle"))?;
    let c_w = cells
        .f64("weight")
        .ok_or_else(|| need("/cells", "weight"))?;
    let i_si = inj
        .u64("speed_index")
        .ok_or_else(|| need("/injections", "speed_index"))?;
    let i_cell = inj.u64("cell").ok_or_else(|| need("/injections", "cell"))?;
    let i_row = inj
        .u64("ejecta_row")
        .ok_or_else(|| need("/injections", "ejecta_row"))?;
    let s_imp = smp
        .u64("impact")
        .ok_or_else(|| need("/samples", "impact"))?;
    let s_an = smp.f64("angle").ok_or_else(|| need("/samples", "angle"))?;
    let s_sp = smp.f64("speed").ok_or_else(|| need("/samples", "speed"))?;
    let s_reb = smp
        .bools("is_rebound")
        .ok_or_else(|| need("/samples", "is_rebound"))?;
    let s_w = smp
        .f64("weight")
        .ok_or_else(|| need("/samples", "weight"))?;
    let s_vs = smp
        .f64("v_star")
        .ok_or_else(|| need("/samples", "v_star"))?;
    let n_speeds = c_si.iter().map(|&k| k as usize + 1).max().unwrap_or(0);
    let mut speeds: Vec<WeightedSpeed> = (0..n_speeds)
        .map(|k| WeightedSpeed {
            speed: f
                .attr_f64(&format!("/speed_{k}"), "speed")
                .unwrap_or(f64::NAN),
            angles: vec![],
            cell_weights: vec![],
            impacts: vec![],
            ejecta_rows: vec![],
            sample_weights: vec![],
            sample_v_star: vec![],
            populations: vec![],
        })
        .collect();
    for r in 0..cells.rows() {
        let s = &mut speeds[c_si[r] as usize];
        s.speed = c_sp[r];
        s.angles.push(c_an[r]);
        s.cell_weights.push(c_w[r]);
    }
    let mut where_: Vec<(usize, usize)> = Vec::with_capacity(inj.rows());
    for r in 0..inj.rows() {
        let k = i_si[r] as usize;
        if k >= n_speeds || i_cell[r] as usize >= speeds[k].angles.len() {
            return Err(f.invalid(format!("/injections row {r}: speed or cell out of range")));
        }
        let s = &mut speeds[k];
        where_.push((k, s.impacts.len()));
        s.impacts.push(Impact {
            cell: i_cell[r] as usize,
            ejecta: vec![],
        });
        s.ejecta_rows.push(i_row[r]);
    }
    for r in 0..smp.rows() {
        let &(k, i) = where_
            .get(s_imp[r] as usize)
            .ok_or_else(|| f.invalid(format!("/samples/impact[{r}] out of range")))?;
        speeds[k].impacts[i].ejecta.push(Eject {
            angle: s_an[r],
            speed: s_sp[r],
            is_rebound: s_reb[r],
        });
    }
    // The samples in impact order (the writer's; a file ordered otherwise is read the same).
    let mut order: Vec<usize> = (0..smp.rows()).collect();
    order.sort_by_key(|&r| s_imp[r]);
    for r in order {
        let (k, _) = where_[s_imp[r] as usize];
        speeds[k].sample_weights.push(s_w[r]);
        speeds[k].sample_v_star.push(s_vs[r]);
    }
    Ok(speeds)
}

/// The populations stored under `/speed_K/` for speed `k`.
fn read_populations(f: &H5File, k: usize) -> Result<Vec<PopulationHists>, IoError> {
    let g = format!("/speed_{k}");
    let mut populations = Vec::new();
    for pop in f.group_names(&g)? {
        let pg = format!("{g}/{pop}");
        populations.push(PopulationHists {
            angle: read_hist(f, &pg, "angle")?,
            vstar: read_hist(f, &pg, "vstar")?,
            mean_speed: f
                .read::<f64>(&format!("{pg}/mean_speed"))?
                .first()
                .copied()
                .unwrap_or(f64::NAN),
            n_ejecta: f.attr_u64(&pg, "n_ejecta")?,
            effective_entries: f.attr_f64(&pg, "effective_entries")?,
            population: pop,
        });
    }
    Ok(populations)
}

/// `/time_windows` and `/time_window_samples` back as the windows' samples.
fn read_time_windows(f: &H5File) -> Result<Vec<TimeWindowSample>, IoError> {
    let tw = f.read_table("/time_windows")?;
    let ts = f.read_table("/time_window_samples")?;
    let si = tw
        .u64("speed_index")
        .ok_or_else(|| missing(f, "/time_windows", "speed_index"))?;
    let wi = tw
        .u64("window")
        .ok_or_else(|| missing(f, "/time_windows", "window"))?;
    let (lo, hi) = (
        f64_column(f, &tw, "/time_windows", "t_lo")?,
        f64_column(f, &tw, "/time_windows", "t_hi")?,
    );
    let (ms, mz) = (
        f64_column(f, &tw, "/time_windows", "mean_speed")?,
        f64_column(f, &tw, "/time_windows", "mean_vz")?,
    );
    let mut time_windows = Vec::with_capacity(tw.rows());
    for r in 0..tw.rows() {
        time_windows.push(TimeWindowSample {
            speed_index: si[r] as usize,
            window: wi[r] as usize,
            t_lo: lo[r],
            t_hi: hi[r],
            mean_speed: ms[r],
            mean_vz: mz[r],
            v_star: vec![],
            vz_star: vec![],
            weights: vec![],
        });
    }
    let g = "/time_window_samples";
    let row = ts.u64("row").ok_or_else(|| missing(f, g, "row"))?;
    let (vs, vz, w) = (
        f64_column(f, &ts, g, "v_star")?,
        f64_column(f, &ts, g, "vz_star")?,
        f64_column(f, &ts, g, "weight")?,
    );
    for r in 0..ts.rows() {
        let x = time_windows
            .get_mut(row[r] as usize)
            .ok_or_else(|| f.invalid(format!("{g}/row[{r}] out of range")))?;
        x.v_star.push(vs[r]);
        x.vz_star.push(vz[r]);
        x.weights.push(w[r]);
    }
    Ok(time_windows)
}

/// One fitted parameter as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredParam {
    pub name: String,
    pub units: String,
    pub value: f64,
    pub std_error: f64,
    pub bootstrap_std_error: f64,
    pub ci_low: f64,
    pub ci_high: f64,
    pub derived: bool,
}

/// One fit as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredFit {
    pub speed_index: usize,
    pub speed: f64,
    /// "all", "rebound", "bed".
    pub population: String,
    /// e.g. "angle_exp_ls".
    pub name: String,
    /// Every group attribute (family, method, variable, range, goodness of fit, ...).
    pub attrs: BTreeMap<String, Attr>,
    pub params: Vec<StoredParam>,
}

/// The fits of the variable `var` ("vstar", "vzstar", ...) of one speed and population, in
/// stored order.
pub fn fits_of<'a>(
    fits: &'a [StoredFit],
    speed_index: usize,
    population: &str,
    var: &str,
) -> Vec<&'a StoredFit> {
    let prefix = format!("{var}_");
    fits.iter()
        .filter(|f| {
            f.speed_index == speed_index
                && f.population == population
                && f.name.starts_with(&prefix)
        })
        .collect()
}

impl StoredFit {
    /// A string attribute ("" if absent).
    pub fn attr_str(&self, name: &str) -> String {
        match self.attrs.get(name) {
            Some(Attr::Str(s)) => s.clone(),
            _ => String::new(),
        }
    }
    /// A numeric attribute (NaN if absent).
    pub fn attr_f64(&self, name: &str) -> f64 {
        match self.attrs.get(name) {
            Some(Attr::F64(v)) => *v,
            Some(Attr::U64(v)) => *v as f64,
            Some(Attr::I64(v)) => *v as f64,
            _ => f64::NAN,
        }
    }
    /// A parameter by name.
    pub fn param(&self, name: &str) -> Option<&StoredParam> {
        self.params.iter().find(|p| p.name == name)
    }
    /// A parameter's value (NaN if absent).
    pub fn value(&self, name: &str) -> f64 {
        self.param(name).map_or(f64::NAN, |p| p.value)
    }
}

/// A fits file.
#[derive(Clone, Debug, PartialEq)]
pub struct FitsFile {
    pub config_toml: String,
    pub inputs: Vec<(String, String)>,
    pub fits: Vec<StoredFit>,
    /// Table 1 (also written as CSV / Markdown).
    pub table1: Table,
}

/// Write a fits file atomically; returns its content hash.
pub fn write_fits(path: &Path, f: &FitsFile) -> Result<String, IoError> {
    let mut w = H5Writer::new(
        FileKind::Fits,
        FITS_FORMAT_VERSION,
        &f.config_toml,
        &f.inputs,
    );
    for fit in &f.fits {
        let g = format!("/speed_{}/{}/{}", fit.speed_index, fit.population, fit.name);
        w.group_attr(&format!("/speed_{}", fit.speed_index), "speed", fit.speed);
        for (k, v) in &fit.attrs {
            w.group_attr(&g, k, v.clone());
        }
        for p in &fit.params {
            let d = format!("{g}/{}", p.name);
            w.dataset(&d, &p.units, vec![p.value])
                .dataset_attr(&d, "std_error", p.std_error)
                .dataset_attr(&d, "bootstrap_std_error", p.bootstrap_std_error)
                .dataset_attr(&d, "ci_low", p.ci_low)
                .dataset_attr(&d, "ci_high", p.ci_high)
                .dataset_attr(&d, "derived", p.derived);
        }
    }
    w.table("/table1", &f.table1);
    w.write(path)
}

/// Read and check a fits file.
pub fn read_fits(path: &Path) -> Result<FitsFile, IoError> {
    let hint = Some("regenerate it with `splash fit`");
    let (f, prov) = H5File::open_checked(path, FileKind::Fits, FITS_FORMAT_VERSION, hint)?;
    let mut fits = Vec::new();
    for sg in f.group_names("/")? {
        let Some(k) = sg
            .strip_prefix("speed_")
            .and_then(|k| k.parse::<usize>().ok())
        else {
            continue;
        };
        let speed = f.attr_f64(&format!("/{sg}"), "speed")?;
        for pop in f.group_names(&format!("/{sg}"))? {
            for name in f.group_names(&format!("/{sg}/{pop}"))? {
                let g = format!("/{sg}/{pop}/{name}");
                let mut params = Vec::new();
                for pn in f.dataset_names(&g)? {
                    let d = format!("{g}/{pn}");
                    let num = |a: &str| f.attr_f64(&d, a).unwrap_or(f64::NAN);
                    params.push(StoredParam {
                        value: f.read::<f64>(&d)?.first().copied().unwrap_or(f64::NAN),
                        units: f.units(&d)?,
                        std_error: num("std_error"),
                        bootstrap_std_error: num("bootstrap_std_error"),
                        ci_low: num("ci_low"),
                        ci_high: num("ci_high"),
                        derived: f.attr_bool(&d, "derived").unwrap_or(false),
                        name: pn,
                    });
                }
                fits.push(StoredFit {
                    speed_index: k,
                    speed,
                    population: pop.clone(),
                    attrs: f.attrs(&g)?,
                    name,
                    params,
                });
            }
        }
    }
    fits.sort_by_key(|x| x.speed_index);
    Ok(FitsFile {
        config_toml: prov.config,
        inputs: prov.inputs,
        fits,
        table1: f.read_table("/table1")?,
    })
}

//! What the weighting reads of a sweep: the ejecta files of one bed and mode pooled
//! ([`EjectaPool`]), the injections of each impact speed with their ejecta at the configured
//! height and velocity (at the z0 crossing or at lift-off), on the configured bed of a
//! several-bed sweep ([`speed_groups`]), and each speed's weighted distributions as the weighted
//! file stores them ([`weigh_speeds`]).

use super::{
    all_samples, cell_weights, distributions, time_window_samples, weigh, window_edges, Eject,
    Impact, Population, NORM,
};
use crate::config::Velocity;
use crate::inject::{Ejectum, InjectionRecord};
use crate::io::analysis_file::{PopulationHists, StoredHist, TimeWindowSample, WeightedSpeed};
use crate::io::EjectaFile;
use crate::params::{WeightFn, WeightParams};
use crate::stats::Histogram;
use anyhow::{anyhow, bail, Result};
use std::collections::BTreeSet;
use std::path::Path;

/// The injections of several ejecta files of one bed and mode (sweeps with different master
/// seeds, say) pooled: added file by file in the order given, each checked against the first
/// (same bed, mode and heights) and against the earlier ones (no injection twice).
#[derive(Default)]
pub struct EjectaPool {
    /// The first file's name (in errors) and the pool so far (config, bed, mode of the first).
    pooled: Option<(String, EjectaFile)>,
    /// The seeds of the injections pooled so far.
    seeds: BTreeSet<u64>,
}

impl EjectaPool {
    /// Add the ejecta file `e`; `name` names it in errors.
    pub fn add(&mut self, name: &str, e: EjectaFile) -> Result<()> {
        for r in &e.records {
            if !self.seeds.insert(r.seed) {
                bail!(
                    "{name}: injection (v = {} m/s, theta = {} deg, k = {}) is in an earlier file \
                     too (same seed); pool sweeps of different master seeds",
                    r.result.speed,
                    r.result.angle,
                    r.k
                );
            }
        }
        let Some((first, p)) = &mut self.pooled else {
            self.pooled = Some((name.to_string(), e));
            return Ok(());
        };
        if e.bed_hash != p.bed_hash || e.mode != p.mode {
            bail!(
                "{name}: made on another bed or in another mode ({}) than {first} ({}); pool only \
                 sweeps of one bed and mode",
                e.mode,
                p.mode
            );
        }
        if e.heights != p.heights {
            bail!(
                "{name}: records the ejection heights {:?}, {first} records {:?}; pool only \
                 sweeps of the same heights",
                e.heights,
                p.heights
            );
        }
        p.total += e.total;
        p.records.extend(e.records);
        Ok(())
    }

    /// The pooled file, or an error if no file was added.
    pub fn finish(self) -> Result<EjectaFile> {
        self.pooled
            .map(|(_, e)| e)
            .ok_or_else(|| anyhow!("no ejecta file given"))
    }
}

/// The injections of one impact speed as the weighting sees them: the impact angles present
/// (sorted), their normalised cell weights, every injection's ejecta at the configured height
/// and velocity (on the configured bed), and the injections' rows in the ejecta file.
pub struct SpeedGroup {
    /// Impact speed (m/s).
    pub speed: f64,
    /// Impact angles present (deg), sorted.
    pub angles: Vec<f64>,
    /// Normalised weights of the angle cells.
    pub cell_weights: Vec<f64>,
    /// The injections.
    pub impacts: Vec<Impact>,
    /// Each injection's row in the ejecta file.
    pub rows: Vec<usize>,
    /// Each ejectum's time of its z0 crossing since the incident grain's first contact (s),
    /// per injection, in the order of `impacts`.
    pub contact_times: Vec<Vec<f64>>,
}

/// An ejectum as the weighting sees it: its angle and speed at the z0 crossing or at lift-off.
fn eject(x: &Ejectum, velocity: Velocity) -> Eject {
    let (angle, speed) = match velocity {
        Velocity::Crossing => (x.angle, x.speed),
        Velocity::LiftOff => (
            libm::atan2(x.lift_vz, x.lift_vx).to_degrees(),
            (x.lift_vx * x.lift_vx + x.lift_vz * x.lift_vz).sqrt(),
        ),
    };
    Eject {
        angle,
        speed,
        is_rebound: x.is_rebound,
    }
}

/// The index of the configured ejection height among the heights the sweep recorded.
fn height_index(wp: &WeightParams, e: &EjectaFile, ejecta: &Path) -> Result<u32> {
    let height = wp.height;
    let hk = e.heights.iter().position(|&h| h == height).ok_or_else(|| {
        anyhow!(
            "{}: the sweep recorded the ejection heights {:?} (mean diameters above z_b); \
             [weighting] height = {height} is not among them",
            ejecta.display(),
            e.heights
        )
    })?;
    Ok(hk as u32)
}

/// The number of beds of the sweep, the configured bed checked to be among them.
fn bed_count(wp: &WeightParams, e: &EjectaFile, ejecta: &Path) -> Result<u64> {
    let n_beds = e.bed_hash.split(',').count() as u64;
    if let Some(b) = wp.bed {
        if b >= n_beds {
            bail!(
                "{}: the sweep ran on {n_beds} bed(s); [weighting] bed = {b} is not among them \
                 (0-based: 0 to {})",
                ejecta.display(),
                n_beds - 1
            );
        }
    }
    Ok(n_beds)
}

/// The injections of `e` grouped by impact speed with the weighting `wp` (height, velocity,
/// bed, cell weights); `ejecta` names the file in errors.
pub fn speed_groups(wp: &WeightParams, e: &EjectaFile, ejecta: &Path) -> Result<Vec<SpeedGroup>> {
    let hk = height_index(wp, e, ejecta)?;
    let n_beds = bed_count(wp, e, ejecta)?;
    let on_bed = |r: &InjectionRecord| wp.bed.is_none_or(|b| r.k % n_beds == b);
    let mut out = Vec::new();
    for &v in &crate::inject::speeds(&e.records) {
        let recs: Vec<(usize, &InjectionRecord)> = e
            .records
            .iter()
            .enumerate()
            .filter(|(_, r)| r.result.speed == v && on_bed(r))
            .collect();
        let mut angles: Vec<f64> = Vec::new();
        for (_, r) in &recs {
            if !angles.contains(&r.result.angle) {
                angles.push(r.result.angle);
            }
        }
        angles.sort_by(f64::total_cmp);
        let cw = cell_weights(&wp.weights, v, &angles)
            .map_err(|m| anyhow!("{}: {m}", ejecta.display()))?;
        let impacts: Vec<Impact> = recs
            .iter()
            .map(|(_, r)| Impact {
                cell: angles
                    .iter()
                    .position(|&a| a == r.result.angle)
                    .unwrap_or(0),
                ejecta: r
                    .result
                    .at_height(hk)
                    .into_iter()
                    .map(|x| eject(x, wp.velocity))
                    .collect(),
            })
            .collect();
        let contact_times = recs
            .iter()
            .map(|(_, r)| r.result.at_height(hk).iter().map(|x| x.t_contact).collect())
            .collect();
        out.push(SpeedGroup {
            speed: v,
            angles,
            cell_weights: cw,
            impacts,
            rows: recs.iter().map(|(i, _)| *i).collect(),
            contact_times,
        });
    }
    Ok(out)
}

fn stored(h: &Histogram) -> StoredHist {
    StoredHist {
        edges: h.edges().to_vec(),
        counts: h.counts().to_vec(),
        sum_w2: h.sum_w2().to_vec(),
        density: h.normalised(NORM),
    }
}

/// The populations' distributions of one speed.
pub fn population_hists(wp: &WeightParams, s: &WeightedSpeed) -> Vec<PopulationHists> {
    let refs: Vec<&Impact> = s.impacts.iter().collect();
    Population::ALL
        .iter()
        .map(|&pop| {
            let smp = weigh(&refs, &s.cell_weights, wp.per_injection, pop);
            let d = distributions(&wp.bins, &smp);
            PopulationHists {
                population: pop.as_str().into(),
                angle: stored(&d.angle),
                vstar: stored(&d.vstar),
                mean_speed: d.mean_speed,
                n_ejecta: smp.len() as u64,
                effective_entries: d.angle.effective_entries(),
            }
        })
        .collect()
}

/// Every speed of `groups` weighted with `wp` as the weighted file stores it (its populations'
/// distributions and its per-ejectum weights and v*), and the samples of its ejection-time
/// windows (none without `[weighting] time_windows`).
pub fn weigh_speeds(
    wp: &WeightParams,
    groups: Vec<SpeedGroup>,
) -> (Vec<WeightedSpeed>, Vec<TimeWindowSample>) {
    let edges = window_edges(&wp.time_windows);
    let mut speeds = Vec::new();
    let mut time_windows = Vec::new();
    for (k, g) in groups.into_iter().enumerate() {
        let mut s = WeightedSpeed {
            speed: g.speed,
            angles: g.angles,
            cell_weights: g.cell_weights,
            impacts: g.impacts,
            ejecta_rows: g.rows.iter().map(|&i| i as u64).collect(),
            sample_weights: vec![],
            sample_v_star: vec![],
            populations: vec![],
        };
        s.populations = population_hists(wp, &s);
        time_windows.extend(time_window_samples(
            k,
            &s.impacts,
            &g.contact_times,
            &s.cell_weights,
            wp.per_injection,
            &edges,
        ));
        (s.sample_weights, s.sample_v_star) =
            all_samples(&s.impacts, &s.cell_weights, wp.per_injection);
        speeds.push(s);
    }
    (speeds, time_windows)
}

/// How the weighted file names its weighting.
pub fn weight_kind(weights: &WeightFn) -> String {
    match weights {
        WeightFn::Exponential { a, b } => format!(
            "exponential f(theta_i) = (1/{a}) exp(-theta_i/{b}), normalised over the angles"
        ),
        WeightFn::Table(_) => "joint table [weighting.table], normalised per speed".into(),
    }
}

//! `splash weight`: superpose the impact-angle cells of every impact speed of an ejecta file
//! with the weights of config section `[weighting]` (docs/model.md §7) and write the weighted
//! distributions — ejection angle and v* = vₑ/⟨vₑ⟩ for all ejecta, the rebound only and bed
//! ejecta only — with the per-ejectum samples and their injections (for the bootstrap of
//! `splash fit`) to a weighted file. The config is the one given or the one stored in the
//! (first) ejecta file. Several ejecta files of the same bed and mode (sweeps with different
//! master seeds, say) are pooled: their injections together, in the order the files are given.
//! `[weighting] height` picks the ejection height whose records are analysed, `[weighting]
//! velocity` the velocity (at the z0 crossing, or at lift-off), `[weighting] bed` one bed of a
//! several-bed sweep. With `[weighting] time_windows`, each window's bed ejecta (by the time of
//! their z0 crossing since the incident grain's first contact) are stored per speed too, with
//! their v* and v_z* and weights, for `splash fit` to fit.

use crate::config::{Config, Velocity};
use crate::io::analysis_file::{
    write_weighted, PopulationHists, StoredHist, TimeWindowSample, WeightedFile, WeightedSpeed,
};
use crate::io::h5::H5File;
use crate::io::read_ejecta;
use crate::io::EjectaFile;
use crate::params::{WeightFn, WeightParams};
use crate::stats::Histogram;
use crate::weighting::{
    all_samples, cell_weights, distributions, in_time_window, weigh, Eject, Impact, Population,
    NORM,
};
use anyhow::{anyhow, bail, Result};
use std::path::{Path, PathBuf};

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

/// Read the ejecta files and pool their injections (same bed, same mode, no injection twice);
/// returns the pooled file (config, bed, mode of the first) and each file's label and hash.
pub fn pool(files: &[PathBuf]) -> Result<(EjectaFile, Vec<(String, String)>)> {
    let mut pooled: Option<EjectaFile> = None;
    let mut inputs = Vec::new();
    let mut seeds = std::collections::BTreeSet::new();
    for path in files {
        let e = read_ejecta(path)?;
        inputs.push((
            super::file_label(path),
            H5File::open(path)?.attr_str("/", "content_sha256")?,
        ));
        for r in &e.records {
            if !seeds.insert(r.seed) {
                bail!(
                    "{}: injection (v = {} m/s, theta = {} deg, k = {}) is in an earlier file too \
                     (same seed); pool sweeps of different master seeds",
                    path.display(),
                    r.result.speed,
                    r.result.angle,
                    r.k
                );
            }
        }
        match &mut pooled {
            None => pooled = Some(e),
            Some(p) => {
                if e.bed_hash != p.bed_hash || e.mode != p.mode {
                    bail!(
                        "{}: made on another bed or in another mode ({}) than {} ({}); pool only \
                         sweeps of one bed and mode",
                        path.display(),
                        e.mode,
                        files[0].display(),
                        p.mode
                    );
                }
                if e.heights != p.heights {
                    bail!(
                        "{}: records the ejection heights {:?}, {} records {:?}; pool only \
                         sweeps of the same heights",
                        path.display(),
                        e.heights,
                        files[0].display(),
                        p.heights
                    );
                }
                p.total += e.total;
                p.records.extend(e.records);
            }
        }
    }
    let pooled = pooled.ok_or_else(|| anyhow!("no ejecta file given"))?;
    Ok((pooled, inputs))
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
}

/// The injections of `e` grouped by impact speed with the weighting `wp` (height, velocity,
/// bed, cell weights); `ejecta` names the file in errors.
pub fn speed_groups(wp: &WeightParams, e: &EjectaFile, ejecta: &Path) -> Result<Vec<SpeedGroup>> {
    let height = wp.height;
    let hk = e.heights.iter().position(|&h| h == height).ok_or_else(|| {
        anyhow!(
            "{}: the sweep recorded the ejection heights {:?} (mean diameters above z_b); \
             [weighting] height = {height} is not among them",
            ejecta.display(),
            e.heights
        )
    })? as u32;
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
    let on_bed = |r: &crate::inject::InjectionRecord| wp.bed.is_none_or(|b| r.k % n_beds == b);
    let mut out = Vec::new();
    for &v in &crate::inject::speeds(&e.records) {
        let recs: Vec<(usize, &crate::inject::InjectionRecord)> = e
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
                    .map(|x| Eject {
                        angle: match wp.velocity {
                            Velocity::Crossing => x.angle,
                            Velocity::LiftOff => libm::atan2(x.lift_vz, x.lift_vx).to_degrees(),
                        },
                        speed: match wp.velocity {
                            Velocity::Crossing => x.speed,
                            Velocity::LiftOff => {
                                (x.lift_vx * x.lift_vx + x.lift_vz * x.lift_vz).sqrt()
                            }
                        },
                        is_rebound: x.is_rebound,
                    })
                    .collect(),
            })
            .collect();
        out.push(SpeedGroup {
            speed: v,
            angles,
            cell_weights: cw,
            impacts,
            rows: recs.iter().map(|(i, _)| *i).collect(),
        });
    }
    Ok(out)
}

/// Superpose the impact-angle cells of each speed with the weights of [weighting].
#[derive(clap::Args)]
pub struct WeightArgs {
    /// The ejecta file (from `splash inject` or `splash merge`). Repeat it to pool sweeps of
    /// the same bed and mode run with different master seeds.
    #[arg(long, required = true)]
    pub ejecta: Vec<PathBuf>,
    /// Use this config instead of the one stored in the ejecta file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output weighted file, e.g. weighted.h5.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: &WeightArgs) -> Result<()> {
    let (files, out) = (a.ejecta.as_slice(), a.out.as_path());
    for f in files {
        super::check_distinct(f, out)?;
    }
    let (e, inputs) = pool(files)?;
    let ejecta = &files[0];
    let cfg = match &a.config {
        Some(p) => Config::load(p)?,
        None => Config::from_toml(
            &e.config_toml,
            &format!("{} (stored config)", ejecta.display()),
        )?,
    };
    if e.shard.is_some() {
        eprintln!(
            "splash weight: warning: {} is one shard of a sweep; merge the shards first for \
             the whole study",
            ejecta.display()
        );
    }
    let wp = WeightParams::of(&cfg);
    let hk = e.heights.iter().position(|&h| h == wp.height).unwrap_or(0) as u32;
    let mut out_speeds = Vec::new();
    let mut time_windows = Vec::new();
    // Ejection-time windows [edge_i, edge_i+1) with 0 and +inf at the ends.
    let edges: Vec<f64> = if wp.time_windows.is_empty() {
        vec![]
    } else {
        std::iter::once(0.0)
            .chain(wp.time_windows.iter().copied())
            .chain(std::iter::once(f64::INFINITY))
            .collect()
    };
    for (k, g) in speed_groups(&wp, &e, ejecta)?.into_iter().enumerate() {
        let v = g.speed;
        let recs: Vec<(usize, &crate::inject::InjectionRecord)> =
            g.rows.iter().map(|&i| (i, &e.records[i])).collect();
        let (angles, cw, impacts) = (g.angles, g.cell_weights, g.impacts);
        let mut s = WeightedSpeed {
            speed: v,
            angles,
            cell_weights: cw,
            impacts,
            ejecta_rows: recs.iter().map(|(i, _)| *i as u64).collect(),
            sample_weights: vec![],
            sample_v_star: vec![],
            populations: vec![],
        };
        s.populations = population_hists(&wp, &s);
        let times: Vec<Vec<f64>> = recs
            .iter()
            .map(|(_, r)| r.result.at_height(hk).iter().map(|x| x.t_contact).collect())
            .collect();
        for (w, win) in edges.windows(2).enumerate() {
            let smp = in_time_window(
                &s.impacts,
                &times,
                &s.cell_weights,
                wp.per_injection,
                (win[0], win[1]),
            );
            // Weighted means of the speed and of the vertical speed (NaN for an empty window).
            let sw: f64 = smp.iter().map(|x| x.2).sum();
            let mean = smp.iter().map(|x| x.2 * x.0).sum::<f64>() / sw;
            let mean_vz = smp.iter().map(|x| x.2 * x.1).sum::<f64>() / sw;
            time_windows.push(TimeWindowSample {
                speed_index: k,
                window: w,
                t_lo: win[0],
                t_hi: win[1],
                mean_speed: mean,
                mean_vz,
                v_star: smp.iter().map(|x| x.0 / mean).collect(),
                vz_star: smp.iter().map(|x| x.1 / mean_vz).collect(),
                weights: smp.iter().map(|x| x.2).collect(),
            });
        }
        (s.sample_weights, s.sample_v_star) =
            all_samples(&s.impacts, &s.cell_weights, wp.per_injection);
        out_speeds.push(s);
    }
    let f = WeightedFile {
        config_toml: cfg.to_toml(),
        inputs,
        weight_kind: match &wp.weights {
            WeightFn::Exponential { a, b } => format!(
                "exponential f(theta_i) = (1/{a}) exp(-theta_i/{b}), normalised over the angles"
            ),
            WeightFn::Table(_) => "joint table [weighting.table], normalised per speed".into(),
        },
        per_injection: wp.per_injection,
        speeds: out_speeds,
        time_windows,
    };
    write_weighted(out, &f)?;
    let n: usize = f.speeds.iter().map(|s| s.impacts.len()).sum();
    println!(
        "splash weight: {} speeds, {n} injections -> {}",
        f.speeds.len(),
        out.display()
    );
    for s in &f.speeds {
        let all = &s.populations[0];
        println!(
            "  v_i = {} m/s: {} ejecta, <v_e> = {:.4} m/s",
            s.speed, all.n_ejecta, all.mean_speed
        );
    }
    Ok(())
}

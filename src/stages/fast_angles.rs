//! `splash fast-angles`: the weighted shares of the fast grains of a population in
//! ejection-angle bands, against a speed cut relative to the population — the test of the
//! published statement on Fig. 4 (the fast rebounds leave mostly at 5°–30°, the fast bed ejecta
//! at 30°–50°; docs/reproduction.md §3). Per impact speed and population, the grains faster
//! than the population's weighted speed quantile q, for q on a grid; the shares come from
//! `weighting::fast_angle_shares`, with bootstrap intervals over whole injections
//! (`[fit] bootstrap_resamples`, seeded from `[fit] seed` as `splash fit` seeds its bootstrap).
//! Writes a CSV and, optionally, a figure (share against q, one panel per impact speed).

use crate::config::Config;
use crate::plot::{write_figure, Axis, Figure, LegendPos, Panel, Rgb, Series, Style};
use crate::weighting::{fast_angle_shares, AngleBand, FastShares, Population};
use anyhow::{anyhow, bail, Result};
use std::fmt::Write as _;
use std::path::PathBuf;

/// The shares of the fast grains in ejection-angle bands against a speed cut (the paper's
/// Fig. 4 statement), with bootstrap bands over whole injections.
///
/// For every impact speed and population, the grains faster than the population's weighted
/// speed quantile q (q = 0: every grain) and, of them, the impact-angle-weighted share whose
/// ejection angle lies in each band [lo, hi) (deg). The CSV has one row per speed, population,
/// band and q: impact_speed_m_s, population, band_lo_deg, band_hi_deg, q, speed_cut_m_s (the
/// cut, m/s), n_fast (ejecta faster, not weighted), share, share_boot_se, share_ci_low,
/// share_ci_high (bootstrap 95 % percentile interval).
#[derive(clap::Args)]
pub struct FastAnglesArgs {
    /// The ejecta file (from `splash inject` or `splash merge`). Repeat it to pool sweeps of
    /// the same bed and mode run with different master seeds.
    #[arg(long, required = true)]
    pub ejecta: Vec<PathBuf>,
    /// Use this config ([weighting] and [fit] bootstrap_resamples, seed) instead of the one
    /// stored in the ejecta file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output CSV, e.g. fast_angles.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Also draw the shares against q here (STEM.png and STEM.svg; a .png or .svg ending is
    /// dropped).
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// The populations, comma-separated: rebound, bed, all.
    #[arg(long, default_value = "rebound,bed", value_delimiter = ',')]
    pub populations: Vec<String>,
    /// The ejection-angle bands, deg, comma-separated LO-HI (each [LO, HI)).
    #[arg(long, default_value = "5-30,30-50", value_delimiter = ',')]
    pub bands: Vec<String>,
    /// The largest speed quantile q (dimensionless, below 1); q runs from 0 in steps of
    /// --q-step.
    #[arg(long, default_value_t = 0.95)]
    pub q_max: f64,
    /// The step of the speed quantiles (dimensionless).
    #[arg(long, default_value_t = 0.05)]
    pub q_step: f64,
}

fn population(s: &str) -> Result<Population> {
    Population::ALL
        .into_iter()
        .find(|p| p.as_str() == s.trim())
        .ok_or_else(|| anyhow!("--populations: `{s}` is not one of rebound, bed, all"))
}

fn band(s: &str) -> Result<AngleBand> {
    let bad = || anyhow!("--bands: `{s}` is not LO-HI in degrees with LO < HI (e.g. 5-30)");
    let (lo, hi) = s.trim().split_once('-').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (
        lo.trim().parse().map_err(|_| bad())?,
        hi.trim().parse().map_err(|_| bad())?,
    );
    // NaN compares as no order: refused with the empty band.
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return Err(bad());
    }
    Ok(AngleBand { lo, hi })
}

/// 0, step, 2 step, … up to q_max.
fn quantile_grid(q_max: f64, step: f64) -> Result<Vec<f64>> {
    if !(0.0..1.0).contains(&q_max) {
        bail!("--q-max {q_max}: give a quantile in [0, 1)");
    }
    if step.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        bail!("--q-step {step}: give a positive step");
    }
    let n = (q_max / step + 1e-9).floor() as usize;
    Ok((0..=n)
        .map(|i| (i as f64 * step * 1e9).round() / 1e9)
        .collect())
}

/// One speed's shares, population by population.
struct SpeedShares {
    speed: f64,
    pops: Vec<(Population, FastShares)>,
}

fn csv(rows: &[SpeedShares]) -> String {
    let mut s = String::from(
        "impact_speed_m_s,population,band_lo_deg,band_hi_deg,q,speed_cut_m_s,n_fast,share,\
         share_boot_se,share_ci_low,share_ci_high\n",
    );
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.6}")
        } else {
            String::new()
        }
    };
    for r in rows {
        for (pop, sh) in &r.pops {
            for (b, band) in sh.bands.iter().enumerate() {
                for (k, &q) in sh.quantiles.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "{},{},{},{},{},{},{},{},{},{},{}",
                        r.speed,
                        pop.as_str(),
                        band.lo,
                        band.hi,
                        q,
                        f(sh.speed_cut[k]),
                        sh.n_fast[k],
                        f(sh.share[b][k]),
                        f(sh.boot_se[b][k]),
                        f(sh.ci_low[b][k]),
                        f(sh.ci_high[b][k])
                    );
                }
            }
        }
    }
    s
}

fn figure(rows: &[SpeedShares]) -> Figure {
    let panels = rows
        .iter()
        .map(|r| {
            let mut series = Vec::new();
            for (pop, sh) in &r.pops {
                for (b, band) in sh.bands.iter().enumerate() {
                    let color = match (pop, b) {
                        (Population::Rebound, 0) => Rgb::palette(1),
                        (Population::Rebound, _) => Rgb::palette(4),
                        (Population::Bed, 0) => Rgb::palette(5),
                        (Population::Bed, _) => Rgb::palette(0),
                        (Population::All, _) => Rgb::palette(2 + b),
                    };
                    let pts = |v: &[f64]| -> Vec<(f64, f64)> {
                        sh.quantiles
                            .iter()
                            .copied()
                            .zip(v.iter().copied())
                            .filter(|p| p.1.is_finite())
                            .collect()
                    };
                    let label = format!(
                        "{} at {}–{}°",
                        match pop {
                            Population::Rebound => "rebounds",
                            Population::Bed => "bed ejecta",
                            Population::All => "all ejecta",
                        },
                        band.lo,
                        band.hi
                    );
                    series.push(
                        Series::new(Some(&label), &pts(&sh.share[b]), Style::Line).color(color),
                    );
                    series.push(
                        Series::new(None, &pts(&sh.share[b]), Style::Points)
                            .color(color)
                            .width(2.5),
                    );
                    for edge in [&sh.ci_low[b], &sh.ci_high[b]] {
                        series.push(
                            Series::new(None, &pts(edge), Style::Dashed)
                                .color(color)
                                .width(0.8),
                        );
                    }
                }
            }
            series.push(
                Series::new(None, &[(0.0, 0.5), (1.0, 0.5)], Style::Dashed)
                    .color(Rgb::GREY)
                    .width(0.8),
            );
            Panel {
                title: format!("vᵢ = {} m/s", r.speed),
                x: Axis::linear(
                    "speed quantile q (grains faster than the population's q quantile)",
                )
                .range(0.0, 1.0),
                y: Axis::linear("weighted share of the fast grains (dimensionless)")
                    .range(0.0, 1.0),
                series,
                legend: LegendPos::UpperLeft,
            }
        })
        .collect();
    Figure::panels(
        Some("Ejection-angle shares of the fast grains (dashed: bootstrap 95 % interval)"),
        2,
        panels,
    )
}

pub fn run(a: &FastAnglesArgs) -> Result<()> {
    for f in &a.ejecta {
        super::check_distinct(f, &a.out)?;
    }
    let pops: Vec<Population> = a
        .populations
        .iter()
        .map(|s| population(s))
        .collect::<Result<_>>()?;
    let bands: Vec<AngleBand> = a.bands.iter().map(|s| band(s)).collect::<Result<_>>()?;
    let quantiles = quantile_grid(a.q_max, a.q_step)?;
    let (e, _) = super::read_pooled_ejecta(&a.ejecta)?;
    let ejecta = &a.ejecta[0];
    let cfg = match &a.config {
        Some(p) => Config::load(p)?,
        None => Config::from_toml(
            &e.config_toml,
            &format!("{} (stored config)", ejecta.display()),
        )?,
    };
    let wp = crate::params::WeightParams::of(&cfg);
    let groups = crate::weighting::speed_groups(&wp, &e, ejecta)?;
    let rows: Vec<SpeedShares> = groups
        .iter()
        .enumerate()
        .map(|(k, g)| {
            let pops = pops
                .iter()
                .map(|&pop| {
                    let seed = cfg.fit.seed ^ ((k as u64) << 8) ^ (pop as u64);
                    fast_angle_shares(
                        &g.impacts,
                        &g.cell_weights,
                        wp.per_injection,
                        pop,
                        &bands,
                        &quantiles,
                        cfg.fit.bootstrap_resamples,
                        seed,
                    )
                    .map(|s| (pop, s))
                    .map_err(|m| anyhow!("{}: {m}", ejecta.display()))
                })
                .collect::<Result<_>>()?;
            Ok(SpeedShares {
                speed: g.speed,
                pops,
            })
        })
        .collect::<Result<_>>()?;
    crate::io::h5::write_atomic(&a.out, csv(&rows).as_bytes())?;
    println!(
        "splash fast-angles: {} speeds, {} quantiles, {} resamples -> {}",
        rows.len(),
        quantiles.len(),
        cfg.fit.bootstrap_resamples,
        a.out.display()
    );
    for r in &rows {
        for (pop, sh) in &r.pops {
            for (b, band) in sh.bands.iter().enumerate() {
                let at = |q: f64| {
                    sh.quantiles
                        .iter()
                        .position(|&x| (x - q).abs() < 1e-9)
                        .map(|k| {
                            format!(
                                "{:.3} [{:.3}, {:.3}]",
                                sh.share[b][k], sh.ci_low[b][k], sh.ci_high[b][k]
                            )
                        })
                        .unwrap_or_else(|| "–".into())
                };
                println!(
                    "  v_i = {} m/s, {} at {}-{} deg: all {}, q = 0.75 {}, q = 0.9 {}",
                    r.speed,
                    pop.as_str(),
                    band.lo,
                    band.hi,
                    at(0.0),
                    at(0.75),
                    at(0.9)
                );
            }
        }
    }
    if let Some(p) = &a.figure {
        let stem = match p.extension().and_then(|x| x.to_str()) {
            Some("png") | Some("svg") => p.with_extension(""),
            _ => p.clone(),
        };
        write_figure(&stem, &figure(&rows))?;
        println!(
            "splash fast-angles: figure -> {}.png and .svg",
            stem.display()
        );
    }
    Ok(())
}

//! `splash compare`: are two sweeps statistically the same? Compares a candidate ejecta file
//! (a changed computation: another time step, the free-flight skip, the active set, another
//! build; several files of different master seeds are pooled) with a reference one: per impact
//! speed and over all injections, the mean number of bed ejecta per impact, the rebound
//! restitution (v_out / v_in) and the mean ejection speed of the bed ejecta; with two weighted
//! (or two fits) files also the fitted B (ejection-angle exponential), mu and sigma (log-normal
//! in v*), maximum likelihood, all ejecta.
//!
//! For each figure: the difference candidate - reference and its standard error. Both sweeps
//! run the same plan (same seeds, same launch positions), so the error of a splash figure is
//! that of the paired per-injection differences (for the mean ejection speed, a ratio, of the
//! paired linearised contributions); for fitted parameters it is that of a paired bootstrap
//! (the same resampled injections refitted in both, from the weighted files), or, from two fits
//! files, that of independent samples, sqrt(se_ref^2 + se_cand^2), far larger. Then the
//! difference in units of that error
//! and the 90% interval of the relative difference. The equivalence test (two one-sided
//! tests at 5%) passes when that 90% interval lies inside +-margin of the reference value; mu,
//! a logarithm, is compared through exp(mu), the median of v*. A figure that is merely not
//! significantly different does not pass: its interval must be narrow enough.

use super::fit::{self, core_fits, core_values};
use crate::config::Config;
use crate::inject::InjectionRecord;
use crate::io::analysis_file::{read_fits, read_weighted, FitsFile, WeightedFile};
use crate::stats::bootstrap_groups;
use crate::stats::Estimate;
use crate::weighting::{distributions, weigh, Bins, Impact, Population};
use anyhow::{bail, Result};
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// z of the standard normal at 95% (one-sided 5%: the 90% two-sided interval).
const Z90: f64 = 1.644_853_626_951_472_2;

/// Compare two sweeps of the same plan statistically (e.g. dt against dt/2, or the
/// free-flight skip against the exact computation): bed ejecta per impact, rebound
/// restitution and mean ejection speed per impact speed, and with --fits the fitted B,
/// exp(mu), sigma; each with the 90% interval of the relative difference and an
/// equivalence verdict (the interval inside +-margin).
#[derive(clap::Args)]
pub struct CompareArgs {
    /// The reference ejecta file (the exact computation). Repeat it (and --candidate, in the
    /// same order) to pool sweeps run with different master seeds.
    #[arg(long, required = true)]
    pub reference: Vec<PathBuf>,
    /// The candidate ejecta file.
    #[arg(long, required = true)]
    pub candidate: Vec<PathBuf>,
    /// Fits files of the reference and of the candidate (from `splash fit`): fitted
    /// parameters compared with their independent bootstrap errors.
    #[arg(long, num_args = 2, value_names = ["REFERENCE_FITS", "CANDIDATE_FITS"])]
    pub fits: Option<Vec<PathBuf>>,
    /// Weighted files of the reference and of the candidate (from `splash weight`): the
    /// fitted B, exp(mu), sigma refitted on the same bootstrap resamples of both, so the
    /// error is that of the paired difference (far smaller than with --fits).
    #[arg(long, num_args = 2, value_names = ["REFERENCE_WEIGHTED", "CANDIDATE_WEIGHTED"])]
    pub weighted: Option<Vec<PathBuf>>,
    /// Equivalence margin, a fraction of the reference value.
    #[arg(long, default_value_t = 0.05)]
    pub margin: f64,
    /// Compare only the injections (seed, speed, angle, k) both sides hold, e.g. a sweep
    /// of 25 injections per cell against the first 25 of each cell of a larger one.
    /// Without it, the two must hold the same injections.
    #[arg(long)]
    pub common: bool,
}

/// One compared figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Compared {
    pub quantity: String,
    /// Impact speed (m/s), or None for all injections together.
    pub speed: Option<f64>,
    pub reference: Estimate,
    pub candidate: Estimate,
    /// Standard error of the difference from paired injections (None: independent samples).
    pub paired_se: Option<f64>,
}

impl Compared {
    /// Candidate - reference and its standard error.
    pub fn difference(&self) -> Estimate {
        Estimate {
            mean: self.candidate.mean - self.reference.mean,
            se: self
                .paired_se
                .unwrap_or(self.reference.se.hypot(self.candidate.se)),
        }
    }

    /// The 90% interval of the relative difference (fractions of the reference value).
    pub fn interval90(&self) -> (f64, f64) {
        let d = self.difference();
        let r = self.reference.mean.abs();
        ((d.mean - Z90 * d.se) / r, (d.mean + Z90 * d.se) / r)
    }

    /// The 90% interval lies inside +-margin.
    pub fn equivalent(&self, margin: f64) -> bool {
        let (lo, hi) = self.interval90();
        lo > -margin && hi < margin
    }
}

/// Per injection: bed ejecta, rebound restitution (None without rebound), summed bed-ejecta
/// speed.
type PerInjection = (f64, Option<f64>, f64);

fn per_injection(r: &InjectionRecord) -> PerInjection {
    let speed_sum = r
        .result
        .ejecta
        .iter()
        .filter(|e| !e.is_rebound)
        .map(|e| e.speed)
        .sum();
    (
        r.result.n_bed_ejecta() as f64,
        r.result.rebound().map(|e| e.speed / r.result.speed),
        speed_sum,
    )
}

/// Linearised contributions of each injection to the ratio sum(y) / sum(n): their mean is 0 and
/// their spread gives the ratio's error (as in [`Estimate::ratio`]).
fn ratio_terms(y: &[f64], n: &[f64]) -> Vec<f64> {
    let k = y.len() as f64;
    let (sy, sn) = (y.iter().sum::<f64>(), n.iter().sum::<f64>());
    let (r, nbar) = (sy / sn, sn / k);
    y.iter()
        .zip(n)
        .map(|(yk, nk)| (yk - r * nk) / nbar)
        .collect()
}

/// The compared splash figures of two sweeps of one plan (records aligned one to one), per
/// speed and overall.
pub fn compare_records(a: &[InjectionRecord], b: &[InjectionRecord]) -> Vec<Compared> {
    let mut speeds: Vec<f64> = a.iter().map(|r| r.result.speed).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let groups: Vec<Option<f64>> = speeds
        .iter()
        .map(|&v| Some(v))
        .chain(std::iter::once(None))
        .collect();
    let mut out = Vec::new();
    for v in groups {
        let pairs: Vec<_> = a
            .iter()
            .zip(b)
            .filter(|(r, _)| v.is_none_or(|v| r.result.speed == v))
            .map(|(ra, rb)| (per_injection(ra), per_injection(rb)))
            .collect();
        let col = |f: &dyn Fn(&(PerInjection, PerInjection)) -> f64| {
            pairs.iter().map(f).collect::<Vec<f64>>()
        };
        let (na, nb) = (col(&|p| p.0 .0), col(&|p| p.1 .0));
        let (ya, yb) = (col(&|p| p.0 .2), col(&|p| p.1 .2));
        let diff =
            |x: &[f64], y: &[f64]| -> Vec<f64> { x.iter().zip(y).map(|(p, q)| q - p).collect() };
        let rest_a: Vec<f64> = pairs.iter().filter_map(|p| p.0 .1).collect();
        let rest_b: Vec<f64> = pairs.iter().filter_map(|p| p.1 .1).collect();
        let rest_pairs: Vec<f64> = pairs
            .iter()
            .filter_map(|p| Some(p.1 .1? - p.0 .1?))
            .collect();
        let (ta, tb) = (ratio_terms(&ya, &na), ratio_terms(&yb, &nb));
        let rows = [
            (
                "bed ejecta per impact",
                Estimate::of(&na),
                Estimate::of(&nb),
                Estimate::of(&diff(&na, &nb)).se,
            ),
            (
                "rebound restitution",
                Estimate::of(&rest_a),
                Estimate::of(&rest_b),
                Estimate::of(&rest_pairs).se,
            ),
            (
                "mean ejection speed (m/s)",
                Estimate::ratio(&ya, &na),
                Estimate::ratio(&yb, &nb),
                Estimate::of(&diff(&ta, &tb)).se,
            ),
        ];
        for (name, ea, eb, se) in rows {
            out.push(Compared {
                quantity: name.to_string(),
                speed: v,
                reference: ea,
                candidate: eb,
                paired_se: Some(se),
            });
        }
    }
    out
}

/// The core fit values (`fit::BOOT` order) of one bootstrap resample: reference, candidate.
type Replicate = (Vec<f64>, Vec<f64>);

/// B, exp(mu), sigma of the maximum-likelihood fits to all ejecta, per speed, from two weighted
/// files of one plan, with the error of each difference from a paired bootstrap: the same
/// resamples of whole injections (`[fit] bootstrap_resamples` of them, `[fit] seed`) refitted in
/// both sweeps, so that the error is that of the difference itself, not of two independent
/// samples.
pub fn paired_fits(cfg: &Config, a: &WeightedFile, b: &WeightedFile) -> Result<Vec<Compared>> {
    let (amin, amax) = (cfg.fit.angle_min, cfg.fit.angle_max);
    // Indices into fit::BOOT of ML B, ML mu, ML sigma.
    let pick = |name: &str| fit::BOOT.iter().position(|&x| x == name).unwrap();
    let idx = [pick("ml:B"), pick("ml:mu"), pick("ml:sigma")];
    let labels = ["fitted B (deg)", "fitted exp(mu)", "fitted sigma"];
    let value = |v: &[f64], q: usize| if q == 1 { v[idx[q]].exp() } else { v[idx[q]] };
    let mut out = Vec::new();
    for (k, (sa, sb)) in a.speeds.iter().zip(&b.speeds).enumerate() {
        if sa.speed != sb.speed || sa.impacts.len() != sb.impacts.len() {
            bail!("the weighted files do not hold the same speeds and injections");
        }
        let fitted = |draw: &[&Impact], cw: &[f64]| {
            let s = weigh(draw, cw, cfg.weighting.per_injection, Population::All);
            core_values(&core_fits(
                &distributions(&Bins::of(&cfg.weighting), &s),
                amin,
                amax,
            ))
        };
        let pairs: Vec<(&Impact, &Impact)> = sa.impacts.iter().zip(&sb.impacts).collect();
        let reps: RefCell<Vec<Replicate>> = RefCell::new(Vec::new());
        bootstrap_groups(
            &pairs,
            |draw: &[&(&Impact, &Impact)]| {
                let da: Vec<&Impact> = draw.iter().map(|p| p.0).collect();
                let db: Vec<&Impact> = draw.iter().map(|p| p.1).collect();
                reps.borrow_mut()
                    .push((fitted(&da, &sa.cell_weights), fitted(&db, &sb.cell_weights)));
                0.0
            },
            cfg.fit.bootstrap_resamples,
            cfg.fit.seed ^ ((k as u64) << 8),
        )
        .map_err(|e| anyhow::anyhow!("paired bootstrap at v = {} m/s: {e}", sa.speed))?;
        let reps = reps.into_inner();
        // The first evaluation is on the original injections.
        let (full_a, full_b) = &reps[0];
        // Bootstrap standard error: the spread of the finite replicates.
        let spread = |f: &dyn Fn(&Replicate) -> f64| {
            let v: Vec<f64> = reps[1..].iter().map(f).filter(|x| x.is_finite()).collect();
            Estimate::of(&v).se * (v.len() as f64).sqrt()
        };
        for (q, label) in labels.iter().enumerate() {
            out.push(Compared {
                quantity: label.to_string(),
                speed: Some(sa.speed),
                reference: Estimate {
                    mean: value(full_a, q),
                    se: spread(&|r| value(&r.0, q)),
                },
                candidate: Estimate {
                    mean: value(full_b, q),
                    se: spread(&|r| value(&r.1, q)),
                },
                paired_se: Some(spread(&|r| value(&r.1, q) - value(&r.0, q))),
            });
        }
    }
    Ok(out)
}

/// B, exp(mu), sigma of the maximum-likelihood fits to all ejecta, per speed.
fn fitted(f: &FitsFile) -> Vec<(f64, &'static str, Estimate)> {
    let mut out = Vec::new();
    for fit in &f.fits {
        if fit.population != "all" {
            continue;
        }
        let want: &[(&str, &'static str)] = match fit.name.as_str() {
            "angle_exp_ml" => &[("B", "fitted B (deg)")],
            "vstar_lognormal_ml" => &[("mu", "fitted exp(mu)"), ("sigma", "fitted sigma")],
            _ => &[],
        };
        for (pname, label) in want {
            if let Some(p) = fit.param(pname) {
                let se = if p.bootstrap_std_error.is_finite() {
                    p.bootstrap_std_error
                } else {
                    p.std_error
                };
                let e = if *pname == "mu" {
                    // exp(mu) and its delta-method error.
                    Estimate {
                        mean: p.value.exp(),
                        se: p.value.exp() * se,
                    }
                } else {
                    Estimate { mean: p.value, se }
                };
                out.push((fit.speed, *label, e));
            }
        }
    }
    out
}

/// The two files of `--fits` or `--weighted` (reference, candidate).
fn pair<'a>(flag: &str, files: &'a Option<Vec<PathBuf>>) -> Result<Option<(&'a Path, &'a Path)>> {
    match files.as_deref() {
        None => Ok(None),
        Some([a, b]) => Ok(Some((a.as_path(), b.as_path()))),
        Some(f) => bail!(
            "--{flag}: give two files, the reference's and the candidate's, not {}",
            f.len()
        ),
    }
}

pub fn run(opt: &CompareArgs) -> Result<()> {
    let fits = pair("fits", &opt.fits)?;
    let weighted = pair("weighted", &opt.weighted)?;
    let names = |f: &[PathBuf]| {
        f.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(" + ")
    };
    let (mut a, _) = super::weight::pool(&opt.reference)?;
    let (mut b, _) = super::weight::pool(&opt.candidate)?;
    let key = |r: &InjectionRecord| {
        (
            r.seed,
            r.result.speed.to_bits(),
            r.result.angle.to_bits(),
            r.k,
        )
    };
    if opt.common && weighted.is_some() {
        bail!(
            "--common with --weighted: the weighted files hold every injection of their sweeps, \
             so their bootstrap cannot be paired on the common ones; use --fits"
        );
    }
    if opt.common {
        let in_a: std::collections::BTreeSet<_> = a.records.iter().map(key).collect();
        let in_b: std::collections::BTreeSet<_> = b.records.iter().map(key).collect();
        a.records.retain(|r| in_b.contains(&key(r)));
        b.records.retain(|r| in_a.contains(&key(r)));
        if a.records.is_empty() {
            bail!(
                "{} and {} have no injection (seed, speed, angle, k) in common",
                names(&opt.reference),
                names(&opt.candidate)
            );
        }
    }
    let ka: Vec<_> = a.records.iter().map(key).collect();
    let kb: Vec<_> = b.records.iter().map(key).collect();
    if ka != kb {
        bail!(
            "{} and {} do not hold the same injections (seed, speed, angle, k); compare sweeps of one plan",
            names(&opt.reference),
            names(&opt.candidate)
        );
    }
    let mut rows = compare_records(&a.records, &b.records);
    if let Some((wa, wb)) = weighted {
        let (wa_f, wb_f) = (read_weighted(wa)?, read_weighted(wb)?);
        let cfg = Config::from_toml(
            &wa_f.config_toml,
            &format!("{} (stored config)", wa.display()),
        )?;
        rows.extend(paired_fits(&cfg, &wa_f, &wb_f)?);
    } else if let Some((fa, fb)) = fits {
        let (fa, fb) = (read_fits(fa)?, read_fits(fb)?);
        let (pa, pb) = (fitted(&fa), fitted(&fb));
        for (x, y) in pa.iter().zip(&pb) {
            if x.0 == y.0 && x.1 == y.1 {
                rows.push(Compared {
                    quantity: x.1.to_string(),
                    speed: Some(x.0),
                    reference: x.2,
                    candidate: y.2,
                    paired_se: None,
                });
            }
        }
    }
    println!(
        "reference {} ({} injections, mode {}), candidate {} (mode {})",
        names(&opt.reference),
        a.records.len(),
        a.mode,
        names(&opt.candidate),
        b.mode
    );
    print!("{}", table(&rows, opt.margin));
    Ok(())
}

/// The comparison as a Markdown table. A figure that cannot be computed says why instead of
/// showing NaN (see [`in_se`], [`estimate_cell`], [`interval_cell`]).
pub fn table(rows: &[Compared], margin: f64) -> String {
    let mut s = format!(
        "| quantity | impact speed (m/s) | reference | candidate | difference / se (paired where possible) | 90% interval of the relative difference | equivalent within +-{:.0}% |\n|---|---|---|---|---|---|---|\n",
        margin * 100.0
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.quantity,
            r.speed.map_or("all".to_string(), |v| format!("{v}")),
            estimate_cell(r.reference),
            estimate_cell(r.candidate),
            in_se(r.difference()),
            interval_cell(r),
            if r.equivalent(margin) { "yes" } else { "no" }
        ));
    }
    s
}

/// The difference in units of its standard error. A zero error is not divided by: with every
/// paired difference zero (a sweep compared with itself) the difference is "no difference"
/// rather than 0 / 0 = NaN, and a nonzero difference with zero error (every pair differs by
/// the same amount) is given as that amount. Without values, or with too few for an error,
/// the cell says so.
fn in_se(d: Estimate) -> String {
    if d.mean.is_nan() {
        "n/a (no values)".to_string()
    } else if d.se.is_nan() {
        "n/a (too few values for an error)".to_string()
    } else if d.se > 0.0 {
        format!("{:+.2}", d.mean / d.se)
    } else if d.mean == 0.0 {
        "no difference (se 0)".to_string()
    } else {
        format!("every pair differs by {:+.4} (se 0)", d.mean)
    }
}

/// A value and its standard error, or why either is missing.
fn estimate_cell(e: Estimate) -> String {
    if e.mean.is_nan() {
        "n/a (no values)".to_string()
    } else if e.se.is_nan() {
        format!("{:.4} +- n/a (too few values)", e.mean)
    } else {
        format!("{:.4} +- {:.4}", e.mean, e.se)
    }
}

/// The 90% interval of the relative difference, or why there is none.
fn interval_cell(r: &Compared) -> String {
    let (lo, hi) = r.interval90();
    if lo.is_finite() && hi.is_finite() {
        format!("[{:+.1}%, {:+.1}%]", 100.0 * lo, 100.0 * hi)
    } else if r.reference.mean == 0.0 {
        "n/a (reference value 0)".to_string()
    } else {
        "n/a (no difference or error)".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::weighting::Eject;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn weighted(impacts: Vec<Impact>) -> WeightedFile {
        WeightedFile {
            config_toml: String::new(),
            inputs: vec![],
            weight_kind: String::new(),
            per_injection: true,
            speeds: vec![crate::io::analysis_file::WeightedSpeed {
                speed: 3.0,
                angles: vec![20.0, 60.0],
                cell_weights: vec![0.6, 0.4],
                ejecta_rows: (0..impacts.len() as u64).collect(),
                impacts,
                sample_weights: vec![],
                sample_v_star: vec![],
                populations: vec![],
            }],
            time_windows: vec![],
        }
    }

    /// A candidate whose every ejection angle is 1 % larger and every speed 1 % higher: the
    /// paired bootstrap finds the ~+1 % in B with an error far below each fit's own, and no
    /// change at all in exp(mu) and sigma (v* is renormalised by the mean speed), with zero
    /// error: the resamples are the same injections in both.
    #[test]
    fn paired_bootstrap_of_the_fits_resolves_a_small_shift() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let impacts: Vec<Impact> = (0..300)
            .map(|k| Impact {
                cell: k % 2,
                ejecta: (0..1 + k % 4)
                    .map(|_| Eject {
                        angle: -40.0 * (1.0 - rng.random::<f64>()).ln(),
                        speed: 0.2 * (0.9 * (rng.random::<f64>() - 0.5) * 3.4).exp(),
                        is_rebound: false,
                    })
                    .collect(),
            })
            .collect();
        let mut shifted = impacts.clone();
        for i in &mut shifted {
            for e in &mut i.ejecta {
                e.speed *= 1.01;
                e.angle *= 1.01;
            }
        }
        let mut cfg = Config::default();
        cfg.fit.bootstrap_resamples = 50;
        let rows = paired_fits(&cfg, &weighted(impacts), &weighted(shifted)).unwrap();
        assert_eq!(rows.len(), 3);
        let by = |q: &str| rows.iter().find(|r| r.quantity.contains(q)).unwrap();
        let emu = by("exp(mu)");
        let rel = emu.difference().mean / emu.reference.mean;
        // v* is renormalised by the mean speed: a uniform 1 % shift leaves v* unchanged.
        assert!(rel.abs() < 1e-9, "exp(mu) moved by {rel}");
        let sigma = by("sigma");
        assert!(sigma.difference().mean.abs() < 1e-9 * sigma.reference.mean);
        assert!(sigma.paired_se.unwrap() < 1e-6 * sigma.reference.se);
        let b = by("B (deg)");
        let rel = b.difference().mean / b.reference.mean;
        assert!((0.005..0.015).contains(&rel), "B moved by {rel}");
        assert!(
            b.paired_se.unwrap() < 0.2 * b.reference.se,
            "paired error {} vs {}",
            b.paired_se.unwrap(),
            b.reference.se
        );
        assert!(b.equivalent(0.05) && !b.equivalent(0.002));
    }

    #[test]
    fn interval_and_equivalence() {
        let c = Compared {
            quantity: "q".into(),
            speed: None,
            reference: Estimate {
                mean: 10.0,
                se: 0.1,
            },
            candidate: Estimate {
                mean: 10.2,
                se: 0.1,
            },
            paired_se: None,
        };
        let d = c.difference();
        assert!((d.mean - 0.2).abs() < 1e-12);
        assert!((d.se - 0.1 * 2f64.sqrt()).abs() < 1e-12);
        let (lo, hi) = c.interval90();
        assert!((lo - (0.2 - Z90 * d.se) / 10.0).abs() < 1e-12);
        assert!((hi - (0.2 + Z90 * d.se) / 10.0).abs() < 1e-12);
        // [-0.33%, +4.33%]: inside +-5%, not inside +-4%.
        assert!(c.equivalent(0.05));
        assert!(!c.equivalent(0.04));
        // A wide interval is not equivalence, however small the difference.
        let wide = Compared {
            reference: Estimate {
                mean: 10.0,
                se: 1.0,
            },
            candidate: Estimate {
                mean: 10.0,
                se: 1.0,
            },
            ..c
        };
        assert!(!wide.equivalent(0.05));
        // Paired: the error of the differences replaces the independent one.
        let paired = Compared {
            paired_se: Some(0.01),
            ..wide
        };
        assert!((paired.difference().se - 0.01).abs() < 1e-15);
        assert!(paired.equivalent(0.05));
    }

    /// No cell of the table is NaN: identical sweeps, a constant difference, a group of one
    /// injection, no values at all and a zero reference each say what they are.
    #[test]
    fn the_table_says_why_a_figure_is_missing() {
        let e = |mean: f64, se: f64| Estimate { mean, se };
        let row = |reference: Estimate, candidate: Estimate, paired_se: f64| Compared {
            quantity: "q".into(),
            speed: Some(2.0),
            reference,
            candidate,
            paired_se: Some(paired_se),
        };
        let one = Estimate::of(&[0.3]);
        let none = Estimate::of(&[]);
        assert!(one.se.is_nan() && none.mean.is_nan());
        let cases = [
            (
                row(e(2.5, 0.6), e(2.5, 0.6), 0.0),
                "| no difference (se 0) |",
            ),
            (
                row(e(2.5, 0.6), e(2.6, 0.6), 0.0),
                "| every pair differs by +0.1000 (se 0) |",
            ),
            (row(e(2.5, 0.6), e(2.6, 0.6), 0.05), "| +2.00 |"),
            (
                row(one, one, one.se),
                "| n/a (too few values for an error) |",
            ),
            (row(none, e(0.2, 0.1), 0.1), "| n/a (no values) |"),
            (
                row(e(0.0, 0.0), e(0.0, 0.0), 0.0),
                "| n/a (reference value 0) |",
            ),
        ];
        let rows: Vec<Compared> = cases.iter().map(|c| c.0.clone()).collect();
        let text = table(&rows, 0.05);
        let lines: Vec<&str> = text.lines().skip(2).collect();
        assert_eq!(lines.len(), cases.len());
        for (line, (_, want)) in lines.iter().zip(&cases) {
            assert!(!line.contains("NaN") && !line.contains("inf"), "{line}");
            assert!(line.contains(want), "{line} lacks {want}");
        }
        assert!(
            lines[0].ends_with("| [+0.0%, +0.0%] | yes |"),
            "{}",
            lines[0]
        );
        assert!(lines[3].contains("| 0.3000 +- n/a (too few values) |"));
        assert!(lines[4].contains("| n/a (no values) | 0.2000 +- 0.1000 |"));
    }

    #[test]
    fn ratio_terms_reproduce_the_ratio_error() {
        let y = [1.0, 2.5, 0.0, 4.0, 1.5];
        let n = [2.0, 3.0, 1.0, 5.0, 2.0];
        let t = ratio_terms(&y, &n);
        assert!(t.iter().sum::<f64>().abs() < 1e-12);
        let se = Estimate::of(&t).se;
        assert!((se - Estimate::ratio(&y, &n).se).abs() < 1e-12);
    }
}

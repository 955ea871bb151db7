//! Two sweeps of one plan compared (`splash compare`): per impact speed and over all
//! injections, the mean number of bed ejecta per impact, the rebound restitution and the mean
//! ejection speed of the bed ejecta with the errors of the paired per-injection differences;
//! the fitted B, exp(mu), sigma (maximum likelihood, all ejecta) with the error of a paired
//! bootstrap (two weighted files) or of independent samples (two fits files). The statistics
//! of one compared figure are `stats::paired`'s.

use super::fits::{core_fits, core_values, BOOT};
use crate::config::Config;
use crate::inject::InjectionRecord;
use crate::io::analysis_file::{FitsFile, WeightedFile};
use crate::io::EjectaFile;
use crate::stats::bootstrap_groups;
use crate::stats::paired::{ratio_terms, replicate_spread, Compared};
use crate::stats::Estimate;
use crate::weighting::{distributions, weigh, Bins, Impact, Population};
use anyhow::{bail, Result};
use std::cell::RefCell;
use std::collections::BTreeSet;

/// The splash figures of one injection that the comparison pairs.
struct InjectionFigures {
    /// Bed ejecta.
    bed_ejecta: f64,
    /// Rebound speed over impact speed (None without rebound).
    restitution: Option<f64>,
    /// Summed speed of the bed ejecta (m/s).
    speed_sum: f64,
}

fn per_injection(r: &InjectionRecord) -> InjectionFigures {
    let speed_sum = r
        .result
        .ejecta
        .iter()
        .filter(|e| !e.is_rebound)
        .map(|e| e.speed)
        .sum();
    InjectionFigures {
        bed_ejecta: r.result.n_bed_ejecta() as f64,
        restitution: r.result.rebound().map(|e| e.speed / r.result.speed),
        speed_sum,
    }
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
        let pairs: Vec<(InjectionFigures, InjectionFigures)> = a
            .iter()
            .zip(b)
            .filter(|(r, _)| v.is_none_or(|v| r.result.speed == v))
            .map(|(ra, rb)| (per_injection(ra), per_injection(rb)))
            .collect();
        out.extend(compare_group(v, &pairs));
    }
    out
}

/// The three compared figures of one group of paired injections (`speed` None: all of them).
fn compare_group(
    speed: Option<f64>,
    pairs: &[(InjectionFigures, InjectionFigures)],
) -> Vec<Compared> {
    let col = |f: &dyn Fn(&(InjectionFigures, InjectionFigures)) -> f64| {
        pairs.iter().map(f).collect::<Vec<f64>>()
    };
    let (na, nb) = (col(&|p| p.0.bed_ejecta), col(&|p| p.1.bed_ejecta));
    let (ya, yb) = (col(&|p| p.0.speed_sum), col(&|p| p.1.speed_sum));
    let diff = |x: &[f64], y: &[f64]| -> Vec<f64> { x.iter().zip(y).map(|(p, q)| q - p).collect() };
    let rest_a: Vec<f64> = pairs.iter().filter_map(|p| p.0.restitution).collect();
    let rest_b: Vec<f64> = pairs.iter().filter_map(|p| p.1.restitution).collect();
    let rest_pairs: Vec<f64> = pairs
        .iter()
        .filter_map(|p| Some(p.1.restitution? - p.0.restitution?))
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
    rows.into_iter()
        .map(|(name, ea, eb, se)| Compared {
            quantity: name.to_string(),
            speed,
            reference: ea,
            candidate: eb,
            paired_se: Some(se),
        })
        .collect()
}

/// The core fit values (`BOOT` order) of one bootstrap resample in both sweeps.
struct Replicate {
    reference: Vec<f64>,
    candidate: Vec<f64>,
}

/// B, exp(mu), sigma of the maximum-likelihood fits to all ejecta, per speed, from two weighted
/// files of one plan, with the error of each difference from a paired bootstrap: the same
/// resamples of whole injections (`[fit] bootstrap_resamples` of them, `[fit] seed`) refitted in
/// both sweeps, so that the error is that of the difference itself, not of two independent
/// samples.
pub fn paired_fits(cfg: &Config, a: &WeightedFile, b: &WeightedFile) -> Result<Vec<Compared>> {
    // Indices into BOOT of ML B, ML mu, ML sigma.
    let pick = |name: &str| BOOT.iter().position(|&x| x == name).unwrap();
    let idx = [pick("ml:B"), pick("ml:mu"), pick("ml:sigma")];
    let labels = ["fitted B (deg)", "fitted exp(mu)", "fitted sigma"];
    let value = |v: &[f64], q: usize| if q == 1 { v[idx[q]].exp() } else { v[idx[q]] };
    let mut out = Vec::new();
    for (k, (sa, sb)) in a.speeds.iter().zip(&b.speeds).enumerate() {
        if sa.speed != sb.speed || sa.impacts.len() != sb.impacts.len() {
            bail!("the weighted files do not hold the same speeds and injections");
        }
        let reps = paired_replicates(cfg, k, (sa, sb))?;
        // The first evaluation is on the original injections.
        let full = &reps[0];
        // Bootstrap standard error: the spread of the finite replicates.
        let spread = |f: &dyn Fn(&Replicate) -> f64| replicate_spread(reps[1..].iter().map(f));
        for (q, label) in labels.iter().enumerate() {
            out.push(Compared {
                quantity: label.to_string(),
                speed: Some(sa.speed),
                reference: Estimate {
                    mean: value(&full.reference, q),
                    se: spread(&|r| value(&r.reference, q)),
                },
                candidate: Estimate {
                    mean: value(&full.candidate, q),
                    se: spread(&|r| value(&r.candidate, q)),
                },
                paired_se: Some(spread(&|r| value(&r.candidate, q) - value(&r.reference, q))),
            });
        }
    }
    Ok(out)
}

/// The core fits of speed `k` of both weighted files on the original injections (first) and on
/// every paired bootstrap resample.
fn paired_replicates(
    cfg: &Config,
    k: usize,
    (sa, sb): (
        &crate::io::analysis_file::WeightedSpeed,
        &crate::io::analysis_file::WeightedSpeed,
    ),
) -> Result<Vec<Replicate>> {
    let (amin, amax) = (cfg.fit.angle_min, cfg.fit.angle_max);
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
            reps.borrow_mut().push(Replicate {
                reference: fitted(&da, &sa.cell_weights),
                candidate: fitted(&db, &sb.cell_weights),
            });
            0.0
        },
        cfg.fit.bootstrap_resamples,
        cfg.fit.seed ^ ((k as u64) << 8),
    )
    .map_err(|e| anyhow::anyhow!("paired bootstrap at v = {} m/s: {e}", sa.speed))?;
    Ok(reps.into_inner())
}

/// One fitted figure of a fits file.
struct Fitted {
    /// Impact speed (m/s).
    speed: f64,
    quantity: &'static str,
    estimate: Estimate,
}

/// B, exp(mu), sigma of the maximum-likelihood fits to all ejecta, per speed.
fn fitted(f: &FitsFile) -> Vec<Fitted> {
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
                out.push(Fitted {
                    speed: fit.speed,
                    quantity: label,
                    estimate: e,
                });
            }
        }
    }
    out
}

/// The fitted B, exp(mu), sigma of two fits files compared with the errors of independent
/// samples (the figures both files hold, in order).
pub fn compare_fits(a: &FitsFile, b: &FitsFile) -> Vec<Compared> {
    let (pa, pb) = (fitted(a), fitted(b));
    pa.iter()
        .zip(&pb)
        .filter(|(x, y)| x.speed == y.speed && x.quantity == y.quantity)
        .map(|(x, y)| Compared {
            quantity: x.quantity.to_string(),
            speed: Some(x.speed),
            reference: x.estimate,
            candidate: y.estimate,
            paired_se: None,
        })
        .collect()
}

/// What identifies an injection of a plan: (seed, impact speed, impact angle, k), the floats
/// by their bits.
pub type InjectionKey = (u64, u64, u64, u64);

/// The key of an injection.
pub fn injection_key(r: &InjectionRecord) -> InjectionKey {
    (
        r.seed,
        r.result.speed.to_bits(),
        r.result.angle.to_bits(),
        r.k,
    )
}

/// Keep in `a` and `b` only the injections both hold.
pub fn keep_common(a: &mut EjectaFile, b: &mut EjectaFile) {
    let in_a: BTreeSet<_> = a.records.iter().map(injection_key).collect();
    let in_b: BTreeSet<_> = b.records.iter().map(injection_key).collect();
    a.records.retain(|r| in_b.contains(&injection_key(r)));
    b.records.retain(|r| in_a.contains(&injection_key(r)));
}

/// Whether `a` and `b` hold the same injections in the same order.
pub fn same_injections(a: &EjectaFile, b: &EjectaFile) -> bool {
    let ka: Vec<_> = a.records.iter().map(injection_key).collect();
    let kb: Vec<_> = b.records.iter().map(injection_key).collect();
    ka == kb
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
}

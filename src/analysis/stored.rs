//! The fits file's records of the fits: one `StoredFit` per fit, with its method, range,
//! normalisation, goodness of fit and each parameter's bootstrap interval.

use super::fits::{BootSummary, FitKey};
use crate::io::analysis_file::{StoredFit, StoredParam};
use crate::io::h5::Attr;
use crate::stats::FitResult;
use std::collections::BTreeMap;

fn units_of(variable: &str, param: &str) -> &'static str {
    match (variable, param) {
        ("angle", "A") | ("angle", "B") => "deg",
        _ => "1",
    }
}

/// The stored fit `name` of the fit `r` of `variable` ("angle" or "vstar"), with the
/// bootstrap summaries of its parameters (`boot`, by `BOOT` name under `boot_prefix`).
pub fn stored_fit(
    r: &FitResult,
    name: &str,
    variable: &str,
    (k, speed, pop): FitKey,
    boot: &BTreeMap<&str, BootSummary>,
    boot_prefix: &str,
    n_boot: usize,
) -> StoredFit {
    let mut attrs: BTreeMap<String, Attr> = BTreeMap::new();
    let mut put = |n: &str, v: Attr| {
        attrs.insert(n.to_string(), v);
    };
    put("family", r.family.as_str().into());
    put("method", r.method.as_str().into());
    put(
        "variable",
        if variable == "angle" {
            "ejection angle theta_e (deg)"
        } else {
            "v* = v_e / <v_e> (dimensionless)"
        }
        .into(),
    );
    put("range_lo", r.range.0.into());
    put("range_hi", r.range.1.into());
    put(
        "normalisation",
        r.normalisation
            .clone()
            .map(|n| {
                if variable == "angle" && n.contains("fraction") {
                    format!("{n}: fraction of all ejecta per bin, the curve at the bin centres")
                } else if variable == "angle" {
                    format!("{n}: probability per degree")
                } else {
                    format!("{n}: probability per unit v*")
                }
            })
            .unwrap_or_else(|| "none (maximum likelihood on the weighted sample)".into())
            .into(),
    );
    put("weighting", r.weighting.as_str().into());
    put("n_used", (r.n_used as u64).into());
    put("n_effective", r.n_effective.into());
    let g = &r.gof;
    for (n, v) in [
        ("chi2", g.chi2),
        ("chi2_per_dof", g.chi2_per_dof),
        ("log_likelihood", g.log_likelihood),
        ("aic", g.aic),
        ("ks_distance", g.ks_distance),
    ] {
        if let Some(v) = v {
            put(n, v.into());
        }
    }
    if let Some(d) = g.dof {
        put("dof", (d as u64).into());
    }
    put("bootstrap_resamples", (n_boot as u64).into());
    put(
        "bootstrap",
        "whole injections resampled with replacement; 95% percentile interval".into(),
    );
    let per_bin = r
        .normalisation
        .as_deref()
        .is_some_and(|n| n.contains("fraction"));
    let params = r
        .params
        .iter()
        .map(|p| {
            let b = boot
                .get(format!("{boot_prefix}:{}", p.name).as_str())
                .copied()
                .unwrap_or(BootSummary::NAN);
            StoredParam {
                name: p.name.clone(),
                units: if per_bin && p.name == "A" {
                    "1"
                } else {
                    units_of(variable, &p.name)
                }
                .into(),
                value: p.value,
                std_error: p.std_error,
                bootstrap_std_error: b.std_error,
                ci_low: b.ci_low,
                ci_high: b.ci_high,
                derived: p.derived,
            }
        })
        .collect();
    StoredFit {
        speed_index: k,
        speed,
        population: pop.as_str().into(),
        name: name.into(),
        attrs,
        params,
    }
}

/// The group `figures` of one speed and population: ejecta per impact, mean ejection speed and
/// backward fraction (`weighting::figures`), each with its bootstrap interval.
pub fn stored_figures(
    values: [f64; 3],
    (k, speed, pop): FitKey,
    boot: &BTreeMap<&str, BootSummary>,
    n_boot: usize,
) -> StoredFit {
    let mut attrs: BTreeMap<String, Attr> = BTreeMap::new();
    attrs.insert(
        "description".into(),
        "weighted figures, not fits: per_impact = sum over angle cells of the cell weight x the \
         cell's mean number of ejecta of the population per impact; mean_speed and \
         backward_fraction (theta_e > 90 deg) weighted as the histograms are"
            .into(),
    );
    attrs.insert("bootstrap_resamples".into(), (n_boot as u64).into());
    attrs.insert(
        "bootstrap".into(),
        "whole injections resampled with replacement; 95% percentile interval".into(),
    );
    let params = [
        ("per_impact", "1"),
        ("mean_speed", "m/s"),
        ("backward_fraction", "1"),
    ]
    .iter()
    .zip(values)
    .map(|(&(name, units), value)| {
        let b = boot
            .get(format!("figures:{name}").as_str())
            .copied()
            .unwrap_or(BootSummary::NAN);
        StoredParam {
            name: name.into(),
            units: units.into(),
            value,
            std_error: f64::NAN,
            bootstrap_std_error: b.std_error,
            ci_low: b.ci_low,
            ci_high: b.ci_high,
            derived: false,
        }
    })
    .collect();
    StoredFit {
        speed_index: k,
        speed,
        population: pop.as_str().into(),
        name: "figures".into(),
        attrs,
        params,
    }
}

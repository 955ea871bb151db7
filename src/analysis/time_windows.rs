//! The ejection-time windows' fits of `splash fit` (`[weighting] time_windows`, docs/model.md §8.7):
//! for every impact speed and window of a weighted file, the window's bed ejecta's v* and v_z*
//! each fitted with a power law above its fitted cut-off and with the log-normal, gamma, Maxwell
//! and Lévy families on the same values above that cut-off (`stats::tail`), ranked by AIC. The
//! fits are stored beside the others in the fits file as population `time_window_W`, fit
//! `vstar_<family>_tail` / `vzstar_<family>_tail`.

use crate::io::analysis_file::{StoredFit, StoredParam, TimeWindowSample};
use crate::io::h5::Attr;
use crate::stats::tail::{power_law_tail, tail_fits, PowerLawTail};
use crate::stats::FitResult;
use std::collections::BTreeMap;

/// The two variables fitted per window: (name, description, values).
fn variables(s: &TimeWindowSample) -> [(&'static str, &'static str, &[f64]); 2] {
    [
        (
            "vstar",
            "v* = v_e / <v_e> of the window (dimensionless)",
            &s.v_star,
        ),
        (
            "vzstar",
            "v_z* = v_z / <v_z> of the window (dimensionless)",
            &s.vz_star,
        ),
    ]
}

/// The family's part of a fit name: "power law" -> "powerlaw", "log-normal" -> "lognormal".
pub fn family_key(family: &str) -> String {
    family.to_lowercase().replace(['-', ' '], "")
}

/// Every window's tail fits; `speed` gives the impact speed of a speed index. A window whose
/// tail cannot be fitted (too few ejecta) is reported through `warn` and left out.
pub fn fits(
    windows: &[TimeWindowSample],
    speed: impl Fn(usize) -> f64,
    warn: &mut dyn FnMut(String),
) -> Vec<StoredFit> {
    let mut out = Vec::new();
    for s in windows {
        let v = speed(s.speed_index);
        for (var, description, xs) in variables(s) {
            let tail = match power_law_tail(xs, Some(&s.weights)) {
                Ok(t) => t,
                Err(e) => {
                    warn(format!(
                        "v_i = {v} m/s, time window {} ({} to {} s), {var}: {e}",
                        s.window, s.t_lo, s.t_hi
                    ));
                    continue;
                }
            };
            let mut ranked = tail_fits(xs, Some(&s.weights), &tail);
            ranked.sort_by(|a, b| {
                a.gof
                    .aic
                    .unwrap_or(f64::INFINITY)
                    .total_cmp(&b.gof.aic.unwrap_or(f64::INFINITY))
            });
            for (rank, r) in ranked.iter().enumerate() {
                out.push(stored_tail_fit(
                    s,
                    v,
                    (var, description),
                    xs.len(),
                    &tail,
                    (rank, r),
                ));
            }
        }
    }
    out
}

/// The stored fit of the family `r`, ranked `rank` (0 = best) among the families fitted to the
/// tail `tail` of variable `var` (described by `description`) of window `s` (impact speed `v`,
/// `n_window` values).
fn stored_tail_fit(
    s: &TimeWindowSample,
    v: f64,
    (var, description): (&str, &str),
    n_window: usize,
    tail: &PowerLawTail,
    (rank, r): (usize, &FitResult),
) -> StoredFit {
    let mut attrs: BTreeMap<String, Attr> = BTreeMap::new();
    let mut put = |n: &str, a: Attr| {
        attrs.insert(n.into(), a);
    };
    put("family", r.family.as_str().into());
    put(
        "method",
        "maximum likelihood on the weighted values above the power law's cut-off, \
         each family truncated there"
            .into(),
    );
    put("variable", description.into());
    put("population", "bed ejecta".into());
    put("t_lo", s.t_lo.into());
    put("t_hi", s.t_hi.into());
    put(
        "time_units",
        "s since the incident grain's first contact".into(),
    );
    put("range_lo", r.range.0.into());
    put("range_hi", r.range.1.into());
    put("x_min", tail.x_min.into());
    put("tail_fraction", tail.fraction.into());
    put("power_law_ks", tail.ks.into());
    put("n_window", (n_window as u64).into());
    put("n_used", (r.n_used as u64).into());
    put("n_effective", r.n_effective.into());
    put("weighting", r.weighting.as_str().into());
    if let Some(l) = r.gof.log_likelihood {
        put("log_likelihood", l.into());
    }
    if let Some(a) = r.gof.aic {
        put("aic", a.into());
    }
    put("aic_rank", ((rank + 1) as u64).into());
    put(
        "ranking",
        "AIC = 2k - 2 ln L on the same values above x_min (x_min conditioned on, \
         not counted in k), 1 = best"
            .into(),
    );
    let params = r
        .params
        .iter()
        .map(|p| StoredParam {
            name: p.name.clone(),
            units: "1".into(),
            value: p.value,
            std_error: p.std_error,
            bootstrap_std_error: f64::NAN,
            ci_low: p.value - 1.96 * p.std_error,
            ci_high: p.value + 1.96 * p.std_error,
            derived: false,
        })
        .collect();
    StoredFit {
        speed_index: s.speed_index,
        speed: v,
        population: format!("time_window_{}", s.window),
        name: format!("{var}_{}_tail", family_key(&r.family)),
        attrs,
        params,
    }
}

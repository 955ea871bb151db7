//! The weights of the impact-angle cells of one speed, the weighted sample of a population and
//! what is made of it: its histograms of ejection angle and v*, and its figures.

use super::{Bins, Impact, Population, WeightFn};
use crate::stats::Histogram;

/// One ejectum of a weighted sample: what [`weigh`] gives for every ejectum of a population.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedEject {
    /// Ejection angle (deg).
    pub angle: f64,
    /// Ejection speed (m/s).
    pub speed: f64,
    /// Its weight in the superposition.
    pub weight: f64,
}

/// The normalised weights of the angle cells of one speed (sum 1), or an error naming the cell.
pub fn cell_weights(w: &WeightFn, speed: f64, angles: &[f64]) -> Result<Vec<f64>, String> {
    let raw: Vec<f64> = angles
        .iter()
        .map(|&a| {
            w.raw_weight(speed, a).ok_or_else(|| {
                format!("weighting.table has no weight for impact speed {speed} m/s, angle {a} deg")
            })
        })
        .collect::<Result<_, _>>()?;
    let sum: f64 = raw.iter().sum();
    if sum.is_nan() || sum <= 0.0 {
        return Err(format!(
            "weighting: the weights of speed {speed} m/s add up to {sum}; need a positive total"
        ));
    }
    Ok(raw.iter().map(|v| v / sum).collect())
}

/// The weighted ejecta of `pop` among `impacts`: angle, speed and weight of every ejectum.
pub fn weigh(
    impacts: &[&Impact],
    cell_w: &[f64],
    per_injection: bool,
    pop: Population,
) -> Vec<WeightedEject> {
    let mut n = vec![0usize; cell_w.len()];
    for i in impacts {
        n[i.cell] += if per_injection {
            1
        } else {
            i.ejecta.iter().filter(|e| pop.holds(e.is_rebound)).count()
        };
    }
    let mut out = Vec::new();
    for i in impacts {
        let w = cell_w[i.cell] / n[i.cell].max(1) as f64;
        for e in i.ejecta.iter().filter(|e| pop.holds(e.is_rebound)) {
            out.push(WeightedEject {
                angle: e.angle,
                speed: e.speed,
                weight: w,
            });
        }
    }
    out
}

/// The weight and v* of every ejectum of `impacts` in the population "all" (what the weighted
/// file stores per ejectum): impacts in order, each impact's ejecta in order.
pub fn all_samples(
    impacts: &[Impact],
    cell_w: &[f64],
    per_injection: bool,
) -> (Vec<f64>, Vec<f64>) {
    let refs: Vec<&Impact> = impacts.iter().collect();
    let smp = weigh(&refs, cell_w, per_injection, Population::All);
    let mean = mean_speed(&smp);
    smp.iter().map(|x| (x.weight, x.speed / mean)).unzip()
}

/// The figures of one population at one speed that are not fits: ejecta per impact (cell
/// j's mean count Mⱼ / Nⱼ weighted by wⱼ, whatever `per_injection` says), the weighted mean
/// ejection speed (m/s) and the weighted fraction leaving backward (θₑ > 90°), both with the
/// configured weighting, as the histograms use it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// Weighted ejecta of the population per impact.
    pub per_impact: f64,
    /// Weighted mean ejection speed (m/s).
    pub mean_speed: f64,
    /// Weighted fraction with θₑ > 90° (against the incident grain's horizontal motion).
    pub backward_fraction: f64,
}

/// [`Figures`] of `pop` among `impacts`, given `s`, the population's weighted sample as
/// [`weigh`] makes it with the configured `per_injection`, and `mean`, its [`mean_speed`]
/// (both already at hand wherever the histograms are made).
pub fn figures(
    impacts: &[&Impact],
    cell_w: &[f64],
    pop: Population,
    s: &[WeightedEject],
    mean: f64,
) -> Figures {
    // Cells without an impact (possible in a bootstrap resample) drop out, and the weights of
    // the cells present are renormalised.
    let mut n = vec![0usize; cell_w.len()];
    for i in impacts {
        n[i.cell] += 1;
    }
    let w_present: f64 = cell_w
        .iter()
        .zip(&n)
        .filter(|x| *x.1 > 0)
        .map(|x| x.0)
        .sum();
    // Each ejectum weighs w_j / N_j (per injection), summed in the order `weigh` lists them.
    let mut per_impact = 0.0;
    for i in impacts {
        let w = cell_w[i.cell] / n[i.cell] as f64;
        for _ in i.ejecta.iter().filter(|e| pop.holds(e.is_rebound)) {
            per_impact += w;
        }
    }
    let (sw, sb) = s.iter().fold((0.0, 0.0), |(a, b), x| {
        (
            a + x.weight,
            b + if x.angle > 90.0 { x.weight } else { 0.0 },
        )
    });
    Figures {
        per_impact: per_impact / w_present,
        mean_speed: mean,
        backward_fraction: if sw > 0.0 { sb / sw } else { f64::NAN },
    }
}

/// Weighted mean of the speeds (NaN without weight).
pub fn mean_speed(s: &[WeightedEject]) -> f64 {
    let (sw, swv) = s.iter().fold((0.0, 0.0), |(a, b), x| {
        (a + x.weight, b + x.weight * x.speed)
    });
    if sw > 0.0 {
        swv / sw
    } else {
        f64::NAN
    }
}

/// The weighted distributions of one population at one speed.
#[derive(Clone, Debug, PartialEq)]
pub struct Distributions {
    /// Ejection-angle histogram (deg), weighted counts.
    pub angle: Histogram,
    /// v* histogram, weighted counts.
    pub vstar: Histogram,
    /// Weighted mean ejection speed ⟨vₑ⟩ (m/s).
    pub mean_speed: f64,
    /// Angles (deg) of the ejecta.
    pub angles: Vec<f64>,
    /// v* of the ejecta.
    pub vstars: Vec<f64>,
    /// Weights of the ejecta.
    pub weights: Vec<f64>,
}

/// Histograms of angle and v* on the bins `w` for the weighted sample `s`.
pub fn distributions(w: &Bins, s: &[WeightedEject]) -> Distributions {
    let na = (w.angle_max / w.angle_bin_width).round().max(1.0) as usize;
    let nv = (w.vstar_max / w.vstar_bin_width).round().max(1.0) as usize;
    let mut angle = Histogram::uniform(0.0, w.angle_max, na).expect("validated bins");
    let mut vstar = Histogram::uniform(0.0, w.vstar_max, nv).expect("validated bins");
    let mean = mean_speed(s);
    let angles: Vec<f64> = s.iter().map(|x| x.angle).collect();
    let vstars: Vec<f64> = s.iter().map(|x| x.speed / mean).collect();
    let weights: Vec<f64> = s.iter().map(|x| x.weight).collect();
    for i in 0..s.len() {
        angle.fill_weighted(angles[i], weights[i]);
        vstar.fill_weighted(vstars[i], weights[i]);
    }
    Distributions {
        angle,
        vstar,
        mean_speed: mean,
        angles,
        vstars,
        weights,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Weighting;
    use crate::weighting::{Eject, NORM};

    /// An unweighted ejectum (weight 1).
    fn unit(e: &Eject) -> WeightedEject {
        WeightedEject {
            angle: e.angle,
            speed: e.speed,
            weight: 1.0,
        }
    }

    /// The two histograms have the same normalised bins.
    fn assert_same(a: &crate::stats::histogram::Histogram, b: &crate::stats::histogram::Histogram) {
        let (na, nb) = (a.normalised(NORM), b.normalised(NORM));
        // Bin by bin: as many bins on both sides (a zip would stop at the shorter), some.
        assert!(
            !na.is_empty() && na.len() == nb.len(),
            "{} vs {} bins",
            na.len(),
            nb.len()
        );
        for (x, y) in na.iter().zip(&nb) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
    }
    use crate::config::{WeightKind, WeightTable};

    fn impacts() -> Vec<Impact> {
        let mut v = Vec::new();
        let mut x = 0.37f64;
        for k in 0..30 {
            let cell = k % 3;
            let n = (k * 7) % 5;
            let ejecta = (0..n)
                .map(|j| {
                    x = (x * 97.13 + 0.29).fract();
                    Eject {
                        angle: 10.0 + 150.0 * x,
                        speed: 0.1 + x + 0.1 * cell as f64,
                        is_rebound: j == 0,
                    }
                })
                .collect();
            v.push(Impact { cell, ejecta });
        }
        v
    }

    /// [`figures`] with the sample made as the fit stage makes it.
    fn fig(impacts: &[&Impact], cw: &[f64], per_injection: bool, pop: Population) -> Figures {
        let s = weigh(impacts, cw, per_injection, pop);
        figures(impacts, cw, pop, &s, mean_speed(&s))
    }

    #[test]
    fn figures_are_the_weighted_counts_speeds_and_backward_share() {
        let e = |angle: f64, speed: f64, is_rebound: bool| Eject {
            angle,
            speed,
            is_rebound,
        };
        // Cell 0 (weight 0.25): two impacts with 1 and 3 bed ejecta; cell 1 (weight 0.75):
        // one impact with 2 bed ejecta, one of them backward, and a rebound.
        let imp = [
            Impact {
                cell: 0,
                ejecta: vec![e(40.0, 1.0, false)],
            },
            Impact {
                cell: 0,
                ejecta: vec![
                    e(50.0, 1.0, false),
                    e(60.0, 1.0, false),
                    e(70.0, 1.0, false),
                ],
            },
            Impact {
                cell: 1,
                ejecta: vec![
                    e(20.0, 4.0, true),
                    e(120.0, 2.0, false),
                    e(80.0, 2.0, false),
                ],
            },
        ];
        let refs: Vec<&Impact> = imp.iter().collect();
        let cw = [0.25, 0.75];
        let f = fig(&refs, &cw, true, Population::Bed);
        // 0.25 x (1 + 3) / 2 + 0.75 x 2 / 1
        assert!((f.per_impact - 2.0).abs() < 1e-15, "{f:?}");
        // Weights: 0.125 for each of cell 0's four, 0.75 for each of cell 1's two.
        assert!(
            (f.mean_speed - (0.5 * 1.0 + 1.5 * 2.0) / 2.0).abs() < 1e-15,
            "{f:?}"
        );
        assert!((f.backward_fraction - 0.75 / 2.0).abs() < 1e-15, "{f:?}");
        // Per cell: each cell's bed ejecta weigh w_j / M_j; the count per impact does not change.
        let g = fig(&refs, &cw, false, Population::Bed);
        assert!((g.per_impact - 2.0).abs() < 1e-15);
        assert!(
            (g.mean_speed - (0.25 * 1.0 + 0.75 * 2.0)).abs() < 1e-15,
            "{g:?}"
        );
        assert!((g.backward_fraction - 0.375).abs() < 1e-15, "{g:?}");
        // Without cell 1's impact, cell 0 alone: its own mean, 2.
        let only0: Vec<&Impact> = imp.iter().filter(|i| i.cell == 0).collect();
        assert!((fig(&only0, &cw, true, Population::Bed).per_impact - 2.0).abs() < 1e-15);
        let r = fig(&refs, &cw, true, Population::Rebound);
        assert!((r.per_impact - 0.75).abs() < 1e-15 && r.mean_speed == 4.0);
        assert_eq!(r.backward_fraction, 0.0);
    }

    #[test]
    fn single_cell_equals_that_cells_histogram() {
        let w = Weighting::default();
        let all = impacts();
        let one: Vec<&Impact> = all.iter().filter(|i| i.cell == 1).collect();
        let cw = cell_weights(&WeightFn::of(&w), 2.0, &[40.0]).unwrap();
        let re: Vec<Impact> = one
            .iter()
            .map(|i| Impact {
                cell: 0,
                ejecta: i.ejecta.clone(),
            })
            .collect();
        let refs: Vec<&Impact> = re.iter().collect();
        let d = distributions(&Bins::of(&w), &weigh(&refs, &cw, true, Population::All));
        let raw: Vec<WeightedEject> = one.iter().flat_map(|i| i.ejecta.iter().map(unit)).collect();
        let r = distributions(&Bins::of(&w), &raw);
        assert_same(&d.angle, &r.angle);
        assert_same(&d.vstar, &r.vstar);
    }

    #[test]
    fn uniform_weights_equal_the_pooled_histogram() {
        // Equal weights and equal injections per cell: per-injection weighting is pooling.
        let w = Weighting {
            kind: WeightKind::Table,
            table: WeightTable {
                speeds: vec![2.0],
                angles: vec![10.0, 20.0, 30.0],
                weights: vec![vec![3.0, 3.0, 3.0]],
            },
            ..Weighting::default()
        };
        let all = impacts();
        let refs: Vec<&Impact> = all.iter().collect();
        let cw = cell_weights(&WeightFn::of(&w), 2.0, &[10.0, 20.0, 30.0]).unwrap();
        let d = distributions(&Bins::of(&w), &weigh(&refs, &cw, true, Population::Bed));
        let raw: Vec<WeightedEject> = all
            .iter()
            .flat_map(|i| i.ejecta.iter().filter(|e| !e.is_rebound))
            .map(unit)
            .collect();
        let r = distributions(&Bins::of(&w), &raw);
        assert!((d.mean_speed - r.mean_speed).abs() < 1e-12);
        assert_same(&d.angle, &r.angle);
    }

    #[test]
    fn independent_joint_table_equals_the_product_form() {
        let angles = [10.0, 20.0, 30.0];
        let speeds = [1.5, 2.0];
        let expo = Weighting::default();
        let g = [0.3, 2.5];
        let table = Weighting {
            kind: WeightKind::Table,
            table: WeightTable {
                speeds: speeds.to_vec(),
                angles: angles.to_vec(),
                weights: g
                    .iter()
                    .map(|gs| {
                        angles
                            .iter()
                            .map(|&a| gs * (-a / 36.3f64).exp() / 7.4)
                            .collect()
                    })
                    .collect(),
            },
            ..Weighting::default()
        };
        let all = impacts();
        let refs: Vec<&Impact> = all.iter().collect();
        for &s in &speeds {
            let a = cell_weights(&WeightFn::of(&expo), s, &angles).unwrap();
            let b = cell_weights(&WeightFn::of(&table), s, &angles).unwrap();
            assert_eq!((a.len(), b.len()), (angles.len(), angles.len()));
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-14);
            }
            for per in [true, false] {
                let da = distributions(&Bins::of(&expo), &weigh(&refs, &a, per, Population::All));
                let db = distributions(&Bins::of(&table), &weigh(&refs, &b, per, Population::All));
                assert_eq!(da.angle.counts().len(), db.angle.counts().len());
                assert!(da.angle.total_weight() > 0.0);
                for (x, y) in da.angle.counts().iter().zip(db.angle.counts()) {
                    assert!((x - y).abs() < 1e-12);
                }
            }
        }
        assert!(cell_weights(&WeightFn::of(&table), 3.0, &angles)
            .unwrap_err()
            .contains("weighting.table"));
    }
}

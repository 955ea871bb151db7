//! The shares of the fast grains in ejection-angle bands (`weighting::fast_angle_shares`), on
//! constructed ejecta whose shares are known analytically.
//!
//! Two impact-angle cells of weights 0.25 and 0.75, 400 injections each. Rebounds: in cell 0
//! they leave at 20° with speeds on a grid in (0, 1) m/s, in cell 1 at 40° with speeds in
//! (1, 2) m/s; the weighted rebounds are 25 % slow at 20° and 75 % fast at 40°, so the share of
//! the rebounds faster than the speed quantile q at 5°–30° is max(0.25 − q, 0) / (1 − q), and
//! at 30°–50° min(0.75 / (1 − q), 1). Bed ejecta: one per injection of cell 0 at 45° with
//! speeds in (1, 2), alternately 1 and 5 per injection of cell 1 (3 on average) at 10° with
//! speeds in (0, 1); weighted per injection, cell 0 holds 0.25 / (0.25 + 0.75 × 3) = 10 % of
//! the bed ejecta, all of them fast, so the share at 30°–50° is min(0.1 / (1 − q), 1) and at
//! 5°–30° the rest. Pooling the ejecta without the weights, or normalising each cell, would
//! give other numbers.

use splash::config::Weighting;
use splash::weighting::{fast_angle_shares, AngleBand, Eject, Impact, Population};

const N: usize = 400;

fn impacts() -> Vec<Impact> {
    let mut v = Vec::new();
    for cell in 0..2 {
        for i in 0..N {
            let x = (i as f64 + 0.5) / N as f64;
            let mut ejecta = vec![Eject {
                angle: if cell == 0 { 20.0 } else { 40.0 },
                speed: if cell == 0 { x } else { 1.0 + x },
                is_rebound: true,
            }];
            let n_bed = if cell == 0 || i % 2 == 0 { 1 } else { 5 };
            for j in 0..n_bed {
                let y = (i as f64 + (j as f64 + 0.5) / n_bed as f64) / N as f64;
                ejecta.push(Eject {
                    angle: if cell == 0 { 45.0 } else { 10.0 },
                    speed: if cell == 0 { 1.0 + y } else { y },
                    is_rebound: false,
                });
            }
            v.push(Impact { cell, ejecta });
        }
    }
    v
}

const BANDS: [AngleBand; 2] = [
    AngleBand { lo: 5.0, hi: 30.0 },
    AngleBand { lo: 30.0, hi: 50.0 },
];
const Q: [f64; 6] = [0.0, 0.1, 0.5, 0.75, 0.85, 0.95];

#[test]
fn shares_of_the_fast_grains_are_the_analytic_ones() {
    let imp = impacts();
    let cw = [0.25, 0.75];
    let w = Weighting::default();
    let rebound = fast_angle_shares(
        &imp,
        &cw,
        w.per_injection,
        Population::Rebound,
        &BANDS,
        &Q,
        100,
        3,
    )
    .unwrap();
    let bed = fast_angle_shares(
        &imp,
        &cw,
        w.per_injection,
        Population::Bed,
        &BANDS,
        &Q,
        100,
        3,
    )
    .unwrap();
    for (k, &q) in Q.iter().enumerate() {
        let r_shallow = (0.25 - q).max(0.0) / (1.0 - q);
        let b_deep = (0.1 / (1.0 - q)).min(1.0);
        for (got, want, what) in [
            (rebound.share[0][k], r_shallow, "rebound 5-30"),
            (rebound.share[1][k], 1.0 - r_shallow, "rebound 30-50"),
            (bed.share[0][k], 1.0 - b_deep, "bed 5-30"),
            (bed.share[1][k], b_deep, "bed 30-50"),
        ] {
            assert!(
                (got - want).abs() < 0.01,
                "{what} at q = {q}: {got}, analytically {want}"
            );
        }
        // The cut is the weighted speed quantile: 25 % of the rebounds are below 1 m/s.
        if q > 0.0 {
            let want = if q <= 0.25 {
                q / 0.25
            } else {
                1.0 + (q - 0.25) / 0.75
            };
            assert!(
                (rebound.speed_cut[k] - want).abs() < 0.01,
                "rebound speed cut at q = {q}: {} m/s, analytically {want}",
                rebound.speed_cut[k]
            );
        }
        // Every band holds its estimate.
        for s in [&rebound, &bed] {
            for b in 0..2 {
                assert!(
                    s.ci_low[b][k] <= s.share[b][k] + 1e-12
                        && s.share[b][k] <= s.ci_high[b][k] + 1e-12,
                    "band [{}, {}] does not hold {} at q = {q}",
                    s.ci_low[b][k],
                    s.ci_high[b][k],
                    s.share[b][k]
                );
            }
        }
    }
    // At q = 0 the rebounds' share at 5-30 is cell 0's weight in every resample (one rebound
    // per injection, cells renormalised): a band of zero width. The bed share at q = 0 moves
    // with the resampled counts of cell 1 (1 or 5 per injection): a band of finite width.
    assert!((rebound.ci_high[0][0] - rebound.ci_low[0][0]).abs() < 1e-12);
    assert!((rebound.ci_low[0][0] - 0.25).abs() < 1e-12);
    assert!(
        bed.ci_high[1][0] - bed.ci_low[1][0] > 1e-3,
        "{:?}",
        bed.ci_low
    );
    // At q = 0.95 every resample's fast bed ejecta are cell 0's at 45 deg.
    assert_eq!((bed.ci_low[1][5], bed.ci_high[1][5]), (1.0, 1.0));
    assert_eq!(rebound.n_resamples, 100);
    // Cell weights matter: with equal cells the fast rebound share at 5-30 for q = 0.1 is
    // (0.5 - 0.1) / 0.9.
    let eq = fast_angle_shares(
        &imp,
        &[0.5, 0.5],
        w.per_injection,
        Population::Rebound,
        &BANDS,
        &[0.1],
        10,
        3,
    )
    .unwrap();
    assert!((eq.share[0][0] - 0.4 / 0.9).abs() < 0.01, "{:?}", eq.share);
}

#[test]
fn bad_quantiles_and_bands_are_refused() {
    let imp = impacts();
    let w = Weighting::default();
    let cw = [0.25, 0.75];
    let e = fast_angle_shares(
        &imp,
        &cw,
        w.per_injection,
        Population::Bed,
        &BANDS,
        &[1.0],
        10,
        1,
    );
    assert!(e.unwrap_err().contains("quantile"));
    let bad = [AngleBand { lo: 50.0, hi: 30.0 }];
    let e = fast_angle_shares(&imp, &cw, w.per_injection, Population::Bed, &bad, &Q, 10, 1);
    assert!(e.unwrap_err().contains("band"));
}

//! Ranking of speed families by AIC on data drawn from each family, and the group bootstrap.

use crate::stats::distributions::{
    standard_normal, ContinuousDistribution, Gamma, Levy, LogNormal, Maxwell,
};
use crate::stats::{bootstrap_groups, rank_speed_fits};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn top(xs: &[f64]) -> Vec<String> {
    let ranked = rank_speed_fits(xs, None).unwrap();
    assert_eq!(ranked.len(), 4);
    for w in ranked.windows(2) {
        assert!(w[0].gof.aic.unwrap() <= w[1].gof.aic.unwrap());
    }
    // KS always; χ² whenever the fitted model spreads over enough bins (always for the best).
    assert!(ranked.iter().all(|r| r.gof.ks_distance.is_some()));
    assert!(ranked[0].gof.chi2_per_dof.unwrap() < 2.0);
    ranked.into_iter().map(|r| r.family).collect()
}

#[test]
fn each_family_ranks_first_on_its_own_data() {
    let n = 2000;
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let cases: Vec<(&str, Vec<f64>)> = vec![
        (
            "log-normal",
            LogNormal::density(0.919f64.ln(), 0.668)
                .unwrap()
                .sample_n(&mut rng, n),
        ),
        ("gamma", Gamma::new(2.0, 0.5).unwrap().sample_n(&mut rng, n)),
        ("Maxwell", Maxwell::new(0.6).unwrap().sample_n(&mut rng, n)),
        ("Levy", Levy::new(0.0, 0.5).unwrap().sample_n(&mut rng, n)),
    ];
    for (family, xs) in cases {
        let order = top(&xs);
        assert_eq!(order[0], family, "data from {family}: ranking {order:?}");
    }
}

#[test]
fn group_bootstrap_se_matches_analytic_and_is_deterministic() {
    // 200 groups of 10: a group effect plus individual noise.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let groups: Vec<Vec<f64>> = (0..200)
        .map(|_| {
            let u = standard_normal(&mut rng);
            (0..10).map(|_| u + standard_normal(&mut rng)).collect()
        })
        .collect();
    let mean = |gs: &[&Vec<f64>]| {
        let (s, n) = gs.iter().fold((0.0, 0usize), |(s, n), g| {
            (s + g.iter().sum::<f64>(), n + g.len())
        });
        s / n as f64
    };
    let b = bootstrap_groups(&groups, mean, 2000, 42).unwrap();
    // Analytic SE of the mean of equal-size groups: sd(group means) / sqrt(G).
    let gm: Vec<f64> = groups
        .iter()
        .map(|g| g.iter().sum::<f64>() / 10.0)
        .collect();
    let m = gm.iter().sum::<f64>() / 200.0;
    let sd = (gm.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 199.0).sqrt();
    let se = sd / 200f64.sqrt();
    assert!(
        (b.std_error - se).abs() < 0.2 * se,
        "bootstrap {} vs {se}",
        b.std_error
    );
    assert!((b.estimate - m).abs() < 1e-12);
    assert!(b.ci_low < b.estimate && b.estimate < b.ci_high);
    assert_eq!(b.n_replicates, 2000);
    // Ignoring the grouping underestimates the SE; the group bootstrap does not.
    let all: Vec<f64> = groups.iter().flatten().copied().collect();
    let sd_all = (all.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 1999.0).sqrt();
    assert!(b.std_error > 1.5 * sd_all / 2000f64.sqrt());

    let again = bootstrap_groups(&groups, mean, 2000, 42).unwrap();
    assert_eq!(b, again);
    let other = bootstrap_groups(&groups, mean, 2000, 43).unwrap();
    assert_ne!(b.replicates, other.replicates);
}

//! Figures of several groups (beds, say) side by side: Pearson's correlation coefficient and its
//! two-sided 5 % critical value, and the spread between the groups against the error within one.

use super::Estimate;

/// Pearson's correlation coefficient (NaN for fewer than 3 finite pairs or no spread).
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let p: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = p.len() as f64;
    if p.len() < 3 {
        return f64::NAN;
    }
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let syy: f64 = p.iter().map(|q| (q.1 - my).powi(2)).sum();
    sxy / (sxx * syy).sqrt()
}

/// The two-sided 5 % critical value of |r| for n pairs (Student's t with n − 2 degrees of
/// freedom, t from a short table of the 97.5 % quantiles).
pub fn r_critical(n: usize) -> f64 {
    const T975: [f64; 10] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    ];
    if n < 3 {
        return f64::NAN;
    }
    let df = n - 2;
    let t = if df <= T975.len() { T975[df - 1] } else { 1.96 };
    t / (t * t + df as f64).sqrt()
}

/// The spread of one figure over groups against the error within a group.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// Mean over the groups.
    pub mean: f64,
    /// Standard deviation of the groups' values.
    pub sd: f64,
    /// The groups' mean standard error (the spread within a group).
    pub se: f64,
    /// χ²/dof of the groups' values about their inverse-variance weighted mean (about 1 if the
    /// groups differed only by sampling).
    pub chi2_per_dof: f64,
}

/// The [`Spread`] of the finite values among `v` (each a value with its standard error); NaN
/// for fewer than 2.
pub fn spread(v: &[Estimate]) -> Spread {
    let x: Vec<&Estimate> = v.iter().filter(|x| x.mean.is_finite()).collect();
    let n = x.len() as f64;
    if x.len() < 2 {
        return Spread {
            mean: f64::NAN,
            sd: f64::NAN,
            se: f64::NAN,
            chi2_per_dof: f64::NAN,
        };
    }
    let mean = x.iter().map(|a| a.mean).sum::<f64>() / n;
    let sd = (x.iter().map(|a| (a.mean - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let se = x.iter().map(|a| a.se).sum::<f64>() / n;
    let w: Vec<f64> = x.iter().map(|a| 1.0 / (a.se * a.se)).collect();
    let wm = x.iter().zip(&w).map(|(a, w)| a.mean * w).sum::<f64>() / w.iter().sum::<f64>();
    let chi2 = x
        .iter()
        .map(|a| ((a.mean - wm) / a.se).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    Spread {
        mean,
        sd,
        se,
        chi2_per_dof: chi2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_and_its_critical_value() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert!((pearson(&x, &[2.0, 4.0, 6.0, 8.0]) - 1.0).abs() < 1e-15);
        assert!((pearson(&x, &[8.0, 6.0, 4.0, 2.0]) + 1.0).abs() < 1e-15);
        assert!(pearson(&x, &[1.0, 1.0, 1.0, 1.0]).is_nan());
        // 8 beds: df 6, t = 2.447, r = 0.707 (the tabulated critical value).
        assert!((r_critical(8) - 0.7067).abs() < 1e-3);
    }

    #[test]
    fn spread_of_groups_that_differ_only_by_their_errors() {
        let v = |mean: f64| Estimate { mean, se: 1.0 };
        let s = spread(&[v(9.0), v(10.0), v(11.0)]);
        assert_eq!((s.mean, s.sd, s.se), (10.0, 1.0, 1.0));
        assert!((s.chi2_per_dof - 1.0).abs() < 1e-15);
    }
}

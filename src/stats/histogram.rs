//! Fixed-edge weighted histograms: filling with f64 weights, the sum of squared weights per bin
//! (for Poisson-type errors), under/overflow, normalisations with a storable name, and pooling,
//! scaling and adding histograms with identical edges.
//!
//! Normalisations divide by the in-range total weight (under- and overflow are kept separately
//! and are not part of the total), so a density integrates to 1 over the histogram range and
//! fractions sum to 1.

use super::{Result, StatsError};

/// How bin contents are normalised. [`Normalisation::as_str`] gives the name files store.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Normalisation {
    /// Raw weighted counts (sum of weights per bin).
    Counts,
    /// Probability density: count / (total weight × bin width), e.g. per degree or per unit v*.
    Density,
    /// Fraction of the total weight per bin (sums to 1).
    Fraction,
    /// Percent of the total weight per bin (sums to 100).
    Percent,
}

impl Normalisation {
    /// The stored name: "counts", "probability density", "fraction per bin", "percent per bin".
    pub fn as_str(&self) -> &'static str {
        match self {
            Normalisation::Counts => "counts",
            Normalisation::Density => "probability density",
            Normalisation::Fraction => "fraction per bin",
            Normalisation::Percent => "percent per bin",
        }
    }
    /// Inverse of [`Normalisation::as_str`].
    pub fn parse(s: &str) -> Option<Self> {
        [
            Normalisation::Counts,
            Normalisation::Density,
            Normalisation::Fraction,
            Normalisation::Percent,
        ]
        .into_iter()
        .find(|n| n.as_str() == s)
    }
}

impl std::fmt::Display for Normalisation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A weighted histogram on fixed, strictly increasing edges. Bin i is [edges[i], edges[i+1]);
/// the last bin also holds x == last edge.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    edges: Vec<f64>,
    sum_w: Vec<f64>,
    sum_w2: Vec<f64>,
    entries: u64,
    underflow: f64,
    overflow: f64,
}

impl Histogram {
    /// A histogram on the given edges (at least 2, finite, strictly increasing).
    pub fn new(edges: Vec<f64>) -> Result<Self> {
        if edges.len() < 2 {
            return Err(StatsError::Invalid(
                "a histogram needs at least 2 edges".into(),
            ));
        }
        if edges.iter().any(|e| !e.is_finite()) || edges.windows(2).any(|w| w[1] <= w[0]) {
            return Err(StatsError::Invalid(
                "histogram edges must be finite and strictly increasing".into(),
            ));
        }
        let n = edges.len() - 1;
        Ok(Histogram {
            edges,
            sum_w: vec![0.0; n],
            sum_w2: vec![0.0; n],
            entries: 0,
            underflow: 0.0,
            overflow: 0.0,
        })
    }

    /// `n` equal bins on [lo, hi].
    pub fn uniform(lo: f64, hi: f64, n: usize) -> Result<Self> {
        if n == 0 || !(hi > lo) {
            return Err(StatsError::Invalid(format!(
                "uniform bins need n > 0 and lo < hi (n = {n}, [{lo}, {hi}])"
            )));
        }
        let w = (hi - lo) / n as f64;
        let mut edges: Vec<f64> = (0..=n).map(|i| lo + i as f64 * w).collect();
        edges[n] = hi;
        Self::new(edges)
    }

    /// The bin edges.
    pub fn edges(&self) -> &[f64] {
        &self.edges
    }
    /// Number of bins.
    pub fn n_bins(&self) -> usize {
        self.sum_w.len()
    }
    /// Bin centres.
    pub fn centres(&self) -> Vec<f64> {
        self.edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
    }
    /// Bin widths.
    pub fn widths(&self) -> Vec<f64> {
        self.edges.windows(2).map(|w| w[1] - w[0]).collect()
    }
    /// Sum of weights per bin.
    pub fn counts(&self) -> &[f64] {
        &self.sum_w
    }
    /// Sum of squared weights per bin.
    pub fn sum_w2(&self) -> &[f64] {
        &self.sum_w2
    }
    /// Number of fill calls (including under/overflow).
    pub fn entries(&self) -> u64 {
        self.entries
    }
    /// Weight below the first edge.
    pub fn underflow(&self) -> f64 {
        self.underflow
    }
    /// Weight above the last edge.
    pub fn overflow(&self) -> f64 {
        self.overflow
    }
    /// In-range total weight (the normalisation denominator).
    pub fn total_weight(&self) -> f64 {
        self.sum_w.iter().sum()
    }
    /// In-range total of squared weights.
    pub fn total_w2(&self) -> f64 {
        self.sum_w2.iter().sum()
    }
    /// Kish effective number of entries (Σw)² / Σw², in range.
    pub fn effective_entries(&self) -> f64 {
        let w2 = self.total_w2();
        if w2 > 0.0 {
            self.total_weight().powi(2) / w2
        } else {
            0.0
        }
    }

    /// The bin holding x, if in range.
    pub fn bin_of(&self, x: f64) -> Option<usize> {
        let n = self.n_bins();
        if !(x >= self.edges[0] && x <= self.edges[n]) {
            return None;
        }
        // First edge strictly greater than x, minus one.
        let i = self.edges.partition_point(|&e| e <= x);
        Some(i.saturating_sub(1).min(n - 1))
    }

    /// Add x with weight 1.
    pub fn fill(&mut self, x: f64) {
        self.fill_weighted(x, 1.0);
    }

    /// Add x with weight w. NaN values are ignored.
    pub fn fill_weighted(&mut self, x: f64, w: f64) {
        if x.is_nan() {
            return;
        }
        self.entries += 1;
        match self.bin_of(x) {
            Some(i) => {
                self.sum_w[i] += w;
                self.sum_w2[i] += w * w;
            }
            None if x < self.edges[0] => self.underflow += w,
            None => self.overflow += w,
        }
    }

    /// Fill from values with optional per-value weights (same length).
    pub fn fill_all(&mut self, values: &[f64], weights: Option<&[f64]>) -> Result<()> {
        match weights {
            Some(w) if w.len() != values.len() => Err(StatsError::Invalid(format!(
                "{} values but {} weights",
                values.len(),
                w.len()
            ))),
            Some(w) => {
                values
                    .iter()
                    .zip(w)
                    .for_each(|(&x, &wi)| self.fill_weighted(x, wi));
                Ok(())
            }
            None => {
                values.iter().for_each(|&x| self.fill(x));
                Ok(())
            }
        }
    }

    /// Factor that turns bin i's weighted count into its normalised value.
    pub fn norm_factor(&self, norm: Normalisation, i: usize) -> f64 {
        let total = self.total_weight();
        match norm {
            Normalisation::Counts => 1.0,
            Normalisation::Density => 1.0 / (total * (self.edges[i + 1] - self.edges[i])),
            Normalisation::Fraction => 1.0 / total,
            Normalisation::Percent => 100.0 / total,
        }
    }

    /// Normalised bin values.
    pub fn normalised(&self, norm: Normalisation) -> Vec<f64> {
        (0..self.n_bins())
            .map(|i| self.sum_w[i] * self.norm_factor(norm, i))
            .collect()
    }

    /// Poisson-type errors of the normalised values, sqrt(Σw²) × factor (the uncertainty of the
    /// total is neglected).
    pub fn errors(&self, norm: Normalisation) -> Vec<f64> {
        (0..self.n_bins())
            .map(|i| self.sum_w2[i].sqrt() * self.norm_factor(norm, i))
            .collect()
    }

    fn check_same_edges(&self, other: &Histogram) -> Result<()> {
        if self.edges != other.edges {
            return Err(StatsError::Invalid(
                "histograms have different edges".into(),
            ));
        }
        Ok(())
    }

    /// Multiply every weight by f (Σw × f, Σw² × f²).
    pub fn scale(&mut self, f: f64) {
        self.sum_w.iter_mut().for_each(|v| *v *= f);
        self.sum_w2.iter_mut().for_each(|v| *v *= f * f);
        self.underflow *= f;
        self.overflow *= f;
    }

    /// Add another histogram with identical edges, bin by bin.
    pub fn add(&mut self, other: &Histogram) -> Result<()> {
        self.add_scaled(other, 1.0)
    }

    /// Add `f` × another histogram with identical edges (weights scaled by f).
    pub fn add_scaled(&mut self, other: &Histogram, f: f64) -> Result<()> {
        self.check_same_edges(other)?;
        for i in 0..self.n_bins() {
            self.sum_w[i] += f * other.sum_w[i];
            self.sum_w2[i] += f * f * other.sum_w2[i];
        }
        self.entries += other.entries;
        self.underflow += f * other.underflow;
        self.overflow += f * other.overflow;
        Ok(())
    }

    /// Pool histograms with identical edges, each scaled by its weight (e.g. the weights
    /// f(θ_i) of docs/model.md §7 over the impact-angle cells).
    pub fn pool<'a, I>(parts: I) -> Result<Histogram>
    where
        I: IntoIterator<Item = (&'a Histogram, f64)>,
    {
        let mut it = parts.into_iter();
        let (first, w0) = it
            .next()
            .ok_or_else(|| StatsError::Invalid("nothing to pool".into()))?;
        let mut out = Histogram::new(first.edges.clone())?;
        out.add_scaled(first, w0)?;
        for (h, w) in it {
            out.add_scaled(h, w)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_hist() -> Histogram {
        let mut h = Histogram::new(vec![0.0, 1.0, 3.0, 4.0, 8.0]).unwrap();
        for (i, x) in [0.5, 1.5, 2.5, 3.5, 7.9, 8.0, 0.0, 2.0].iter().enumerate() {
            h.fill_weighted(*x, 0.5 + i as f64 * 0.25);
        }
        h.fill(-1.0);
        h.fill(9.0);
        h
    }

    #[test]
    fn normalisations_integrate_and_sum() {
        let h = sample_hist();
        let d = h.normalised(Normalisation::Density);
        let integral: f64 = d.iter().zip(h.widths()).map(|(v, w)| v * w).sum();
        assert!((integral - 1.0).abs() < 1e-12);
        let f: f64 = h.normalised(Normalisation::Fraction).iter().sum();
        assert!((f - 1.0).abs() < 1e-12);
        let p: f64 = h.normalised(Normalisation::Percent).iter().sum();
        assert!((p - 100.0).abs() < 1e-10);
        assert_eq!(h.underflow(), 1.0);
        assert_eq!(h.overflow(), 1.0);
        assert_eq!(h.entries(), 10);
        for n in [
            Normalisation::Counts,
            Normalisation::Density,
            Normalisation::Fraction,
            Normalisation::Percent,
        ] {
            assert_eq!(Normalisation::parse(n.as_str()), Some(n));
        }
    }

    #[test]
    fn binning_edges() {
        let h = Histogram::uniform(0.0, 90.0, 18).unwrap();
        assert_eq!(h.bin_of(0.0), Some(0));
        assert_eq!(h.bin_of(5.0), Some(1));
        assert_eq!(h.bin_of(90.0), Some(17));
        assert_eq!(h.bin_of(90.1), None);
        assert_eq!(h.bin_of(-0.1), None);
        assert!(Histogram::new(vec![0.0, 0.0, 1.0]).is_err());
    }

    #[test]
    fn pool_scale_add() {
        let a = sample_hist();
        let mut b = a.clone();
        b.scale(2.0);
        assert!((b.total_weight() - 2.0 * a.total_weight()).abs() < 1e-12);
        assert!((b.total_w2() - 4.0 * a.total_w2()).abs() < 1e-12);
        let p = Histogram::pool([(&a, 1.0), (&a, 2.0)]).unwrap();
        let mut c = a.clone();
        c.add(&b).unwrap();
        assert_eq!(p.counts().len(), c.counts().len());
        assert!(p.total_weight() > 0.0);
        for (x, y) in p.counts().iter().zip(c.counts()) {
            assert!((x - y).abs() < 1e-12);
        }
        // Normalised shape is unchanged by pooling copies of one histogram.
        for (x, y) in p
            .normalised(Normalisation::Density)
            .iter()
            .zip(a.normalised(Normalisation::Density))
        {
            assert!((x - y).abs() < 1e-12);
        }
        let other = Histogram::uniform(0.0, 8.0, 4).unwrap();
        assert!(c.add(&other).is_err());
    }
}

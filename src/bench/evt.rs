//! Extreme values of the flight's response time from its block maxima
//! (docs/design/timing.md, "Extreme values"): first an independence check
//! of the series, then a generalized-extreme-value (GEV) fit by
//! probability-weighted moments (Hosking, Wallis & Wood 1985), then the
//! probability that a block's — and so a period's — response exceeds the
//! period, beside what the blocks themselves show. Where a precondition
//! fails the answer is why, not a number.

use msgs::timing::BlockMaxima;
use serde::{Deserialize, Serialize};

/// Fewer blocks than this give no fit (the third moment of 50 values is noise).
pub const MIN_BLOCKS: usize = 50;
/// Lags of the independence check.
pub const LAGS: usize = 10;

/// Ljung–Box on the series' ranks: Q = n(n+2) Σ_{k≤h} ρ_k² / (n−k), against
/// χ²(h) at 5 %. Ranks, because a heavy tail's few outliers would make the
/// values' autocorrelation say more about them than about the series.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Independence {
    pub lags: usize,
    pub q: f64,
    /// The ranks' autocorrelation one block, `lags` blocks and a minute
    /// (60 blocks) apart, where the series is that long: (lag, ρ).
    pub rho: Vec<(usize, f64)>,
    /// χ²(lags) at 5 % (Wilson–Hilferty).
    pub critical: f64,
    pub independent: bool,
}

/// A GEV in Hosking's parameters: F(x) = exp(−(1 − k(x−µ)/σ)^{1/k});
/// `shape` k > 0 has an upper bound, k < 0 a heavy tail, k = 0 is Gumbel.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Gev {
    pub location: f64,
    pub scale: f64,
    pub shape: f64,
}

/// What the extreme-value step gave: the check, and the fit with its
/// estimate where the check passed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Evt {
    pub blocks: usize,
    pub block_periods: u64,
    pub period_us: f64,
    pub independence: Option<Independence>,
    /// Blocks whose largest response exceeded the period.
    pub blocks_over: usize,
    pub fit: Option<Gev>,
    /// Kolmogorov–Smirnov distance of the fit to the blocks.
    pub ks_distance: Option<f64>,
    /// P(a block's largest response > the period) from the fit.
    pub p_block: Option<f64>,
    /// 1 − (1 − p_block)^{1/block_periods}: per period, blocks independent.
    pub p_period: Option<f64>,
    /// Why there is no estimate (None: there is one).
    pub none_because: Option<String>,
}

fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        // Ties share their mean rank.
        let j = (i..idx.len()).take_while(|&j| x[idx[j]] == x[idx[i]]).last().unwrap_or(i);
        let mean = (i + j) as f64 / 2.0 + 1.0;
        idx[i..=j].iter().for_each(|&k| r[k] = mean);
        i = j + 1;
    }
    r
}

/// χ²(df) quantile at 95 % (Wilson–Hilferty, within 0.1 % at df ≥ 5).
fn chi2_95(df: usize) -> f64 {
    let d = df as f64;
    let a = 2.0 / (9.0 * d);
    d * (1.0 - a + 1.644_853_6 * a.sqrt()).powi(3)
}

/// The Ljung–Box check on the ranks of `x`; None for fewer than 2·lags values.
pub fn ljung_box_ranks(x: &[f64], lags: usize) -> Option<Independence> {
    let n = x.len();
    if n < 2 * lags || lags == 0 {
        return None;
    }
    let r = ranks(x);
    let mean = r.iter().sum::<f64>() / n as f64;
    let d: Vec<f64> = r.iter().map(|v| v - mean).collect();
    let var: f64 = d.iter().map(|v| v * v).sum();
    if var == 0.0 {
        return None;
    }
    let rho_at = |k: usize| d.iter().zip(&d[k..]).map(|(a, b)| a * b).sum::<f64>() / var;
    let q = (1..=lags).map(|k| rho_at(k).powi(2) / (n - k) as f64).sum::<f64>() * (n * (n + 2)) as f64;
    let critical = chi2_95(lags);
    let rho = [1, lags, 60].into_iter().filter(|&k| k < n / 2).map(|k| (k, rho_at(k))).collect();
    Some(Independence { lags, q, rho, critical, independent: q <= critical })
}

impl Gev {
    /// The PWM fit (Hosking, Wallis & Wood 1985, Eqs. 12-15, the shape by
    /// their rational approximation); None when the moments admit no GEV.
    pub fn fit(x: &[f64]) -> Option<Gev> {
        let n = x.len();
        if n < 3 {
            return None;
        }
        let mut s = x.to_vec();
        s.sort_by(f64::total_cmp);
        let nf = n as f64;
        let (mut b0, mut b1, mut b2) = (0.0, 0.0, 0.0);
        for (j, v) in s.iter().enumerate() {
            let j = j as f64;
            b0 += v;
            b1 += v * j / (nf - 1.0);
            b2 += v * j * (j - 1.0) / ((nf - 1.0) * (nf - 2.0));
        }
        (b0, b1, b2) = (b0 / nf, b1 / nf, b2 / nf);
        let c = (2.0 * b1 - b0) / (3.0 * b2 - b0) - 2f64.ln() / 3f64.ln();
        let k = 7.8590 * c + 2.9554 * c * c;
        let l2 = 2.0 * b1 - b0;
        if !c.is_finite() || !(l2 > 0.0) || k <= -1.0 {
            return None;
        }
        if k.abs() < 1e-6 {
            let scale = l2 / 2f64.ln();
            return Some(Gev { location: b0 - 0.577_215_664_9 * scale, scale, shape: 0.0 });
        }
        let g = libm::tgamma(1.0 + k);
        let scale = l2 * k / (g * (1.0 - 2f64.powf(-k)));
        Some(Gev { location: b0 + scale * (g - 1.0) / k, scale, shape: k }).filter(|f| f.scale > 0.0)
    }

    pub fn cdf(&self, x: f64) -> f64 {
        let z = (x - self.location) / self.scale;
        if self.shape == 0.0 {
            return (-(-z).exp()).exp();
        }
        let t = 1.0 - self.shape * z;
        if t <= 0.0 {
            // Past the upper bound (k > 0) or below the lower one (k < 0).
            return if self.shape > 0.0 { 1.0 } else { 0.0 };
        }
        (-t.powf(1.0 / self.shape)).exp()
    }

    /// The value of non-exceedance probability `f`.
    pub fn quantile(&self, f: f64) -> f64 {
        let y = -f.ln();
        match self.shape {
            0.0 => self.location - self.scale * y.ln(),
            k => self.location + self.scale * (1.0 - y.powf(k)) / k,
        }
    }
}

/// The largest distance between the fit's CDF and the blocks' empirical one.
fn ks_distance(fit: &Gev, x: &[f64]) -> f64 {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len() as f64;
    s.iter()
        .enumerate()
        .map(|(i, &v)| {
            let f = fit.cdf(v);
            (f - i as f64 / n).max((i + 1) as f64 / n - f)
        })
        .fold(0.0, f64::max)
}

/// The extreme-value step on `b` against the period.
pub fn analyse(b: &BlockMaxima) -> Evt {
    let x: Vec<f64> = b.response_max_us.iter().map(|&v| v as f64).collect();
    let period_us = b.period_s * 1e6;
    let mut e = Evt {
        blocks: x.len(),
        block_periods: b.block_periods,
        period_us,
        independence: ljung_box_ranks(&x, LAGS),
        blocks_over: x.iter().filter(|&&v| v > period_us).count(),
        fit: None,
        ks_distance: None,
        p_block: None,
        p_period: None,
        none_because: None,
    };
    e.none_because = match &e.independence {
        _ if x.len() < MIN_BLOCKS => Some(format!("{} blocks, fewer than the {MIN_BLOCKS} a fit needs", x.len())),
        None => Some("the blocks do not vary: no independence check".into()),
        Some(i) if !i.independent => {
            let rho: Vec<String> = i.rho.iter().map(|(k, r)| format!("{r:.2} at {k}")).collect();
            Some(format!(
                "the block maxima are not independent (Ljung–Box Q = {:.1} over {} lags on their ranks, above χ²'s 5 % point {:.1}; the ranks' autocorrelation {} blocks apart): the response's level wanders over seconds to minutes (the host's load, the mission's phases), and a fit would count one slow stretch as many independent blocks",
                i.q,
                i.lags,
                i.critical,
                rho.join(", ")
            ))
        }
        Some(_) => None,
    };
    if e.none_because.is_some() {
        return e;
    }
    let Some(fit) = Gev::fit(&x) else {
        e.none_because = Some("the blocks' moments admit no GEV (shape ≤ −1 or no spread)".into());
        return e;
    };
    let p_block = 1.0 - fit.cdf(period_us);
    e.fit = Some(fit);
    e.ks_distance = Some(ks_distance(&fit, &x));
    e.p_block = Some(p_block);
    e.p_period = Some(1.0 - (1.0 - p_block).powf(1.0 / b.block_periods.max(1) as f64));
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};

    fn uniforms(seed: u64, n: usize) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| rng.random_range(1e-9..1.0)).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Samples drawn from a known GEV give its parameters back.
        #[test]
        fn the_fit_recovers_the_gev_it_is_drawn_from(
            seed in any::<u64>(), shape in -0.3f64..0.3, scale in 1.0f64..100.0, location in 100.0f64..1000.0,
        ) {
            let truth = Gev { location, scale, shape };
            let x: Vec<f64> = uniforms(seed, 4000).into_iter().map(|u| truth.quantile(u)).collect();
            let fit = Gev::fit(&x).unwrap();
            prop_assert!((fit.shape - shape).abs() < 0.1, "{fit:?} vs {truth:?}");
            prop_assert!((fit.scale / scale - 1.0).abs() < 0.1, "{fit:?} vs {truth:?}");
            prop_assert!((fit.location - location).abs() < 0.1 * scale, "{fit:?} vs {truth:?}");
            prop_assert!(ks_distance(&fit, &x) < 0.05);
        }
    }

    #[test]
    fn independent_blocks_pass_and_a_bursty_series_does_not() {
        let iid = uniforms(7, 1800);
        assert!(ljung_box_ranks(&iid, LAGS).unwrap().independent, "{:?}", ljung_box_ranks(&iid, LAGS));
        let noise = uniforms(8, 1800);
        let mut ar = vec![0.0; 1800];
        for k in 1..ar.len() {
            ar[k] = 0.8 * ar[k - 1] + noise[k];
        }
        let i = ljung_box_ranks(&ar, LAGS).unwrap();
        assert!(!i.independent && i.q > 10.0 * i.critical, "{i:?}");
        assert!((chi2_95(10) - 18.307).abs() < 0.05, "{}", chi2_95(10));
    }

    fn blocks(x: Vec<f64>) -> BlockMaxima {
        BlockMaxima {
            block_periods: 250,
            period_s: 4e-3,
            response_max_us: x.into_iter().map(|v| v as f32).collect(),
            dropped: 0,
        }
    }

    /// Gumbel blocks of a known law: the estimate is the law's exceedance,
    /// per block and per period; a correlated series gets a reason instead.
    #[test]
    fn the_estimate_is_the_laws_exceedance_or_a_reason() {
        let truth = Gev { location: 2000.0, scale: 300.0, shape: 0.0 };
        let e = analyse(&blocks(uniforms(3, 1800).into_iter().map(|u| truth.quantile(u)).collect()));
        assert!(e.none_because.is_none(), "{e:?}");
        let want = 1.0 - truth.cdf(4000.0);
        let p = e.p_block.unwrap();
        assert!(p > want / 4.0 && p < want * 4.0, "{p} vs {want}");
        assert!((e.p_period.unwrap() - p / 250.0).abs() < 1e-3 * p / 250.0 + 1e-12, "{e:?}");
        let mut ar = vec![1000.0; 1800];
        for (k, u) in uniforms(4, 1799).into_iter().enumerate() {
            ar[k + 1] = 0.9 * ar[k] + 100.0 + 200.0 * u;
        }
        let e = analyse(&blocks(ar));
        assert!(e.p_block.is_none() && e.none_because.as_ref().unwrap().contains("not independent"), "{e:?}");
        let e = analyse(&blocks(vec![500.0; 10]));
        assert!(e.none_because.unwrap().contains("fewer than"));
    }
}

//! Convergence diagnostics of Markov chains (used by [`super::birl`]; `proofs/bayesian_irl.md`
//! §Diagnostics): effective sample size, split-R̂ and the Monte-Carlo standard error of the
//! mean, for one scalar quantity observed on `M ≥ 1` chains of equal length `N`.
//!
//! **Autocovariance.** Per chain the biased estimate `γ̂_t = (1/N) Σ_{i<N−t} (x_i − x̄)(x_{i+t} −
//! x̄)`, computed for every lag at once by a zero-padded radix-2 FFT (O(N log N); equal to the
//! direct sum up to rounding, checked in the tests).
//!
//! **Effective sample size** (Geyer 1992, initial monotone sequence, in the multi-chain form of
//! Vehtari, Gelman, Simpson, Carpenter & Bürkner 2021, §3.2, as in Stan): with `s²_m =
//! γ̂_{0,m} N/(N−1)`, `W = mean_m s²_m`, `B/N` the variance (divisor `M − 1`; 0 when `M = 1`) of
//! the chain means and `var⁺ = (N−1)/N·W + B/N`, the combined autocorrelation is
//! `ρ̂_t = 1 − (W − mean_m γ̂_{t,m})/var⁺` for `t ≥ 1` and `ρ̂_0 = 1`. The pair sums
//! `P̂_k = ρ̂_{2k} + ρ̂_{2k+1}` are summed while positive (Geyer's initial positive sequence;
//! the first non-positive pair and everything after it are dropped), each clipped to the
//! smallest earlier one (initial monotone sequence), giving `τ̂ = −1 + 2 Σ_k P̂_k` and
//! `ESS = MN/τ̂`, capped at `MN·log₁₀(MN)` (as Stan does, for antithetic chains). For an AR(1)
//! chain `x_{t+1} = ρx_t + ε_t` the integrated autocorrelation time is `(1+ρ)/(1−ρ)`, so
//! `ESS → N(1−ρ)/(1+ρ)` (a test).
//!
//! **Split-R̂** (Gelman et al., BDA3 §11.4): every chain is cut into its first and second half
//! (the middle draw of an odd-length chain is dropped), and on the `2M` halves of length
//! `n = ⌊N/2⌋`: `R̂ = sqrt(var⁺/W)` with `W`, `B/n` and `var⁺ = (n−1)/n·W + B/n` as above.
//! `R̂ → 1` as the chains mix; values above [`RHAT_THRESHOLD`] mean the halves disagree more
//! than their own spread explains. (The rank-normalised and folded variants of Vehtari et al.
//! are not computed.) A quantity that is constant on every draw has `R̂ = 1`; one that is
//! constant within every half but differs between halves has `R̂ = ∞`.
//!
//! **MCSE** of the mean of all `MN` draws: `sd/sqrt(ESS)` with `sd` the standard deviation of the
//! pooled draws (divisor `MN − 1`). The estimate is precise enough when `MCSE ≤ MCSE_FRACTION·sd`,
//! that is `ESS ≥ 1/MCSE_FRACTION²` ([`MIN_ESS`] = 400).

use crate::error::{Error, Result};

/// Split-R̂ above this value is reported as non-convergence (Vehtari et al. 2021 recommend
/// 1.01).
pub const RHAT_THRESHOLD: f64 = 1.01;
/// The Monte-Carlo standard error of a posterior mean should be at most this fraction of the
/// posterior standard deviation.
pub const MCSE_FRACTION: f64 = 0.05;
/// The effective sample size for which `MCSE = MCSE_FRACTION·sd`: `1/MCSE_FRACTION² = 400`.
pub const MIN_ESS: f64 = 400.0;

/// The diagnostics of one scalar quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Diagnostics {
    /// Mean of all draws.
    pub mean: f64,
    /// Standard deviation of all draws (divisor `MN − 1`).
    pub sd: f64,
    /// Effective sample size (module docs); `MN` for a constant quantity.
    pub ess: f64,
    /// Split-R̂ (`∞` when the halves are constant but differ).
    pub rhat: f64,
    /// Monte-Carlo standard error of `mean`, `sd/sqrt(ESS)`.
    pub mcse: f64,
}

fn check_chains(chains: &[&[f64]], min_len: usize) -> Result<usize> {
    let Some(first) = chains.first() else {
        return Err(Error::setting("chains", "at least one chain is needed"));
    };
    let n = first.len();
    if let Some((m, c)) = chains.iter().enumerate().find(|(_, c)| c.len() != n) {
        return Err(Error::setting(
            "chains",
            format!("chain {m} has {} draws, chain 0 has {n}", c.len()),
        ));
    }
    if n < min_len {
        return Err(Error::setting(
            "chains",
            format!("{n} draws per chain, at least {min_len} are needed"),
        ));
    }
    for (m, c) in chains.iter().enumerate() {
        if let Some(i) = c.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                context: format!("chain {m}, draw {i}"),
            });
        }
    }
    Ok(n)
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// In-place iterative radix-2 FFT of `(re, im)` (length a power of two); `inverse` uses
/// `e^{+2πi/n}` and does not divide by `n`.
fn fft(re: &mut [f64], im: &mut [f64], inverse: bool) {
    let n = re.len();
    debug_assert!(n.is_power_of_two() && im.len() == n);
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let sign = if inverse { 1.0 } else { -1.0 };
    let mut len = 2;
    while len <= n {
        let ang = sign * 2.0 * std::f64::consts::PI / len as f64;
        let half = len / 2;
        for start in (0..n).step_by(len) {
            for k in 0..half {
                // Twiddles computed directly (not by repeated multiplication) to keep rounding
                // at the level of one sin/cos evaluation.
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + half);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// The biased autocovariances `γ̂_t = (1/N) Σ_{i<N−t} (x_i − x̄)(x_{i+t} − x̄)`, `t = 0..N`
/// (module docs), by FFT. Empty for an empty input.
pub fn autocovariance(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let m = mean(x);
    let size = (2 * n).next_power_of_two();
    let mut re = vec![0.0; size];
    let mut im = vec![0.0; size];
    for (r, &v) in re.iter_mut().zip(x) {
        *r = v - m;
    }
    fft(&mut re, &mut im, false);
    for (r, i) in re.iter_mut().zip(im.iter_mut()) {
        *r = *r * *r + *i * *i;
        *i = 0.0;
    }
    fft(&mut re, &mut im, true);
    re.truncate(n);
    let scale = 1.0 / (size as f64 * n as f64);
    re.iter_mut().for_each(|v| *v *= scale);
    re
}

/// `(W, var⁺)` of equal-length chains (module docs).
fn within_and_pooled(chains: &[&[f64]]) -> (f64, f64, Vec<f64>) {
    let n = chains[0].len() as f64;
    let means: Vec<f64> = chains.iter().map(|c| mean(c)).collect();
    let w = chains
        .iter()
        .zip(&means)
        .map(|(c, &m)| c.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0))
        .sum::<f64>()
        / chains.len() as f64;
    let between = if chains.len() > 1 {
        let mm = mean(&means);
        means.iter().map(|x| (x - mm).powi(2)).sum::<f64>() / (chains.len() - 1) as f64
    } else {
        0.0
    };
    (w, (n - 1.0) / n * w + between, means)
}

/// Split-R̂ of `M ≥ 1` chains of equal length `N ≥ 4` (module docs).
pub fn split_rhat(chains: &[&[f64]]) -> Result<f64> {
    let n = check_chains(chains, 4)?;
    let half = n / 2;
    let halves: Vec<&[f64]> = chains
        .iter()
        .flat_map(|c| [&c[..half], &c[n - half..]])
        .collect();
    let (w, var_plus, _) = within_and_pooled(&halves);
    Ok(if var_plus == 0.0 {
        1.0
    } else if w == 0.0 {
        f64::INFINITY
    } else {
        (var_plus / w).sqrt()
    })
}

/// Effective sample size of `M ≥ 1` chains of equal length `N ≥ 4` (module docs); `MN` for a
/// constant quantity.
pub fn effective_sample_size(chains: &[&[f64]]) -> Result<f64> {
    let n = check_chains(chains, 4)?;
    let total = (chains.len() * n) as f64;
    let (w, var_plus, _) = within_and_pooled(chains);
    if var_plus == 0.0 {
        return Ok(total);
    }
    let acov: Vec<Vec<f64>> = chains.iter().map(|c| autocovariance(c)).collect();
    let rho = |t: usize| -> f64 {
        if t == 0 {
            1.0
        } else {
            let g = acov.iter().map(|a| a[t]).sum::<f64>() / acov.len() as f64;
            1.0 - (w - g) / var_plus
        }
    };
    let mut tau = -1.0;
    let mut previous = f64::INFINITY;
    let mut k = 0;
    while 2 * k + 1 < n {
        let p = rho(2 * k) + rho(2 * k + 1);
        if p <= 0.0 {
            break;
        }
        let p = p.min(previous);
        tau += 2.0 * p;
        previous = p;
        k += 1;
    }
    let cap = total * total.log10();
    Ok(if tau > 0.0 {
        (total / tau).min(cap)
    } else {
        cap
    })
}

/// Every diagnostic of one quantity on `M ≥ 1` chains of equal length `N ≥ 4`.
pub fn diagnose(chains: &[&[f64]]) -> Result<Diagnostics> {
    let n = check_chains(chains, 4)?;
    let total = (chains.len() * n) as f64;
    let m = chains.iter().map(|c| c.iter().sum::<f64>()).sum::<f64>() / total;
    let ss: f64 = chains
        .iter()
        .map(|c| c.iter().map(|x| (x - m).powi(2)).sum::<f64>())
        .sum();
    let sd = (ss / (total - 1.0)).sqrt();
    let ess = effective_sample_size(chains)?;
    Ok(Diagnostics {
        mean: m,
        sd,
        ess,
        rhat: split_rhat(chains)?,
        mcse: sd / ess.sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The FFT autocovariance equals the direct O(N²) sum (to 1e-12 of γ̂_0) on lengths that
    /// are and are not powers of two.
    #[test]
    fn fft_autocovariance_matches_the_direct_sum() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for n in [1usize, 2, 3, 7, 16, 33, 100] {
            let x: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * 3.0 - 1.0).collect();
            let m = mean(&x);
            let g = autocovariance(&x);
            for t in 0..n {
                let direct: f64 =
                    (0..n - t).map(|i| (x[i] - m) * (x[i + t] - m)).sum::<f64>() / n as f64;
                assert!(
                    (g[t] - direct).abs() <= 1e-12 * g[0].max(1e-300),
                    "n {n} t {t}"
                );
            }
        }
    }

    /// Hand computations. One chain x = (0, 0, 0, 0, 1, 1, 1, 1): deviations ±½, so
    /// γ̂_t = (1/32)·(8 − 3t) for t ≤ 4 (pairs within a block count +1, the t crossing pairs
    /// −1); W = s² = ¼·8/7 = 2/7, var⁺ = (7/8)(2/7) = ¼ and ρ̂_t = −1/7 + (8 − 3t)/8:
    /// ρ̂_1 = 27/56, ρ̂_2 = 3/28, ρ̂_3 = −15/56. P̂_0 = 83/56 > 0, P̂_1 = −9/56 ≤ 0 stops the sum:
    /// τ̂ = −1 + 2·83/56 = 55/28 and ESS = 8·28/55 = 224/55 (below the cap 8·log₁₀8 ≈ 7.2).
    /// x = (1, 2, 3, 4) has split halves (1, 2), (3, 4): W = ½, the half means 1.5 and 3.5
    /// give B/n = 2, var⁺ = ½·½ + 2 = 9/4, R̂ = sqrt(9/2); its ESS, 4/(5/6) = 4.8 by the same
    /// steps (ρ̂_1 = −1/12, P̂_1 < 0), is above the cap 4·log₁₀4, so the cap is returned.
    #[test]
    fn hand_computed_tiny_chain() {
        let s = [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];
        let e = effective_sample_size(&[&s]).unwrap();
        assert!((e - 224.0 / 55.0).abs() < 1e-12, "{e}");
        let x = [1.0, 2.0, 3.0, 4.0];
        let r = split_rhat(&[&x]).unwrap();
        assert!((r - 4.5f64.sqrt()).abs() < 1e-14, "{r}");
        let e = effective_sample_size(&[&x]).unwrap();
        assert!((e - 4.0 * 4.0f64.log10()).abs() < 1e-12, "{e}");
        // Alternating x = (1, −1, 1, −1, 1, −1): x̄ = 0, γ̂_0 = 1, γ̂_1 = −5/6, s² = 6/5 = W,
        // var⁺ = 1; ρ̂_1 = 1 − (6/5 + 5/6) = −31/30 so P̂_0 = −1/30 ≤ 0: no pair is kept,
        // τ̂ = −1 and the cap 6·log₁₀6 applies.
        let y = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0];
        let e = effective_sample_size(&[&y]).unwrap();
        assert!((e - 6.0 * 6.0f64.log10()).abs() < 1e-12, "{e}");
        // Two chains (0, 0, 1, 1) and (1, 1, 0, 0): halves (0,0), (1,1), (1,1), (0,0) are
        // constant and differ: R̂ = ∞. A constant quantity: R̂ = 1, ESS = MN.
        assert_eq!(
            split_rhat(&[&[0.0, 0.0, 1.0, 1.0], &[1.0, 1.0, 0.0, 0.0]]).unwrap(),
            f64::INFINITY
        );
        let c = [2.0; 5];
        assert_eq!(split_rhat(&[&c, &c]).unwrap(), 1.0);
        assert_eq!(effective_sample_size(&[&c, &c]).unwrap(), 10.0);
    }

    /// Two chains of length 12 (uncapped ESS): the estimator against the module's formula
    /// written out here with the direct O(N²) autocovariance instead of the FFT.
    #[test]
    fn two_chain_ess_follows_the_formula() {
        let a = [0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0];
        let b = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0];
        let n = a.len();
        let direct = |x: &[f64], t: usize| {
            let m = mean(x);
            (0..n - t).map(|i| (x[i] - m) * (x[i + t] - m)).sum::<f64>() / n as f64
        };
        let (ma, mb) = (mean(&a), mean(&b));
        let w = (direct(&a, 0) + direct(&b, 0)) * n as f64 / (n as f64 - 1.0) / 2.0;
        let mm = (ma + mb) / 2.0;
        let between = (ma - mm).powi(2) + (mb - mm).powi(2);
        let var_plus = (n as f64 - 1.0) / n as f64 * w + between;
        let rho = |t: usize| {
            if t == 0 {
                1.0
            } else {
                1.0 - (w - (direct(&a, t) + direct(&b, t)) / 2.0) / var_plus
            }
        };
        let mut tau = -1.0;
        let mut prev = f64::INFINITY;
        for k in 0..n / 2 {
            let p = rho(2 * k) + rho(2 * k + 1);
            if p <= 0.0 {
                break;
            }
            prev = p.min(prev);
            tau += 2.0 * prev;
        }
        let expected = (2 * n) as f64 / tau;
        assert!(expected < (2 * n) as f64 * ((2 * n) as f64).log10());
        let e = effective_sample_size(&[&a, &b]).unwrap();
        assert!((e - expected).abs() < 1e-12 * expected, "{e} vs {expected}");
    }

    fn ar1(rho: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let normal = |rng: &mut ChaCha8Rng| {
            // Box–Muller.
            let (u, v): (f64, f64) = (rng.random(), rng.random());
            (-2.0 * (1.0 - u).ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
        };
        let scale = (1.0 - rho * rho).sqrt();
        let mut x = normal(&mut rng);
        (0..n)
            .map(|_| {
                let out = x;
                x = rho * x + scale * normal(&mut rng);
                out
            })
            .collect()
    }

    /// AR(1) with ρ = 0.5 and 0.9 (stationary start, N = 200 000 per chain, 2 chains): the
    /// closed-form ESS is MN(1−ρ)/(1+ρ). The estimator's relative error at these lengths is a
    /// few per cent (its standard deviation is about sqrt(2·(2K+1)/N)·τ relative, K the
    /// truncation lag); the tolerance is 8 %.
    #[test]
    fn ar1_ess_matches_the_closed_form() {
        for (rho, seed) in [(0.5, 1u64), (0.9, 2)] {
            let n = 200_000;
            let (a, b) = (ar1(rho, n, seed), ar1(rho, n, seed + 100));
            let e = effective_sample_size(&[&a, &b]).unwrap();
            let expected = (2 * n) as f64 * (1.0 - rho) / (1.0 + rho);
            assert!(
                (e / expected - 1.0).abs() < 0.08,
                "ρ = {rho}: ESS {e}, expected {expected}"
            );
            let r = split_rhat(&[&a, &b]).unwrap();
            assert!(r < 1.01, "ρ = {rho}: R̂ {r}");
        }
    }

    /// I.i.d. uniform draws on 4 chains of 10 000: ESS ≈ MN (within 5 %: the relative standard
    /// deviation of the estimate is about 2 % here), R̂ within 0.005 of 1, and the MCSE is
    /// sd/sqrt(ESS). Chains with shifted means (+1 on one chain) give R̂ well above 1.01.
    #[test]
    fn iid_draws_give_rhat_one_and_full_ess() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let chains: Vec<Vec<f64>> = (0..4)
            .map(|_| (0..10_000).map(|_| rng.random::<f64>()).collect())
            .collect();
        let refs: Vec<&[f64]> = chains.iter().map(|c| c.as_slice()).collect();
        let d = diagnose(&refs).unwrap();
        assert!((d.ess / 40_000.0 - 1.0).abs() < 0.05, "{}", d.ess);
        assert!((d.rhat - 1.0).abs() < 0.005, "{}", d.rhat);
        assert!((d.mcse - d.sd / d.ess.sqrt()).abs() < 1e-15);
        assert!((d.sd - (1.0f64 / 12.0).sqrt()).abs() < 0.01);
        let mut shifted = chains.clone();
        shifted[0].iter_mut().for_each(|x| *x += 1.0);
        let refs: Vec<&[f64]> = shifted.iter().map(|c| c.as_slice()).collect();
        assert!(split_rhat(&refs).unwrap() > 1.1);
    }

    #[test]
    fn min_ess_is_the_mcse_fraction() {
        assert!((MIN_ESS - 1.0 / (MCSE_FRACTION * MCSE_FRACTION)).abs() < 1e-9);
    }

    #[test]
    fn bad_chains_are_errors() {
        assert!(diagnose(&[]).is_err());
        assert!(diagnose(&[&[1.0, 2.0, 3.0]]).is_err());
        assert!(diagnose(&[&[1.0, 2.0, 3.0, 4.0], &[1.0, 2.0, 3.0]]).is_err());
        assert!(diagnose(&[&[1.0, f64::NAN, 3.0, 4.0]]).is_err());
    }
}

//! Theory tests for Bayesian IRL / PolicyWalk (THEORY §4.7, `proofs/bayesian_irl.md`) and
//! MLIRL with EM (THEORY §4.6, `proofs/mlirl.md`), plus shaping invariance (§4.8).
//!
//! Expected values are derived independently of the implementation: exact posteriors by
//! enumerating the grid with value iteration (not the policy iteration the chain uses) and a
//! log-likelihood written out here; gradients by central finite differences; stationary
//! distributions from the kernel's structure.

use apprentice::envs::garnet::Garnet;
use apprentice::envs::theory::bayes_b1;
use apprentice::irl::birl::{log_likelihood, PolicyWalk, Prior};
use apprentice::mdp::{Mdp, Policy, Rewards};
use apprentice::plan::{evaluate_policy, q_from_v, PolicyIteration, ValueIteration};

// ---------------------------------------------------------------------------------------------
// Bayesian IRL
// ---------------------------------------------------------------------------------------------

/// `Σ_i α Q(s_i,a_i) − ln Σ_b exp(α Q(s_i,b))`, written out independently of the crate.
fn boltzmann_log_lik(mdp: &Mdp, q: &[f64], pairs: &[(usize, usize)], alpha: f64) -> f64 {
    pairs
        .iter()
        .map(|&(s, a)| {
            let qs: Vec<f64> = mdp.rows_of(s).map(|r| alpha * q[r]).collect();
            let m = qs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let lse = m + qs.iter().map(|x| (x - m).exp()).sum::<f64>().ln();
            qs[a] - lse
        })
        .sum()
}

/// `Q*` by value iteration to a certified 1e-12 (a different solver than the chain's PI).
fn q_star_vi(mdp: &Mdp) -> Vec<f64> {
    let sol = ValueIteration::default()
        .with_tolerance(1e-12)
        .solve(mdp)
        .unwrap();
    q_from_v(mdp, &sol.values)
}

/// The B1 grid `{−1, −½, 0, ½, 1}³` in lexicographic order, with index `Σ_j (k_j + 2)·5^j`.
fn b1_grid() -> Vec<[f64; 3]> {
    let v = [-1.0, -0.5, 0.0, 0.5, 1.0];
    let mut out = Vec::new();
    for c in 0..5 {
        for b in 0..5 {
            for a in 0..5 {
                out.push([v[a], v[b], v[c]]);
            }
        }
    }
    out
}

fn b1_index(r: &[f64]) -> usize {
    r.iter()
        .enumerate()
        .map(|(j, &x)| {
            let k = (x / 0.5).round() as i64 + 2;
            assert!((0..5).contains(&k), "off-grid reward {r:?}");
            k as usize * 5usize.pow(j as u32)
        })
        .sum()
}

/// The exact B1 posterior (uniform prior, α = 2): log posteriors and normalised probabilities.
fn b1_exact() -> (Mdp, Vec<(usize, usize)>, Vec<[f64; 3]>, Vec<f64>, Vec<f64>) {
    let (mdp, pairs) = bayes_b1().unwrap();
    let grid = b1_grid();
    let lp: Vec<f64> = grid
        .iter()
        .map(|r| {
            let m = mdp.with_state_rewards(r).unwrap();
            boltzmann_log_lik(&m, &q_star_vi(&m), &pairs, 2.0)
        })
        .collect();
    let mx = lp.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let z: f64 = lp.iter().map(|x| (x - mx).exp()).sum();
    let p: Vec<f64> = lp.iter().map(|x| (x - mx).exp() / z).collect();
    (mdp, pairs, grid, lp, p)
}

fn b1_walk() -> PolicyWalk {
    PolicyWalk::new()
        .with_confidence(2.0)
        .with_r_max(1.0)
        .with_step(0.5)
        .with_prior(Prior::Uniform)
}

/// THEORY §4.7, family B1: PolicyWalk's empirical distribution (2×10⁵ steps after 10⁴ burn-in,
/// fixed seed) is within total variation 0.02 of the exactly enumerated posterior.
/// Tolerance: the Monte-Carlo TV error is about ½·√(2/π)·Σ_R √(p(R)/N_eff); the measured TV for
/// this seed is printed and well below 0.02 (see `proofs/bayesian_irl.md` for the measured
/// values over several seeds). The posterior mean of the walk is also compared with the exact
/// mean (0.05 per coordinate, ≈ 5 MC standard errors at N_eff ≈ 10⁴ and σ ≤ 0.8).
#[test]
fn b1_policywalk_matches_exact_posterior() {
    let (mdp, pairs, grid, _lp, p) = b1_exact();
    let out = b1_walk()
        .with_samples(200_000)
        .with_burn_in(10_000)
        .with_seed(2007)
        .run(&mdp, &pairs)
        .unwrap();
    assert_eq!(out.samples.len(), 200_000);
    let mut freq = vec![0.0; 125];
    for r in &out.samples {
        freq[b1_index(r)] += 1.0 / out.samples.len() as f64;
    }
    let tv = 0.5 * freq.iter().zip(&p).map(|(a, b)| (a - b).abs()).sum::<f64>();
    println!(
        "B1: TV = {tv:.4}, acceptance {:.3}, boundary rejections {}, PI runs {}",
        out.acceptance_rate, out.boundary_rejections, out.policy_iterations
    );
    assert!(tv < 0.02, "TV(empirical, exact) = {tv}");
    for j in 0..3 {
        let exact_mean: f64 = grid.iter().zip(&p).map(|(r, w)| w * r[j]).sum();
        assert!(
            (out.mean[j] - exact_mean).abs() < 0.05,
            "mean[{j}] = {} vs exact {exact_mean}",
            out.mean[j]
        );
    }
    // The chain did meet the boundary and did change policy.
    assert!(out.boundary_rejections > 0 && out.policy_iterations > 0);
}

/// THEORY §4.7: the warm-started policy iteration (and the incremental `V^π` updates between
/// runs) gives the same acceptance ratios as a fresh solve per step: every recorded in-box
/// step's `ln P(R̃|O) − ln P(R|O)` equals the difference of the independently enumerated log
/// posteriors (value iteration per grid point) to 1e-9; boundary proposals have ratio −∞ and
/// are never accepted. Both kinds of step (with and without a PI run) occur.
#[test]
fn b1_warm_start_matches_fresh_solves() {
    let (mdp, pairs, _grid, lp, _p) = b1_exact();
    let out = b1_walk()
        .with_samples(20_000)
        .with_burn_in(0)
        .with_seed(11)
        .with_record_steps(20_000)
        .run(&mdp, &pairs)
        .unwrap();
    let (mut with_pi, mut without_pi, mut boundary) = (0, 0, 0);
    for (i, st) in out.trace.iter().enumerate() {
        if st.boundary {
            boundary += 1;
            assert_eq!(st.log_ratio, f64::NEG_INFINITY, "step {i}");
            assert!(!st.accepted, "step {i}");
            continue;
        }
        let expected = lp[b1_index(&st.proposal)] - lp[b1_index(&st.from)];
        assert!(
            (st.log_ratio - expected).abs() < 1e-9,
            "step {i}: {} vs fresh {expected}",
            st.log_ratio
        );
        if st.ran_policy_iteration {
            with_pi += 1;
        } else {
            without_pi += 1;
        }
        // Consecutive steps chain: the next step starts where this one ended.
        if let Some(next) = out.trace.get(i + 1) {
            let end = if st.accepted { &st.proposal } else { &st.from };
            assert_eq!(&next.from, end, "step {i}");
        }
    }
    assert!(with_pi > 0 && without_pi > 0 && boundary > 0);
    assert_eq!(boundary, out.boundary_rejections);
}

/// THEORY §4.7 (D-safe form): for each of the 2³ deterministic policies π, the posterior
/// expected value `E_{R|O}[ρ·V^π(R)]` (by enumerating the exact posterior) equals
/// `ρ·V^π(E[R|O])` (linearity of V^π in R), to 1e-9; and the policy optimal for the posterior
/// mean reward attains the maximum posterior expected value over all 8 policies.
#[test]
fn b1_mean_reward_theorem() {
    let (mdp, _pairs, grid, _lp, p) = b1_exact();
    let rho = mdp.initial().to_vec();
    let mean: Vec<f64> = (0..3)
        .map(|j| grid.iter().zip(&p).map(|(r, w)| w * r[j]).sum())
        .collect();
    let value = |r: &[f64], pi: &[u32]| -> f64 {
        let m = mdp.with_state_rewards(r).unwrap();
        let v = evaluate_policy(&m, &Policy::Deterministic(pi.to_vec()))
            .unwrap()
            .values;
        rho.iter().zip(&v).map(|(a, b)| a * b).sum()
    };
    let mut expected_values = Vec::new();
    for code in 0..8u32 {
        let pi: Vec<u32> = (0..3).map(|s| (code >> s) & 1).collect();
        let posterior_expected: f64 = grid.iter().zip(&p).map(|(r, w)| w * value(r, &pi)).sum();
        let at_mean = value(&mean, &pi);
        assert!(
            (posterior_expected - at_mean).abs() < 1e-9,
            "π = {pi:?}: E[ρ·V^π(R)] = {posterior_expected}, ρ·V^π(E R) = {at_mean}"
        );
        expected_values.push(posterior_expected);
    }
    let best = expected_values
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let pi_mean = PolicyIteration::default()
        .solve(&mdp.with_state_rewards(&mean).unwrap())
        .unwrap()
        .policy;
    let code: u32 = pi_mean.iter().enumerate().map(|(s, &a)| a << s).sum();
    assert!(expected_values[code as usize] >= best - 1e-9);
}

/// Detailed balance with boundary rejection (THEORY §4.7 pitfall): one state with two
/// self-loop actions has `Q*(0,·) = (R/(1−γ), R/(1−γ))`, so the likelihood is constant and the
/// posterior under a uniform prior is uniform on the grid {−1, −0.8, …, 1} (11 points). Exact
/// part: every in-box proposal has log ratio 0 and is accepted, every out-of-box proposal is
/// rejected and stays put, so the kernel is symmetric, hence doubly stochastic, hence has the
/// uniform stationary distribution. Statistical part: visit frequencies within 5 standard
/// errors of 1/11 (with a generous autocorrelation factor of 30 for the random walk), and the
/// boundary-rejection rate within 5σ of its stationary value (2/11)·½.
#[test]
fn boundary_rejection_keeps_uniform_stationary_law() {
    let mdp = Mdp::builder(1, 2)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 0, 1.0)
        .rewards(Rewards::PerState(vec![0.0]))
        .discount(0.5)
        .build()
        .unwrap();
    let steps = 200_000;
    let out = PolicyWalk::new()
        .with_step(0.2)
        .with_r_max(1.0)
        .with_samples(steps)
        .with_burn_in(0)
        .with_seed(5)
        .with_record_steps(steps)
        .run(&mdp, &[(0, 0), (0, 1), (0, 1)])
        .unwrap();
    for (i, st) in out.trace.iter().enumerate() {
        let outside = st.proposal[0].abs() > 1.0 + 1e-9;
        assert_eq!(st.boundary, outside, "step {i}");
        if outside {
            assert!(!st.accepted);
        } else {
            assert!(st.log_ratio.abs() < 1e-12 && st.accepted, "step {i}");
        }
    }
    let mut freq = [0.0f64; 11];
    for r in &out.samples {
        let k = ((r[0] + 1.0) / 0.2).round() as usize;
        freq[k] += 1.0 / steps as f64;
    }
    let p = 1.0 / 11.0;
    let se = (p * (1.0 - p) * 30.0 / steps as f64).sqrt();
    for (k, f) in freq.iter().enumerate() {
        assert!((f - p).abs() < 5.0 * se, "grid point {k}: {f} vs {p}");
    }
    let rate = out.boundary_rejections as f64 / steps as f64;
    let q = 1.0 / 11.0;
    let se = (q * (1.0 - q) * 30.0 / steps as f64).sqrt();
    assert!((rate - q).abs() < 5.0 * se, "boundary rate {rate} vs {q}");
}

/// THEORY §4.8: the per-state-normalised BIRL likelihood is invariant to potential shaping
/// `R'(s,a) = R(s,a) + γ Σ_{s'} P(s'|s,a)Φ(s') − Φ(s)` (Q* shifts by −Φ(s), which the
/// normaliser cancels), to 1e-9 on Garnet models with random Φ; the unnormalised sum
/// `Σ_i αQ*(s_i,a_i)` of the paper's single-constant form shifts by `−αΣ_iΦ(s_i)` instead.
#[test]
fn birl_likelihood_is_shaping_invariant() {
    for seed in 0..4u64 {
        let mdp = Garnet::new(8, 3, 3).discount(0.9).seed(seed).build().unwrap();
        let phi: Vec<f64> = (0..8)
            .map(|s| ((s as f64 + 1.0) * (seed as f64 + 2.0)).sin() * 3.0)
            .collect();
        let g = mdp.discount();
        let shaped: Vec<f64> = (0..mdp.n_rows())
            .map(|row| {
                let s = mdp.state_of_row(row);
                mdp.rewards()[row] + g * mdp.expect(row, &phi) - phi[s]
            })
            .collect();
        let shaped_mdp = mdp.with_rewards(shaped).unwrap();
        let pairs: Vec<(usize, usize)> = (0..12).map(|i| (i % 8, (i * 7 + seed as usize) % 3)).collect();
        let alpha = 1.5;
        let a = log_likelihood(&mdp, &pairs, alpha).unwrap();
        let b = log_likelihood(&shaped_mdp, &pairs, alpha).unwrap();
        assert!((a - b).abs() < 1e-9 * (1.0 + a.abs()), "seed {seed}: {a} vs {b}");
        let unnormalised = |m: &Mdp| -> f64 {
            let q = q_star_vi(m);
            pairs.iter().map(|&(s, a)| alpha * q[m.row(s, a)]).sum()
        };
        let shift = unnormalised(&shaped_mdp) - unnormalised(&mdp);
        let expected: f64 = -alpha * pairs.iter().map(|&(s, _)| phi[s]).sum::<f64>();
        assert!((shift - expected).abs() < 1e-8, "seed {seed}: {shift} vs {expected}");
        assert!(expected.abs() > 0.1);
    }
}

/// The B1 TV over 20 seeds (slow-ish, run with `--ignored`): records the distribution of the
/// Monte-Carlo TV error behind the single-seed test's tolerance, asserting that the mean TV is
/// below 0.02 and printing every value.
#[test]
#[ignore]
fn b1_tv_over_seeds() {
    let (mdp, pairs, _grid, _lp, p) = b1_exact();
    let mut tvs = Vec::new();
    for seed in 0..20 {
        let out = b1_walk()
            .with_samples(200_000)
            .with_burn_in(10_000)
            .with_seed(seed)
            .run(&mdp, &pairs)
            .unwrap();
        let mut freq = vec![0.0; 125];
        for r in &out.samples {
            freq[b1_index(r)] += 1.0 / out.samples.len() as f64;
        }
        tvs.push(0.5 * freq.iter().zip(&p).map(|(a, b)| (a - b).abs()).sum::<f64>());
    }
    let mean = tvs.iter().sum::<f64>() / tvs.len() as f64;
    println!("TV over seeds: {tvs:.4?}; mean {mean:.4}");
    assert!(mean < 0.02);
}

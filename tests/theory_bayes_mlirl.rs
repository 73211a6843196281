//! Theory tests for Bayesian IRL / PolicyWalk (docs/theory.md §4.7, `proofs/bayesian_irl.md`) and
//! MLIRL with EM (docs/theory.md §4.6, `proofs/mlirl.md`), plus shaping invariance (§4.8).
//!
//! Expected values are derived independently of the implementation: exact posteriors by
//! enumerating the grid with value iteration (not the policy iteration the chain uses) and a
//! log-likelihood written out here; gradients by central finite differences; stationary
//! distributions from the kernel's structure.

use apprentice::envs::garnet::Garnet;
use apprentice::envs::theory::bayes_b1;
use apprentice::irl::birl::{log_likelihood, PolicyWalk, Prior};
use apprentice::irl::Visit;

/// Demonstrated `(state, action)` pairs as one trajectory of unit-weight visits, the form
/// `PolicyWalk::fit` reads them in.
fn pair_visits(pairs: &[(usize, usize)]) -> Vec<Vec<Visit>> {
    vec![pairs
        .iter()
        .enumerate()
        .map(|(t, &(s, a))| Visit::new(t, s, a, 1.0))
        .collect()]
}

/// Pooled visits as the single list of weighted visits `Mlirl::fit` reads.
fn one(visits: &[Visit]) -> Vec<Vec<Visit>> {
    vec![visits.to_vec()]
}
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

/// The B1 model, its pairs, the grid, the exact log posteriors and the normalised posterior.
type B1Exact = (Mdp, Vec<(usize, usize)>, Vec<[f64; 3]>, Vec<f64>, Vec<f64>);

/// The exact B1 posterior (uniform prior, α = 2): log posteriors and normalised probabilities.
fn b1_exact() -> B1Exact {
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
    PolicyWalk::default()
        .with_confidence(2.0)
        .with_r_max(1.0)
        .with_step(0.5)
        .with_prior(Prior::Uniform)
}

/// docs/theory.md §4.7, family B1: PolicyWalk's empirical distribution (2×10⁵ steps after 10⁴ burn-in,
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
        .fit(&mdp, &pair_visits(&pairs))
        .unwrap()
        .chains
        .remove(0);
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

/// docs/theory.md §4.7: the warm-started policy iteration (and the incremental `V^π` updates between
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
        .fit(&mdp, &pair_visits(&pairs))
        .unwrap()
        .chains
        .remove(0);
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

/// docs/theory.md §4.7 (D-safe form): for each of the 2³ deterministic policies π, the posterior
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

/// Detailed balance with boundary rejection (docs/theory.md §4.7 pitfall): one state with two
/// self-loop actions has `Q*(0,·) = (R/(1−γ), R/(1−γ))`, so the likelihood is constant and the
/// posterior under a uniform prior is uniform on the grid {−1, −0.8, …, 1} (11 points). Exact
/// part: every in-box proposal has log ratio 0 and is accepted, every out-of-box proposal is
/// rejected and stays put, so the kernel is symmetric, hence doubly stochastic, hence has the
/// uniform stationary distribution. Statistical part: visit frequencies within 5 standard
/// errors of 1/11, and the boundary-rejection rate within 5σ of its stationary value
/// (2/11)·½; the variance is inflated by 50 ≥ (1+λ₂)/(1−λ₂) = 48.4, the largest integrated
/// autocorrelation time of any observable of this reversible walk (λ₂ = cos(π/11)).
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
    let out = PolicyWalk::default()
        .with_step(0.2)
        .with_r_max(1.0)
        .with_samples(steps)
        .with_burn_in(0)
        .with_seed(5)
        .with_record_steps(steps)
        .fit(&mdp, &pair_visits(&[(0, 0), (0, 1), (0, 1)]))
        .unwrap()
        .chains
        .remove(0);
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
    let se = (p * (1.0 - p) * 50.0 / steps as f64).sqrt();
    for (k, f) in freq.iter().enumerate() {
        assert!((f - p).abs() < 5.0 * se, "grid point {k}: {f} vs {p}");
    }
    let rate = out.boundary_rejections as f64 / steps as f64;
    let q = 1.0 / 11.0;
    let se = (q * (1.0 - q) * 50.0 / steps as f64).sqrt();
    assert!((rate - q).abs() < 5.0 * se, "boundary rate {rate} vs {q}");
}

/// docs/theory.md §4.8: the per-state-normalised BIRL likelihood is invariant to potential shaping
/// `R'(s,a) = R(s,a) + γ Σ_{s'} P(s'|s,a)Φ(s') − Φ(s)` (Q* shifts by −Φ(s), which the
/// normaliser cancels), to 1e-9 on Garnet models with random Φ; the unnormalised sum
/// `Σ_i αQ*(s_i,a_i)` of the paper's single-constant form shifts by `−αΣ_iΦ(s_i)` instead.
#[test]
fn birl_likelihood_is_shaping_invariant() {
    for seed in 0..4u64 {
        let mdp = Garnet::new(8, 3, 3)
            .discount(0.9)
            .seed(seed)
            .build()
            .unwrap();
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
        let pairs: Vec<(usize, usize)> = (0..12)
            .map(|i| (i % 8, (i * 7 + seed as usize) % 3))
            .collect();
        let alpha = 1.5;
        let a = log_likelihood(&mdp, &pairs, alpha).unwrap();
        let b = log_likelihood(&shaped_mdp, &pairs, alpha).unwrap();
        assert!(
            (a - b).abs() < 1e-9 * (1.0 + a.abs()),
            "seed {seed}: {a} vs {b}"
        );
        let unnormalised = |m: &Mdp| -> f64 {
            let q = q_star_vi(m);
            pairs.iter().map(|&(s, a)| alpha * q[m.row(s, a)]).sum()
        };
        let shift = unnormalised(&shaped_mdp) - unnormalised(&mdp);
        let expected: f64 = -alpha * pairs.iter().map(|&(s, _)| phi[s]).sum::<f64>();
        assert!(
            (shift - expected).abs() < 1e-8,
            "seed {seed}: {shift} vs {expected}"
        );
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
            .fit(&mdp, &pair_visits(&pairs))
            .unwrap()
            .chains
            .remove(0);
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

// ---------------------------------------------------------------------------------------------
// MLIRL and EM
// ---------------------------------------------------------------------------------------------

use apprentice::irl::mlirl::{Horizon, Mlirl, MlirlProblem};
use apprentice::irl::mlirl_em::MlirlEm;
use apprentice::mdp::FeatureMap;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A Garnet model with `k` seeded random state features in [−1, 1].
fn featured_garnet(n: usize, a: usize, k: usize, discount: f64, seed: u64) -> Mdp {
    let mdp = Garnet::new(n, a, 3)
        .discount(discount)
        .seed(seed)
        .build()
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    let data: Vec<f64> = (0..n * k)
        .map(|_| 2.0 * rng.random::<f64>() - 1.0)
        .collect();
    mdp.with_features(Some(FeatureMap::states(n, k, data).unwrap()))
        .unwrap()
}

fn random_visits(mdp: &Mdp, horizon: usize, count: usize, seed: u64) -> Vec<Visit> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let s = rng.random_range(0..mdp.n_states());
            Visit::new(
                rng.random_range(0..horizon),
                s,
                rng.random_range(0..mdp.n_actions(s)),
                0.5 + rng.random::<f64>(),
            )
        })
        .collect()
}

/// Central differences of `L` along each coordinate, step `h`.
fn fd_gradient(p: &MlirlProblem<'_>, theta: &[f64], visits: &[Visit], h: f64) -> Vec<f64> {
    (0..theta.len())
        .map(|i| {
            let mut a = theta.to_vec();
            let mut b = theta.to_vec();
            a[i] += h;
            b[i] -= h;
            let la = p.value_and_gradient(&a, visits).unwrap().0;
            let lb = p.value_and_gradient(&b, visits).unwrap().0;
            (la - lb) / (2.0 * h)
        })
        .collect()
}

/// docs/theory.md §4.6 check 1 (finite horizon): the adjoint gradient equals central finite
/// differences (h = 1e-5, truncation O(h²)·L''' ≈ 1e-9) to 1e-6 relative, on Garnet models with
/// random features, θ and visit weights.
#[test]
fn mlirl_gradient_matches_finite_differences_finite_horizon() {
    for seed in 0..3u64 {
        let mdp = featured_garnet(6, 3, 3, 0.9, seed);
        let visits = random_visits(&mdp, 5, 40, seed);
        let p = Mlirl::default()
            .with_beta(1.3)
            .with_horizon(Horizon::Finite(5))
            .problem(&mdp, &visits)
            .unwrap();
        let theta = [0.7, -1.1, 0.4];
        let g = p.value_and_gradient(&theta, &visits).unwrap().1;
        let fd = fd_gradient(&p, &theta, &visits, 1e-5);
        for i in 0..3 {
            assert!(
                (g[i] - fd[i]).abs() <= 1e-6 * (1.0 + fd[i].abs()),
                "seed {seed}, i {i}: {} vs {}",
                g[i],
                fd[i]
            );
        }
    }
}

/// docs/theory.md §4.6 check 1 with state-action features (given in the settings, since a model's own
/// feature map is over states): the adjoint gradient equals central differences to 1e-6,
/// finite horizon and discounted.
#[test]
fn mlirl_gradient_matches_finite_differences_with_row_features() {
    let mdp = featured_garnet(5, 3, 2, 0.7, 21);
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let rows: Vec<f64> = (0..mdp.n_rows() * 4)
        .map(|_| 2.0 * rng.random::<f64>() - 1.0)
        .collect();
    let phi = FeatureMap::rows(mdp.n_rows(), 4, rows).unwrap();
    for horizon in [Horizon::Finite(4), Horizon::Discounted] {
        let visits = random_visits(&mdp, 4, 30, 23);
        let p = Mlirl::default()
            .with_beta(0.6)
            .with_horizon(horizon)
            .with_features(phi.clone())
            .problem(&mdp, &visits)
            .unwrap();
        assert_eq!(p.features().1, 4);
        let theta = [0.4, -0.6, 0.2, 0.5];
        let g = p.value_and_gradient(&theta, &visits).unwrap().1;
        let fd = fd_gradient(&p, &theta, &visits, 1e-5);
        for i in 0..4 {
            assert!(
                (g[i] - fd[i]).abs() <= 1e-6 * (1.0 + fd[i].abs()),
                "{horizon:?}, i {i}: {} vs {}",
                g[i],
                fd[i]
            );
        }
    }
}

/// docs/theory.md §4.6 check 1 (discounted, β·scale small so the Boltzmann-mean iteration converges):
/// the gradient from the linear fixed point equals central finite differences to 1e-6.
#[test]
fn mlirl_gradient_matches_finite_differences_discounted() {
    for seed in 0..3u64 {
        let mdp = featured_garnet(6, 3, 3, 0.7, seed);
        let visits = random_visits(&mdp, 1, 40, seed);
        let p = Mlirl::default()
            .with_beta(0.5)
            .with_horizon(Horizon::Discounted)
            .problem(&mdp, &visits)
            .unwrap();
        let theta = [0.5, -0.3, 0.8];
        let g = p.value_and_gradient(&theta, &visits).unwrap().1;
        let fd = fd_gradient(&p, &theta, &visits, 1e-5);
        for i in 0..3 {
            assert!(
                (g[i] - fd[i]).abs() <= 1e-6 * (1.0 + fd[i].abs()),
                "seed {seed}, i {i}: {} vs {}",
                g[i],
                fd[i]
            );
        }
    }
}

/// The exact visitation `d_t(s)π_t(a|s)` of the Boltzmann policy of `θ` from the model's start
/// distribution, as visits (a forward pass written out here).
fn exact_visitation(mdp: &Mdp, p: &MlirlProblem<'_>, theta: &[f64], horizon: usize) -> Vec<Visit> {
    let model = p.model(theta).unwrap();
    let mut d = mdp.initial().to_vec();
    let mut out = Vec::new();
    for t in 0..horizon {
        let mut next = vec![0.0; mdp.n_states()];
        for (s, &ds) in d.iter().enumerate() {
            for a in 0..mdp.n_actions(s) {
                let w = ds * model.log_prob(mdp, t, s, a).exp();
                out.push(Visit::new(t, s, a, w));
                let (idx, pr) = mdp.successors(mdp.row(s, a));
                for (&j, &q) in idx.iter().zip(pr) {
                    next[j as usize] += w * q;
                }
            }
        }
        d = next;
    }
    out
}

/// docs/theory.md §4.6 check 2 (well-specified): with weights equal to the exact visitation of
/// π_{θ*}, `L(θ) = Σ_{t,s} d_t(s) Σ_a π_{θ*,t}(a|s) log π_{θ,t}(a|s)` is maximised at θ* (Gibbs'
/// inequality per (t, s)), so `∇L(θ*) = 0` to 1e-8; and θ* beats nearby points. The same
/// holds for the discounted model with any state weights.
#[test]
fn mlirl_gradient_vanishes_at_truth_when_well_specified() {
    let mdp = featured_garnet(7, 3, 3, 0.9, 4);
    let theta_star = [1.0, -0.5, 0.3];
    let p = Mlirl::default()
        .with_horizon(Horizon::Finite(6))
        .problem(&mdp, &[])
        .unwrap();
    let visits = exact_visitation(&mdp, &p, &theta_star, 6);
    let (l_star, g) = p.value_and_gradient(&theta_star, &visits).unwrap();
    let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm < 1e-8, "finite horizon: ‖∇L(θ*)‖ = {norm:e}");
    for dir in [[0.05, 0.0, 0.0], [0.0, -0.05, 0.0], [0.02, 0.02, -0.03]] {
        let th: Vec<f64> = theta_star.iter().zip(dir).map(|(a, b)| a + b).collect();
        assert!(p.value_and_gradient(&th, &visits).unwrap().0 < l_star);
    }
    // Discounted: stationary policy, weights d(s)π*(a|s) for arbitrary d.
    let mdp = mdp.with_discount(0.6).unwrap();
    let p = Mlirl::default()
        .with_beta(0.7)
        .with_horizon(Horizon::Discounted)
        .problem(&mdp, &[])
        .unwrap();
    let model = p.model(&theta_star).unwrap();
    let visits: Vec<Visit> = (0..mdp.n_states())
        .flat_map(|s| {
            let model = &model;
            let mdp = &mdp;
            (0..mdp.n_actions(s)).map(move |a| {
                Visit::new(
                    0,
                    s,
                    a,
                    (1.0 + s as f64) * model.log_prob(mdp, 0, s, a).exp(),
                )
            })
        })
        .collect();
    let g = p.value_and_gradient(&theta_star, &visits).unwrap().1;
    let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm < 1e-8, "discounted: ‖∇L(θ*)‖ = {norm:e}");
}

/// docs/theory.md §4.6 check 3: gradient ascent with a small fixed step (η = 0.01) never decreases L
/// (first-order Taylor: L(θ + ηg) = L(θ) + η‖g‖² + O(η²)), over 100 steps, and increases it.
#[test]
fn mlirl_small_step_ascent_never_decreases() {
    let mdp = featured_garnet(6, 3, 3, 0.9, 9);
    let visits = random_visits(&mdp, 5, 60, 9);
    let p = Mlirl::default()
        .with_horizon(Horizon::Finite(5))
        .problem(&mdp, &visits)
        .unwrap();
    let mut theta = vec![0.0; 3];
    let (l0, _) = p.value_and_gradient(&theta, &visits).unwrap();
    let mut last = l0;
    for it in 0..100 {
        let (_, g) = p.value_and_gradient(&theta, &visits).unwrap();
        for (t, gi) in theta.iter_mut().zip(&g) {
            *t += 0.01 * gi;
        }
        let (l, _) = p.value_and_gradient(&theta, &visits).unwrap();
        assert!(l >= last - 1e-12, "step {it}: {l} < {last}");
        last = l;
    }
    assert!(last > l0 + 1e-3);
}

/// L-BFGS with restarts reaches a stationary point and reports every run; on the
/// well-specified data it recovers the likelihood of θ* (the maximum, by Gibbs).
#[test]
fn mlirl_fit_reaches_well_specified_maximum() {
    let mdp = featured_garnet(7, 3, 3, 0.9, 4);
    let theta_star = [1.0, -0.5, 0.3];
    let settings = Mlirl::default()
        .with_horizon(Horizon::Finite(6))
        .with_restarts(3);
    let p = settings.problem(&mdp, &[]).unwrap();
    let visits = exact_visitation(&mdp, &p, &theta_star, 6);
    let l_star = p.value_and_gradient(&theta_star, &visits).unwrap().0;
    let fit = settings.fit(&mdp, &one(&visits)).unwrap();
    assert_eq!(fit.runs.len(), 3);
    assert!(fit.gradient_norm < 1e-6);
    assert!(fit.log_likelihood <= l_star + 1e-9);
    assert!(
        fit.log_likelihood >= l_star - 1e-8,
        "{} vs {l_star}",
        fit.log_likelihood
    );
}

/// With deterministic demonstrations (always "right" on a chain) the likelihood has no finite
/// maximiser; the L2-penalised fit must stop at a finite θ̂ satisfying the first-order
/// condition of `L(θ) − (λ/2)‖θ‖²`, i.e. `∇L(θ̂) = λθ̂`, with `∇L` recomputed here from the
/// unpenalised problem (independent of the optimiser's own gradient). Its reported
/// log-likelihood is `L(θ̂)` itself, and a negative λ is a setting error.
#[test]
fn mlirl_l2_penalised_fit_is_finite_and_stationary() {
    let mdp = chain5();
    let visits: Vec<Visit> = (0..4).map(|t| Visit::new(t, t, 1, 1.0)).collect();
    let lambda = 0.05;
    let settings = Mlirl::default()
        .with_horizon(Horizon::Finite(4))
        .with_restarts(2)
        .with_l2(lambda);
    let fit = settings.fit(&mdp, &one(&visits)).unwrap();
    assert!(fit.theta().iter().all(|x| x.is_finite() && x.abs() < 1e3));
    let p = settings.problem(&mdp, &visits).unwrap();
    let (l, g) = p.value_and_gradient(fit.theta(), &visits).unwrap();
    assert!((fit.log_likelihood - l).abs() <= 1e-12 * l.abs().max(1.0));
    let residual: f64 = g
        .iter()
        .zip(fit.theta())
        .map(|(gi, ti)| (gi - lambda * ti).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(residual <= 1e-6, "{residual}");
    assert!(Mlirl::default()
        .with_l2(-1.0)
        .fit(&mdp, &one(&visits))
        .is_err());
}

/// The discounted iteration that has not converged is an error, never a silent answer.
#[test]
fn mlirl_discounted_non_convergence_is_an_error() {
    let mdp = featured_garnet(6, 3, 3, 0.9, 1);
    let mut settings = Mlirl::default().with_horizon(Horizon::Discounted);
    settings.max_sweeps = 5;
    let p = settings.problem(&mdp, &[]).unwrap();
    let err = p.model(&[1.0, 1.0, 1.0]).unwrap_err();
    assert!(err.to_string().contains("did not converge"), "{err}");
}

/// A 5-state chain (actions left/right, deterministic) with one-hot state features.
fn chain5() -> Mdp {
    let mut b = Mdp::builder(5, 2);
    for s in 0..5usize {
        b = b
            .transition(s, 0, s.saturating_sub(1), 1.0)
            .transition(s, 1, (s + 1).min(4), 1.0);
    }
    b.rewards(Rewards::PerState(vec![0.0; 5]))
        .discount(0.9)
        .features(FeatureMap::one_hot_states(5))
        .build()
        .unwrap()
}

/// Samples `count` trajectories of length `len` from the Boltzmann policy of `θ`, started at
/// `start`.
fn sample_trajectories(
    mdp: &Mdp,
    p: &MlirlProblem<'_>,
    theta: &[f64],
    start: usize,
    len: usize,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<Visit>> {
    let model = p.model(theta).unwrap();
    (0..count)
        .map(|_| {
            let mut s = start;
            (0..len)
                .map(|t| {
                    let u: f64 = rng.random();
                    let mut acc = 0.0;
                    let mut a = mdp.n_actions(s) - 1;
                    for b in 0..mdp.n_actions(s) {
                        acc += model.log_prob(mdp, t, s, b).exp();
                        if u < acc {
                            a = b;
                            break;
                        }
                    }
                    let v = Visit::new(t, s, a, 1.0);
                    s = mdp.successors(mdp.row(s, a)).0[0] as usize;
                    v
                })
                .collect()
        })
        .collect()
}

/// docs/theory.md §4.6 (EM): the mixture log-likelihood recorded per EM iteration never decreases
/// (1e-9 relative: the M-step is warm-started and monotone, `proofs/mlirl.md`), on a
/// 2-intention mixture, over several EM seeds.
#[test]
fn mlirl_em_log_likelihood_never_decreases() {
    let mdp = chain5();
    let settings = Mlirl::default()
        .with_horizon(Horizon::Finite(6))
        .with_beta(1.0);
    let p = settings.problem(&mdp, &[]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut data = sample_trajectories(&mdp, &p, &[1.0, 0.0, 0.0, 0.0, 0.0], 2, 6, 10, &mut rng);
    data.extend(sample_trajectories(
        &mdp,
        &p,
        &[0.0, 0.0, 0.0, 0.5, 0.3],
        2,
        6,
        10,
        &mut rng,
    ));
    for seed in 0..3 {
        let out = MlirlEm::new(2)
            .with_mlirl(settings.clone())
            .with_seed(seed)
            .with_max_iterations(30)
            .fit(&mdp, &data)
            .unwrap();
        assert!(out.log_likelihood.len() >= 2);
        for w in out.log_likelihood.windows(2) {
            assert!(
                w[1] >= w[0] - 1e-9 * (1.0 + w[0].abs()),
                "seed {seed}: {:?}",
                out.log_likelihood
            );
        }
        let total: f64 = out.priors.iter().sum();
        assert!((total - 1.0).abs() < 1e-12);
    }
}

/// EM recovers two well-separated intentions on the chain with features "at the left end" and
/// "at the right end": one intention has θ = (3, 0), the other θ = (0, 3); 8 trajectories each
/// from the middle, β = 2; EM with 4 seeded restarts (F is not concave: a single run can stall
/// in a mixed solution). Every trajectory's responsibility for its true cluster (up to
/// relabelling) exceeds 0.99 — asserted on responsibilities, not θ (θ is identified only up
/// to invariances).
#[test]
fn mlirl_em_recovers_separated_intentions() {
    let mut ends = vec![0.0; 10];
    ends[0] = 1.0;
    ends[9] = 1.0;
    let mdp = chain5()
        .with_features(Some(FeatureMap::states(5, 2, ends).unwrap()))
        .unwrap();
    let settings = Mlirl::default()
        .with_horizon(Horizon::Finite(6))
        .with_beta(2.0);
    let p = settings.problem(&mdp, &[]).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut data = sample_trajectories(&mdp, &p, &[3.0, 0.0], 2, 6, 8, &mut rng);
    data.extend(sample_trajectories(
        &mdp,
        &p,
        &[0.0, 3.0],
        2,
        6,
        8,
        &mut rng,
    ));
    let out = MlirlEm::new(2)
        .with_mlirl(settings)
        .with_seed(1)
        .with_restarts(4)
        .fit(&mdp, &data)
        .unwrap();
    let label = if out.responsibilities[0][0] > 0.5 {
        0
    } else {
        1
    };
    for (i, z) in out.responsibilities.iter().enumerate() {
        let truth = if i < 8 { label } else { 1 - label };
        assert!(z[truth] > 0.99, "trajectory {i}: {z:?}");
    }
    assert!((out.priors[0] - 0.5).abs() < 0.01);
    // Non-concavity of F (proofs/mlirl.md item 8): F at the midpoint of the two clusters'
    // θ (which equals the midpoint of the solution and its relabelling) is strictly smaller.
    let f = |thetas: &[Vec<f64>]| -> f64 {
        let models: Vec<_> = thetas.iter().map(|t| p.model(t).unwrap()).collect();
        data.iter()
            .map(|tr| {
                let logs: Vec<f64> = models
                    .iter()
                    .zip(&out.priors)
                    .map(|(m, r)| r.ln() + p.log_likelihood(m, tr))
                    .collect();
                let mx = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                mx + logs.iter().map(|x| (x - mx).exp()).sum::<f64>().ln()
            })
            .sum()
    };
    let thetas: Vec<Vec<f64>> = (0..2).map(|k| out.theta(k).to_vec()).collect();
    let found = f(&thetas);
    assert!((found - out.log_likelihood.last().unwrap()).abs() < 1e-9 * (1.0 + found.abs()));
    let mid: Vec<f64> = thetas[0]
        .iter()
        .zip(&thetas[1])
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let at_mid = f(&[mid.clone(), mid]);
    assert!(at_mid < found - 1.0, "F(mid) = {at_mid}, F = {found}");
}

/// Priors (docs/theory.md §4.7; `proofs/bayesian_irl.md` item 3): on the one-state toy the likelihood
/// is constant, so the posterior is the prior restricted to the 11-point grid. Exact part: every
/// in-box step's log ratio equals the change of the prior's log density, written out here
/// (Gaussian σ = 0.5, Laplace b = 0.3, Beta(2, 3) rescaled to [−1, 1]), to 1e-12, and Beta's
/// zero-density end points are never visited. Statistical part: TV(empirical, discrete prior)
/// < 0.05 after 2×10⁵ steps (measured for seed 3: 0.0026, 0.0029, 0.0018; the bound only
/// guards against a wrong target, e.g. a prior ignored or applied twice).
#[test]
fn policywalk_samples_each_prior_on_the_grid() {
    let mdp = Mdp::builder(1, 2)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 0, 1.0)
        .rewards(Rewards::PerState(vec![0.0]))
        .discount(0.5)
        .build()
        .unwrap();
    let grid: Vec<f64> = (0..11).map(|k| -1.0 + 0.2 * k as f64).collect();
    type LogDensity = Box<dyn Fn(f64) -> f64>;
    let cases: [(Prior, LogDensity); 3] = [
        (
            Prior::Gaussian { std_dev: 0.5 },
            Box::new(|r: f64| -r * r / 0.5),
        ),
        (
            Prior::Laplace { scale: 0.3 },
            Box::new(|r: f64| -r.abs() / 0.3),
        ),
        (
            Prior::Beta { a: 2.0, b: 3.0 },
            Box::new(|r: f64| {
                let x = (r + 1.0) / 2.0;
                x.ln() + 2.0 * (1.0 - x).ln()
            }),
        ),
    ];
    for (prior, log_f) in cases {
        let out = PolicyWalk::default()
            .with_step(0.2)
            .with_prior(prior)
            .with_samples(200_000)
            .with_burn_in(1000)
            .with_seed(3)
            .with_record_steps(20_000)
            .fit(&mdp, &pair_visits(&[(0, 1), (0, 0)]))
            .unwrap()
            .chains
            .remove(0);
        for (i, st) in out.trace.iter().enumerate() {
            if st.boundary {
                continue;
            }
            let expected = log_f(st.proposal[0]) - log_f(st.from[0]);
            if expected.is_finite() {
                assert!(
                    (st.log_ratio - expected).abs() < 1e-12,
                    "{prior:?} step {i}"
                );
            } else {
                assert!(
                    !st.accepted,
                    "{prior:?} step {i}: zero-density point accepted"
                );
            }
        }
        let w: Vec<f64> = grid.iter().map(|&r| log_f(r).exp()).collect();
        let z: f64 = w.iter().sum();
        let mut freq = [0.0f64; 11];
        for r in &out.samples {
            freq[((r[0] + 1.0) / 0.2).round() as usize] += 1.0 / out.samples.len() as f64;
        }
        let tv = 0.5
            * freq
                .iter()
                .zip(&w)
                .map(|(f, x)| (f - x / z).abs())
                .sum::<f64>();
        println!("{prior:?}: TV {tv:.4}");
        assert!(tv < 0.05, "{prior:?}: TV {tv}");
        if matches!(prior, Prior::Beta { .. }) {
            assert!(freq[0] == 0.0 && freq[10] == 0.0);
        }
    }
}

/// Multi-chain PolicyWalk on B1 (exact posterior by enumeration): chain 0 of `fit` with 4 chains is
/// exactly `run` (same seed, stream 0, start R = 0); the chains are reproducible; with 4 chains
/// of 20 000 steps after 2 000 burn-in, split-R̂ is below 1.01 on every coordinate, and the
/// pooled mean is within 4 reported MCSEs of the exact posterior mean (4σ: a false failure has
/// probability below 1e-4 per coordinate if the MCSE is honest). A chain of 100 steps reports
/// an ESS far below the 400 needed for MCSE ≤ 0.05·sd.
#[test]
fn b1_multi_chain_diagnostics_are_honest() {
    use apprentice::irl::mcmc_diagnostics::{MIN_ESS, RHAT_THRESHOLD};
    let (mdp, pairs, grid, _lp, p) = b1_exact();
    let walk = b1_walk()
        .with_samples(20_000)
        .with_burn_in(2_000)
        .with_seed(11);
    let out = walk
        .clone()
        .with_chains(4)
        .fit(&mdp, &pair_visits(&pairs))
        .unwrap();
    assert_eq!(out.chains.len(), 4);
    assert_eq!(
        out.chains[0],
        walk.fit(&mdp, &pair_visits(&pairs))
            .unwrap()
            .chains
            .remove(0)
    );
    assert_eq!(
        out,
        walk.clone()
            .with_chains(4)
            .fit(&mdp, &pair_visits(&pairs))
            .unwrap()
    );
    // Over-dispersed starts: the first stored draws of the chains are not all equal.
    assert!(out
        .chains
        .iter()
        .any(|c| c.samples[0] != out.chains[0].samples[0]));
    let d = out.diagnostics.as_ref().unwrap();
    let mean = out.reward.state_rewards().unwrap();
    for j in 0..3 {
        let exact_mean: f64 = grid.iter().zip(&p).map(|(r, w)| w * r[j]).sum();
        println!(
            "B1 coordinate {j}: mean {:.4} (exact {exact_mean:.4}), MCSE {:.4}, ESS {:.0}, R̂ {:.4}",
            mean[j], d[j].mcse, d[j].ess, d[j].rhat
        );
        assert!(d[j].rhat < RHAT_THRESHOLD, "R̂ {}", d[j].rhat);
        assert!(d[j].ess >= MIN_ESS);
        assert!(
            (mean[j] - exact_mean).abs() <= 4.0 * d[j].mcse,
            "coordinate {j}: |{} − {exact_mean}| > 4·{}",
            mean[j],
            d[j].mcse
        );
        assert!((d[j].mean - mean[j]).abs() < 1e-12);
    }
    let short = b1_walk()
        .with_samples(100)
        .with_burn_in(0)
        .with_seed(11)
        .with_chains(2)
        .fit(&mdp, &pair_visits(&pairs))
        .unwrap();
    let d = short.diagnostics.unwrap();
    assert!(d.iter().any(|x| x.ess < MIN_ESS));
    assert!(walk
        .clone()
        .with_chains(0)
        .fit(&mdp, &pair_visits(&pairs))
        .is_err());
}

/// Memory budget: a chain whose stored draws exceed the budget (10¹² samples) is refused
/// before it runs, naming the samples.
#[test]
fn birl_refuses_chains_beyond_the_memory_budget() {
    let (mdp, pairs, ..) = b1_exact();
    let e = b1_walk()
        .with_samples(1_000_000_000_000)
        .with_chains(2)
        .fit(&mdp, &pair_visits(&pairs))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("1000000000000 samples") && e.contains("memory budget"),
        "{e}"
    );
}

/// MLIRL with an L2 penalty: every run's `log_likelihood` is `L(θ)` recomputed at the run's θ
/// by an independent model evaluation (`value_and_gradient`), its `maximum.value` is
/// `L − (λ/2)‖θ‖²`, and the outcome's `penalised_objective` / `log_likelihood` are those of the
/// best run (to 1e-12 relative). A horizon of 10⁹ and 10⁹ restarts are refused by the memory
/// budget before allocating.
#[test]
fn mlirl_objectives_are_named_apart_and_memory_is_bounded() {
    let mdp = featured_garnet(6, 2, 3, 0.9, 4);
    let visits = random_visits(&mdp, 5, 30, 8);
    let l2 = 0.7;
    let fit = Mlirl::default()
        .with_horizon(Horizon::Finite(5))
        .with_restarts(3)
        .with_l2(l2)
        .fit(&mdp, &one(&visits))
        .unwrap();
    let problem = Mlirl::default()
        .with_horizon(Horizon::Finite(5))
        .problem(&mdp, &visits)
        .unwrap();
    for r in &fit.runs {
        let (ll, _) = problem.value_and_gradient(&r.maximum.x, &visits).unwrap();
        let n2: f64 = r.maximum.x.iter().map(|x| x * x).sum();
        assert!((r.log_likelihood - ll).abs() <= 1e-12 * (1.0 + ll.abs()));
        assert!((r.maximum.value - (ll - 0.5 * l2 * n2)).abs() <= 1e-10 * (1.0 + ll.abs()));
    }
    let best = &fit.runs[fit.best_run];
    assert_eq!(fit.penalised_objective, best.maximum.value);
    assert_eq!(fit.log_likelihood, best.log_likelihood);
    assert!(fit
        .runs
        .iter()
        .all(|r| r.maximum.value <= fit.penalised_objective));
    let e = Mlirl::default()
        .with_horizon(Horizon::Finite(1_000_000_000))
        .problem(&mdp, &visits)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("horizon 1000000000") && e.contains("memory budget"),
        "{e}"
    );
    let e = Mlirl::default()
        .with_horizon(Horizon::Finite(5))
        .with_restarts(1_000_000_000)
        .fit(&mdp, &one(&visits))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--restarts 1000000000"), "{e}");
}

/// Issue 11 item 7 (long runs show progress): the observer of
/// `PolicyWalk::fit_observed` only watches. With 3 chains of 1 000 burn-in + 5 000 samples
/// it is called once per `PROGRESS_STEPS` = 1024 steps of each chain, i.e. ⌊6000/1024⌋ = 5 times
/// per chain and 15 times in all, with the running total of steps done by all chains: the
/// reported totals, sorted, are exactly 1024, 2048, …, 15·1024 (each call adds 1024 to a shared
/// counter), never above 3·6000; and the chains are bit-for-bit those of `fit`.
#[test]
fn birl_progress_observer_counts_steps_and_changes_nothing() {
    use apprentice::irl::birl::PROGRESS_STEPS;
    use std::sync::Mutex;
    let (mdp, pairs, _grid, _lp, _p) = b1_exact();
    let walk = b1_walk()
        .with_samples(5_000)
        .with_burn_in(1_000)
        .with_seed(3);
    let seen = Mutex::new(Vec::new());
    let observed = walk
        .clone()
        .with_chains(3)
        .fit_observed(&mdp, &pair_visits(&pairs), &|d| {
            seen.lock().unwrap().push(d)
        })
        .unwrap();
    assert_eq!(
        observed,
        walk.clone()
            .with_chains(3)
            .fit(&mdp, &pair_visits(&pairs))
            .unwrap()
    );
    let mut seen = seen.into_inner().unwrap();
    seen.sort_unstable();
    let per_chain = 6_000 / PROGRESS_STEPS as u64;
    let expected: Vec<u64> = (1..=3 * per_chain)
        .map(|i| i * PROGRESS_STEPS as u64)
        .collect();
    assert_eq!(seen, expected);
    assert!(*seen.last().unwrap() <= 3 * 6_000);
}

/// Issue 18: PolicyWalk's likelihood counts each observed pair once, so it accepts
/// demonstrations, unit-weight visits or a deterministic policy, and refuses what it cannot
/// count: weighted visits and feature expectations are `Error::Unsupported` naming the method
/// (`birl`), before any chain runs. The refusals hold whatever the settings, so this uses B1.
#[test]
fn birl_refuses_weighted_visits_and_feature_expectations() {
    use apprentice::irl::ExpertData;
    use apprentice::Error;
    let (mdp, pairs, ..) = b1_exact();
    let walk = b1_walk().with_samples(10).with_burn_in(0);
    let mut weighted = pair_visits(&pairs);
    weighted[0][0].weight = 2.0;
    let mu = vec![0.5; 3];
    for (what, expert) in [
        ("weighted visits", ExpertData::Visits(&weighted)),
        ("feature expectations", ExpertData::FeatureExpectations(&mu)),
    ] {
        match walk.fit(&mdp, expert) {
            Err(Error::Unsupported(m)) => assert!(m.contains("birl"), "{what}: {m}"),
            other => panic!("{what}: expected Unsupported, got {other:?}"),
        }
    }
    // Unit weights are accepted.
    assert!(walk.fit(&mdp, &pair_visits(&pairs)).is_ok());
}

//! Theory checks for MaxEnt IRL (Ziebart et al. 2008) and maximum-causal-entropy IRL (Ziebart
//! et al. 2010): docs/theory.md §4.4, §4.5, §4.8; `proofs/maxent_irl.md`, `proofs/mce_irl.md`.
//!
//! Models: Garnet(n, A, b) (stochastic, docs/theory.md family P3), deterministic Garnets (b = 1), the
//! deterministic 4×4 grid of family M1 and a layered model (every state belongs to one time
//! step) built inline below, and the risky lottery (`envs::theory::risky_lottery`). Expected
//! values come from closed forms, finite differences, or a second computation through
//! independent code (`measure::finite_horizon_occupancy`, `measure::occupancy`,
//! `plan::soft`), never from the output under test. Tolerances are stated at each test.

// Index loops over states and steps mirror the formulas being checked.
#![allow(clippy::needless_range_loop)]

use apprentice::demos::{Demonstrations, Trajectory};
use apprentice::envs::theory::risky_lottery;
use apprentice::envs::Garnet;
use apprentice::irl::maxent::{MaxEnt, MaxEntForward, PathModel};
use apprentice::irl::mce::MaxCausalEntropy;
use apprentice::irl::mce_selection::select_l2;
use apprentice::irl::reward_model::RewardModel;
use apprentice::mdp::{FeatureMap, Mdp, NonStationaryPolicy, Policy, Rewards};
use apprentice::measure::{finite_horizon_occupancy, occupancy, LearnerPolicy};
use apprentice::optim::OptimTermination;
use apprentice::Error;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5eed)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn normal_vec(r: &mut ChaCha8Rng, k: usize, scale: f64) -> Vec<f64> {
    (0..k)
        .map(|_| scale * (2.0 * r.random::<f64>() - 1.0))
        .collect()
}

/// A Garnet with random state features (k = 3), a random initial distribution, and either a
/// horizon with discount `gamma` or (horizon `None`) the discounted model.
fn garnet(seed: u64, n: usize, a: usize, b: usize, horizon: Option<usize>, gamma: f64) -> Mdp {
    let mut r = rng(seed);
    let base = Garnet::new(n, a, b)
        .seed(seed)
        .discount(0.9)
        .build()
        .unwrap();
    let phi: Vec<f64> = (0..n * 3).map(|_| r.random::<f64>()).collect();
    let mut init: Vec<f64> = (0..n).map(|_| r.random::<f64>() + 0.05).collect();
    let z: f64 = init.iter().sum();
    init.iter_mut().for_each(|x| *x /= z);
    base.with_features(Some(FeatureMap::states(n, 3, phi).unwrap()))
        .unwrap()
        .with_initial(init)
        .unwrap()
        .with_horizon(horizon)
        .unwrap()
        .with_discount(gamma)
        .unwrap()
}

/// A random stochastic policy with every probability ≥ 0.05/A.
fn random_policy(mdp: &Mdp, r: &mut ChaCha8Rng) -> Policy {
    let mut rows = Vec::with_capacity(mdp.n_rows());
    for s in 0..mdp.n_states() {
        let w: Vec<f64> = (0..mdp.n_actions(s))
            .map(|_| r.random::<f64>() + 0.05)
            .collect();
        let z: f64 = w.iter().sum();
        rows.extend(w.iter().map(|x| x / z));
    }
    Policy::stochastic(mdp, rows).unwrap()
}

fn random_non_stationary(mdp: &Mdp, horizon: usize, r: &mut ChaCha8Rng) -> NonStationaryPolicy {
    NonStationaryPolicy {
        steps: (0..horizon).map(|_| random_policy(mdp, r)).collect(),
    }
}

/// `Σ_t γ^t d_t(s,a)` of a non-stationary policy, by `measure::finite_horizon_occupancy`.
fn discounted_rows(mdp: &Mdp, pi: &NonStationaryPolicy, gamma: f64) -> Vec<f64> {
    let fh = finite_horizon_occupancy(mdp, pi).unwrap();
    let mut out = vec![0.0; mdp.n_rows()];
    let mut w = 1.0;
    for d in &fh.state_actions {
        for (o, x) in out.iter_mut().zip(d) {
            *o += w * x;
        }
        w *= gamma;
    }
    out
}

/// The exact `f̃` of a demonstrator with per-row occupancy `x`, in the coordinates of `model`.
fn counts(mdp: &Mdp, model: RewardModel, x: &[f64]) -> Vec<f64> {
    model.expected_features(mdp, x).unwrap()
}

const MODELS: [RewardModel; 3] = [
    RewardModel::States,
    RewardModel::StateActions,
    RewardModel::Features,
];

/// The deterministic 4×4 grid of family M1: 4 moves (+x, +y, −x, −y), moves off the grid stay,
/// `γ = 1`, horizon 6, start in the corner 0.
fn grid_m1() -> Mdp {
    let side = 4;
    let mut rows = Vec::new();
    for s in 0..side * side {
        let (x, y) = (s % side, s / side);
        for (dx, dy) in [(1i64, 0i64), (0, 1), (-1, 0), (0, -1)] {
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            let next = if (0..side as i64).contains(&nx) && (0..side as i64).contains(&ny) {
                (ny as usize) * side + nx as usize
            } else {
                s
            };
            rows.push(vec![(next, 1.0)]);
        }
    }
    let mut init = vec![0.0; side * side];
    init[0] = 1.0;
    Mdp::builder(side * side, 4)
        .transitions_rows(rows)
        .rewards(Rewards::PerState(vec![0.0; side * side]))
        .discount(1.0)
        .horizon(Some(6))
        .initial(init)
        .build()
        .unwrap()
}

/// A layered model: `layers` layers of `width` states; a state of layer `l < layers − 1` moves
/// to random states of layer `l + 1` (2 successors per action), the last layer moves to the
/// absorbing sink `z` (the last state). `ρ` is spread over layer 0 and the horizon is
/// `layers + 1`, so the state at step `t ≤ layers` is in layer `t` (the sink at `t = layers`)
/// and a potential with `Φ(z) = 0` telescopes to `−Φ(s_0)` over an episode.
fn layered(seed: u64, layers: usize, width: usize, gamma: f64) -> Mdp {
    let mut r = rng(seed);
    let n = layers * width + 1;
    let z = n - 1;
    let mut rows = Vec::new();
    for s in 0..n {
        for _ in 0..2 {
            if s == z || s / width == layers - 1 {
                rows.push(vec![(z, 1.0)]);
            } else {
                let l = s / width + 1;
                let a = l * width + r.random_range(0..width);
                let mut b = l * width + r.random_range(0..width);
                if b == a {
                    b = l * width + (b - l * width + 1) % width;
                }
                let p = 0.2 + 0.6 * r.random::<f64>();
                let mut row = vec![(a, p), (b, 1.0 - p)];
                row.sort_by_key(|e| e.0);
                rows.push(row);
            }
        }
    }
    let mut init = vec![0.0; n];
    for s in 0..width {
        init[s] = 1.0 / width as f64;
    }
    Mdp::builder(n, 2)
        .transitions_rows(rows)
        .rewards(Rewards::PerState(vec![0.0; n]))
        .discount(gamma)
        .horizon(Some(layers + 1))
        .initial(init)
        .build()
        .unwrap()
}

/// An objective returning its value and gradient.
type Objective<'a> = &'a dyn Fn(&[f64]) -> (f64, Vec<f64>);

/// `(g(θ + h u) − g(θ − h u))/(2h)` against `∇g·u`; returns `|fd − analytic|/max(1, |analytic|)`.
fn fd_error(f: Objective<'_>, theta: &[f64], u: &[f64], h: f64) -> f64 {
    let (_, grad) = f(theta);
    let shifted = |c: f64| -> Vec<f64> { theta.iter().zip(u).map(|(t, d)| t + c * d).collect() };
    let fd = (f(&shifted(h)).0 - f(&shifted(-h)).0) / (2.0 * h);
    let an = dot(&grad, u);
    (fd - an).abs() / an.abs().max(1.0)
}

// ---------------------------------------------------------------------------------------------
// Finite-difference gradients (docs/theory.md §4.4 check 1, §4.5 check 3)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(12)))]

    /// ∇g = f̃ − μ_θ of the MCE dual matches central differences along random directions, for
    /// every reward parameterisation, finite horizon (γ = 1 and γ = 0.8) and discounted
    /// (γ = 0.8). Step h = 1e-4: the truncation error is O(h²·g''') ≈ 1e-8·T³ and the rounding
    /// error O(ε|g|/h) ≈ 1e-11 (discounted: soft VI's certified 1e-12 relative error divided by
    /// h, ≈ 1e-8), both far below the 1e-6 relative tolerance.
    #[test]
    fn mce_gradient_matches_finite_differences(seed in 0u64..10_000) {
        let mut r = rng(seed);
        for (horizon, gamma) in [(Some(5), 1.0), (Some(4), 0.8), (None, 0.8)] {
            let mdp = garnet(seed, 7, 3, 3, horizon, gamma);
            let demo = random_policy(&mdp, &mut r);
            for model in MODELS {
                let k = model.dim(&mdp).unwrap();
                let settings = MaxCausalEntropy::default().with_reward(model);
                let x = match horizon {
                    Some(t) => discounted_rows(&mdp, &NonStationaryPolicy::repeat(demo.clone(), t), gamma),
                    None => occupancy(&mdp, &demo).unwrap().unnormalised_state_action(),
                };
                let target = counts(&mdp, model, &x);
                let theta = normal_vec(&mut r, k, 1.0);
                let u = normal_vec(&mut r, k, 1.0);
                let f = |th: &[f64]| {
                    let g = settings.gradient(&mdp, &target, th).unwrap();
                    (g.objective, g.gradient)
                };
                let e = fd_error(&f, &theta, &u, 1e-4);
                prop_assert!(e < 1e-6, "{model:?} {horizon:?} γ={gamma}: relative error {e}");
            }
        }
    }

    /// ∇L = f̃ − Σ_t D_t·f of the MaxEnt log-likelihood (path-model forward pass) matches central
    /// differences on stochastic Garnets, for every parameterisation (same step and tolerance
    /// as above).
    #[test]
    fn maxent_gradient_matches_finite_differences(seed in 0u64..10_000) {
        let mut r = rng(seed);
        let mdp = garnet(seed, 6, 3, 2, Some(5), 1.0);
        for model in MODELS {
            let k = model.dim(&mdp).unwrap();
            let settings = MaxEnt::default().with_reward(model);
            let target = normal_vec(&mut r, k, 1.0).iter().map(|x| x.abs()).collect::<Vec<_>>();
            let theta = normal_vec(&mut r, k, 1.0);
            let u = normal_vec(&mut r, k, 1.0);
            let f = |th: &[f64]| {
                let g = settings.gradient(&mdp, &target, th).unwrap();
                (g.objective, g.gradient)
            };
            let e = fd_error(&f, &theta, &u, 1e-4);
            prop_assert!(e < 1e-6, "{model:?}: relative error {e}");
        }
    }

    /// Concavity of the MCE dual along random lines (docs/theory.md §4.5 check 2): second differences
    /// g(θ + (j+1)h u) − 2g(θ + jh u) + g(θ + (j−1)h u) ≤ 1e-9·max(1, |g|) for h = 0.3 over 12
    /// points, finite horizon and discounted. (Rounding of g is ~1e-14 relative; discounted
    /// g carries soft VI's certified 1e-12 relative error, so 1e-9 is a safe allowance.)
    #[test]
    fn mce_dual_is_concave_along_random_lines(seed in 0u64..10_000) {
        let mut r = rng(seed);
        for (horizon, gamma) in [(Some(6), 1.0), (None, 0.7)] {
            let mdp = garnet(seed, 6, 3, 3, horizon, gamma);
            for model in MODELS {
                let k = model.dim(&mdp).unwrap();
                let settings = MaxCausalEntropy::default().with_reward(model);
                let target = normal_vec(&mut r, k, 2.0);
                let theta = normal_vec(&mut r, k, 2.0);
                let u = normal_vec(&mut r, k, 1.0);
                let g: Vec<f64> = (0..12)
                    .map(|j| {
                        let th: Vec<f64> = theta.iter().zip(&u).map(|(t, d)| t + 0.3 * j as f64 * d).collect();
                        settings.gradient(&mdp, &target, &th).unwrap().objective
                    })
                    .collect();
                for j in 1..11 {
                    let second = g[j + 1] - 2.0 * g[j] + g[j - 1];
                    prop_assert!(second <= 1e-9 * g[j].abs().max(1.0), "{model:?} {horizon:?}: {second}");
                }
            }
        }
    }

    /// The identity of docs/theory.md §4.5: for f̃ the exact counts of a random non-stationary π_D,
    /// g(θ) = E_{π_D}[Σ_t γ^t log π_{θ,t}(a_t|s_t)], the right side computed from π_D's per-step
    /// occupancy by `measure::finite_horizon_occupancy` and the model's log-probabilities
    /// (relative 1e-10). Discounted analogue: g(θ) = Σ_{s,a} x_D(s,a) log π_θ(a|s) with x_D from
    /// an occupancy solve (relative 1e-9: soft VI's certified 1e-12 error times ‖x‖₁ = 1/(1−γ)).
    #[test]
    fn mce_dual_equals_the_causal_log_likelihood(seed in 0u64..10_000) {
        let mut r = rng(seed);
        let (t, gamma) = (5, 0.9);
        let mdp = garnet(seed, 7, 3, 3, Some(t), gamma);
        let pi_d = random_non_stationary(&mdp, t, &mut r);
        let fh = finite_horizon_occupancy(&mdp, &pi_d).unwrap();
        let x = discounted_rows(&mdp, &pi_d, gamma);
        for model in MODELS {
            let settings = MaxCausalEntropy::default().with_reward(model);
            let theta = normal_vec(&mut r, model.dim(&mdp).unwrap(), 1.5);
            let g = settings.gradient(&mdp, &counts(&mdp, model, &x), &theta).unwrap().objective;
            let m = settings.evaluate(&mdp, &theta).unwrap();
            let mut rhs = 0.0;
            let mut w = 1.0;
            for step in 0..t {
                let p = m.step_probs(step);
                for (row, d) in fh.state_actions[step].iter().enumerate() {
                    rhs += w * d * p[row].ln();
                }
                w *= gamma;
            }
            prop_assert!((g - rhs).abs() <= 1e-10 * rhs.abs().max(1.0), "{model:?}: {g} vs {rhs}");
        }
        let disc = garnet(seed, 7, 3, 3, None, gamma);
        let pi = random_policy(&disc, &mut r);
        let xd = occupancy(&disc, &pi).unwrap().unnormalised_state_action();
        for model in MODELS {
            let settings = MaxCausalEntropy::default().with_reward(model);
            let theta = normal_vec(&mut r, model.dim(&disc).unwrap(), 1.5);
            let g = settings.gradient(&disc, &counts(&disc, model, &xd), &theta).unwrap().objective;
            let p = settings.evaluate(&disc, &theta).unwrap();
            let rhs: f64 = xd.iter().zip(p.step_probs(0)).map(|(x, q)| x * q.ln()).sum();
            prop_assert!((g - rhs).abs() <= 1e-9 * rhs.abs().max(1.0), "{model:?}: {g} vs {rhs}");
        }
    }

    /// For deterministic dynamics MaxEnt's local policy is exactly the MCE policy (γ = 1), and
    /// log Z^0 = V_0 (docs/theory.md §4.4 check 3); both forward rules then give the same visitation.
    /// Tolerance 1e-12 (the two recursions perform the same operations up to a log of 1).
    #[test]
    fn maxent_local_policy_is_the_mce_policy_for_deterministic_dynamics(seed in 0u64..10_000) {
        let mut r = rng(seed);
        let mdp = garnet(seed, 8, 3, 1, Some(6), 1.0);
        prop_assert_eq!(PathModel::of(&mdp), PathModel::Deterministic);
        let theta = normal_vec(&mut r, 8, 2.0);
        let me = MaxEnt::default().evaluate(&mdp, &theta).unwrap();
        let mce = MaxCausalEntropy::default().evaluate(&mdp, &theta).unwrap();
        for t in 0..6 {
            for s in 0..8 {
                for a in 0..3 {
                    let (p, q) = (me.policy_prob(&mdp, t, s, a), mce.policy_prob(&mdp, t, s, a));
                    prop_assert!((p - q).abs() < 1e-12, "t={t} s={s} a={a}: {p} vs {q}");
                }
            }
        }
        for (z, v) in me.log_partition_per_state.iter().zip(&mce.values) {
            prop_assert!((z - v).abs() < 1e-12 * v.abs().max(1.0));
        }
        let dyn_forward = MaxEnt::default().with_forward(MaxEntForward::Dynamics).evaluate(&mdp, &theta).unwrap();
        for (a, b) in dyn_forward.visitation.iter().zip(&me.visitation) {
            prop_assert!((a - b).abs() < 1e-12);
        }
        for (a, b) in me.visitation.iter().zip(&mce.occupancy) {
            prop_assert!((a - b).abs() < 1e-12);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Feature matching and family M1 (docs/theory.md §4.4 checks 2, §4.5 check 4)
// ---------------------------------------------------------------------------------------------

/// At the maximiser of the dual the model matches the target counts: f̃ from a random
/// full-support stationary π_D (so f̃ is in the relative interior of the achievable set), three
/// random features, finite horizon and discounted. The fit stops on ‖∇‖₂ = ‖f̃ − μ_θ‖₂ ≤ 1e-8,
/// so feature matching is checked by recomputing μ_θ at the returned θ with a fresh evaluation.
#[test]
fn mce_fit_matches_the_target_features() {
    for seed in 0..4u64 {
        let mut r = rng(seed);
        for horizon in [Some(6), None] {
            let mdp = garnet(seed, 8, 3, 3, horizon, 0.8);
            let pi = random_policy(&mdp, &mut r);
            let x = match horizon {
                Some(t) => discounted_rows(&mdp, &NonStationaryPolicy::repeat(pi.clone(), t), 0.8),
                None => occupancy(&mdp, &pi).unwrap().unnormalised_state_action(),
            };
            let target = counts(&mdp, RewardModel::Features, &x);
            let settings = MaxCausalEntropy::default()
                .with_reward(RewardModel::Features)
                .with_gradient_tolerance(1e-8);
            let fit = settings.fit(&mdp, &target).unwrap();
            assert_eq!(
                fit.optimiser_termination,
                OptimTermination::GradientTolerance
            );
            let mu = settings
                .evaluate(&mdp, fit.theta())
                .unwrap()
                .expected_features;
            let gap = mu
                .iter()
                .zip(&target)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(gap <= 1e-8, "seed {seed} {horizon:?}: ‖μ − f̃‖ = {gap}");
            assert!(matches!(
                (&fit.learner_policy, horizon),
                (LearnerPolicy::NonStationary(_), Some(_)) | (LearnerPolicy::Stationary(_), None)
            ));
        }
    }
}

/// Σ_t Σ_s d*_t(s) KL(π*_t(·|s) ‖ π̂_t(·|s)), the KL divergence between the path distributions
/// of two non-stationary policies from the same start (chain rule of KL).
fn path_kl(mdp: &Mdp, star: &NonStationaryPolicy, hat: &NonStationaryPolicy) -> f64 {
    let fh = finite_horizon_occupancy(mdp, star).unwrap();
    let mut kl = 0.0;
    for (t, d) in fh.states.iter().enumerate() {
        for s in 0..mdp.n_states() {
            for a in 0..mdp.n_actions(s) {
                let (p, q) = (star.steps[t].prob(mdp, s, a), hat.steps[t].prob(mdp, s, a));
                if p > 0.0 {
                    kl += d[s] * p * (p / q).ln();
                }
            }
        }
    }
    kl
}

/// Family M1: deterministic 4×4 grid, one-hot state features, horizon 6, f̃ the exact counts of
/// π_{θ*} (computed by `measure::finite_horizon_occupancy` of the MCE policy of θ*). Both MaxEnt
/// and MCE fits recover the path distribution: KL(P_θ* ‖ P_θ̂) ≤ 1e-9 and ‖μ − f̃‖₂ ≤ 1e-6.
/// θ̂ = θ* is not tested: θ is identified only up to invariances (docs/theory.md §4.4).
#[test]
fn family_m1_recovers_the_path_distribution() {
    let mdp = grid_m1();
    let mut r = rng(11);
    let theta_star = normal_vec(&mut r, 16, 1.0);
    let star = MaxCausalEntropy::default()
        .evaluate(&mdp, &theta_star)
        .unwrap()
        .non_stationary_policy()
        .unwrap();
    let fh = finite_horizon_occupancy(&mdp, &star).unwrap();
    let mut target = vec![0.0; 16];
    for d in &fh.states {
        for (t, x) in target.iter_mut().zip(d) {
            *t += x;
        }
    }
    let mce = MaxCausalEntropy::default()
        .with_gradient_tolerance(1e-9)
        .fit(&mdp, &target)
        .unwrap();
    let me = MaxEnt::default()
        .with_gradient_tolerance(1e-9)
        .fit(&mdp, &target)
        .unwrap();
    let LearnerPolicy::NonStationary(mce_policy) = &mce.learner_policy else {
        panic!("finite horizon gives a non-stationary policy")
    };
    for (name, hat, mu) in [
        ("mce", mce_policy, &mce.model.expected_features),
        (
            "maxent",
            &me.non_stationary_policy,
            &me.model.expected_features,
        ),
    ] {
        let kl = path_kl(&mdp, &star, hat);
        assert!(
            (0.0..=1e-9).contains(&kl.max(0.0)) && kl > -1e-12,
            "{name}: KL {kl}"
        );
        let gap = mu
            .iter()
            .zip(&target)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(gap <= 1e-6, "{name}: ‖μ − f̃‖ = {gap}");
    }
}

// ---------------------------------------------------------------------------------------------
// The risky lottery (docs/theory.md §4.4 pitfall)
// ---------------------------------------------------------------------------------------------

/// With the lottery's true rewards θ = (0, 2, −10, 0) as state rewards, the non-causal model
/// picks "risky" with probability (½e² + ½e⁻¹⁰)/(½e² + ½e⁻¹⁰ + 1) ≈ 0.787 (E[e^r] weighting) and
/// the causal one with e⁻⁴/(1 + e⁻⁴) ≈ 0.018 (e^{E[r]}); closed forms to 1e-12, and the
/// docs/theory.md's rounded values to 5e-4.
#[test]
fn risky_lottery_gap() {
    let mdp = risky_lottery().unwrap();
    let theta = [0.0, 2.0, -10.0, 0.0];
    let me = MaxEnt::default().evaluate(&mdp, &theta).unwrap();
    assert_eq!(me.path_model, PathModel::StochasticApproximation);
    let w = 0.5 * 2f64.exp() + 0.5 * (-10f64).exp();
    let p_noncausal = me.policy_prob(&mdp, 0, 0, 1);
    assert!((p_noncausal - w / (w + 1.0)).abs() < 1e-12);
    assert!((p_noncausal - 0.787).abs() < 5e-4, "{p_noncausal}");
    let mce = MaxCausalEntropy::default().evaluate(&mdp, &theta).unwrap();
    let p_causal = mce.policy_prob(&mdp, 0, 0, 1);
    let e4 = (-4f64).exp();
    assert!((p_causal - e4 / (1.0 + e4)).abs() < 1e-12);
    assert!((p_causal - 0.018).abs() < 5e-4, "{p_causal}");
    // The dynamics-only forward pass (Algorithm 1) puts ½ of the risky mass on each outcome,
    // the path model reweights by Z: the win gets ½e²/(½e² + ½e⁻¹⁰) of it.
    let alg1 = MaxEnt::default()
        .with_forward(MaxEntForward::Dynamics)
        .evaluate(&mdp, &theta)
        .unwrap();
    let win = mdp.row(1, 0);
    assert!((alg1.visitation[win] - 0.5 * p_noncausal).abs() < 1e-12);
    let share = 0.5 * 2f64.exp() / w;
    assert!((me.visitation[win] - share * p_noncausal).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Shaping invariance (docs/theory.md §4.8, §4.5 check 5)
// ---------------------------------------------------------------------------------------------

/// The per-row shaping term `γ Σ_{s'} P(s'|s,a) Φ(s') − Φ(s)`.
fn shaping_rows(mdp: &Mdp, phi: &[f64]) -> Vec<f64> {
    (0..mdp.n_states())
        .flat_map(|s| mdp.rows_of(s).map(move |row| (s, row)))
        .map(|(s, row)| mdp.discount() * mdp.expect(row, phi) - phi[s])
        .collect()
}

/// MCE with state-action rewards θ and shaped θ' = θ + (γPΦ − Φ): (a) discounted Garnet — the
/// policy is unchanged (1e-10) and the dual at the exact counts of a random π_D is unchanged
/// (1e-9 relative); (b) finite horizon on the layered model with Φ(sink) = 0 — the policy at
/// every (step, state) pair that can occur (the state's own layer) and the dual are unchanged.
/// Potential shaping telescopes to −Φ(s_0), which the ρ·V term absorbs (docs/theory.md §4.8).
#[test]
fn mce_is_invariant_to_potential_shaping() {
    let settings = MaxCausalEntropy::default().with_reward(RewardModel::StateActions);
    for seed in 0..4u64 {
        let mut r = rng(100 + seed);
        // (a) discounted
        let mdp = garnet(seed, 7, 3, 3, None, 0.85);
        let theta = normal_vec(&mut r, mdp.n_rows(), 1.0);
        let phi = normal_vec(&mut r, 7, 3.0);
        let shaped: Vec<f64> = theta
            .iter()
            .zip(shaping_rows(&mdp, &phi))
            .map(|(a, b)| a + b)
            .collect();
        let x = occupancy(&mdp, &random_policy(&mdp, &mut r))
            .unwrap()
            .unnormalised_state_action();
        let (p, q) = (
            settings.evaluate(&mdp, &theta).unwrap(),
            settings.evaluate(&mdp, &shaped).unwrap(),
        );
        for (a, b) in p.step_probs(0).iter().zip(q.step_probs(0)) {
            assert!((a - b).abs() < 1e-10);
        }
        let (g, gs) = (
            settings.gradient(&mdp, &x, &theta).unwrap().objective,
            settings.gradient(&mdp, &x, &shaped).unwrap().objective,
        );
        assert!(
            (g - gs).abs() <= 1e-9 * g.abs().max(1.0),
            "discounted: {g} vs {gs}"
        );
        // (b) finite horizon, layered
        let (layers, width) = (4, 3);
        let lm = layered(seed, layers, width, 0.9);
        let n = lm.n_states();
        let theta = normal_vec(&mut r, lm.n_rows(), 1.0);
        let mut phi = normal_vec(&mut r, n, 3.0);
        phi[n - 1] = 0.0;
        let shaped: Vec<f64> = theta
            .iter()
            .zip(shaping_rows(&lm, &phi))
            .map(|(a, b)| a + b)
            .collect();
        let pi_d = random_non_stationary(&lm, layers + 1, &mut r);
        let x = discounted_rows(&lm, &pi_d, 0.9);
        let (p, q) = (
            settings.evaluate(&lm, &theta).unwrap(),
            settings.evaluate(&lm, &shaped).unwrap(),
        );
        for t in 0..layers {
            for s in t * width..(t + 1) * width {
                for a in 0..2 {
                    let (u, v) = (p.policy_prob(&lm, t, s, a), q.policy_prob(&lm, t, s, a));
                    assert!((u - v).abs() < 1e-10, "t={t} s={s}: {u} vs {v}");
                }
            }
        }
        let (g, gs) = (
            settings.gradient(&lm, &x, &theta).unwrap().objective,
            settings.gradient(&lm, &x, &shaped).unwrap().objective,
        );
        assert!(
            (g - gs).abs() <= 1e-10 * g.abs().max(1.0),
            "finite horizon: {g} vs {gs}"
        );
    }
}

/// MaxEnt's log-likelihood and local policy are invariant to potential shaping of the rewards
/// under deterministic dynamics (γ = 1), where the path reward telescopes exactly: the layered
/// construction with one successor per action, Φ(sink) = 0, f̃ the exact counts of a random
/// π_D. (Under stochastic dynamics the approximation's path weight uses E[Φ(s')] per step and
/// does not telescope path by path.)
#[test]
fn maxent_is_invariant_to_potential_shaping_for_deterministic_dynamics() {
    let settings = MaxEnt::default().with_reward(RewardModel::StateActions);
    for seed in 0..4u64 {
        let mut r = rng(200 + seed);
        let (layers, width) = (4, 3);
        // Deterministic layered model: each action moves to one state of the next layer.
        let n = layers * width + 1;
        let z = n - 1;
        let mut rows = Vec::new();
        for s in 0..n {
            for _ in 0..2 {
                if s == z || s / width == layers - 1 {
                    rows.push(vec![(z, 1.0)]);
                } else {
                    rows.push(vec![(
                        (s / width + 1) * width + r.random_range(0..width),
                        1.0,
                    )]);
                }
            }
        }
        let mut init = vec![0.0; n];
        init[..width]
            .iter_mut()
            .for_each(|x| *x = 1.0 / width as f64);
        let mdp = Mdp::builder(n, 2)
            .transitions_rows(rows)
            .rewards(Rewards::PerState(vec![0.0; n]))
            .discount(1.0)
            .horizon(Some(layers + 1))
            .initial(init)
            .build()
            .unwrap();
        let theta = normal_vec(&mut r, mdp.n_rows(), 1.0);
        let mut phi = normal_vec(&mut r, n, 3.0);
        phi[z] = 0.0;
        let shaped: Vec<f64> = theta
            .iter()
            .zip(shaping_rows(&mdp, &phi))
            .map(|(a, b)| a + b)
            .collect();
        let x = discounted_rows(&mdp, &random_non_stationary(&mdp, layers + 1, &mut r), 1.0);
        let (l, ls) = (
            settings.gradient(&mdp, &x, &theta).unwrap().objective,
            settings.gradient(&mdp, &x, &shaped).unwrap().objective,
        );
        assert!((l - ls).abs() <= 1e-10 * l.abs().max(1.0), "{l} vs {ls}");
        let (p, q) = (
            settings.evaluate(&mdp, &theta).unwrap(),
            settings.evaluate(&mdp, &shaped).unwrap(),
        );
        for t in 0..layers {
            for s in t * width..(t + 1) * width {
                for a in 0..2 {
                    assert!(
                        (p.policy_prob(&mdp, t, s, a) - q.policy_prob(&mdp, t, s, a)).abs() < 1e-10
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------------

/// Non-finite θ or f̃, overflowing rewards, wrong lengths and horizon 0 are typed errors.
#[test]
fn bad_input_is_a_typed_error() {
    let mdp = garnet(1, 5, 2, 2, Some(4), 1.0);
    let mce = MaxCausalEntropy::default();
    let me = MaxEnt::default();
    let ok = vec![0.0; 5];
    let nan = vec![0.0, f64::NAN, 0.0, 0.0, 0.0];
    let inf = vec![0.0, 0.0, f64::INFINITY, 0.0, 0.0];
    assert!(matches!(
        mce.gradient(&mdp, &ok, &nan),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        mce.gradient(&mdp, &inf, &ok),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        me.gradient(&mdp, &ok, &nan),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        me.gradient(&mdp, &inf, &ok),
        Err(Error::NonFinite { .. })
    ));
    // Rewards near the largest double overflow the soft values: an error, never a value.
    let huge = vec![1.7e308; 5];
    assert!(matches!(
        mce.gradient(&mdp, &ok, &huge),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        me.gradient(&mdp, &ok, &huge),
        Err(Error::NonFinite { .. })
    ));
    let disc = garnet(1, 5, 2, 2, None, 0.9);
    assert!(matches!(
        mce.gradient(&disc, &ok, &huge),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        mce.gradient(&mdp, &ok, &[0.0; 3]),
        Err(Error::Shape { what: "theta", .. })
    ));
    assert!(matches!(
        mce.gradient(&mdp, &[0.0; 4], &ok),
        Err(Error::Shape { .. })
    ));
    assert!(matches!(
        mce.clone().with_horizon(0).gradient(&mdp, &ok, &ok),
        Err(Error::Setting {
            name: "horizon",
            ..
        })
    ));
    assert!(matches!(
        me.clone().with_horizon(0).gradient(&mdp, &ok, &ok),
        Err(Error::Setting {
            name: "horizon",
            ..
        })
    ));
    assert!(matches!(
        me.gradient(&disc, &ok, &ok),
        Err(Error::Unsupported(_))
    ));
    assert!(matches!(
        mce.clone().with_l2(f64::NAN).gradient(&mdp, &ok, &ok),
        Err(Error::Setting { name: "l2", .. })
    ));
}

// ---------------------------------------------------------------------------------------------
// Held-out likelihood and the cross-validated choice of λ (irl::mce_selection)
// ---------------------------------------------------------------------------------------------

/// The one-decision model of the `irl::mce` module docs: from state 0, action 0 → state 1
/// (reward θ₁), action 1 → state 2 (reward θ₂), both absorbing; horizon 2, γ = 1.
fn one_decision() -> Mdp {
    Mdp::builder(3, 2)
        .transitions_rows(vec![
            vec![(1, 1.0)],
            vec![(2, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
        ])
        .rewards(Rewards::PerState(vec![0.0; 3]))
        .discount(1.0)
        .horizon(Some(2))
        .initial(vec![1.0, 0.0, 0.0])
        .build()
        .unwrap()
}

/// The causal log-likelihood in closed form on the one-decision model at θ = (0, 1, 0):
/// `π_0(0|0) = e/(1+e)`, and at step 1 every action of an absorbing state leads to the same
/// state, so `π_1(a|s) = 1/2`. The trajectory 0 →a0→ 1 →a1→ 1 has log-likelihood
/// `ln(e/(1+e)) + ln ½`; a third step is cut by the horizon. A probability that underflows to 0
/// (θ₂ = −800 makes `π_0(1|0) = e^{−800}/(1 + e^{−800}) = 0` in doubles) is an error naming the
/// trajectory and step, never a silent −∞ or NaN.
#[test]
fn mce_log_likelihood_closed_form() {
    let mdp = one_decision();
    let settings = MaxCausalEntropy::default();
    let model = settings.evaluate(&mdp, &[0.0, 1.0, 0.0]).unwrap();
    let demos = Demonstrations::new(vec![
        Trajectory::new(vec![0, 1, 1, 1], vec![0, 1, 0]).unwrap()
    ])
    .unwrap();
    let e = 1f64.exp();
    let expect = (e / (1.0 + e)).ln() + 0.5f64.ln();
    let got = model.log_likelihood(&mdp, &demos).unwrap();
    assert!((got - expect).abs() < 1e-12, "{got} vs {expect}");
    let extreme = settings.evaluate(&mdp, &[0.0, 0.0, -800.0]).unwrap();
    let to_two = Demonstrations::new(vec![Trajectory::new(vec![0, 2], vec![1]).unwrap()]).unwrap();
    let err = extreme.log_likelihood(&mdp, &to_two).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err:?}");
    assert!(err.to_string().contains("trajectory 0, step 0"), "{err}");
}

/// `select_l2`'s held-out scores equal a by-hand K-fold computation (trajectory i in fold
/// i mod K, fit on the rest with `MaxCausalEntropy::fit`, sum of `log_likelihood` over the
/// folds), the chosen λ is the arg-max, and the returned fit is the fit on all demonstrations
/// at that λ (same θ to 1e-12). Bad settings are typed errors.
#[test]
fn l2_selection_is_k_fold_held_out_likelihood() {
    let mdp = garnet(3, 8, 2, 3, Some(6), 0.9);
    let expert = apprentice::plan::BackwardInduction::default()
        .solve(&mdp)
        .unwrap()
        .policy();
    let demos = apprentice::demos::Sampling::new(9, 6)
        .with_seed(4)
        .sample_non_stationary(&mdp, &expert)
        .unwrap();
    let settings = MaxCausalEntropy::default().with_horizon(6);
    let candidates = [1e-2, 1e-1, 1.0];
    let k = 3;
    let chosen = select_l2(&settings, &mdp, &demos, &candidates, k).unwrap();
    for (j, &l2) in candidates.iter().enumerate() {
        let mut total = 0.0;
        for fold in 0..k {
            let pick = |held: bool| {
                let t: Vec<Trajectory> = demos
                    .trajectories()
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| (i % k == fold) == held)
                    .map(|(_, t)| t.clone())
                    .collect();
                Demonstrations::new(t).unwrap()
            };
            let fit = settings
                .clone()
                .with_l2(l2)
                .fit(&mdp, &pick(false))
                .unwrap();
            total += fit.model.log_likelihood(&mdp, &pick(true)).unwrap();
        }
        assert!(
            (chosen.held_out[j] - total).abs() <= 1e-9 * total.abs(),
            "λ = {l2}"
        );
    }
    let best = (0..3)
        .max_by(|&a, &b| chosen.held_out[a].total_cmp(&chosen.held_out[b]))
        .unwrap();
    assert_eq!(chosen.l2, candidates[best]);
    let refit = settings
        .clone()
        .with_l2(chosen.l2)
        .fit(&mdp, &demos)
        .unwrap();
    for (a, b) in refit.theta().iter().zip(chosen.fit.theta()) {
        assert!((a - b).abs() < 1e-12);
    }
    for (c, f) in [
        (&[][..], 3),
        (&[-1.0][..], 3),
        (&[f64::NAN][..], 3),
        (&[0.1][..], 1),
        (&[0.1][..], 10),
    ] {
        let e = select_l2(&settings, &mdp, &demos, c, f).unwrap_err();
        assert!(matches!(e, Error::Setting { .. }), "{e:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 11: discounted MCE at high discounts, log-space soft policies, memory budget,
// feasibility gap and normalised EVD
// ---------------------------------------------------------------------------------------------

/// The soft-optimal (α = 1) policy of per-row rewards `r` on a discounted model, by plain soft
/// value iteration written here (log-sum-exp with max subtraction, 20 000 sweeps — far more
/// than the `ln ε / ln γ ≈ 3 600` sweeps a 0.99-contraction needs to reach rounding level),
/// independent of `plan::soft`.
fn reference_soft_policy(mdp: &Mdp, r: &[f64]) -> Vec<f64> {
    let g = mdp.discount();
    let mut v = vec![0.0; mdp.n_states()];
    let q = |v: &[f64], row: usize| {
        let (ns, ps) = mdp.successors(row);
        r[row]
            + g * ns
                .iter()
                .zip(ps)
                .map(|(&j, &p)| p * v[j as usize])
                .sum::<f64>()
    };
    for _ in 0..20_000 {
        v = (0..mdp.n_states())
            .map(|s| {
                let qs: Vec<f64> = mdp.rows_of(s).map(|row| q(&v, row)).collect();
                let m = qs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                m + qs.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
            })
            .collect();
    }
    let mut pi = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let qs: Vec<f64> = mdp.rows_of(s).map(|row| q(&v, row)).collect();
        let m = qs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let z: f64 = qs.iter().map(|x| (x - m).exp()).sum();
        for (row, x) in mdp.rows_of(s).zip(&qs) {
            pi[row] = (x - m).exp() / z;
        }
    }
    pi
}

/// `x = ρ (I − γ P_π)^{-1}` per state by dense Gaussian elimination with partial pivoting
/// (written here), then `x(s)` summed over actions: the discounted state visitation.
fn reference_state_visitation(mdp: &Mdp, rho: &[f64], pi: &[f64]) -> Vec<f64> {
    let n = mdp.n_states();
    let g = mdp.discount();
    // Solve (I − γ P_πᵀ) x = ρ.
    let mut a = vec![vec![0.0; n + 1]; n];
    for s in 0..n {
        a[s][s] += 1.0;
        a[s][n] = rho[s];
    }
    for s in 0..n {
        for row in mdp.rows_of(s) {
            let (ns, ps) = mdp.successors(row);
            for (&j, &p) in ns.iter().zip(ps) {
                a[j as usize][s] -= g * p * pi[row];
            }
        }
    }
    for c in 0..n {
        let piv = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, piv);
        for i in 0..n {
            if i != c {
                let f = a[i][c] / a[c][c];
                for k in c..=n {
                    a[i][k] -= f * a[c][k];
                }
            }
        }
    }
    (0..n).map(|s| a[s][n] / a[s][s]).collect()
}

/// Demonstrations of the optimal policy (policy iteration) sampled with a fixed seed.
fn expert_demos(mdp: &Mdp, episodes: usize, length: usize, seed: u64) -> Demonstrations {
    let expert = apprentice::plan::PolicyIteration::default()
        .solve(mdp)
        .unwrap();
    let expert = Policy::Deterministic(expert.policy);
    apprentice::demos::Sampling::new(episodes, length)
        .with_seed(seed)
        .sample(mdp, &expert)
        .unwrap()
}

/// Issue 11 item 1: discounted MCE on the 6×6 slippery gridworld at γ = 0.9 and 0.99 and on a
/// 16-state Garnet at γ = 0.9 (which used to fail with "the bound stalled" before the first
/// gradient) runs to the gradient tolerance, and its optimum satisfies the regularised
/// first-order condition `f̃ − μ_θ = λθ` where every term is computed here independently:
/// `f̃` by a direct loop over the demonstrations (discounted counts of every recorded state,
/// averaged), `ρ` the
/// empirical start, the soft policy of `r_θ` by [`reference_soft_policy`] and `μ_θ` by a dense
/// linear solve ([`reference_state_visitation`]). Tolerance `1e-5 + ‖∇‖₂` in the sup norm,
/// `‖∇‖₂` as reported by the fit (≤ 1e-6 when it converges, required ≤ 1e-3); the inner soft values are certified to ≲ 1e-9 relative (their
/// effect on `μ_θ` is of that order times `1/(1−γ)`), and the dense solve is accurate to
/// ≈ 1e-12 at these sizes.
#[test]
fn discounted_mce_runs_at_high_discounts_and_meets_the_first_order_condition() {
    let models: Vec<(&str, Mdp)> = vec![
        (
            "slippery 6×6 γ=0.9",
            apprentice::envs::SlipperyGridworld::new(6)
                .discount(0.9)
                .build()
                .unwrap(),
        ),
        (
            "slippery 6×6 γ=0.99",
            apprentice::envs::SlipperyGridworld::new(6)
                .discount(0.99)
                .build()
                .unwrap(),
        ),
        (
            "garnet 16 γ=0.9",
            Garnet::new(16, 4, 3).seed(5).discount(0.9).build().unwrap(),
        ),
    ];
    let l2 = 0.01;
    for (name, mdp) in models {
        let demos = expert_demos(&mdp, 20, 60, 1);
        let fit = MaxCausalEntropy::default()
            .with_l2(l2)
            .fit(&mdp, &demos)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        // At γ = 0.99 the dual is ill-conditioned (curvature up to ~1/(1−γ)² against λ = 0.01)
        // and L-BFGS may stop with `NoProgress` once the objective's rounding hides the
        // remaining increase; the run must still end near the optimum.
        assert!(
            matches!(
                fit.optimiser_termination,
                OptimTermination::GradientTolerance | OptimTermination::NoProgress
            ),
            "{name}: {:?}",
            fit.termination
        );
        assert!(
            fit.gradient_norm <= 1e-3,
            "{name}: ‖∇‖ = {:e}",
            fit.gradient_norm
        );
        let g = mdp.discount();
        let n = mdp.n_states();
        let m = demos.n_trajectories() as f64;
        let mut target = vec![0.0; n];
        let mut rho = vec![0.0; n];
        for t in demos.trajectories() {
            rho[t.states()[0] as usize] += 1.0 / m;
            let mut w = 1.0;
            // Every recorded state, the last one (after the last action) included, as
            // `RewardModel::empirical` documents for state rewards without a horizon.
            for &s in t.states() {
                target[s as usize] += w / m;
                w *= g;
            }
        }
        let r: Vec<f64> = (0..n)
            .flat_map(|s| mdp.rows_of(s).map(move |_| s))
            .map(|s| fit.theta()[s])
            .collect();
        let pi = reference_soft_policy(&mdp, &r);
        let mu = reference_state_visitation(&mdp, &rho, &pi);
        // The independent residual is the gradient: at most the reported ‖∇‖₂ (plus 1e-5 for
        // the inner tolerances and the two solves).
        let allowed = 1e-5 + fit.gradient_norm;
        for s in 0..n {
            let residual = target[s] - mu[s] - l2 * fit.theta()[s];
            assert!(
                residual.abs() < allowed,
                "{name}: state {s}: f̃ − μ − λθ = {residual:e} (allowed {allowed:e})"
            );
        }
    }
}

/// Issue 11 item 9: on a one-state model whose soft values are of size 10⁹ (rewards ~10⁷,
/// γ = 0.99) the soft policies are normalised in log space: each sums to 1 within 8 ε (was
/// 1.8e-9 off, rejected as a policy), in soft value iteration, discounted MCE and MaxEnt.
/// Expected probabilities: the softmax of the rewards `(0, 1, 0.5)` shifted by 10⁷ (the state
/// has one successor, so `Q(a) = r(a) + γV` differs from `r(a)` by a constant), computed here.
#[test]
fn soft_policies_of_huge_values_sum_to_one() {
    let big = 1e7;
    let r = [big, big + 1.0, big + 0.5];
    let mdp = Mdp::builder(1, 3)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 0, 1.0)
        .transition(0, 2, 0, 1.0)
        .rewards(Rewards::PerRow(r.to_vec()))
        .discount(0.99)
        .features(FeatureMap::states(1, 2, vec![1.0, 2.0]).unwrap())
        .build()
        .unwrap();
    let z: f64 = [0.0f64, 1.0, 0.5].iter().map(|x| x.exp()).sum();
    let expected: Vec<f64> = [0.0f64, 1.0, 0.5].iter().map(|x| x.exp() / z).collect();
    let check = |p: &[f64], what: &str| {
        let sum: f64 = p.iter().sum();
        assert!((sum - 1.0).abs() <= 8.0 * f64::EPSILON, "{what}: sum {sum}");
        for (a, b) in p.iter().zip(&expected) {
            // Q − max Q loses ε·10⁹ ≈ 2e-7 absolute to rounding of the values.
            assert!((a - b).abs() < 1e-6, "{what}: {a} vs {b}");
        }
    };
    let sol = apprentice::plan::soft::SoftValueIteration::default()
        .with_temperature(1.0)
        .with_tolerance(apprentice::plan::soft::attainable_tolerance(&mdp, 1.0))
        .solve(&mdp)
        .unwrap();
    match &sol.policy {
        Policy::Stochastic(p) => check(p, "soft value iteration"),
        _ => unreachable!(),
    }
    sol.policy.check(&mdp).unwrap();
    // MCE at θ giving the same per-row rewards.
    let mce = MaxCausalEntropy::default().with_reward(RewardModel::StateActions);
    let model = mce.evaluate(&mdp, &r).unwrap();
    let p = model.stationary_policy().unwrap();
    p.check(&mdp).unwrap();
    match &p {
        Policy::Stochastic(p) => check(p, "mce"),
        _ => unreachable!(),
    }
    // MaxEnt over 5 steps: the last step's policy is the softmax of r alone.
    let fh = mdp.with_horizon(Some(5)).unwrap();
    let me = MaxEnt::default().with_reward(RewardModel::StateActions);
    let model = me.evaluate(&fh, &r).unwrap();
    let pol = model.local_policy();
    for step in &pol.steps {
        step.check(&fh).unwrap();
    }
    match &pol.steps[4] {
        Policy::Stochastic(p) => check(p, "maxent"),
        _ => unreachable!(),
    }
}

/// Issue 11 item 7: a horizon whose per-step tables exceed the memory budget is refused by the
/// library fit (a typed error naming the horizon and the budget) before allocating: 10⁹ steps
/// × 16 rows × 8 bytes = 119 GiB > the default 4 GiB.
#[test]
fn huge_horizons_are_refused_before_allocating() {
    let mdp = apprentice::envs::SlipperyGridworld::new(2)
        .discount(0.9)
        .build()
        .unwrap();
    let demos = expert_demos(&mdp, 2, 5, 1);
    for e in [
        MaxCausalEntropy::default()
            .with_horizon(1_000_000_000)
            .fit(&mdp, &demos)
            .unwrap_err(),
        MaxEnt::default()
            .with_horizon(1_000_000_000)
            .fit(&mdp, &demos)
            .unwrap_err(),
    ] {
        let text = e.to_string();
        assert!(
            text.contains("horizon 1000000000") && text.contains("memory budget"),
            "{text}"
        );
    }
}

/// Issue 11 item 1 (soft value iteration): a tolerance below the f64 floor of the values is
/// refused at once as provably unreachable (one state, reward 0, two actions, γ = 0.999999:
/// `V = ln 2/(1−γ) ≈ 6.9·10⁵`, and one sweep's rounding allowance ÷ (1−γ) is ≳ 1e-3, so
/// 1e-8 is unreachable), while `attainable_tolerance` is reached and certified against the
/// closed form `ln 2/(1−γ)`.
#[test]
fn soft_value_iteration_refuses_unreachable_tolerances_and_reaches_attainable_ones() {
    use apprentice::plan::soft::{attainable_tolerance, SoftValueIteration};
    let g = 0.999999;
    let mdp = Mdp::builder(1, 2)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 0, 1.0)
        .rewards(Rewards::PerRow(vec![0.0, 0.0]))
        .discount(g)
        .build()
        .unwrap();
    let e = SoftValueIteration::default()
        .with_temperature(1.0)
        .with_tolerance(1e-8)
        .solve(&mdp)
        .unwrap_err();
    assert!(e.to_string().contains("cannot be certified"), "{e}");
    let tol = attainable_tolerance(&mdp, 1.0);
    assert!(tol < 1.0, "attainable tolerance {tol}");
    let sol = SoftValueIteration::default()
        .with_temperature(1.0)
        .with_tolerance(tol)
        .with_max_iterations(100_000_000)
        .solve(&mdp)
        .unwrap();
    assert_eq!(sol.termination, apprentice::plan::Termination::Converged);
    let exact = 2f64.ln() / (1.0 - g);
    assert!((sol.values[0] - exact).abs() <= sol.bound + 1e-6 * exact);
    // A sweep limit ends the run with a valid bound.
    let capped = SoftValueIteration::default()
        .with_temperature(1.0)
        .with_tolerance(tol)
        .with_max_iterations(10)
        .solve(&mdp)
        .unwrap();
    assert_eq!(
        capped.termination,
        apprentice::plan::Termination::MaxIterations
    );
    assert!((capped.values[0] - exact).abs() <= capped.bound);
}

/// Feasibility gap, zero case: the exact discounted occupancy of a random stochastic policy on
/// a random Garnet (by `measure::occupancy`, a sparse solve) is achievable, so its gap is 0 up
/// to the LP's accuracy (≈ 1e-8 of the mass 1/(1−γ) = 10; tolerance 1e-5) — and the same
/// for the finite-horizon aggregate `Σ_t γ^t d_t` of a random non-stationary policy
/// (`measure::finite_horizon_occupancy`).
#[test]
fn feasibility_gap_is_zero_for_achievable_counts() {
    use apprentice::measure::feasibility_gap;
    let mut r = rng(7);
    let mdp = garnet(7, 12, 3, 3, None, 0.9);
    let pi = random_policy(&mdp, &mut r);
    let x = occupancy(&mdp, &pi).unwrap().unnormalised_state_action();
    let gap = feasibility_gap(&mdp, &x, None).unwrap();
    assert!(gap.gap < 1e-5 && gap.lp_value.abs() < 1e-5, "{gap:?}");
    let fh = garnet(8, 10, 3, 2, Some(6), 0.95);
    let ns = random_non_stationary(&fh, 6, &mut r);
    let x = discounted_rows(&fh, &ns, 0.95);
    let gap = feasibility_gap(&fh, &x, Some(6)).unwrap();
    assert!(gap.gap < 1e-5, "{gap:?}");
    // Perturbing one row's count by δ moves it off the set by at most δ (and here by more
    // than 0, as the flow constraints pin every row's total): a positive gap ≤ δ.
    let mut y = occupancy(&mdp, &pi).unwrap().unnormalised_state_action();
    y[0] += 0.3;
    let gap = feasibility_gap(&mdp, &y, None).unwrap();
    assert!(gap.gap > 1e-3 && gap.gap <= 0.3 + 1e-5, "{gap:?}");
}

/// State 0: action 0 stays, action 1 moves to the absorbing state 1; reward `r1` per step in
/// state 1 (0 in state 0), γ = 1/2, start in state 0.
fn stay_or_move(r1: f64) -> Mdp {
    Mdp::builder(2, 2)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 1, 1.0)
        .transition(1, 0, 1, 1.0)
        .transition(1, 1, 1, 1.0)
        .rewards(Rewards::PerState(vec![0.0, r1]))
        .discount(0.5)
        .initial(vec![1.0, 0.0])
        .build()
        .unwrap()
}

/// Feasibility gap, a hand-derived positive case (`proofs/feasibility_gap.md`, example):
/// state 0 with action 0 staying and action 1 moving to the absorbing state 1, start in 0.
/// Discounted, γ = 1/2: occupancies `(p, q, z)` satisfy `p/2 + q = 1`, `z = q`, so the counts
/// `(0, 1, 0, 0)` are at distance `p + |q − 1| + z = 1 + p`, minimal 1 at `p = 0`. Horizon 2,
/// γ = 1: the aggregate is `(p + pu, (1 − p) + p(1 − u), 1 − p)` (u = step-1 probability of
/// staying) and the distance `1 + 2pu`, minimal 1.
#[test]
fn feasibility_gap_of_impossible_counts_is_the_hand_derived_distance() {
    use apprentice::measure::feasibility_gap;
    let mdp = stay_or_move(0.0);
    let gap = feasibility_gap(&mdp, &[0.0, 1.0, 0.0, 0.0], None).unwrap();
    assert!((gap.gap - 1.0).abs() < 1e-6, "{gap:?}");
    assert!((gap.lp_value - 1.0).abs() < 1e-6, "{gap:?}");
    let fh = mdp
        .with_horizon(Some(2))
        .unwrap()
        .with_discount(1.0)
        .unwrap();
    let gap = feasibility_gap(&fh, &[0.0, 1.0, 0.0, 0.0], Some(2)).unwrap();
    assert!((gap.gap - 1.0).abs() < 1e-6, "{gap:?}");
}

/// Normalised EVD on a model computed by hand: two states, γ = 1/2, ρ = (1, 0); in state 0
/// action 0 stays (reward 0) and action 1 moves to the absorbing state 1 (reward 1 on both of
/// its self-loops). `V*(1) = 1/(1−γ) = 2`, `V*(0) = max(γV*(0), γV*(1)) = 1` (moving
/// earns `0 + γ·2 = 1`, staying for ever 0), so `J* = 1`. Uniform: `V(1) = 2`,
/// `V(0) = ½(γV(0)) + ½(γ·2)` → `V(0)(1 − 1/4) = 1/2`, `V(0) = 2/3`. So an EVD of 1/6 is
/// `(1/6)/(1 − 2/3) = 1/2`.
#[test]
fn normalised_evd_matches_the_hand_computation() {
    let mdp = stay_or_move(1.0);
    let n = apprentice::measure::normalised_evd(&mdp, 1.0 / 6.0).unwrap();
    assert!((n.optimal - 1.0).abs() < 1e-12, "{n:?}");
    assert!((n.uniform - 2.0 / 3.0).abs() < 1e-12, "{n:?}");
    assert!((n.value - 0.5).abs() < 1e-12, "{n:?}");
    // All-zero rewards: every policy is as good as uniform, the ratio is undefined.
    let flat = mdp.with_rewards(vec![0.0; 4]).unwrap();
    assert!(apprentice::measure::normalised_evd(&flat, 0.0).is_err());
}

/// Issue 18: an expert given as feature expectations is the same expert as the demonstrations
/// they were computed from. `fit(mdp, &demos)` maximises the dual for the demonstrations'
/// empirical counts `f̃` on the model with their empirical start distribution; handing that
/// `f̃` and that model to `fit` as `ExpertData::FeatureExpectations` is the same concave
/// problem, so the rewards agree up to the optimiser's stopping point (λ = 0.1 makes the
/// objective 0.1-strongly concave, so a gradient tolerance of 1e-10 leaves θ within 1e-9 of
/// the maximiser; 1e-7 is asserted). The counts are computed independently of the library's
/// empirical-count code: MaxEnt (state reward, undiscounted, first `T` recorded states) by
/// hand; MCE (feature reward, discount γ, cut at `T`) by `ExpertData::feature_expectations`,
/// whose model is the one with the demonstrations' empirical start.
#[test]
fn feature_expectations_expert_gives_the_demonstrations_reward() {
    use apprentice::demos::{empirical_initial, Sampling};
    use apprentice::irl::ExpertData;
    let horizon = 5;
    let base = Garnet::new(6, 2, 2)
        .seed(9)
        .build()
        .unwrap()
        .with_horizon(Some(horizon))
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let phi: Vec<f64> = (0..6 * 3).map(|_| rng.random::<f64>()).collect();
    let mdp = base
        .with_features(Some(FeatureMap::states(6, 3, phi).unwrap()))
        .unwrap();
    let demos = Sampling::new(30, horizon)
        .with_seed(8)
        .sample(&mdp, &Policy::uniform(&mdp))
        .unwrap();
    let close = |a: &[f64], b: &[f64], what: &str| {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-7, "{what}: {x} vs {y}");
        }
    };

    // MaxEnt, one reward per state: f̃(s) = (1/m) Σ_i #{t < T : s_t = s}.
    let maxent = MaxEnt::default()
        .with_l2(0.1)
        .with_gradient_tolerance(1e-10);
    let mut counts = vec![0.0; 6];
    for t in demos.trajectories() {
        for &s in t.states().iter().take(horizon) {
            counts[s as usize] += 1.0;
        }
    }
    counts
        .iter_mut()
        .for_each(|c| *c /= demos.n_trajectories() as f64);
    let learn = mdp
        .with_initial(empirical_initial(&mdp, &demos).unwrap())
        .unwrap();
    let from_demos = maxent.fit(&mdp, &demos).unwrap();
    let from_counts = maxent.fit(&learn, &counts).unwrap();
    close(
        from_demos.reward.row_rewards(),
        from_counts.reward.row_rewards(),
        "maxent rewards",
    );

    // MCE, feature-linear reward: μ_E and the model from ExpertData's own conversion.
    let mce = MaxCausalEntropy::default()
        .with_reward(RewardModel::Features)
        .with_l2(0.1)
        .with_gradient_tolerance(1e-10);
    let features = ExpertData::from(&demos)
        .feature_expectations(&mdp, "test")
        .unwrap();
    let from_demos = mce.fit(&mdp, &demos).unwrap();
    let from_mu = mce.fit(&features.model, &features.mu).unwrap();
    close(
        from_demos.reward.weights().unwrap(),
        from_mu.reward.weights().unwrap(),
        "mce weights",
    );
    close(
        from_demos.reward.row_rewards(),
        from_mu.reward.row_rewards(),
        "mce rewards",
    );
    // Forms without an exact target are refused, naming the method.
    let policy = Policy::uniform(&mdp);
    match mce.fit(&mdp, &policy) {
        Err(Error::Unsupported(m)) => assert!(m.contains("mce"), "{m}"),
        other => panic!("expected Unsupported, got {other:?}"),
    }
}

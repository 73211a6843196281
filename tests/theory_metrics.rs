//! Theory checks for demonstrations and metrics: potential shaping (Q, values, optimal and
//! soft-optimal policies), EPIC (its definition, invariances, D(R, −R) = 1, pseudometric
//! properties, the expected-reward pitfall), EVD, normalised performance, feature-expectation
//! distance, misprediction rate, policy ℓ₁ and reward ℓ₂ distances, the 1/√m convergence of
//! empirical feature expectations, seeded sampling, the `apprentice.demos/1` JSON Lines format,
//! `apprentice sample`, and every bad-input error path (docs/theory.md §0, §1.8, §4.2, §4.8).
//!
//! Proofs checked: `proofs/shaping_invariance.md`, `proofs/epic.md`,
//! `proofs/feature_expectation_estimates.md` (and `proofs/occupancy_identities.md` for the
//! identities used). Random models are Garnet(n, k, 3) (docs/theory.md family P3) with n ∈ {5, 8, 20},
//! k ∈ {2, 3}, γ ∈ {0.5, 0.9, 0.99}; case counts are modest (12–32; `PROPTEST_CASES` raises
//! them). Every expected value comes from a closed form, a hand computation, an enumeration of
//! the definition written here, or a second method — never from the output of the code under
//! test. Value tolerances are relative to `R_max/(1−γ)` (docs/theory.md §0: 1e-9) unless a sharper
//! argument is given; statistical checks use fixed seeds and 5σ margins.

// Index loops over states and rows mirror the formulas (Σ_s, Σ_{s,a}) being checked.
#![allow(clippy::needless_range_loop)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use apprentice::demos::{
    counts, empirical_policy, empirical_visitation, jsonl, DemoError, Demonstrations,
    FeatureEstimator, Sampling, Trajectory, Unvisited,
};
use apprentice::envs::Garnet;
use apprentice::io;
use apprentice::mdp::{FeatureMap, Mdp, NonStationaryPolicy, Policy, Rewards};
use apprentice::measure::epic::{Epic, TransitionReward};
use apprentice::measure::metrics::{
    evd_of_policy, exact_feature_expectations, feature_expectation_distance, linear_rewards,
    misprediction_rate, normalise, normalised_performance, policy_l1_distance, reward_l2_distances,
    state_weights, ExpectedValueDifference, LearnerPolicy, StateWeights,
};
use apprentice::measure::shaping::shaped_rewards;
use apprentice::measure::{feature_expectations, occupancy};
use apprentice::plan::soft::SoftValueIteration;
use apprentice::plan::{evaluate_policy, q_from_v, PolicyIteration};
use apprentice::{Error, PolicyError};
use proptest::prelude::*;
use proptest::sample::select;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BIN: &str = env!("CARGO_BIN_EXE_apprentice");

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// Proptest cases: `default`, or `PROPTEST_CASES` when it is set.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn garnet_params() -> impl Strategy<Value = (usize, usize, f64, u64)> {
    (
        select(vec![5usize, 8, 20]),
        select(vec![2usize, 3]),
        select(vec![0.5f64, 0.9, 0.99]),
        any::<u64>(),
    )
}

fn garnet(n: usize, k: usize, g: f64, seed: u64) -> Mdp {
    Garnet::new(n, k, 3).discount(g).seed(seed).build().unwrap()
}

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn uniform_vec(r: &mut ChaCha8Rng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| lo + (hi - lo) * r.random::<f64>()).collect()
}

/// A random distribution with every entry ≥ 0.05/(1.05 n).
fn random_distribution(r: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let w = uniform_vec(r, n, 0.05, 1.0);
    let t: f64 = w.iter().sum();
    w.iter().map(|x| x / t).collect()
}

/// A random stochastic policy with every probability ≥ 0.05/A (so all actions are used).
fn random_stochastic(mdp: &Mdp, r: &mut ChaCha8Rng) -> Policy {
    let mut p = Vec::with_capacity(mdp.n_rows());
    for s in 0..mdp.n_states() {
        p.extend(random_distribution(r, mdp.n_actions(s)));
    }
    Policy::stochastic(mdp, p).unwrap()
}

fn random_deterministic(mdp: &Mdp, r: &mut ChaCha8Rng) -> Policy {
    Policy::Deterministic(
        (0..mdp.n_states())
            .map(|s| r.random_range(0..mdp.n_actions(s)) as u32)
            .collect(),
    )
}

/// The same policy written as one-hot probabilities (a different code path in every consumer).
fn one_hot(mdp: &Mdp, actions: &[u32]) -> Policy {
    let mut p = vec![0.0; mdp.n_rows()];
    for (s, &a) in actions.iter().enumerate() {
        p[mdp.row(s, a as usize)] = 1.0;
    }
    Policy::stochastic(mdp, p).unwrap()
}

/// Random state features in [0, 1]^k.
fn with_random_features(mdp: &Mdp, k: usize, r: &mut ChaCha8Rng) -> Mdp {
    let data = uniform_vec(r, mdp.n_states() * k, 0.0, 1.0);
    mdp.with_features(Some(FeatureMap::states(mdp.n_states(), k, data).unwrap()))
        .unwrap()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sup(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// docs/theory.md §0 value tolerance: 1e-9 · max(1, R_max/(1−γ)) for rewards of size `r_max`.
fn tol_v(r_max: f64, g: f64) -> f64 {
    1e-9 * (r_max / (1.0 - g)).max(1.0)
}

/// The two-state chain of the CLI tests: state 0 has "stay" (0) and "move" (1, to state 1),
/// state 1 is absorbing; reward 1 per step in state 1. γ = 0.9 gives V* = (9, 10) (Bellman:
/// V*(1) = 1/(1 − 0.9), V*(0) = max(0.9 V*(0), 0.9 V*(1))), π*(0) = move.
fn two_state(initial: Vec<f64>) -> Mdp {
    Mdp::builder(2, 2)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 1, 1.0)
        .transition(1, 0, 1, 1.0)
        .transition(1, 1, 1, 1.0)
        .rewards(Rewards::PerState(vec![0.0, 1.0]))
        .discount(0.9)
        .initial(initial)
        .build()
        .unwrap()
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §4.8 Potential shaping (proofs/shaping_invariance.md)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// docs/theory.md §4.8, `proofs/shaping_invariance.md` items 1–2: for r' = r + γPΦ − Φ and any
    /// stationary π, V'^π = V^π − Φ and Q'^π = Q^π − Φ(s); hence Q'* = Q* − Φ and the argmax
    /// sets (so the optimal policies) coincide. Expected values: the theorem's right-hand sides
    /// computed from the *unshaped* model's exact evaluation and policy iteration.
    /// Tolerance: each side is an exact solve with residual ≤ 1e-12·R_max; the shaped rewards
    /// have scale R' ≤ R_max + (1+γ)‖Φ‖∞, so docs/theory.md §0's 1e-9·max(1, R'/(1−γ)) applies, plus the
    /// evaluations' own certified bounds. Argmax sets use a gap τ = 1e-7·R'/(1−γ), 100× above
    /// the tolerance and far below the typical action gap of a random Garnet.
    #[test]
    fn shaping_shifts_values_and_q_by_the_potential((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 1);
        let phi = uniform_vec(&mut r, n, -3.0, 3.0);
        let shaped = mdp.with_rewards(shaped_rewards(&mdp, mdp.rewards(), &phi).unwrap()).unwrap();
        let rmax = 1.0 + (1.0 + g) * 3.0;
        let tol = tol_v(rmax, g);
        let pi = random_stochastic(&mdp, &mut r);
        let (ev, ev2) = (evaluate_policy(&mdp, &pi).unwrap(), evaluate_policy(&shaped, &pi).unwrap());
        let (q, q2) = (q_from_v(&mdp, &ev.values), q_from_v(&shaped, &ev2.values));
        for s in 0..n {
            prop_assert!((ev2.values[s] - (ev.values[s] - phi[s])).abs() <= tol + ev.bound + ev2.bound);
            for row in mdp.rows_of(s) {
                prop_assert!((q2[row] - (q[row] - phi[s])).abs() <= tol + ev.bound + ev2.bound);
            }
        }
        let (a, b) = (PolicyIteration::default().solve(&mdp).unwrap(),
                      PolicyIteration::default().solve(&shaped).unwrap());
        prop_assert_eq!(&a.policy, &b.policy);
        let (qa, qb) = (q_from_v(&mdp, &a.values), q_from_v(&shaped, &b.values));
        let tau = 1e-7 * rmax / (1.0 - g);
        for s in 0..n {
            prop_assert!((b.values[s] - (a.values[s] - phi[s])).abs() <= tol + a.bound + b.bound);
            let rows = mdp.rows_of(s);
            let ma = rows.clone().map(|x| qa[x]).fold(f64::NEG_INFINITY, f64::max);
            let mb = rows.clone().map(|x| qb[x]).fold(f64::NEG_INFINITY, f64::max);
            for row in rows {
                prop_assert!((qb[row] - (qa[row] - phi[s])).abs() <= tol + a.bound + b.bound);
                prop_assert_eq!(qa[row] >= ma - tau, qb[row] >= mb - tau, "argmax sets differ at state {}", s);
            }
        }
    }

    /// docs/theory.md §4.8, `proofs/shaping_invariance.md` item 3: the soft Bellman operator commutes
    /// with shaping, T'_α(V − Φ) = T_α V − Φ, so V'_α = V_α − Φ and the soft-optimal policies
    /// are equal. Expected values: the unshaped soft solution shifted by Φ.
    /// Tolerance: both soft solutions carry certified bounds b, b' (tolerance 1e-11·R'/(1−γ));
    /// the policy exp((Q − V)/α) then has |log π' − log π| ≤ 2(b + b' + tol)/α, so
    /// |π' − π| ≤ 4(b + b' + tol)/α (e^x − 1 ≤ 2x for x ≤ 1).
    #[test]
    fn shaping_preserves_the_soft_optimal_policy(
        (n, k, g, seed) in garnet_params(),
        alpha in select(vec![0.1f64, 1.0]),
    ) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 2);
        let phi = uniform_vec(&mut r, n, -3.0, 3.0);
        let shaped = mdp.with_rewards(shaped_rewards(&mdp, mdp.rewards(), &phi).unwrap()).unwrap();
        let rmax = 1.0 + (1.0 + g) * 3.0;
        let tol = tol_v(rmax, g);
        let sv = SoftValueIteration::default().with_temperature(alpha).with_tolerance(1e-11 * rmax / (1.0 - g));
        let (a, b) = (sv.solve(&mdp).unwrap(), sv.solve(&shaped).unwrap());
        for s in 0..n {
            prop_assert!((b.values[s] - (a.values[s] - phi[s])).abs() <= tol + a.bound + b.bound);
        }
        let (pa, pb) = (a.policy.row_probs(&mdp), b.policy.row_probs(&mdp));
        let ptol = 4.0 * (a.bound + b.bound + tol) / alpha;
        for row in 0..mdp.n_rows() {
            prop_assert!((pa[row] - pb[row]).abs() <= ptol, "row {}: {} vs {}", row, pa[row], pb[row]);
        }
    }
}

/// docs/theory.md §4.8 (the converse), `proofs/shaping_invariance.md` item 4: a bonus that is *not* a
/// potential difference can change the optimal policy. On [`two_state`], F = +2 on (0, stay)
/// only. A potential would need F(1,·) = −0.1Φ(1) = 0, F(0, move) = 0.9Φ(1) − Φ(0) = 0, so Φ = 0
/// and F(0, stay) = 0: F is not one. By hand: staying now pays 2/(1 − 0.9) = 20 > 9 = moving, so
/// π*(0) = stay and V* = (20, 10). Tolerance: policy iteration's certified bound.
#[test]
fn a_non_potential_bonus_can_change_the_optimal_policy() {
    let mdp = two_state(vec![0.5, 0.5]);
    let base = PolicyIteration::default().solve(&mdp).unwrap();
    assert_eq!(base.policy[0], 1);
    let mut r = mdp.rewards().to_vec();
    r[mdp.row(0, 0)] += 2.0;
    let bonus = PolicyIteration::default()
        .solve(&mdp.with_rewards(r).unwrap())
        .unwrap();
    assert_eq!(bonus.policy[0], 0);
    assert!((bonus.values[0] - 20.0).abs() <= bonus.bound + 1e-12);
    assert!((bonus.values[1] - 10.0).abs() <= bonus.bound + 1e-12);
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §4.8 EPIC (proofs/epic.md)
// ---------------------------------------------------------------------------------------------

fn random_transition_reward(mdp: &Mdp, r: &mut ChaCha8Rng) -> TransitionReward {
    TransitionReward::new(
        mdp,
        uniform_vec(r, mdp.n_rows(), -1.0, 1.0),
        uniform_vec(r, mdp.n_states(), -1.0, 1.0),
    )
    .unwrap()
}

/// EPIC by enumerating docs/theory.md §4.8's definition over every (s, a, s'): the canonical shaping
/// C(R)(s,a,s') = R(s,a,s') + E[γR(s',A,S') − R(s,A,S') − γR(S,A,S')] with S, S' ∼ D_S and
/// A ∼ D_A(·|state) independent, then the Pearson correlation under the coverage weights
/// D_S(s)·D_A(a|s)·D_S(s'). Written from the definition, independently of the closed form of
/// `measure::epic`. Returns (ρ, C(R_a), C(R_b)) with C over the triples in (s, a, s') order.
fn epic_by_enumeration(
    mdp: &Mdp,
    ra: &TransitionReward,
    rb: &TransitionReward,
    ds: &[f64],
    da: &[f64],
) -> (f64, Vec<f64>, Vec<f64>) {
    let n = mdp.n_states();
    let g = mdp.discount();
    let reward =
        |r: &TransitionReward, row: usize, next: usize| r.state_action[row] + r.next_state[next];
    // E_{A ∼ D_A(·|x), S' ∼ D_S}[R(x, A, S')] for every state x.
    let inner = |r: &TransitionReward| -> Vec<f64> {
        (0..n)
            .map(|x| {
                let mut acc = 0.0;
                for row in mdp.rows_of(x) {
                    for s3 in 0..n {
                        acc += da[row] * ds[s3] * reward(r, row, s3);
                    }
                }
                acc
            })
            .collect()
    };
    let canon = |r: &TransitionReward| -> Vec<f64> {
        let e = inner(r);
        let ess: f64 = (0..n).map(|x| ds[x] * e[x]).sum();
        let mut out = Vec::new();
        for s in 0..n {
            for row in mdp.rows_of(s) {
                for s2 in 0..n {
                    out.push(reward(r, row, s2) + g * e[s2] - e[s] - g * ess);
                }
            }
        }
        out
    };
    let (ca, cb) = (canon(ra), canon(rb));
    let mut w = Vec::new();
    for s in 0..n {
        for row in mdp.rows_of(s) {
            for s2 in 0..n {
                w.push(ds[s] * da[row] * ds[s2]);
            }
        }
    }
    let mean = |c: &[f64]| dot(&w, c);
    let (ma, mb) = (mean(&ca), mean(&cb));
    let cov = |x: &[f64], mx: f64, y: &[f64], my: f64| -> f64 {
        (0..w.len()).map(|i| w[i] * (x[i] - mx) * (y[i] - my)).sum()
    };
    let rho = cov(&ca, ma, &cb, mb) / (cov(&ca, ma, &ca, ma) * cov(&cb, mb, &cb, mb)).sqrt();
    (rho, ca, cb)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(16), ..ProptestConfig::default() })]

    /// docs/theory.md §4.8, `proofs/epic.md` items 1–2: the closed form of `measure::epic`
    /// (C(R) = U + W + c, moments as sums over (s,a) and s' separately) equals the enumeration
    /// of the definition ([`epic_by_enumeration`]) for random rewards R = u(s,a) + w(s'), random
    /// D_S and random D_A. Tolerance: both compute sums of ≤ S²A = 1200 terms of size ≤ 4, so
    /// their rounding is ≤ 1200·4·ε ≈ 1e-12 absolute on C; ρ is a ratio of such sums with
    /// variances ≳ 0.05, so 1e-10 on ρ (and on D² = (1 − ρ)/2) leaves a wide margin.
    #[test]
    fn epic_closed_form_matches_the_definition((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 3);
        let a = random_transition_reward(&mdp, &mut r);
        // b correlated with a (so ρ is spread over (−1, 1)), plus independent noise.
        let noise = random_transition_reward(&mdp, &mut r);
        let c = r.random::<f64>() * 2.0 - 1.0;
        let b = TransitionReward::new(
            &mdp,
            a.state_action.iter().zip(&noise.state_action).map(|(x, y)| c * x + y).collect(),
            a.next_state.iter().zip(&noise.next_state).map(|(x, y)| c * x + y).collect(),
        ).unwrap();
        let ds = random_distribution(&mut r, n);
        let dpol = random_stochastic(&mdp, &mut r);
        let da = dpol.row_probs(&mdp);
        let epic = Epic::default().with_state_distribution(ds.clone()).with_action_distribution(dpol);
        let (rho, ca, _) = epic_by_enumeration(&mdp, &a, &b, &ds, &da);
        let got = epic.distance(&mdp, &a, &b).unwrap();
        prop_assert!((got.correlation - rho).abs() <= 1e-10, "{} vs {}", got.correlation, rho);
        prop_assert!((got.distance.powi(2) - (1.0 - rho) / 2.0).abs() <= 1e-10);
        let canon = epic.canonicalise(&mdp, &a).unwrap();
        let mut i = 0;
        for s in 0..n {
            for x in 0..mdp.n_actions(s) {
                for s2 in 0..n {
                    prop_assert!((canon.value(&mdp, s, x, s2) - ca[i]).abs() <= 1e-12);
                    i += 1;
                }
            }
        }
    }

    /// docs/theory.md §4.8, `proofs/epic.md` items 2–4: D(R, R + γΦ(s') − Φ(s)) = 0 and D(R, cR) = 0 for
    /// c > 0 (C(R') = C(R) + const and C(cR) = c·C(R), so ρ = 1), and D(R, −R) = 1 (ρ = −1),
    /// also for shaped −R, under uniform and random coverage distributions. Tolerance (docs/theory.md
    /// §4.8 pitfall): 1 − ρ ≤ 1e-12 — a perturbation e of the canonical reward lowers ρ only
    /// by ≈ ‖e⊥‖²/(2‖C‖²) (second order), and the rounding of the moments is ≲ S²A·ε ≈ 3e-13;
    /// for −R, |D − 1| ≤ 1e-12 since dD/dρ = −1/4 at ρ = −1.
    #[test]
    fn epic_is_zero_under_shaping_and_scaling_and_one_under_negation(
        (n, k, g, seed) in garnet_params(),
        scale in select(vec![0.01f64, 0.5, 3.0, 100.0]),
    ) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 4);
        let a = random_transition_reward(&mdp, &mut r);
        let phi = uniform_vec(&mut r, n, -5.0, 5.0);
        let shaped = a.shaped(&mdp, &phi).unwrap();
        let random = Epic::default()
            .with_state_distribution(random_distribution(&mut r, n))
            .with_action_distribution(random_stochastic(&mdp, &mut r));
        for epic in [Epic::default(), random] {
            for b in [shaped.clone(), a.scaled(scale).unwrap(), shaped.scaled(scale).unwrap()] {
                let d = epic.distance(&mdp, &a, &b).unwrap();
                prop_assert!(1.0 - d.correlation <= 1e-12, "1 − ρ = {}", 1.0 - d.correlation);
                prop_assert!(d.distance <= 1e-6);
            }
            for b in [a.scaled(-1.0).unwrap(), shaped.scaled(-scale).unwrap()] {
                let d = epic.distance(&mdp, &a, &b).unwrap();
                prop_assert!((d.distance - 1.0).abs() <= 1e-12, "D(R, −R) = {}", d.distance);
            }
        }
        // A learned state reward lifted to transitions: shaping it is still invisible.
        let rs = uniform_vec(&mut r, n, 0.0, 1.0);
        let lifted = TransitionReward::from_states(&mdp, &rs).unwrap();
        let d = Epic::default().distance(&mdp, &lifted, &lifted.shaped(&mdp, &phi).unwrap()).unwrap();
        prop_assert!(1.0 - d.correlation <= 1e-12);
    }

    /// `proofs/epic.md` item 5: D_EPIC is a pseudometric with values in [0, 1] — D(R, R) = 0,
    /// symmetric (the implementation's arithmetic is symmetric, so exactly), and the triangle
    /// inequality holds (D is half the L²(coverage) distance of standardised canonical
    /// rewards). Tolerance: 1e-12 on the triangle inequality (each D is computed to ~1e-15
    /// relative away from ρ = 1; near ρ = 1 the square root's amplification only lowers the
    /// left side's accuracy to ~1e-8 when D itself is ≲ 1e-8, covered by the 1e-6 identity check).
    #[test]
    fn epic_is_a_bounded_symmetric_pseudometric((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 5);
        let a = random_transition_reward(&mdp, &mut r);
        let c = random_transition_reward(&mdp, &mut r);
        // b in between a and c, so the triangle inequality is close to tight.
        let t = r.random::<f64>();
        let b = TransitionReward::new(
            &mdp,
            a.state_action.iter().zip(&c.state_action).map(|(x, y)| (1.0 - t) * x + t * y).collect(),
            a.next_state.iter().zip(&c.next_state).map(|(x, y)| (1.0 - t) * x + t * y).collect(),
        ).unwrap();
        let epic = Epic::default();
        let d = |x: &TransitionReward, y: &TransitionReward| epic.distance(&mdp, x, y).unwrap().distance;
        let (ab, bc, ac) = (d(&a, &b), d(&b, &c), d(&a, &c));
        for v in [ab, bc, ac] {
            prop_assert!((0.0..=1.0).contains(&v));
        }
        prop_assert_eq!(ab, d(&b, &a));
        prop_assert_eq!(ac, d(&c, &a));
        prop_assert!(ac <= ab + bc + 1e-12, "{} > {} + {}", ac, ab, bc);
        prop_assert!(d(&a, &a) <= 1e-6);
    }
}

/// `proofs/epic.md` item 6 (the pitfall): EPIC removes shaping *on transitions*, not of the
/// expected reward. Two states, two actions, action a moves to state a; γ = ½; uniform D_S, D_A;
/// R(s) = s; Φ = (0, 2). The expected shaped reward r'(s,a) = s + ½Φ(a) − Φ(s) is
/// (0, 1, −1, 0) for (s,a) = (0,0), (0,1), (1,0), (1,1). By hand: C(R) = s'/2 − ¼ and
/// C(r') = (a − ½) + (¼ − s'/2); with s, a, s' independent fair bits Var C(R) = 1/16,
/// Var C(r') = ¼ + 1/16, Cov = −1/16, so ρ = −1/√5 and D = √((1 + 1/√5)/2) ≈ 0.8507 — far from
/// 0, while the genuine transition shaping has D = 0. Tolerance 1e-12 (a handful of exact
/// dyadic operations plus one square root).
#[test]
fn epic_does_not_remove_shaping_of_expected_rewards() {
    let mdp = Mdp::builder(2, 2)
        .transitions_rows(vec![
            vec![(0, 1.0)],
            vec![(1, 1.0)],
            vec![(0, 1.0)],
            vec![(1, 1.0)],
        ])
        .rewards(Rewards::PerState(vec![0.0, 1.0]))
        .discount(0.5)
        .build()
        .unwrap();
    let phi = [0.0, 2.0];
    let base = TransitionReward::from_states(&mdp, &[0.0, 1.0]).unwrap();
    let expected = shaped_rewards(&mdp, mdp.rewards(), &phi).unwrap();
    assert_eq!(expected, vec![0.0, 1.0, -1.0, 0.0]);
    let lifted = TransitionReward::from_rows(&mdp, &expected).unwrap();
    let d = Epic::default().distance(&mdp, &base, &lifted).unwrap();
    let rho = -1.0 / 5f64.sqrt();
    assert!((d.correlation - rho).abs() <= 1e-12, "{}", d.correlation);
    assert!((d.distance - ((1.0 - rho) / 2.0).sqrt()).abs() <= 1e-12);
    let genuine = base.shaped(&mdp, &phi).unwrap();
    assert!(
        Epic::default()
            .distance(&mdp, &base, &genuine)
            .unwrap()
            .distance
            <= 1e-6
    );
    // On the model's dynamics the genuine shaping has exactly the expected reward r'.
    assert_eq!(genuine.expected(&mdp), expected);
}

// ---------------------------------------------------------------------------------------------
// EVD (Levine et al. 2011; proofs/shaping_invariance.md items 5–7)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// `proofs/shaping_invariance.md` item 5: EVD ≥ 0 per start state (V^π ≤ V* for every π,
    /// `proofs/bellman_contraction.md` BC-d), = 0 for the true reward with the hard learner (π* attains
    /// V*), and 0 ≤ soft EVD(R) ≤ α ln A/(1−γ) for the soft learner on the true reward
    /// (V^{π_α} = V_α − α·(discounted entropy) ≥ V_α − α ln A/(1−γ) ≥ V* − α ln A/(1−γ)).
    /// Tolerance: the reported certified bound; for the soft upper bound also the soft
    /// policy's approximation (certified soft tolerance 1e-10·R/(1−γ), whose effect on V^π is
    /// ≤ 4(2γ·tol/α)R_max/(1−γ)², see item 7), plus docs/theory.md §0's 1e-9 relative.
    #[test]
    fn evd_is_nonnegative_and_zero_for_the_true_reward(
        (n, k, g, seed) in garnet_params(),
        alpha in select(vec![0.25f64, 1.0]),
    ) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 6);
        let learned = uniform_vec(&mut r, mdp.n_rows(), -1.0, 1.0);
        for evd in [ExpectedValueDifference::hard(), ExpectedValueDifference::soft(alpha)] {
            let e = evd.compute(&mdp, &learned).unwrap();
            prop_assert!(e.value >= -e.bound);
            prop_assert!(e.per_state.iter().all(|x| *x >= -e.bound));
            prop_assert!((e.value - dot(mdp.initial(), &e.per_state)).abs() <= 1e-12 * (1.0 + e.value.abs()));
        }
        let truth = ExpectedValueDifference::hard().compute(&mdp, mdp.rewards()).unwrap();
        prop_assert!(truth.value.abs() <= truth.bound, "EVD(R) = {} > {}", truth.value, truth.bound);
        prop_assert!(truth.per_state.iter().all(|x| x.abs() <= truth.bound));
        let soft = ExpectedValueDifference::soft(alpha).compute(&mdp, mdp.rewards()).unwrap();
        let scale = 1.0 / (1.0 - g);
        let approx = 4.0 * (2.0 * g * 1e-10 * scale / alpha) * scale * scale;
        let upper = alpha * (k as f64).ln() / (1.0 - g);
        prop_assert!(soft.value >= -soft.bound);
        prop_assert!(soft.value <= upper + soft.bound + approx + tol_v(1.0, g),
            "soft EVD {} above α ln A/(1−γ) = {}", soft.value, upper);
    }

    /// `proofs/shaping_invariance.md` items 6–7: the hard learner's policy, hence EVD, is
    /// unchanged by potential shaping and positive scaling of the learned reward; the soft
    /// learner's by shaping. Expected value: the EVD of the unmodified learned reward.
    /// Tolerance: hard — identical policies, so identical evaluations (the two EVDs are computed
    /// from the same policy and must agree within the two bounds); soft — two approximations of
    /// the same π_α with |log π̂ − log π_α| ≤ δ = 2γ·tol/α each (tol the certified soft
    /// tolerance), so by the policy-perturbation bound |V^{π̂} − V^{π̂'}| ≤ 2·2δ·R̂... applied to
    /// the true reward (R ≤ 1): ≤ 4δ/(1−γ)², plus both bounds.
    #[test]
    fn evd_is_invariant_to_shaping_and_scaling_of_the_learned_reward(
        (n, k, g, seed) in garnet_params(),
        c in select(vec![0.1f64, 2.0, 10.0]),
    ) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 7);
        let learned = uniform_vec(&mut r, mdp.n_rows(), -1.0, 1.0);
        let phi = uniform_vec(&mut r, n, -2.0, 2.0);
        let shaped = shaped_rewards(&mdp, &learned, &phi).unwrap();
        let scaled: Vec<f64> = learned.iter().map(|x| c * x).collect();
        let hard = ExpectedValueDifference::hard();
        let base = hard.compute(&mdp, &learned).unwrap();
        for other in [&shaped, &scaled] {
            let e = hard.compute(&mdp, other).unwrap();
            prop_assert_eq!(&e.policy, &base.policy);
            prop_assert!((e.value - base.value).abs() <= e.bound + base.bound);
        }
        let alpha = 0.5;
        let soft = ExpectedValueDifference::soft(alpha);
        let (a, b) = (soft.compute(&mdp, &learned).unwrap(), soft.compute(&mdp, &shaped).unwrap());
        let rhat = 1.0 + (1.0 + g) * 2.0;
        let delta = 2.0 * g * 1e-10 * (rhat / (1.0 - g)) / alpha;
        let tol = 4.0 * delta / (1.0 - g).powi(2) + a.bound + b.bound + tol_v(1.0, g);
        prop_assert!((a.value - b.value).abs() <= tol, "{} vs {}", a.value, b.value);
    }
}

/// EVD by hand on [`two_state`] with ρ = (¼, ¾): a learned reward paying for "stay" in state 0
/// makes the learner stay, so V^{π̂} = (0, 10) against V* = (9, 10): per-state EVD (9, 0) and
/// EVD = ¼·9 = 2.25 (and (9 + 0)/2 = 4.5 over a uniform start). With the finite horizon 3
/// (γ = 0.9 kept) from ρ = δ_0: the optimal plan moves at once and collects 0.9 + 0.81 = 1.71;
/// staying collects 0, so EVD = 1.71; the learner is then non-stationary. [`evd_of_policy`] of the optimal policy is 0.
/// Tolerance: the reported bound plus 1e-12 (dyadic-exact data, a few operations).
#[test]
fn evd_on_a_hand_example() {
    let mdp = two_state(vec![0.25, 0.75]);
    let learned = vec![1.0, 0.0, 0.0, 0.0];
    let e = ExpectedValueDifference::hard()
        .compute(&mdp, &learned)
        .unwrap();
    assert_eq!(
        e.policy,
        LearnerPolicy::Stationary(Policy::Deterministic(vec![0, 0]))
    );
    assert!((e.per_state[0] - 9.0).abs() <= e.bound + 1e-12);
    assert!(e.per_state[1].abs() <= e.bound + 1e-12);
    assert!((e.value - 2.25).abs() <= e.bound + 1e-12);
    assert!((e.uniform_start_value() - 4.5).abs() <= e.bound + 1e-12);
    let opt = evd_of_policy(&mdp, &Policy::Deterministic(vec![1, 0])).unwrap();
    assert!(opt.value.abs() <= opt.bound);

    let fh = two_state(vec![1.0, 0.0]).with_horizon(Some(3)).unwrap();
    let e = ExpectedValueDifference::hard()
        .compute(&fh, &learned)
        .unwrap();
    assert!(matches!(e.policy, LearnerPolicy::NonStationary(ref p) if p.steps.len() == 3));
    assert!((e.value - 1.71).abs() <= e.bound + 1e-12, "{}", e.value);
    let soft = ExpectedValueDifference::soft(1.0)
        .compute(&fh, &learned)
        .unwrap();
    assert!(soft.value >= -soft.bound && soft.value <= 1.71 + soft.bound);
}

// ---------------------------------------------------------------------------------------------
// Normalised performance, feature-expectation distance (docs/theory.md §1.8, §4.2)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// Normalised performance (Abbeel & Ng 2004; docs/environments.md §1): 1 for the expert and 0 for
    /// the uniform policy, each passed in a *different* representation than the one the metric
    /// evaluates internally (one-hot probabilities; explicit per-state uniform distributions),
    /// ≤ 1 for any policy when the expert is optimal (J(π) ≤ J*), and equal to
    /// (J − J_U)/(J_E − J_U) with the returns recomputed by the occupancy identity
    /// J = ⟨d, r⟩/(1−γ) (docs/theory.md §1.8, a second method). Tolerance: the reported propagated
    /// bound, plus 1e-9·(R/(1−γ))/|J_E − J_U| for the second method's own rounding.
    #[test]
    fn normalised_performance_is_one_for_the_expert_and_zero_for_uniform(
        (n, k, g, seed) in garnet_params(),
    ) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 8);
        let expert = Policy::Deterministic(PolicyIteration::default().solve(&mdp).unwrap().policy);
        let expert_hot = one_hot(&mdp, &expert.greedy_actions(&mdp));
        let uniform = Policy::from_state_distributions(
            &mdp,
            &(0..n).map(|s| vec![1.0 / mdp.n_actions(s) as f64; mdp.n_actions(s)]).collect::<Vec<_>>(),
        ).unwrap();
        let one = normalised_performance(&mdp, &expert_hot, &expert).unwrap();
        prop_assert!((one.value - 1.0).abs() <= one.bound, "{} ± {}", one.value, one.bound);
        let zero = normalised_performance(&mdp, &uniform, &expert).unwrap();
        prop_assert!(zero.value.abs() <= zero.bound, "{} ± {}", zero.value, zero.bound);
        let pi = random_stochastic(&mdp, &mut r);
        let np = normalised_performance(&mdp, &pi, &expert).unwrap();
        prop_assert!(np.value <= 1.0 + np.bound);
        let j = |p: &Policy| occupancy(&mdp, p).unwrap().value(mdp.rewards());
        let (jl, je, ju) = (j(&pi), j(&expert), j(&Policy::uniform(&mdp)));
        let tol = np.bound + tol_v(1.0, g) / (je - ju).abs();
        prop_assert!((np.value - (jl - ju) / (je - ju)).abs() <= tol);
        prop_assert!((np.value - normalise(jl, je, ju).unwrap()).abs() <= tol);
    }

    /// docs/theory.md §4.2 (P) and §1.8 (Features): with R = w·φ, J(π) = w·μ(π), so by Cauchy–Schwarz
    /// |J(π) − J(π_E)| ≤ ‖w‖₂·‖μ(π) − μ(π_E)‖₂ for every w. Here w is random with ‖w‖₂ ≤ 1, J is
    /// computed by exact policy evaluation (not through μ), and the distance by the metric;
    /// also ‖μ(π_E) − μ_E‖₂ = 0 for the expert itself. Tolerance: 1e-9·max(1, √k/(1−γ))
    /// (docs/theory.md §0 on values of scale ‖w‖₁‖φ‖∞/(1−γ) ≤ √k/(1−γ)) plus the evaluations' bounds.
    #[test]
    fn feature_expectation_distance_bounds_the_return_gap((n, k, g, seed) in garnet_params()) {
        let mut r = rng(seed, 9);
        let kf = 4;
        let base = with_random_features(&garnet(n, k, g, seed), kf, &mut r);
        let w = uniform_vec(&mut r, kf, -1.0, 1.0);
        let norm = dot(&w, &w).sqrt();
        let w: Vec<f64> = w.iter().map(|x| x / norm.max(1.0)).collect();
        let mdp = base.with_rewards(linear_rewards(&base, &w).unwrap()).unwrap();
        let expert = random_stochastic(&mdp, &mut r);
        let mu_e = feature_expectations(&mdp, &expert).unwrap();
        let tol = 1e-9 * ((kf as f64).sqrt() / (1.0 - g)).max(1.0);
        prop_assert!(feature_expectation_distance(&mdp, &expert, &mu_e).unwrap() <= tol);
        for learner in [random_stochastic(&mdp, &mut r), random_deterministic(&mdp, &mut r)] {
            let dist = feature_expectation_distance(&mdp, &learner, &mu_e).unwrap();
            let (el, ee) = (evaluate_policy(&mdp, &learner).unwrap(), evaluate_policy(&mdp, &expert).unwrap());
            let gap = (dot(mdp.initial(), &el.values) - dot(mdp.initial(), &ee.values)).abs();
            prop_assert!(gap <= dot(&w, &w).sqrt() * dist + tol + el.bound + ee.bound,
                "gap {} > ‖w‖ {}", gap, dist);
        }
    }
}

/// Normalised performance is undefined when the expert is no better than random: with a
/// constant reward c every policy has J = c/(1−γ) exactly (ρᵀ(I − γP_π)^{-1}c1 = c/(1−γ)), so the
/// denominator is 0 up to rounding and the metric must refuse; `normalise` refuses equal
/// returns and non-finite inputs.
#[test]
fn normalised_performance_rejects_an_uninformative_expert() {
    let mdp = garnet(8, 3, 0.9, 1);
    let flat = mdp.with_rewards(vec![0.5; mdp.n_rows()]).unwrap();
    let expert = Policy::Deterministic(vec![0; 8]);
    let e = normalised_performance(&flat, &Policy::uniform(&flat), &expert).unwrap_err();
    assert!(
        matches!(e, Error::Unsupported(ref m) if m.contains("undefined")),
        "{e}"
    );
    assert!(normalise(1.0, 2.0, 2.0).is_err());
    assert!(matches!(
        normalise(f64::NAN, 2.0, 1.0),
        Err(Error::NonFinite { .. })
    ));
    assert_eq!(normalise(1.5, 2.0, 1.0).unwrap(), 0.5);
}

// ---------------------------------------------------------------------------------------------
// Misprediction rate, policy ℓ₁ distance, reward ℓ₂ distances (Levine et al. 2011)
// ---------------------------------------------------------------------------------------------

/// By hand on a 3-state chain with ρ = δ_0, γ = ½: the expert's action 1 moves 0 → 1, state 1
/// is absorbing under both actions, state 2 is never reached. Expert π_E = (1, 1, 0), learner
/// π̂ = (1, 0, 0). Uniform weights: they differ at one of three states, misprediction 1/3 and
/// ℓ₁ distance 2/3 (‖e_1 − e_0‖₁ = 2). Expert occupancy: d^{π_E}_S = (1−γ)Σ_tγ^t Pr(s_t) =
/// (½, ½, 0), so misprediction ½ and ℓ₁ 1. A stochastic learner with π̂(·|s) = (¼, ¾) everywhere
/// has per-state disagreement 1 − ¾ = ¼ at states 0, 1 and 1 − ¼ = ¾ at state 2: uniform
/// misprediction (¼ + ¼ + ¾)/3 = 5/12; its ℓ₁ distance is |¼ − 0| + |¾ − 1| = ½ at states 0, 1
/// and |¼ − 1| + |¾ − 0| = 3/2 at state 2, so (½ + ½ + 3/2)/3 = 5/6 uniformly. Given weights
/// (0, 0, 2) select state 2 only (¾ and 3/2). Tolerance 1e-12 (occupancy solve residual ~1e-16).
#[test]
fn misprediction_and_policy_l1_on_a_hand_example() {
    let mdp = Mdp::builder(3, 2)
        .transitions_rows(vec![
            vec![(0, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
        ])
        .rewards(Rewards::PerState(vec![0.0, 1.0, 0.0]))
        .discount(0.5)
        .initial(vec![1.0, 0.0, 0.0])
        .build()
        .unwrap();
    let expert = Policy::Deterministic(vec![1, 1, 0]);
    let learner = Policy::Deterministic(vec![1, 0, 0]);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12;
    let u = StateWeights::Uniform;
    let occ = StateWeights::ExpertOccupancy;
    assert!(close(
        misprediction_rate(&mdp, &learner, &expert, &u).unwrap(),
        1.0 / 3.0
    ));
    assert!(close(
        policy_l1_distance(&mdp, &learner, &expert, &u).unwrap(),
        2.0 / 3.0
    ));
    let w = state_weights(&mdp, &expert, &occ).unwrap();
    assert!(
        close(w[0], 0.5) && close(w[1], 0.5) && close(w[2], 0.0),
        "{w:?}"
    );
    assert!(close(
        misprediction_rate(&mdp, &learner, &expert, &occ).unwrap(),
        0.5
    ));
    assert!(close(
        policy_l1_distance(&mdp, &learner, &expert, &occ).unwrap(),
        1.0
    ));
    let soft = Policy::from_state_distributions(&mdp, &vec![vec![0.25, 0.75]; 3]).unwrap();
    assert!(close(
        misprediction_rate(&mdp, &soft, &expert, &u).unwrap(),
        5.0 / 12.0
    ));
    assert!(close(
        policy_l1_distance(&mdp, &soft, &expert, &u).unwrap(),
        5.0 / 6.0
    ));
    let only2 = StateWeights::Given(vec![0.0, 0.0, 2.0]);
    assert!(close(
        misprediction_rate(&mdp, &soft, &expert, &only2).unwrap(),
        0.75
    ));
    assert!(close(
        policy_l1_distance(&mdp, &soft, &expert, &only2).unwrap(),
        1.5
    ));
    assert_eq!(misprediction_rate(&mdp, &expert, &expert, &u).unwrap(), 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// For deterministic policies ‖e_a − e_b‖₁ = 2·1[a ≠ b], so policy ℓ₁ = 2 × misprediction
    /// under any weights; both lie in [0, 1] and [0, 2], and vanish for equal policies.
    /// The misprediction rate equals the weighted share of disagreeing states counted here.
    /// Tolerance 1e-12 (sums of ≤ 20 terms in [0, 2]).
    #[test]
    fn misprediction_is_half_the_l1_distance_for_deterministic_policies(
        (n, k, g, seed) in garnet_params(),
    ) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 10);
        let (a, b) = (random_deterministic(&mdp, &mut r), random_deterministic(&mdp, &mut r));
        let given = uniform_vec(&mut r, n, 0.0, 1.0);
        let total: f64 = given.iter().sum();
        let (pa, pb) = (a.greedy_actions(&mdp), b.greedy_actions(&mdp));
        let share: f64 = (0..n).filter(|&s| pa[s] != pb[s]).map(|s| given[s] / total).sum();
        for w in [StateWeights::Uniform, StateWeights::ExpertOccupancy, StateWeights::Given(given.clone())] {
            let m = misprediction_rate(&mdp, &a, &b, &w).unwrap();
            let l1 = policy_l1_distance(&mdp, &a, &b, &w).unwrap();
            prop_assert!((l1 - 2.0 * m).abs() <= 1e-12);
            prop_assert!((0.0..=1.0 + 1e-12).contains(&m));
            prop_assert!(misprediction_rate(&mdp, &a, &a, &w).unwrap() == 0.0);
        }
        let m = misprediction_rate(&mdp, &a, &b, &StateWeights::Given(given)).unwrap();
        prop_assert!((m - share).abs() <= 1e-12);
    }

    /// Reward ℓ₂ distances: mean-matched is invariant to adding constants to either reward and
    /// moment-matched to positive affine maps of the learned reward (both by their definitions),
    /// and moment-matched is 0 for a positive affine image of the reference. Tolerance:
    /// 1e-12·(1 + |shift| + scale)·√N (rounding of the centring and rescaling).
    #[test]
    fn reward_distances_have_their_invariances(
        seed in any::<u64>(),
        shift in -5.0f64..5.0,
        scale in 0.1f64..10.0,
    ) {
        let mut r = rng(seed, 11);
        let reference = uniform_vec(&mut r, 12, -1.0, 1.0);
        let learned = uniform_vec(&mut r, 12, -1.0, 1.0);
        let base = reward_l2_distances(&reference, &learned).unwrap();
        let moved: Vec<f64> = learned.iter().map(|x| scale * x + shift).collect();
        let d = reward_l2_distances(&reference, &moved).unwrap();
        let tol = 1e-12 * (1.0 + shift.abs() + scale) * 12f64.sqrt();
        prop_assert!((d.moment_matched - base.moment_matched).abs() <= tol * 10.0);
        let shifted: Vec<f64> = learned.iter().map(|x| x + shift).collect();
        let d = reward_l2_distances(&reference, &shifted).unwrap();
        prop_assert!((d.mean_matched - base.mean_matched).abs() <= tol);
        let affine: Vec<f64> = reference.iter().map(|x| scale * x + shift).collect();
        prop_assert!(reward_l2_distances(&reference, &affine).unwrap().moment_matched <= tol * 10.0);
    }
}

/// Reward ℓ₂ distances by hand: R = (0, 1, 2, 3), R̂ = 2R + 1 = (1, 3, 5, 7). Plain:
/// ‖(1, 2, 3, 4)‖₂ = √30. Mean-matched: R − 1.5 = (−1.5, −.5, .5, 1.5), R̂ − 4 = (−3, −1, 1, 3),
/// difference (−1.5, −.5, .5, 1.5), norm √5. Moment-matched: R̂ is a positive affine image of R,
/// so 0. A constant R̂ is replaced by mean R: ‖R − 1.5‖₂ = √5; R̂ = −R gives, moment-matched,
/// ‖2(R − 1.5)‖₂ = 2√5. Tolerance 1e-12.
#[test]
fn reward_distances_on_a_hand_example() {
    let r = [0.0, 1.0, 2.0, 3.0];
    let d = reward_l2_distances(&r, &[1.0, 3.0, 5.0, 7.0]).unwrap();
    assert!((d.plain - 30f64.sqrt()).abs() < 1e-12);
    assert!((d.mean_matched - 5f64.sqrt()).abs() < 1e-12);
    assert!(d.moment_matched < 1e-12);
    let flat = reward_l2_distances(&r, &[5.0; 4]).unwrap();
    assert!((flat.moment_matched - 5f64.sqrt()).abs() < 1e-12);
    let zero = reward_l2_distances(&r, &[0.0; 4]).unwrap();
    assert!((zero.moment_matched - 5f64.sqrt()).abs() < 1e-12);
    let neg = reward_l2_distances(&r, &[0.0, -1.0, -2.0, -3.0]).unwrap();
    assert!((neg.moment_matched - 2.0 * 5f64.sqrt()).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Empirical feature expectations (proofs/feature_expectation_estimates.md)
// ---------------------------------------------------------------------------------------------

/// `proofs/feature_expectation_estimates.md`: μ̂ = (1/m)Σ_iZ_i with Z_i = Σ_{t<L}γ^tφ(s^i_t) is
/// unbiased for μ_L := Σ_{t<L}γ^t E[φ(s_t)], |μ_L − μ(π)| ≤ γ^L max|φ|/(1−γ) coordinatewise, and
/// Var μ̂_j = σ_j²/m. Checked on Garnet(20, 3, 3), γ = 0.9, random φ ∈ [0,1]^4, a random
/// stochastic π, T = 150 actions (L = 151 states), m ∈ {100, 1000, 10000} (separate seeds):
/// - μ_L by a forward recursion of the state distribution written here (d_0 = ρ,
///   d_{t+1} = P_πᵀd_t), μ(π) by the exact occupancy solve; |μ_L − μ| ≤ γ^L max|φ|/(1−γ) + 1e-12/(1−γ)
///   (rounding of the two exact computations) — deterministic;
/// - the per-trajectory sums Z_i recomputed here; their sample mean and standard deviation σ̂
///   must equal the estimator's (1e-12 relative);
/// - the 1/√m rate: |μ̂_j − μ_L,j| ≤ 5σ̂_j/√m and |μ̂_j − μ_j| ≤ 5σ̂_j/√m + γ^L max|φ|/(1−γ)
///   (docs/theory.md §0: 5 standard deviations, fixed seeds);
/// - a rigorous a priori check that needs no estimated σ: Hoeffding with Z_j in an interval of
///   width (max φ_j − min φ_j)(1 − γ^L)/(1−γ) and δ = 1e-6 split over 4 coordinates × 3 sizes;
/// - with one-hot features the estimate equals `empirical_visitation` (1e-12) and estimates
///   the unnormalised occupancy x^π within 5σ̂/√m + γ^L/(1−γ).
#[test]
fn empirical_feature_expectations_converge_at_the_root_m_rate() {
    let g = 0.9;
    let mut r = rng(2024, 12);
    let mdp = with_random_features(&garnet(20, 3, g, 2024), 4, &mut r);
    let phi = mdp.features().unwrap().clone();
    let pi = random_stochastic(&mdp, &mut r);
    let t_len = 150;
    let l = t_len + 1;
    let mu = feature_expectations(&mdp, &pi).unwrap();
    // μ_L by forward recursion.
    let n = mdp.n_states();
    let mut d = mdp.initial().to_vec();
    let mut mu_l = [0.0; 4];
    let mut w = 1.0;
    for _ in 0..l {
        for s in 0..n {
            for j in 0..4 {
                mu_l[j] += w * d[s] * phi.row(s)[j];
            }
        }
        let mut next = vec![0.0; n];
        for s in 0..n {
            pi.for_each_action(&mdp, s, |row, p| {
                let (ns, ps) = mdp.successors(row);
                for (&x, &q) in ns.iter().zip(ps) {
                    next[x as usize] += d[s] * p * q;
                }
            });
        }
        d = next;
        w *= g;
    }
    let phi_max = sup(phi.data());
    let trunc = g.powi(l as i32) * phi_max / (1.0 - g);
    for j in 0..4 {
        assert!((mu_l[j] - mu[j]).abs() <= trunc + 1e-12 / (1.0 - g));
    }
    // The library's finite-horizon feature expectations are the same truncated sum.
    let fh = mdp.with_horizon(Some(l)).unwrap();
    let exact_l = exact_feature_expectations(&fh, &pi).unwrap();
    for j in 0..4 {
        assert!((exact_l[j] - mu_l[j]).abs() <= 1e-12 / (1.0 - g));
    }
    let delta: f64 = 1e-6 / 12.0;
    for (m, seed) in [(100usize, 11u64), (1000, 12), (10000, 13)] {
        let demos = Sampling::new(m, t_len)
            .with_seed(seed)
            .sample(&mdp, &pi)
            .unwrap();
        let est = FeatureEstimator::new(g)
            .estimate(&mdp, &demos, &phi)
            .unwrap();
        assert_eq!(est.min_terms, l);
        let tb = est.truncation_bound.unwrap();
        // powf in the library, powi here: a few hundred ulps apart at most.
        assert!((tb - trunc).abs() <= 1e-12 * trunc);
        // Per-trajectory sums recomputed here.
        let z: Vec<Vec<f64>> = demos
            .trajectories()
            .iter()
            .map(|t| {
                let mut z = vec![0.0; 4];
                let mut w = 1.0;
                for &s in t.states() {
                    for j in 0..4 {
                        z[j] += w * phi.row(s as usize)[j];
                    }
                    w *= g;
                }
                z
            })
            .collect();
        let mut worst = 0.0f64;
        for j in 0..4 {
            let mean = z.iter().map(|v| v[j]).sum::<f64>() / m as f64;
            let var = z.iter().map(|v| (v[j] - mean).powi(2)).sum::<f64>() / (m - 1) as f64;
            let sd = var.sqrt();
            assert!((est.mean[j] - mean).abs() <= 1e-12 * mean.abs().max(1.0));
            assert!((est.std_dev[j] - sd).abs() <= 1e-9 * sd.max(1e-3));
            let se = sd / (m as f64).sqrt();
            let err_l = (est.mean[j] - mu_l[j]).abs();
            assert!(
                err_l <= 5.0 * se,
                "m = {m}, feature {j}: |μ̂ − μ_L| = {err_l:e} > 5σ/√m = {:e}",
                5.0 * se
            );
            assert!((est.mean[j] - mu[j]).abs() <= 5.0 * se + trunc);
            let (lo, hi) = (0..n).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(phi.row(s)[j]), b.max(phi.row(s)[j]))
            });
            let width = (hi - lo) * (1.0 - g.powi(l as i32)) / (1.0 - g);
            let hoeffding = width * ((2.0 / delta).ln() / (2.0 * m as f64)).sqrt();
            assert!(err_l <= hoeffding);
            worst = worst.max(err_l / se);
        }
        eprintln!(
            "feature expectations, m = {m}: max_j |μ̂ − μ_L|/(σ̂/√m) = {worst:.2}, max σ̂/√m = {:.2e}",
            est.standard_error.iter().fold(0.0f64, |a, b| a.max(*b))
        );
        if m == 10000 {
            let onehot = FeatureEstimator::new(g)
                .estimate(&mdp, &demos, &FeatureMap::one_hot_states(n))
                .unwrap();
            let vis = empirical_visitation(&mdp, &demos, g).unwrap();
            let x = occupancy(&mdp, &pi).unwrap().unnormalised_state();
            let t1 = g.powi(l as i32) / (1.0 - g);
            for s in 0..n {
                assert!((onehot.mean[s] - vis.state[s]).abs() <= 1e-12);
                assert!((onehot.mean[s] - x[s]).abs() <= 5.0 * onehot.standard_error[s] + t1);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sampling
// ---------------------------------------------------------------------------------------------

/// Seeded sampling is reproducible: the same seed gives the same demonstrations, another seed
/// others; the stream layout (1 + 2T draws per episode, also for certain outcomes) makes a
/// deterministic policy and its one-hot stochastic form sample identically and the first m of
/// N > m episodes equal the run with m episodes; a non-stationary policy acts per step
/// (here: action 0 at even steps, 1 at odd ones); a given start distribution δ_3 starts every
/// episode in state 3; every recorded transition has positive probability in the model.
#[test]
fn sampling_is_reproducible_by_seed() {
    let mdp = garnet(8, 3, 0.9, 77);
    let mut r = rng(77, 13);
    let pi = random_stochastic(&mdp, &mut r);
    let s = Sampling::new(20, 15).with_seed(5);
    let a = s.sample(&mdp, &pi).unwrap();
    assert_eq!(a, s.sample(&mdp, &pi).unwrap());
    let other = Sampling::new(20, 15)
        .with_seed(6)
        .sample(&mdp, &pi)
        .unwrap();
    assert_ne!(a.trajectories(), other.trajectories());
    a.check_transitions(&mdp).unwrap();
    let first = Sampling::new(5, 15).with_seed(5).sample(&mdp, &pi).unwrap();
    assert_eq!(first.trajectories(), &a.trajectories()[..5]);
    let det = random_deterministic(&mdp, &mut r);
    let hot = one_hot(&mdp, &det.greedy_actions(&mdp));
    let (x, y) = (s.sample(&mdp, &det).unwrap(), s.sample(&mdp, &hot).unwrap());
    assert_eq!(x.trajectories(), y.trajectories());
    for t in x.trajectories() {
        for (st, act) in t.pairs() {
            assert_eq!(act, det.greedy_actions(&mdp)[st as usize]);
        }
    }
    let steps = (0..15)
        .map(|t| Policy::Deterministic(vec![(t % 2) as u32; 8]))
        .collect();
    let ns = NonStationaryPolicy { steps };
    let z = Sampling::new(4, 15)
        .with_seed(1)
        .with_initial((0..8).map(|s| f64::from(s == 3)).collect())
        .sample_non_stationary(&mdp, &ns)
        .unwrap();
    z.check_transitions(&mdp).unwrap();
    for t in z.trajectories() {
        assert_eq!(t.states()[0], 3);
        assert_eq!((t.states().len(), t.actions().len()), (16, 15));
        for (i, &act) in t.actions().iter().enumerate() {
            assert_eq!(act, (i % 2) as u32);
        }
    }
    assert_eq!(z.metadata()["policy"], "non-stationary");
    assert_eq!(z.metadata()["seed"], 1);
}

/// The sampler draws from the right distributions: with 20000 one-step episodes on a Garnet
/// (n = 8, A = 3) from a random ρ and a random stochastic π, the start frequencies estimate
/// ρ(s), the action frequencies in s estimate π(a|s), and the successor frequencies of (s,a)
/// estimate P(s'|s,a). Each frequency is a binomial proportion, checked within 5 standard
/// deviations √(p(1−p)/count) (docs/theory.md §0), plus 1/count for the lattice of attainable values.
/// Also the empirical policy (counts) equals these frequencies exactly.
#[test]
fn sampled_frequencies_match_their_distributions() {
    let mdp0 = garnet(8, 3, 0.9, 31);
    let mut r = rng(31, 14);
    let rho = random_distribution(&mut r, 8);
    let mdp = mdp0.with_initial(rho.clone()).unwrap();
    let pi = random_stochastic(&mdp, &mut r);
    let m = 20000;
    let demos = Sampling::new(m, 1).with_seed(3).sample(&mdp, &pi).unwrap();
    let c = counts(&mdp, &demos).unwrap();
    let within = |f: f64, p: f64, count: f64| {
        (f - p).abs() <= 5.0 * (p * (1.0 - p) / count).sqrt() + 1.0 / count
    };
    for s in 0..8 {
        assert!(within(c.initial[s] as f64 / m as f64, rho[s], m as f64));
    }
    let emp = empirical_policy(&mdp, &demos, &Unvisited::Uniform).unwrap();
    let mut next = vec![vec![0u64; 8]; mdp.n_rows()];
    for t in demos.trajectories() {
        for (s, a, x) in t.transitions() {
            next[mdp.row(s as usize, a as usize)][x as usize] += 1;
        }
    }
    for s in 0..8 {
        assert!(c.acted[s] > 0);
        for a in 0..3 {
            let row = mdp.row(s, a);
            let f = c.state_action[row] as f64 / c.acted[s] as f64;
            assert_eq!(emp.prob(&mdp, s, a), f);
            assert!(
                within(f, pi.prob(&mdp, s, a), c.acted[s] as f64),
                "π({a}|{s})"
            );
            let (ns, ps) = mdp.successors(row);
            let total = c.state_action[row] as f64;
            for (&x, &p) in ns.iter().zip(ps) {
                assert!(
                    within(next[row][x as usize] as f64 / total, p, total),
                    "P({x}|{s},{a})"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// JSON Lines (docs/formats.md apprentice.demos/1)
// ---------------------------------------------------------------------------------------------

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("metrics-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// docs/formats.md: one trajectory per line, optional header first; both length conventions.
/// Writing and reading back gives equal demonstrations (metadata included), through memory and
/// through a file written atomically by `io::write_demos` (no temporary file left behind).
#[test]
fn jsonl_round_trip_preserves_demonstrations() {
    let text = "{\"format\": \"apprentice.demos/1\", \"expert\": \"pi\", \"n\": [1, 2]}\n\
                {\"states\": [0, 1, 2], \"actions\": [1, 1]}\n\
                {\"states\": [2, 0], \"actions\": [0, 1]}\n";
    let d = jsonl::from_slice(text.as_bytes()).unwrap();
    assert_eq!(d.trajectories()[0].states(), &[0, 1, 2]);
    assert!(d.trajectories()[0].has_final_state());
    assert!(!d.trajectories()[1].has_final_state());
    assert_eq!(d.metadata()["expert"], "pi");
    assert_eq!(d.metadata()["n"], serde_json::json!([1, 2]));
    let no_header = jsonl::from_slice(b"{\"actions\": [3], \"states\": [7]}").unwrap();
    assert!(no_header.metadata().is_empty());
    assert_eq!(no_header.trajectories()[0].actions(), &[3]);

    let mdp = garnet(20, 3, 0.9, 8);
    let mut r = rng(8, 15);
    let sampled = Sampling::new(12, 9)
        .with_seed(4)
        .sample(&mdp, &random_stochastic(&mdp, &mut r))
        .unwrap();
    for demos in [d, sampled] {
        let mut buf = Vec::new();
        jsonl::to_writer(&mut buf, &demos).unwrap();
        assert_eq!(jsonl::from_slice(&buf).unwrap(), demos);
        let dir = scratch("round-trip");
        let path = dir.join("demos.jsonl");
        io::write_demos(&path, &demos).unwrap();
        assert_eq!(io::read_demos(&path).unwrap(), demos);
        let entries: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(entries.len(), 1);
    }
}

/// Every malformed line is rejected with an error naming the 1-based line number and the
/// field (and index): expected messages written from docs/formats.md's rules.
#[test]
fn jsonl_rejects_malformed_lines_naming_line_and_field() {
    let ok = "{\"states\": [0], \"actions\": [0]}";
    let cases: Vec<(String, &str)> = vec![
        (format!("{ok}\n{{\"states\": [0"), "line 2: truncated JSON"),
        (format!("{ok}\n{ok}\nnot json"), "line 3: malformed JSON"),
        ("[0, 1]".into(), "line 1: expected a JSON object"),
        (
            "{\"format\": \"apprentice.mdp/1\"}".into(),
            "line 1: `format` is \"apprentice.mdp/1\", expected \"apprentice.demos/1\"",
        ),
        ("{\"format\": 1}".into(), "line 1: `format` is 1"),
        (
            format!("{ok}\n{{\"format\": \"apprentice.demos/1\"}}"),
            "line 2: a header",
        ),
        (
            "{\"states\": [0]}".into(),
            "line 1: missing field `actions`",
        ),
        ("{\"actions\": []}".into(), "line 1: missing field `states`"),
        (
            "{\"states\": [0], \"actions\": [], \"reward\": 1}".into(),
            "line 1: unknown field `reward`",
        ),
        (
            "{\"states\": [0, -2], \"actions\": [0]}".into(),
            "line 1: `states`[1]: -2 is not a non-negative integer",
        ),
        (
            "{\"states\": [0], \"actions\": [\"a\"]}".into(),
            "line 1: `actions`[0]: \"a\" is not a non-negative integer",
        ),
        (
            "{\"states\": [0], \"actions\": [5000000000]}".into(),
            "line 1: `actions`[0]: 5000000000 is too large",
        ),
        (
            "{\"states\": {}, \"actions\": []}".into(),
            "line 1: `states` must be a list",
        ),
        (
            format!("{ok}\n{{\"states\": [1, 2, 3], \"actions\": [0]}}"),
            "line 2: trajectory 1 has 3 states and 1 actions",
        ),
        (
            "{\"states\": [], \"actions\": []}".into(),
            "line 1: trajectory 0 has no states",
        ),
        (
            "{\"format\": \"apprentice.demos/1\"}\n".into(),
            "there are no trajectories",
        ),
        ("\n\n".into(), "there are no trajectories"),
    ];
    for (text, want) in cases {
        let e = jsonl::from_slice(text.as_bytes()).unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e:?} lacks {want:?}");
        assert_eq!(e.lines().count(), 1);
    }
    let e = jsonl::from_slice(b"{\"states\": [0], \"actions\": [0]}\n\xfe").unwrap_err();
    assert_eq!(e.to_string(), "line 2: invalid UTF-8 at byte 0");
    assert!(io::read_demos("/nonexistent/demos.jsonl").is_err());
}

// ---------------------------------------------------------------------------------------------
// Bad inputs: validation, sampling settings, metric shapes
// ---------------------------------------------------------------------------------------------

/// Demonstrations that do not fit the model fail with typed errors naming trajectory, step
/// and value (hand-made inputs against a Garnet with 5 states and 2 actions), and every
/// consumer (estimator, counts, visitation, empirical policy) propagates them.
#[test]
fn demonstrations_validation_errors_name_trajectory_step_and_value() {
    let mdp = with_random_features(&garnet(5, 2, 0.9, 3), 2, &mut rng(3, 16));
    let bad_state =
        Demonstrations::from_parts(vec![(vec![0, 1], vec![0]), (vec![1, 2, 9], vec![0, 1])])
            .unwrap();
    assert_eq!(
        bad_state.validate(&mdp),
        Err(DemoError::StateOutOfRange {
            trajectory: 1,
            step: 2,
            state: 9,
            n_states: 5
        })
    );
    let bad_action = Demonstrations::from_parts(vec![(vec![4, 0], vec![2])]).unwrap();
    assert_eq!(
        bad_action.validate(&mdp),
        Err(DemoError::ActionOutOfRange {
            trajectory: 0,
            step: 0,
            state: 4,
            action: 2,
            n_actions: 2
        })
    );
    // A successor the model cannot produce: Garnet rows have 3 of 5 successors.
    let row = mdp.row(0, 0);
    let (ns, _) = mdp.successors(row);
    let impossible = (0..5u32).find(|x| !ns.contains(x)).unwrap();
    let jump = Demonstrations::from_parts(vec![(vec![0, impossible], vec![0])]).unwrap();
    jump.validate_indices(&mdp).unwrap();
    // `validate` checks the dynamics too (issue 11); demonstrations marked as allowing
    // impossible steps get the range-only check.
    assert_eq!(jump.validate(&mdp), jump.check_transitions(&mdp));
    jump.clone()
        .allowing_impossible_transitions()
        .validate(&mdp)
        .unwrap();
    assert_eq!(
        jump.check_transitions(&mdp),
        Err(DemoError::ImpossibleTransition {
            trajectory: 0,
            step: 0,
            state: 0,
            action: 0,
            next: impossible
        })
    );
    assert_eq!(Demonstrations::new(vec![]), Err(DemoError::Empty));
    assert_eq!(
        Demonstrations::from_parts(vec![(vec![0], vec![]), (vec![], vec![])]),
        Err(DemoError::EmptyTrajectory {
            trajectory: Some(1)
        })
    );
    assert!(matches!(
        Trajectory::new(vec![0, 1, 2], vec![0]),
        Err(DemoError::Lengths {
            states: 3,
            actions: 1,
            ..
        })
    ));
    let phi = mdp.features().unwrap();
    for d in [&bad_state, &bad_action] {
        let is_demo = |e: Error| matches!(e, Error::Demos(_));
        assert!(is_demo(
            FeatureEstimator::new(0.9)
                .estimate(&mdp, d, phi)
                .unwrap_err()
        ));
        assert!(is_demo(counts(&mdp, d).unwrap_err()));
        assert!(is_demo(empirical_visitation(&mdp, d, 0.9).unwrap_err()));
        assert!(is_demo(
            empirical_policy(&mdp, d, &Unvisited::Uniform).unwrap_err()
        ));
    }
    let msg = Error::from(bad_action.validate(&mdp).unwrap_err()).to_string();
    assert_eq!(msg, "invalid demonstrations: trajectory 0, step 0: action 2 does not exist in state 4, which has 2 actions");
}

/// Sampling refuses bad settings before drawing anything: 0 episodes, length 0, a
/// non-stationary policy shorter than the length, a start distribution of the wrong length or
/// mass, and policies that do not fit the model (wrong number of states, action out of range,
/// probabilities not summing to 1).
#[test]
fn sampling_rejects_bad_settings() {
    let mdp = garnet(5, 2, 0.9, 4);
    let p = Policy::uniform(&mdp);
    let setting = |e: Error, name: &str| matches!(e, Error::Setting { name: n, .. } if n == name);
    assert!(setting(
        Sampling::new(0, 3).sample(&mdp, &p).unwrap_err(),
        "episodes"
    ));
    assert!(setting(
        Sampling::new(3, 0).sample(&mdp, &p).unwrap_err(),
        "length"
    ));
    let short = NonStationaryPolicy::repeat(p.clone(), 2);
    assert!(setting(
        Sampling::new(3, 3)
            .sample_non_stationary(&mdp, &short)
            .unwrap_err(),
        "length"
    ));
    assert!(matches!(
        Sampling::new(1, 1).with_initial(vec![1.0]).sample(&mdp, &p),
        Err(Error::Model(_))
    ));
    assert!(matches!(
        Sampling::new(1, 1)
            .with_initial(vec![0.5; 5])
            .sample(&mdp, &p),
        Err(Error::Model(_))
    ));
    assert!(matches!(
        Sampling::new(1, 1).sample(&mdp, &Policy::Deterministic(vec![0; 3])),
        Err(Error::Policy(PolicyError::Length { .. }))
    ));
    assert!(matches!(
        Sampling::new(1, 1).sample(&mdp, &Policy::Deterministic(vec![0, 0, 2, 0, 0])),
        Err(Error::Policy(PolicyError::ActionOutOfRange {
            state: 2,
            ..
        }))
    ));
    assert!(matches!(
        Sampling::new(1, 1).sample(&mdp, &Policy::Stochastic(vec![0.75; 10])),
        Err(Error::Policy(PolicyError::BadDistribution { .. }))
    ));
}

/// Every metric rejects inputs of the wrong shape (typed `Error::Shape` naming the argument,
/// with expected and found sizes), non-finite inputs, bad settings and missing model parts.
#[test]
fn metrics_reject_bad_inputs() {
    let mdp = with_random_features(&garnet(5, 2, 0.9, 5), 3, &mut rng(5, 17));
    let bare = garnet(5, 2, 0.9, 5);
    let p = Policy::uniform(&mdp);
    let shape = |e: Error, exp: usize, got: usize| matches!(e, Error::Shape { expected, found, .. } if expected == exp && found == got);
    let hard = ExpectedValueDifference::hard();
    assert!(shape(hard.compute(&mdp, &[0.0; 3]).unwrap_err(), 10, 3));
    let mut nan = vec![0.0; 10];
    nan[4] = f64::NAN;
    assert!(matches!(
        hard.compute(&mdp, &nan),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        ExpectedValueDifference::soft(0.0).compute(&mdp, &[0.0; 10]),
        Err(Error::Setting {
            name: "temperature",
            ..
        })
    ));
    assert!(matches!(
        ExpectedValueDifference::soft(1.0)
            .with_soft_relative_tolerance(-1.0)
            .compute(&mdp, &[0.0; 10]),
        Err(Error::Setting { .. })
    ));
    assert!(shape(
        feature_expectation_distance(&mdp, &p, &[0.0; 2]).unwrap_err(),
        3,
        2
    ));
    assert!(matches!(
        feature_expectation_distance(&bare, &p, &[0.0; 3]),
        Err(Error::Unsupported(_))
    ));
    assert!(matches!(
        feature_expectation_distance(&mdp, &p, &[0.0, f64::INFINITY, 0.0]),
        Err(Error::NonFinite { .. })
    ));
    let ns = NonStationaryPolicy::repeat(p.clone(), 3);
    assert!(matches!(
        evd_of_policy(&mdp, &ns),
        Err(Error::Unsupported(_))
    ));
    assert!(matches!(
        normalised_performance(&mdp, &ns, &p),
        Err(Error::Unsupported(_))
    ));
    assert!(matches!(
        normalised_performance(&mdp, &Policy::Deterministic(vec![0; 4]), &p),
        Err(Error::Policy(_))
    ));
    let u = StateWeights::Uniform;
    assert!(matches!(
        misprediction_rate(&mdp, &Policy::Deterministic(vec![0; 4]), &p, &u),
        Err(Error::Policy(_))
    ));
    assert!(matches!(
        policy_l1_distance(&mdp, &p, &Policy::Deterministic(vec![3; 5]), &u),
        Err(Error::Policy(_))
    ));
    assert!(shape(
        misprediction_rate(&mdp, &p, &p, &StateWeights::Given(vec![1.0; 4])).unwrap_err(),
        5,
        4
    ));
    for bad in [
        vec![1.0, -1.0, 1.0, 1.0, 1.0],
        vec![0.0; 5],
        vec![f64::NAN; 5],
    ] {
        assert!(matches!(
            policy_l1_distance(&mdp, &p, &p, &StateWeights::Given(bad)),
            Err(Error::Setting {
                name: "weights",
                ..
            })
        ));
    }
    assert!(shape(
        reward_l2_distances(&[1.0, 2.0], &[1.0]).unwrap_err(),
        2,
        1
    ));
    assert!(shape(reward_l2_distances(&[], &[]).unwrap_err(), 1, 0));
    assert!(matches!(
        reward_l2_distances(&[1.0], &[f64::NAN]),
        Err(Error::NonFinite { .. })
    ));
    assert!(shape(
        shaped_rewards(&mdp, &[0.0; 10], &[0.0; 4]).unwrap_err(),
        5,
        4
    ));
    assert!(shape(
        shaped_rewards(&mdp, &[0.0; 9], &[0.0; 5]).unwrap_err(),
        10,
        9
    ));
    assert!(shape(linear_rewards(&mdp, &[1.0; 2]).unwrap_err(), 3, 2));
    assert!(matches!(
        linear_rewards(&bare, &[1.0]),
        Err(Error::Unsupported(_))
    ));
    // EPIC.
    assert!(shape(
        TransitionReward::from_rows(&mdp, &[0.0; 9]).unwrap_err(),
        10,
        9
    ));
    assert!(shape(
        TransitionReward::from_states(&mdp, &[0.0; 6]).unwrap_err(),
        5,
        6
    ));
    assert!(shape(
        TransitionReward::new(&mdp, vec![0.0; 10], vec![0.0; 4]).unwrap_err(),
        5,
        4
    ));
    let a = TransitionReward::from_rows(&mdp, mdp.rewards()).unwrap();
    assert!(shape(a.shaped(&mdp, &[1.0; 3]).unwrap_err(), 5, 3));
    assert!(a.scaled(f64::INFINITY).is_err());
    assert!(shape(
        Epic::default()
            .with_state_distribution(vec![0.5, 0.5])
            .distance(&mdp, &a, &a)
            .unwrap_err(),
        5,
        2
    ));
    assert!(matches!(
        Epic::default()
            .with_state_distribution(vec![0.5; 5])
            .distance(&mdp, &a, &a),
        Err(Error::Setting {
            name: "state_distribution",
            ..
        })
    ));
    assert!(matches!(
        Epic::default()
            .with_action_distribution(Policy::Deterministic(vec![0; 2]))
            .distance(&mdp, &a, &a),
        Err(Error::Policy(_))
    ));
    // A constant reward (up to a shaping) has no correlation: 0 against another constant,
    // an error against a non-constant reward.
    let constant = TransitionReward::from_rows(&mdp, &[2.0; 10])
        .unwrap()
        .shaped(&mdp, &[1.0, -2.0, 0.5, 3.0, 0.0])
        .unwrap();
    let zero = TransitionReward::from_rows(&mdp, &[0.0; 10]).unwrap();
    assert_eq!(
        Epic::default()
            .distance(&mdp, &constant, &zero)
            .unwrap()
            .distance,
        0.0
    );
    assert!(matches!(
        Epic::default().distance(&mdp, &a, &constant),
        Err(Error::Unsupported(ref m)) if m.contains("second")
    ));
}

// ---------------------------------------------------------------------------------------------
// apprentice sample (docs/formats.md, "Command line")
// ---------------------------------------------------------------------------------------------

/// [`two_state`] as an `apprentice.mdp/1` document, ρ = (½, ½).
const TWO_STATE: &str = r#"{
  "format": "apprentice.mdp/1", "states": 2, "actions": 2, "discount": 0.9,
  "transitions": [[[0, 1]], [[1, 1]], [[1, 1]], [[1, 1]]],
  "state_rewards": [0, 1]
}"#;

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// `apprentice sample` writes `apprentice.demos/1` demonstrations that are reproducible by
/// seed (identical bytes on a second run), follow the stored deterministic policy
/// (π(0) = move, π(1) = 0), equal the library's sampler with the same settings, carry the
/// settings in the header, and can go to standard output; a non-stationary `policy_probs`
/// acts per step.
#[test]
fn cli_sample_writes_reproducible_demonstrations() {
    let dir = scratch("cli-sample");
    let mdp_path = write(&dir, "m.json", TWO_STATE);
    let sol = write(
        &dir,
        "s.json",
        r#"{"format": "apprentice.solution/1", "policy": [1, 0]}"#,
    );
    let out = dir.join("d.jsonl");
    let out_s = out.to_str().unwrap();
    let args = [
        "sample",
        &mdp_path,
        "--policy",
        &sol,
        "--episodes",
        "6",
        "--length",
        "4",
        "--seed",
        "9",
        "--out",
        out_s,
    ];
    let o = run(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let first = std::fs::read(&out).unwrap();
    assert!(run(&args).status.success());
    assert_eq!(std::fs::read(&out).unwrap(), first);
    let demos = io::read_demos(&out).unwrap();
    assert_eq!(demos.n_trajectories(), 6);
    for t in demos.trajectories() {
        assert_eq!((t.states().len(), t.actions().len()), (5, 4));
        for (s, a) in t.pairs() {
            assert_eq!(a, if s == 0 { 1 } else { 0 });
        }
    }
    let mdp = two_state(vec![0.5, 0.5]);
    let lib = Sampling::new(6, 4)
        .with_seed(9)
        .sample(&mdp, &Policy::Deterministic(vec![1, 0]))
        .unwrap();
    assert_eq!(demos.trajectories(), lib.trajectories());
    assert_eq!(demos.metadata()["episodes"], 6);
    assert_eq!(demos.metadata()["seed"], 9);
    assert_eq!(demos.metadata()["policy_file"], sol.as_str());

    let o = run(&[
        "sample",
        &mdp_path,
        "--policy",
        &sol,
        "--episodes",
        "2",
        "--length",
        "3",
        "--out",
        "-",
    ]);
    assert!(o.status.success());
    assert_eq!(jsonl::from_slice(&o.stdout).unwrap().n_trajectories(), 2);

    // Non-stationary: "stay" at step 0, "move" at step 1.
    let ns = write(
        &dir,
        "ns.json",
        r#"{"format": "apprentice.solution/1",
            "policy_probs": [[[1, 0], [1, 0]], [[0, 1], [1, 0]]]}"#,
    );
    let o = run(&[
        "sample",
        &mdp_path,
        "--policy",
        &ns,
        "--episodes",
        "5",
        "--length",
        "2",
        "--out",
        "-",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in jsonl::from_slice(&o.stdout).unwrap().trajectories() {
        assert_eq!(t.actions()[0], 0);
        assert_eq!(t.actions()[1], if t.states()[1] == 0 { 1 } else { 0 });
    }
}

/// Bad input exits with status 1 and exactly one stderr line naming the problem: 0 episodes,
/// length 0, a policy for the wrong number of states, an action out of range, a non-stationary
/// policy shorter than the length, a missing file, both inputs from standard input; wrong
/// usage (a negative count) is clap's status 2. No output file is left behind on failure.
#[test]
fn cli_sample_rejects_bad_input_with_one_line() {
    let dir = scratch("cli-sample-bad");
    let mdp_path = write(&dir, "m.json", TWO_STATE);
    let sol = write(
        &dir,
        "s.json",
        r#"{"format": "apprentice.solution/1", "policy": [1, 0]}"#,
    );
    let three = write(
        &dir,
        "three.json",
        r#"{"format": "apprentice.solution/1", "policy": [1, 0, 0]}"#,
    );
    let range = write(
        &dir,
        "range.json",
        r#"{"format": "apprentice.solution/1", "policy": [1, 2]}"#,
    );
    let ns = write(
        &dir,
        "ns.json",
        r#"{"format": "apprentice.solution/1", "policy_probs": [[[1, 0], [1, 0]]]}"#,
    );
    let out = dir.join("d.jsonl");
    let out_s = out.to_str().unwrap().to_string();
    let one_line = |o: &Output, needles: &[&str]| {
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(1), "{e:?}");
        assert_eq!(e.lines().count(), 1, "{e:?}");
        assert!(e.starts_with("error: "), "{e:?}");
        for n in needles {
            assert!(e.contains(n), "{e:?} lacks {n:?}");
        }
    };
    let sample = |policy: &str, episodes: &str, length: &str| {
        run(&[
            "sample",
            &mdp_path,
            "--policy",
            policy,
            "--episodes",
            episodes,
            "--length",
            length,
            "--out",
            &out_s,
        ])
    };
    one_line(&sample(&sol, "0", "3"), &["episodes", "at least 1"]);
    one_line(&sample(&sol, "3", "0"), &["length", "at least 1"]);
    one_line(
        &sample(&three, "3", "3"),
        &["three.json", "policy has 3 states, the model has 2"],
    );
    one_line(
        &sample(&range, "3", "3"),
        &["range.json", "action 2 in state 1"],
    );
    one_line(&sample(&ns, "3", "2"), &["length", "only 1 steps"]);
    one_line(
        &sample("/nonexistent/s.json", "3", "3"),
        &["/nonexistent/s.json"],
    );
    let o = run(&[
        "sample",
        "-",
        "--policy",
        "-",
        "--episodes",
        "1",
        "--length",
        "1",
        "--out",
        &out_s,
    ]);
    one_line(&o, &["standard input"]);
    assert!(!out.exists());
    let o = sample(&sol, "-3", "3");
    assert_eq!(o.status.code(), Some(2));
}

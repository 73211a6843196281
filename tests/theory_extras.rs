//! Theory checks for the planning extras: LP duality, occupancy identities, mixtures and
//! stationarisation, the performance difference lemma, finite-horizon DP, soft value iteration,
//! the exact rational certificate and tabular Q-learning (docs/theory.md §1.1, §1.7–1.9, §1.11, §4.5).
//!
//! Random models are Garnet(n, k, 3) (docs/theory.md family P3) with n ∈ {5, 8, 20}, k ∈ {2, 3},
//! γ ∈ {0.5, 0.9, 0.99}. Case counts are modest (16–32); `PROPTEST_CASES` raises them.
//! Every expected value comes from a closed form, a second method or an exact solve, never from
//! the output of the code under test. Tolerances are stated relative to the value scale
//! `R_max/(1−γ)` (docs/theory.md §0: 1e-9 relative on values, 1e-12 on probabilities) unless a sharper
//! argument is given.

// Index loops over states and rows mirror the formulas (Σ_s, Σ_{s,a}) being checked.
#![allow(clippy::needless_range_loop)]

use apprentice::envs::Garnet;
use apprentice::mdp::{FeatureMap, Mdp, NonStationaryPolicy, Policy, Rewards};
use apprentice::measure::{
    feature_expectations, finite_horizon_occupancy, mixture_feature_expectations,
    mixture_occupancy, occupancy, stationarise,
};
use apprentice::plan::exact::ExactCertificate;
use apprentice::plan::finite_horizon::{evaluate_finite_horizon, BackwardInduction};
use apprentice::plan::lp::{LinearProgramming, LpBackend};
use apprentice::plan::soft::{soft_bellman, SoftValueIteration};
use apprentice::plan::{evaluate_policy, q_from_v, PolicyIteration, Solution};
use apprentice::rl::{QLearning, Regime, StepSize, SyncTarget, SynchronousQLearning};
use proptest::prelude::*;
use proptest::sample::select;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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

/// `R_max/(1−γ)`, at least `1/(1−γ)`.
fn scale(mdp: &Mdp) -> f64 {
    mdp.reward_scale().max(1.0) / (1.0 - mdp.discount())
}

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// A random stochastic policy with every probability ≥ 0.05/A (so all actions are used).
fn random_stochastic(mdp: &Mdp, r: &mut ChaCha8Rng) -> Policy {
    let mut p = Vec::with_capacity(mdp.n_rows());
    for s in 0..mdp.n_states() {
        let w: Vec<f64> = (0..mdp.n_actions(s))
            .map(|_| 0.05 + r.random::<f64>())
            .collect();
        let t: f64 = w.iter().sum();
        p.extend(w.iter().map(|x| x / t));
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

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sup_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// `J(π) = ρᵀV^π` by exact policy evaluation (the second method for occupancy identities).
fn j_by_evaluation(mdp: &Mdp, p: &Policy) -> f64 {
    dot(mdp.initial(), &evaluate_policy(mdp, p).unwrap().values)
}

/// V* by Howard's policy iteration with exact evaluation (a method independent of LP and VI).
fn optimal(mdp: &Mdp) -> Solution {
    PolicyIteration::default().solve(mdp).unwrap()
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §1.7 Linear programming
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// docs/theory.md §1.7 solver-free certificate (`proofs/lp_duality.md`): V* from policy iteration
    /// and x* = x^{π*} from the exact flow solve `(I − γP_{π*}ᵀ)x_S = ρ` are primal and dual
    /// feasible with equal objectives ρᵀV* = ⟨x*, r⟩, which proves both optimal. The flow
    /// equalities and Bellman inequalities are re-derived here from the CSR rows.
    /// Tolerances: PI's values carry a residual ≤ 1e-12·R_max, so the inequalities and the
    /// objective gap hold to 1e-9·R_max/(1−γ) (docs/theory.md §0); x* solves its system to ~1e-16 per
    /// entry, so flows hold to 1e-12 and x* ≥ −1e-12.
    #[test]
    fn lp_primal_dual_feasible_equal_objectives((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let sc = scale(&mdp);
        let sol = optimal(&mdp);
        let v = &sol.values;
        // 1. primal feasibility: r(s,a) + γ P(·|s,a)·V* ≤ V*(s).
        for s in 0..n {
            for row in mdp.rows_of(s) {
                let (ns, ps) = mdp.successors(row);
                let q = mdp.rewards()[row]
                    + g * ns.iter().zip(ps).map(|(&j, &p)| p * v[j as usize]).sum::<f64>();
                prop_assert!(q <= v[s] + 1e-9 * sc, "row {row}: {q} > {}", v[s]);
            }
        }
        // 2. dual feasibility of x* = d^{π*}/(1−γ).
        let x = occupancy(&mdp, &Policy::Deterministic(sol.policy.clone()))
            .unwrap()
            .unnormalised_state_action();
        prop_assert!(x.iter().all(|&xi| xi >= -1e-12), "x* has a negative entry");
        let mut flow = mdp.initial().to_vec();
        for s in 0..n {
            for row in mdp.rows_of(s) {
                flow[s] -= x[row];
                let (ns, ps) = mdp.successors(row);
                for (&j, &p) in ns.iter().zip(ps) {
                    flow[j as usize] += g * p * x[row];
                }
            }
        }
        let fr = flow.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        prop_assert!(fr <= 1e-12, "flow residual {fr:e}");
        // 3. equal objectives.
        let primal = dot(mdp.initial(), v);
        let dual = dot(&x, mdp.rewards());
        prop_assert!((primal - dual).abs() <= 1e-9 * sc, "{primal} vs {dual}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(16), ..ProptestConfig::default() })]

    /// docs/theory.md §1.7 cross-check with both LP backends (`proofs/lp_duality.md`): with ρ > 0
    /// (Garnet's ρ is uniform) the primal optimum is V*, computed independently by policy
    /// iteration. Expected accuracy, relative to R_max/(1−γ): microlp's simplex ≈ 1e-12
    /// (docs/theory.md §1.7; worst measured over 300 Garnets 5e-14), asserted at 1e-10; clarabel's
    /// interior point stops at its default gap tolerance 1e-8 and good_lp's feasibility
    /// tolerance 1e-9, which gives ≈ 1e-9 typically and 2.7e-8 at worst over the same 300
    /// Garnets, asserted at 1e-6; with `clarabel_tolerance =
    /// 1e-10` the worst measured is 7.8e-10, asserted at 1e-8. Whatever the accuracy, the
    /// certified bound must cover the true error (PI's own bound added), and both objectives
    /// equal J* = ρᵀV* to the same relative tolerance.
    #[test]
    fn lp_backends_agree_with_policy_iteration((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let sc = scale(&mdp);
        let pi = optimal(&mdp);
        let jstar = dot(mdp.initial(), &pi.values);
        let runs = [
            (LpBackend::Clarabel, None, 1e-6),
            (LpBackend::Clarabel, Some(1e-10), 1e-8),
            (LpBackend::Microlp, None, 1e-10),
        ];
        for (backend, clarabel_tolerance, rel) in runs {
            let mut lp = LinearProgramming::default().with_backend(backend);
            lp.clarabel_tolerance = clarabel_tolerance;
            let out = lp.solve(&mdp).unwrap();
            let err = sup_diff(&out.solution.values, &pi.values);
            prop_assert!(err <= rel * sc, "{backend:?}: ‖V_lp − V*‖ = {err:e} (scale {sc})");
            prop_assert!(err <= out.solution.bound + pi.bound,
                "{backend:?}: certified bound {:e} does not cover the error {err:e}",
                out.solution.bound);
            prop_assert!((out.primal_objective - jstar).abs() <= rel * sc);
            prop_assert!((out.dual_objective - jstar).abs() <= rel * sc);
            prop_assert_eq!(out.solution.method, "lp");
        }
    }

    /// docs/theory.md §1.7 (`proofs/lp_duality.md`): the dual optimum is x^{π*}, the unnormalised occupancy
    /// of the optimal policy, computed here by the exact flow solve (a second method);
    /// complementary slackness puts no mass on non-greedy actions. Garnet rewards are continuous,
    /// so π* is unique with probability 1. Tolerances relative to the dual scale Σx = 1/(1−γ):
    /// microlp 1e-10 (measured worst over 300 Garnets 2.4e-13); clarabel's duals are less accurate
    /// than its primal (measured worst 4.9e-7 at default tolerances), asserted at 1e-5.
    #[test]
    fn lp_dual_is_occupancy_of_optimal_policy((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let pi = optimal(&mdp);
        let xstar = occupancy(&mdp, &Policy::Deterministic(pi.policy.clone()))
            .unwrap()
            .unnormalised_state_action();
        let xscale = 1.0 / (1.0 - g);
        for (backend, tol) in [(LpBackend::Clarabel, 1e-5), (LpBackend::Microlp, 1e-10)] {
            let out = LinearProgramming::default().with_backend(backend).solve(&mdp).unwrap();
            let err = sup_diff(&out.occupancy, &xstar);
            prop_assert!(err <= tol * xscale, "{backend:?}: ‖x_lp − x*‖ = {err:e}");
            let mass: f64 = out.occupancy.iter().sum();
            prop_assert!((mass - xscale).abs() <= tol * xscale, "Σx = {mass}");
            for s in 0..n {
                for (a, row) in mdp.rows_of(s).enumerate() {
                    if a as u32 != pi.policy[s] {
                        prop_assert!(out.occupancy[row].abs() <= tol * xscale,
                            "{backend:?}: mass {} on non-greedy ({s},{a})", out.occupancy[row]);
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §1.8 Occupancy identities, features, mixtures
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// docs/theory.md §1.8 flow identity (`proofs/occupancy_identities.md`):
    /// d(s') = (1−γ)ρ(s') + γ Σ_{s,a} P(s'|s,a) d(s,a), Σ d = 1, d ≥ 0, re-derived here from the
    /// state-action rows (the solve used P_πᵀ). The solve's residual is ~1e-16 per entry, so the
    /// identity holds to 1e-13 and the proven ℓ₁ bound is below 1e-12 (docs/theory.md §0: 1e-12 on
    /// probabilities).
    #[test]
    fn occupancy_flow_identity((n, k, g, seed) in garnet_params(), det in any::<bool>()) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 1);
        let p = if det {
            random_deterministic(&mdp, &mut r)
        } else {
            random_stochastic(&mdp, &mut r)
        };
        let occ = occupancy(&mdp, &p).unwrap();
        let d = &occ.state_action;
        let mut rhs: Vec<f64> = mdp.initial().iter().map(|x| (1.0 - g) * x).collect();
        for row in 0..mdp.n_rows() {
            let (ns, ps) = mdp.successors(row);
            for (&j, &q) in ns.iter().zip(ps) {
                rhs[j as usize] += g * q * d[row];
            }
        }
        prop_assert!(sup_diff(&occ.state, &rhs) <= 1e-13);
        for s in 0..n {
            let ds: f64 = d[mdp.rows_of(s)].iter().sum();
            prop_assert!((ds - occ.state[s]).abs() <= 1e-15);
        }
        prop_assert!((d.iter().sum::<f64>() - 1.0).abs() <= 1e-12);
        prop_assert!(d.iter().all(|&x| x >= -1e-15));
        // The proven bound is the ℓ₁ residual (~1e-16) plus a rounding allowance of
        // ≈ 6(c+3)ε per unit mass, both amplified by 1/(1−γ): 1e-12/(1−γ) covers it.
        prop_assert!(occ.l1_bound <= 1e-12 / (1.0 - g), "l1 bound {:e}", occ.l1_bound);
    }

    /// docs/theory.md §1.8 value identity (`proofs/occupancy_identities.md`): J(π) = ⟨d^π, r⟩/(1−γ) =
    /// ρᵀV^π, the right side by exact policy evaluation (a second method: the value system (I −
    /// γP_π)V = r_π instead of the flow system). Both solves have residuals ~1e-16·scale; tolerance
    /// 1e-10·R_max/(1−γ).
    #[test]
    fn occupancy_value_identity((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let p = random_stochastic(&mdp, &mut rng(seed, 2));
        let occ = occupancy(&mdp, &p).unwrap();
        let j1 = occ.value(mdp.rewards());
        let j2 = j_by_evaluation(&mdp, &p);
        prop_assert!((j1 - j2).abs() <= 1e-10 * scale(&mdp), "{j1} vs {j2}");
        let x: f64 = occ.unnormalised_state_action().iter().sum();
        prop_assert!((x - 1.0 / (1.0 - g)).abs() <= 1e-12 / (1.0 - g));
    }

    /// docs/theory.md §1.8 features (`proofs/occupancy_identities.md`): with r(s) = w·φ(s), J(π) = w·μ(π),
    /// μ(π) = Σ_s x^π(s)φ(s). J comes from exact policy evaluation of the reward model w·φ (second
    /// method); φ ∈ [0,1]⁴ and w ∈ [−1,1]⁴ give R_max ≤ 4; tolerance 1e-10·R_max/(1−γ).
    #[test]
    fn feature_expectations_linear_reward((n, k, g, seed) in garnet_params()) {
        let base = garnet(n, k, g, seed);
        let mut r = rng(seed, 3);
        let phi: Vec<f64> = (0..n * 4).map(|_| r.random::<f64>()).collect();
        let w: Vec<f64> = (0..4).map(|_| 2.0 * r.random::<f64>() - 1.0).collect();
        let fm = FeatureMap::states(n, 4, phi).unwrap();
        let rs = fm.linear(&w);
        let mdp = base.with_state_rewards(&rs).unwrap().with_features(Some(fm)).unwrap();
        let p = random_stochastic(&mdp, &mut r);
        let mu = feature_expectations(&mdp, &p).unwrap();
        let j = j_by_evaluation(&mdp, &p);
        let wmu = dot(&w, &mu);
        prop_assert!((wmu - j).abs() <= 1e-10 * 4.0 / (1.0 - g), "{wmu} vs {j}");
        // μ of the features' constant part: Σ_s x(s) = 1/(1−γ) (μ of a constant feature 1).
        let ones = FeatureMap::states(n, 1, vec![1.0; n]).unwrap();
        let m1 = occupancy(&mdp, &p).unwrap().feature_expectations(&ones).unwrap();
        prop_assert!((m1[0] - 1.0 / (1.0 - g)).abs() <= 1e-12 / (1.0 - g));
    }
}

/// The per-episode mixture as a Markov chain on the augmented state (i, s): copy i of the model
/// follows π_i, and the initial distribution is λ_i ρ(s). Its occupancy, marginalised over i, is
/// the mixture's occupancy by definition, computed without any convex combination.
fn augmented_mixture(mdp: &Mdp, policies: &[Policy], weights: &[f64]) -> (Mdp, Policy) {
    let n = mdp.n_states();
    let k = mdp.uniform_actions().unwrap();
    let m = policies.len();
    let mut rows = Vec::with_capacity(m * mdp.n_rows());
    let mut rewards = Vec::with_capacity(m * mdp.n_rows());
    let mut init = Vec::with_capacity(m * n);
    let mut probs = Vec::with_capacity(m * mdp.n_rows());
    for (i, p) in policies.iter().enumerate() {
        for row in 0..mdp.n_rows() {
            let (ns, ps) = mdp.successors(row);
            rows.push(
                ns.iter()
                    .zip(ps)
                    .map(|(&j, &q)| (i * n + j as usize, q))
                    .collect(),
            );
            rewards.push(mdp.rewards()[row]);
        }
        init.extend(mdp.initial().iter().map(|r| weights[i] * r));
        probs.extend(p.row_probs(mdp));
    }
    let aug = Mdp::builder(m * n, k)
        .transitions_rows(rows)
        .rewards(Rewards::PerRow(rewards))
        .discount(mdp.discount())
        .initial(init)
        .build()
        .unwrap();
    let pol = Policy::stochastic(&aug, probs).unwrap();
    (aug, pol)
}

fn random_weights(r: &mut ChaCha8Rng, m: usize) -> Vec<f64> {
    let w: Vec<f64> = (0..m).map(|_| 0.1 + r.random::<f64>()).collect();
    let t: f64 = w.iter().sum();
    w.iter().map(|x| x / t).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// docs/theory.md §1.8 per-episode mixtures (`proofs/occupancy_identities.md`): d^ψ = Σλ_i d^{π_i},
    /// μ(ψ) = Σλ_i μ(π_i), J(ψ) = Σλ_i J(π_i). Expected d^ψ: the occupancy of the augmented chain
    /// on (i, s) (second method, see `augmented_mixture`), marginalised over i; expected J: exact
    /// evaluation of each π_i. Tolerances: 1e-12 on probabilities, 1e-10·R_max/(1−γ) on values
    /// (docs/theory.md §0).
    #[test]
    fn mixture_occupancy_is_convex_combination((n, k, g, seed) in garnet_params(), m in 2usize..4) {
        let base = garnet(n, k, g, seed);
        let mut r = rng(seed, 4);
        let fm = FeatureMap::states(n, 3, (0..3 * n).map(|_| r.random::<f64>()).collect()).unwrap();
        let mdp = base.with_features(Some(fm.clone())).unwrap();
        let policies: Vec<Policy> = (0..m)
            .map(|i| {
                if i % 2 == 0 {
                    random_deterministic(&mdp, &mut r)
                } else {
                    random_stochastic(&mdp, &mut r)
                }
            })
            .collect();
        let w = random_weights(&mut r, m);
        let mix = mixture_occupancy(&mdp, &policies, &w).unwrap();
        let (aug, apol) = augmented_mixture(&mdp, &policies, &w);
        let da = occupancy(&aug, &apol).unwrap();
        let mut marginal = vec![0.0; mdp.n_rows()];
        for i in 0..m {
            for row in 0..mdp.n_rows() {
                marginal[row] += da.state_action[i * mdp.n_rows() + row];
            }
        }
        prop_assert!(sup_diff(&mix.state_action, &marginal) <= 1e-12);
        let jmix = mix.value(mdp.rewards());
        let jsum: f64 = policies.iter().zip(&w).map(|(p, wi)| wi * j_by_evaluation(&mdp, p)).sum();
        prop_assert!((jmix - jsum).abs() <= 1e-10 * scale(&mdp));
        let mu = mixture_feature_expectations(&mdp, &policies, &w).unwrap();
        let mut musum = vec![0.0; 3];
        for (p, wi) in policies.iter().zip(&w) {
            for (a, b) in musum.iter_mut().zip(feature_expectations(&mdp, p).unwrap()) {
                *a += wi * b;
            }
        }
        prop_assert!(sup_diff(&mu, &musum) <= 1e-10 / (1.0 - g));
    }

    /// docs/theory.md §1.8 stationarisation (Syed, Bowling & Schapire 2008;
    /// `proofs/occupancy_identities.md`): π̄(a|s) = Σλ_i d_i(s,a)/Σλ_i d_i(s) has exactly d^{π̄} =
    /// Σλ_i d^{π_i}. d^{π̄} is computed by a fresh exact flow solve for π̄; expected: the convex
    /// combination of the components' occupancies (each by its own solve). Tolerance 1e-12
    /// (probabilities), and J(π̄) = Σλ_i J(π_i) by exact evaluation to 1e-10·R_max/(1−γ).
    #[test]
    fn stationarisation_reproduces_mixture_occupancy(
        (n, k, g, seed) in garnet_params(),
        m in 2usize..5,
    ) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 5);
        let policies: Vec<Policy> = (0..m).map(|_| random_deterministic(&mdp, &mut r)).collect();
        let w = random_weights(&mut r, m);
        let pbar = stationarise(&mdp, &policies, &w).unwrap();
        let dbar = occupancy(&mdp, &pbar).unwrap();
        let mut expected = vec![0.0; mdp.n_rows()];
        for (p, wi) in policies.iter().zip(&w) {
            for (e, x) in expected.iter_mut().zip(occupancy(&mdp, p).unwrap().state_action) {
                *e += wi * x;
            }
        }
        prop_assert!(sup_diff(&dbar.state_action, &expected) <= 1e-12);
        let jsum: f64 = policies.iter().zip(&w).map(|(p, wi)| wi * j_by_evaluation(&mdp, p)).sum();
        prop_assert!((j_by_evaluation(&mdp, &pbar) - jsum).abs() <= 1e-10 * scale(&mdp));
    }
}

/// docs/theory.md §1.8 negative test (`proofs/occupancy_identities.md`): a per-step mixture βπ₁ + (1−β)π₂
/// is a different Markov policy and its return is **not** βJ(π₁) + (1−β)J(π₂) in general (while the
/// per-episode mixture's is). Closed form: two states, action 0 stays, action 1 switches, r = 1[s =
/// 1], ρ = δ₀, γ = 0.9. J(stay) = 0; J(switch) = γ/(1−γ²) (reward at odd steps) = 0.9/0.19; the
/// per-step β = ½ mixture moves to the uniform distribution after one step, so J = ½·γ/(1−γ) = 4.5,
/// whereas ½(0 + 0.9/0.19) = 2.368…. Then a Garnet instance (fixed seeds) must show a gap > 1e-3
/// too.
#[test]
fn per_step_mixture_is_not_linear() {
    let g = 0.9;
    let mdp = Mdp::builder(2, 2)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 1, 1.0)
        .transition(1, 0, 1, 1.0)
        .transition(1, 1, 0, 1.0)
        .rewards(Rewards::PerState(vec![0.0, 1.0]))
        .discount(g)
        .initial(vec![1.0, 0.0])
        .build()
        .unwrap();
    let stay = Policy::Deterministic(vec![0, 0]);
    let switch = Policy::Deterministic(vec![1, 1]);
    let half = Policy::Stochastic(vec![0.5; 4]);
    assert!(j_by_evaluation(&mdp, &stay).abs() < 1e-12);
    assert!((j_by_evaluation(&mdp, &switch) - g / (1.0 - g * g)).abs() < 1e-12);
    let j_step = j_by_evaluation(&mdp, &half);
    assert!((j_step - 0.5 * g / (1.0 - g)).abs() < 1e-12, "{j_step}");
    let linear = 0.5 * g / (1.0 - g * g);
    assert!(
        (j_step - linear).abs() > 2.0,
        "per-step mixture looked linear"
    );
    // The per-episode mixture is linear.
    let j_episode = mixture_occupancy(&mdp, &[stay, switch], &[0.5, 0.5])
        .unwrap()
        .value(mdp.rewards());
    assert!((j_episode - linear).abs() < 1e-12);

    for seed in [1u64, 2, 3] {
        let m = garnet(8, 3, 0.9, seed);
        let mut r = rng(seed, 6);
        let p1 = random_deterministic(&m, &mut r);
        let p2 = random_deterministic(&m, &mut r);
        let beta = 0.3;
        let (a, b) = (p1.row_probs(&m), p2.row_probs(&m));
        let mixed: Vec<f64> = a
            .iter()
            .zip(&b)
            .map(|(x, y)| beta * x + (1.0 - beta) * y)
            .collect();
        let jm = j_by_evaluation(&m, &Policy::stochastic(&m, mixed).unwrap());
        let lin = beta * j_by_evaluation(&m, &p1) + (1.0 - beta) * j_by_evaluation(&m, &p2);
        assert!(
            (jm - lin).abs() > 1e-3,
            "seed {seed}: per-step gap only {:e}",
            (jm - lin).abs()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §1.9 Performance difference lemma
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// docs/theory.md §1.9 (Kakade & Langford 2002; `proofs/performance_difference.md`), exact identity:
    /// J(π') − J(π) = (1/(1−γ)) Σ_{s,a} d^{π'}(s,a) A^π(s,a). Left: two exact evaluations;
    /// right: the occupancy of π' (flow solve) and A^π = Q^π − V^π from π's evaluation.
    /// Agreement 1e-10·R_max/(1−γ) (each solve's residual is ~1e-16·scale).
    #[test]
    fn performance_difference_lemma_discounted((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed, 7);
        let p = random_stochastic(&mdp, &mut r);
        let q = random_stochastic(&mdp, &mut r);
        let vp = evaluate_policy(&mdp, &p).unwrap().values;
        let qp = q_from_v(&mdp, &vp);
        let dq = occupancy(&mdp, &q).unwrap();
        let mut rhs = 0.0;
        for s in 0..n {
            for row in mdp.rows_of(s) {
                rhs += dq.state_action[row] * (qp[row] - vp[s]);
            }
        }
        rhs /= 1.0 - g;
        let lhs = j_by_evaluation(&mdp, &q) - dot(mdp.initial(), &vp);
        prop_assert!((lhs - rhs).abs() <= 1e-10 * scale(&mdp), "{lhs} vs {rhs}");
    }

    /// docs/theory.md §1.9 finite-horizon form (`proofs/performance_difference.md`): J(π) − J(E) = Σ_t γ^t
    /// E_{s∼d^t_π} E_{a∼π_t}[A^E_t(s,a)], with E a deterministic non-stationary "expert" (need not
    /// be optimal), π stochastic and non-stationary, T ∈ {1, 5, 20}, γ ∈ {1, 0.9}. Left: two
    /// backward evaluations; right: forward per-step distributions of π and the expert's advantages
    /// A^E_t = Q^E_t − V^E_t. Agreement 1e-10·T·R_max.
    #[test]
    fn performance_difference_lemma_finite_horizon(
        (n, k, _g, seed) in garnet_params(),
        horizon in select(vec![1usize, 5, 20]),
        g in select(vec![1.0f64, 0.9]),
    ) {
        let mdp = garnet(n, k, 0.5, seed)
            .with_horizon(Some(horizon)).unwrap()
            .with_discount(g).unwrap();
        let mut r = rng(seed, 8);
        let expert = NonStationaryPolicy {
            steps: (0..horizon).map(|_| random_deterministic(&mdp, &mut r)).collect(),
        };
        let learner = NonStationaryPolicy {
            steps: (0..horizon).map(|_| random_stochastic(&mdp, &mut r)).collect(),
        };
        let ve = evaluate_finite_horizon(&mdp, &expert).unwrap();
        let vl = evaluate_finite_horizon(&mdp, &learner).unwrap();
        let dl = finite_horizon_occupancy(&mdp, &learner).unwrap();
        let mut rhs = 0.0;
        let mut w = 1.0;
        for t in 0..horizon {
            let qe = ve.q_values(&mdp, t);
            for s in 0..n {
                for row in mdp.rows_of(s) {
                    rhs += w * dl.state_actions[t][row] * (qe[row] - ve.values[t][s]);
                }
            }
            w *= g;
        }
        let lhs = vl.objective - ve.objective;
        prop_assert!((lhs - rhs).abs() <= 1e-10 * horizon as f64 * mdp.reward_scale().max(1.0),
            "{lhs} vs {rhs}");
    }
}

// ---------------------------------------------------------------------------------------------
// Finite horizon
// ---------------------------------------------------------------------------------------------

/// Backward induction (`proofs/finite_horizon.md`) against brute force: on tiny models
/// (n ∈ {2, 3}, k = 2, T ∈ {1, 2, 3}, γ ∈ {1, 0.9}, several seeds) enumerate all k^{nT}
/// deterministic non-stationary policies (≤ 512), evaluate each exactly by DP, and check that
/// V_0(s) = max_π V^π_0(s) for every s and J* = max_π J(π), where J(π) is computed a second way
/// from the forward per-step distributions (Σ_t γ^t ⟨d^t, r⟩). The maximising policy's values
/// equal backward induction's at every state (an optimal policy is optimal from every state).
/// Tolerance 1e-12·T (sums of ≤ 3T terms of size ≤ 1).
#[test]
fn finite_horizon_backward_induction_matches_enumeration() {
    for n in [2usize, 3] {
        for horizon in [1usize, 2, 3] {
            for g in [1.0f64, 0.9] {
                for seed in 0..3u64 {
                    let mdp = Garnet::new(n, 2, n.min(3))
                        .seed(seed * 31 + n as u64)
                        .build()
                        .unwrap()
                        .with_horizon(Some(horizon))
                        .unwrap()
                        .with_discount(g)
                        .unwrap();
                    let bi = BackwardInduction::default().solve(&mdp).unwrap();
                    let tol = 1e-12 * horizon as f64;
                    let total = 1usize << (n * horizon);
                    let mut best_v = vec![f64::NEG_INFINITY; n];
                    let mut best_j = f64::NEG_INFINITY;
                    for code in 0..total {
                        let steps = (0..horizon)
                            .map(|t| {
                                Policy::Deterministic(
                                    (0..n).map(|s| ((code >> (t * n + s)) & 1) as u32).collect(),
                                )
                            })
                            .collect();
                        let p = NonStationaryPolicy { steps };
                        let ev = evaluate_finite_horizon(&mdp, &p).unwrap();
                        for s in 0..n {
                            best_v[s] = best_v[s].max(ev.values[0][s]);
                        }
                        let j = finite_horizon_occupancy(&mdp, &p)
                            .unwrap()
                            .value(mdp.rewards(), g);
                        best_j = best_j.max(j);
                        assert!(j <= bi.objective + tol);
                    }
                    assert!(
                        sup_diff(&best_v, &bi.values[0]) <= tol,
                        "n={n} T={horizon} g={g}"
                    );
                    assert!((best_j - bi.objective).abs() <= tol);
                    let opt = evaluate_finite_horizon(&mdp, &bi.policy()).unwrap();
                    assert!(sup_diff(&opt.values[0], &bi.values[0]) <= tol);
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// docs/theory.md §1.8, finite horizon (`proofs/occupancy_identities.md`): each per-step distribution
    /// d^t is a probability vector (Σ_s d^t(s) = 1 to 1e-12, entries ≥ 0, Σ_a d^t(s,a) = d^t(s)),
    /// and the value identity Σ_t γ^t ⟨d^t, r⟩ = ρᵀV^π_0 holds against backward evaluation (second
    /// method) to 1e-12·T·R_max.
    #[test]
    fn finite_horizon_occupancy_sums_to_one_per_step(
        (n, k, _g, seed) in garnet_params(),
        horizon in 1usize..30,
        g in select(vec![1.0f64, 0.9]),
    ) {
        let mdp = garnet(n, k, 0.5, seed)
            .with_horizon(Some(horizon)).unwrap()
            .with_discount(g).unwrap();
        let mut r = rng(seed, 9);
        let p = NonStationaryPolicy {
            steps: (0..horizon)
                .map(|t| {
                    if t % 2 == 0 {
                        random_stochastic(&mdp, &mut r)
                    } else {
                        random_deterministic(&mdp, &mut r)
                    }
                })
                .collect(),
        };
        let occ = finite_horizon_occupancy(&mdp, &p).unwrap();
        prop_assert_eq!(occ.states.len(), horizon);
        for t in 0..horizon {
            let tot: f64 = occ.states[t].iter().sum();
            prop_assert!((tot - 1.0).abs() <= 1e-12, "step {t}: Σd = {tot}");
            prop_assert!(occ.states[t].iter().all(|&x| x >= 0.0));
            for s in 0..n {
                let ds: f64 = occ.state_actions[t][mdp.rows_of(s)].iter().sum();
                prop_assert!((ds - occ.states[t][s]).abs() <= 1e-15);
            }
        }
        let ev = evaluate_finite_horizon(&mdp, &p).unwrap();
        let j = occ.value(mdp.rewards(), g);
        let tol = 1e-12 * horizon as f64 * mdp.reward_scale().max(1.0);
        prop_assert!((j - ev.objective).abs() <= tol);
    }
}

// ---------------------------------------------------------------------------------------------
// Soft value iteration
// ---------------------------------------------------------------------------------------------

/// Soft policy iteration as an independent reference for V_α: evaluate the entropy-regularised
/// value of π exactly, V = (I − γP_π)⁻¹(r_π − α Σ_a π log π), then π ← softmax(Q/α). Returns V
/// and a proven bound on ‖V − V_α‖∞ from the contraction: ‖T_α V − V‖∞/(1−γ) plus the
/// evaluation's own bound.
fn soft_reference(mdp: &Mdp, alpha: f64) -> (Vec<f64>, f64) {
    let g = mdp.discount();
    let mut pi = Policy::uniform(mdp).row_probs(mdp);
    let mut v = vec![0.0; mdp.n_states()];
    let mut eval_bound = 0.0;
    for _ in 0..200 {
        let r: Vec<f64> = mdp
            .rewards()
            .iter()
            .zip(&pi)
            .map(|(&r, &p)| if p > 0.0 { r - alpha * p.ln() } else { r })
            .collect();
        let m = mdp.with_rewards(r).unwrap();
        let ev = evaluate_policy(&m, &Policy::Stochastic(pi.clone())).unwrap();
        let change = sup_diff(&ev.values, &v);
        v = ev.values;
        eval_bound = ev.bound;
        let q = q_from_v(mdp, &v);
        for s in 0..mdp.n_states() {
            let rows = mdp.rows_of(s);
            let mx = q[rows.clone()]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            let z: f64 = q[rows.clone()]
                .iter()
                .map(|x| ((x - mx) / alpha).exp())
                .sum();
            for row in rows {
                pi[row] = ((q[row] - mx) / alpha).exp() / z;
            }
        }
        if change <= 1e-13 * scale(mdp) {
            break;
        }
    }
    let mut tv = vec![0.0; mdp.n_states()];
    soft_bellman(mdp, alpha, &v, &mut tv);
    let res = sup_diff(&tv, &v);
    (v, res / (1.0 - g) + eval_bound + 1e-14 * scale(mdp))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// docs/theory.md §1.1 / §4.5 (`proofs/soft_value_iteration.md`): the soft operator is a sup-norm
    /// γ-contraction, ‖T_α V − T_α U‖∞ ≤ γ‖V − U‖∞, with equality for U = V + c·1
    /// (T_α(V + c) = T_α V + γc, shift equivariance of log-sum-exp). Random V, U of the value
    /// scale; α ∈ {0.01, 0.1, 1, 10}; tolerance a few ulps of the scale: 1e-13·(scale + α ln A).
    #[test]
    fn soft_bellman_is_sup_norm_contraction(
        (n, k, g, seed) in garnet_params(),
        alpha in select(vec![0.01f64, 0.1, 1.0, 10.0]),
        c in -5.0f64..5.0,
    ) {
        let mdp = garnet(n, k, g, seed);
        let sc = scale(&mdp);
        let mut r = rng(seed, 10);
        let v: Vec<f64> = (0..n).map(|_| sc * (2.0 * r.random::<f64>() - 1.0)).collect();
        let u: Vec<f64> = (0..n).map(|_| sc * (2.0 * r.random::<f64>() - 1.0)).collect();
        let (mut tv, mut tu) = (vec![0.0; n], vec![0.0; n]);
        soft_bellman(&mdp, alpha, &v, &mut tv);
        soft_bellman(&mdp, alpha, &u, &mut tu);
        let tol = 1e-13 * (sc + alpha * (k as f64).ln() + 10.0 * sc);
        prop_assert!(sup_diff(&tv, &tu) <= g * sup_diff(&v, &u) + tol);
        let shifted: Vec<f64> = v.iter().map(|x| x + c * sc).collect();
        let mut ts = vec![0.0; n];
        soft_bellman(&mdp, alpha, &shifted, &mut ts);
        for s in 0..n {
            prop_assert!((ts[s] - tv[s] - g * c * sc).abs() <= tol);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(16), ..ProptestConfig::default() })]

    /// Soft VI's certified bound (`proofs/soft_value_iteration.md`): for tolerances 1e-2, 1e-5,
    /// 1e-8 the returned bound covers the true error ‖V − V_α‖∞, where V_α comes from soft
    /// *policy* iteration with exact evaluations (independent method, with its own proven
    /// error added). The returned policy must be exp((Q − lse Q)/α), with Q = r + γPV
    /// recomputed here, to 1e-12.
    #[test]
    fn soft_vi_bound_holds((n, k, g, seed) in garnet_params(), alpha in select(vec![0.1f64, 1.0])) {
        let mdp = garnet(n, k, g, seed);
        let (vref, ref_err) = soft_reference(&mdp, alpha);
        for tol in [1e-2, 1e-5, 1e-8] {
            let tol = tol * scale(&mdp);
            let sol = SoftValueIteration::default().with_temperature(alpha).with_tolerance(tol).solve(&mdp).unwrap();
            let err = sup_diff(&sol.values, &vref);
            prop_assert!(sol.bound <= tol);
            prop_assert!(err <= sol.bound + ref_err,
                "error {err:e} > bound {:e} + {ref_err:e}", sol.bound);
            let q = q_from_v(&mdp, &sol.values);
            for s in 0..n {
                let rows = mdp.rows_of(s);
                let mx = q[rows.clone()].iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let z: f64 = q[rows.clone()].iter().map(|x| ((x - mx) / alpha).exp()).sum();
                for row in rows.clone() {
                    let expect = ((q[row] - mx) / alpha).exp() / z;
                    let got = sol.policy.prob(&mdp, s, row - rows.start);
                    prop_assert!((got - expect).abs() <= 1e-12);
                }
            }
        }
    }

    /// Soft → hard as α → 0 (`proofs/soft_value_iteration.md`): max ≤ α·lse(·/α) ≤ max + α ln A,
    /// monotonicity and the γ-contraction give V* ≤ V_α ≤ V* + α ln A/(1−γ). V* from policy
    /// iteration; both certified bounds are added as slack. α ∈ {1, 0.1, 0.01, 0.001}.
    #[test]
    fn soft_vi_tends_to_hard_vi_as_temperature_vanishes((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let pi = optimal(&mdp);
        for alpha in [1.0, 0.1, 0.01, 0.001] {
            let sol = SoftValueIteration::default().with_temperature(alpha)
                .with_tolerance(1e-9 * scale(&mdp))
                .solve(&mdp)
                .unwrap();
            let slack = sol.bound + pi.bound;
            let cap = alpha * (k as f64).ln() / (1.0 - g);
            for s in 0..n {
                prop_assert!(sol.values[s] >= pi.values[s] - slack, "α={alpha}: V_α < V* at {s}");
                prop_assert!(sol.values[s] <= pi.values[s] + cap + slack,
                    "α={alpha}: V_α − V* > α ln A/(1−γ)");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Exact certificate
// ---------------------------------------------------------------------------------------------

/// A random model whose probabilities are multiples of 1/20 and whose rewards are multiples of
/// 1/100, so every row sums to exactly 1 when read as decimals.
fn decimal_model(n: usize, k: usize, g: f64, seed: u64) -> Mdp {
    let mut r = rng(seed, 11);
    let mut rows = Vec::with_capacity(n * k);
    let mut rewards = Vec::with_capacity(n * k);
    for _ in 0..n * k {
        let b = 1 + r.random_range(0..n.min(3));
        let mut cols: Vec<usize> = Vec::new();
        while cols.len() < b {
            let c = r.random_range(0..n);
            if !cols.contains(&c) {
                cols.push(c);
            }
        }
        // Split 20 twentieths into b positive parts.
        let mut parts = vec![1u32; b];
        for _ in 0..(20 - b) {
            parts[r.random_range(0..b)] += 1;
        }
        rows.push(
            cols.iter()
                .zip(&parts)
                .map(|(&c, &m)| (c, f64::from(m) / 20.0))
                .collect(),
        );
        rewards.push(f64::from(r.random_range(0..=100u32)) / 100.0);
    }
    Mdp::builder(n, k)
        .transitions_rows(rows)
        .rewards(Rewards::PerRow(rewards))
        .discount(g)
        .build()
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// Exact certificate (`proofs/exact_certificate.md`): on decimal models, the policy found
    /// by floating-point policy iteration is certified optimal in exact rational arithmetic,
    /// and the exact V^{π*} rounds to PI's values within 1e-9·R_max/(1−γ). (Coarse decimals can
    /// create exact ties, which are fine: a tied action has gap exactly 0.)
    #[test]
    fn exact_certificate_accepts_optimal_policy(
        n in 2usize..9, k in 2usize..4, g in select(vec![0.5f64, 0.9, 0.99]), seed in any::<u64>(),
    ) {
        let mdp = decimal_model(n, k, g, seed);
        let pi = optimal(&mdp);
        let out = ExactCertificate::default()
            .solve(&mdp, &Policy::Deterministic(pi.policy.clone()))
            .unwrap();
        prop_assert!(out.optimal, "violation {:?}", out.worst_violation);
        prop_assert_eq!(out.violations, 0);
        prop_assert!(sup_diff(&out.values, &pi.values) <= 1e-9 * scale(&mdp));
    }

    /// Exact certificate (`proofs/exact_certificate.md`) rejects a strictly suboptimal policy:
    /// switch π* at one state to an action with Q*(s,a) < V*(s) − 1e-6·scale (then V^{π'} ≠ V*, so
    /// T V^{π'} ≠ V^{π'} and some gap is positive). Expected worst gap: max_{s,a} Q^{π'}(s,a) −
    /// V^{π'}(s) from floating-point evaluation (second method), agreement 1e-9·R_max/(1−γ).
    #[test]
    fn exact_certificate_rejects_suboptimal_policy(
        n in 2usize..9, k in 2usize..4, g in select(vec![0.5f64, 0.9, 0.99]), seed in any::<u64>(),
    ) {
        let mdp = decimal_model(n, k, g, seed);
        let sc = scale(&mdp);
        let pi = optimal(&mdp);
        let qstar = q_from_v(&mdp, &pi.values);
        let choice = (0..n).flat_map(|s| mdp.rows_of(s).map(move |row| (s, row)))
            .find(|&(s, row)| qstar[row] < pi.values[s] - 1e-6 * sc);
        prop_assume!(choice.is_some());
        let (s, row) = choice.unwrap();
        let mut acts = pi.policy.clone();
        acts[s] = (row - mdp.rows_of(s).start) as u32;
        let p = Policy::Deterministic(acts);
        let out = ExactCertificate::default().solve(&mdp, &p).unwrap();
        prop_assert!(!out.optimal);
        let w = out.worst_violation.clone().unwrap();
        prop_assert!(w.gap_f64 > 0.0);
        let v = evaluate_policy(&mdp, &p).unwrap().values;
        let q = q_from_v(&mdp, &v);
        let mut worst = f64::NEG_INFINITY;
        for s2 in 0..n {
            for row2 in mdp.rows_of(s2) {
                worst = worst.max(q[row2] - v[s2]);
            }
        }
        prop_assert!((w.gap_f64 - worst).abs() <= 1e-9 * sc, "{} vs {worst}", w.gap_f64);
        prop_assert!(sup_diff(&out.values, &v) <= 1e-9 * sc);
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §1.11 Q-learning
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// docs/theory.md §1.11 (i) (`proofs/q_learning.md`): synchronous Q-learning with the expected next
    /// value and α = 1 is Q-value iteration, Q_{k+1} = r + γP max Q_k, a γ-contraction with
    /// fixed point Q* = r + γPV* (V* by policy iteration), so ‖Q_k − Q*‖∞ ≤ γ^k‖Q_0 − Q*‖∞ for
    /// every k. Q_0 random in [0, 2·scale]; slack: Q*'s own error (≤ PI's bound) doubled, plus
    /// 1e-12·scale of rounding.
    #[test]
    fn synchronous_q_learning_is_q_value_iteration((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let sc = scale(&mdp);
        let pi = optimal(&mdp);
        let qstar = q_from_v(&mdp, &pi.values);
        let mut r = rng(seed, 12);
        let q0: Vec<f64> = (0..mdp.n_rows()).map(|_| 2.0 * sc * r.random::<f64>()).collect();
        let e0 = sup_diff(&q0, &qstar);
        let out = SynchronousQLearning::default().with_max_iterations(60).with_step_size(StepSize::Constant(1.0)).with_target(SyncTarget::Expected).with_initial_q(q0).with_trace_every(1)
        .run(&mdp)
        .unwrap();
        prop_assert_eq!(out.trace.len(), 61);
        let slack = 2.0 * pi.bound + 1e-12 * sc;
        for snap in &out.trace {
            let e = sup_diff(&snap.q, &qstar);
            prop_assert!(e <= g.powi(snap.updates as i32) * e0 + slack,
                "round {}: {e:e} > γ^k e0 = {:e}", snap.updates, g.powi(snap.updates as i32) * e0);
        }
    }
}

/// docs/theory.md P6: one state, one action, r = 1, deterministic; Q* = 1/(1−γ).
fn p6(g: f64) -> Mdp {
    Mdp::builder(1, 1)
        .transition(0, 0, 0, 1.0)
        .rewards(Rewards::PerRow(vec![1.0]))
        .discount(g)
        .build()
        .unwrap()
}

/// e_n/e_1 on P6 after n − 1 updates from Q_0 = 0 (e_1 = Q* = 1/(1−γ)).
fn p6_ratio(g: f64, step: StepSize, updates: u64) -> f64 {
    let qstar = 1.0 / (1.0 - g);
    let q = if updates == 0 {
        0.0
    } else {
        QLearning::default()
            .with_step_size(step)
            .with_epsilon(0.0)
            .with_regime(Regime::Continuing { steps: updates })
            .run(&p6(g))
            .unwrap()
            .q[0]
    };
    (qstar - q) / qstar
}

/// docs/theory.md §1.11 (ii) (`proofs/q_learning.md`), P6 with α_n = 1/n: e_{n+1} = (1 − (1−γ)/n)e_n, so
/// e_n/e_1 = Π_{j<n}(1 − (1−γ)/j) (closed form, evaluated here as a product). Agreement 1e-8
/// (docs/theory.md); the product and the iterate each accumulate ≈ n ulps, 1e-10 at n = 10⁶. At γ = 0.99
/// and n = 10⁶ the ratio is ≈ n^{−(1−γ)}/Γ(γ) = 0.866 (docs/theory.md; asymptotic, so 1e-3): "1/n is
/// slow".
#[test]
fn q_learning_one_over_n_closed_form() {
    for g in [0.5, 0.9, 0.99] {
        for n in [1u64, 2, 3, 10, 100, 1000, 100_000, 1_000_000] {
            let expected: f64 = (1..n).map(|j| 1.0 - (1.0 - g) / j as f64).product();
            let got = p6_ratio(g, StepSize::Harmonic, n - 1);
            assert!(
                (got - expected).abs() <= 1e-8,
                "γ={g} n={n}: {got} vs {expected}"
            );
        }
    }
    let slow = p6_ratio(0.99, StepSize::Harmonic, 1_000_000 - 1);
    assert!((slow - 0.866).abs() < 1e-3, "{slow}");
}

/// docs/theory.md §1.11 (ii) (`proofs/q_learning.md`), P6 with the rescaled linear step α_n = 1/(1 +
/// (1−γ)n): e_{n+1}/e_1 = Π_{j≤n} (1 + (1−γ)(j−1))/(1 + (1−γ)j) = 1/(1 + (1−γ)n) exactly
/// (telescoping). Agreement 1e-10 (rounding of ≤ 10⁶ updates).
#[test]
fn q_learning_rescaled_step_closed_form() {
    for g in [0.5, 0.9, 0.99] {
        for n in [0u64, 1, 2, 10, 100, 10_000, 1_000_000] {
            let expected = 1.0 / (1.0 + (1.0 - g) * n as f64);
            let got = p6_ratio(g, StepSize::RescaledLinear, n);
            assert!(
                (got - expected).abs() <= 1e-10,
                "γ={g} n={n}: {got} vs {expected}"
            );
        }
    }
    // Same number of updates, γ = 0.99: the rescaled step is far ahead of 1/n.
    assert!(p6_ratio(0.99, StepSize::RescaledLinear, 999_999) < 1e-3);
}

/// docs/theory.md §1.11 convergence (Watkins & Dayan 1992; `proofs/q_learning.md`), statistical: Garnet(5,
/// 2, 3), γ = 0.5, fixed seeds, uniform behaviour (ε = 1), one trajectory of 400 000 steps, α_n =
/// 1/n^0.8 (ω ∈ (½,1): Even-Dar & Mansour's polynomial regime). Tolerance from a noise estimate:
/// with rewards in [0,1], V* ∈ [0, 2], so the sampled target γ max Q(s') has standard deviation σ ≤
/// γ·sp(V*)/2 ≤ 0.5. Linearising e_{n+1} = (1 − α_n(1−γ))e_n + α_n ξ_n, the stationary variance at
/// step size α is ≈ ασ²/(2(1−γ)) = ασ² here, so after N updates of a pair the noise has sd ≈
/// σ·N^{−0.4}; the deterministic part decays like exp(−(1−γ)Σα_n) = exp(−2.5 N^{0.2}), negligible.
/// We assert ‖Q − Q*‖∞ ≤ 5σ·N_min^{−0.4} with N_min the fewest updates of any pair (≥ 5000
/// asserted, so the tolerance is at most 0.08; a union bound over the 10 pairs keeps the 5-sd event
/// rare). Measured errors on 12 seeds: 0.0006–0.0037. The greedy policy must be optimal wherever
/// the action gap of Q* exceeds twice the tolerance.
#[test]
fn q_learning_converges_on_small_garnet() {
    for seed in [3u64, 4, 5] {
        let mdp = garnet(5, 2, 0.5, seed);
        let pi = optimal(&mdp);
        let qstar = q_from_v(&mdp, &pi.values);
        let out = QLearning::default()
            .with_step_size(StepSize::Polynomial { omega: 0.8 })
            .with_epsilon(1.0)
            .with_regime(Regime::Continuing { steps: 400_000 })
            .with_seed(100 + seed)
            .run(&mdp)
            .unwrap();
        let min_visits = *out.visits.iter().min().unwrap();
        assert!(
            min_visits >= 5_000,
            "seed {seed}: a pair got only {min_visits} updates"
        );
        let tol = 5.0 * 0.5 * (min_visits as f64).powf(-0.4);
        let err = sup_diff(&out.q, &qstar);
        assert!(err <= tol, "seed {seed}: ‖Q − Q*‖ = {err} > {tol}");
        for s in 0..5 {
            let rows = mdp.rows_of(s);
            let (q0, q1) = (qstar[rows.start], qstar[rows.start + 1]);
            if (q0 - q1).abs() > 2.0 * tol {
                assert_eq!(
                    out.policy.greedy_actions(&mdp)[s],
                    pi.policy[s],
                    "seed {seed}, state {s}"
                );
            }
        }
    }
}

//! Theory checks for the imitation-learning reductions (docs/theory.md §1.9 finite-horizon form and
//! §2.1–2.6), each naming the `proofs/` file it checks.
//!
//! Conventions (docs/theory.md §0): steps t = 1..T (array index t − 1), costs C ∈ [0, 1] minimised and
//! stored as rewards −C with γ = 1, d^t_π the step-t state distribution, d_π = (1/T) Σ_t d^t_π,
//! the expert deterministic and stationary unless stated, e_π(s) = 1 − π(π*(s)|s).
//!
//! Every expected value comes from a closed form derived in the test's doc comment or from an
//! independent forward/backward recursion written here with plain loops over the successor
//! lists (`forward`, `cost_of`, `expert_q`), never from the output of the code under test.
//! Tolerances: values are sums of at most T·S·A products of numbers in [0, T], so their rounding
//! error is below T²·S·A·2⁻⁵² ≈ 1e-11 for the sizes used; we assert 1e-9·max(1, T) on costs
//! unless a test states otherwise, and 1e-12 on probabilities (docs/theory.md §0).

// Index loops over steps, states and rows mirror the sums being checked.
#![allow(clippy::needless_range_loop)]

use apprentice::envs::imitation::{
    absorbing_cliff, aliased_cliff_edge, flip_chain, oscillator, recovery_chain, start_cliff,
    uniform_cliff, ImitationFamily,
};
use apprentice::envs::Garnet;
use apprentice::imitate::{
    non_stationary_expert, Aggrevate, BehaviourCloning, BetaSchedule, ControlledError, Dagger,
    DaggerOutcome, Data, DataAggregation, DeterministicExpert, Expert, ExpertTable,
    ForwardTraining, ImitationProblem, ObservationPolicy, PerObservation, Searn, Smile,
    TabularClassifier, Unlabelled,
};
use apprentice::mdp::{Mdp, NonStationaryPolicy, Policy};
use apprentice::Error;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Independent reference computations.
// ---------------------------------------------------------------------------------------------

/// `d^t(s)` for t = 0..T by the forward recursion, with `pi(t, s, a)` the policy.
fn forward(mdp: &Mdp, horizon: usize, pi: &dyn Fn(usize, usize, usize) -> f64) -> Vec<Vec<f64>> {
    let n = mdp.n_states();
    let mut d = vec![mdp.initial().to_vec()];
    for t in 0..horizon - 1 {
        let mut next = vec![0.0; n];
        for s in 0..n {
            for a in 0..mdp.n_actions(s) {
                let w = d[t][s] * pi(t, s, a);
                let (ns, ps) = mdp.successors(mdp.row(s, a));
                for (&j, &p) in ns.iter().zip(ps) {
                    next[j as usize] += w * p;
                }
            }
        }
        d.push(next);
    }
    d
}

/// `J(π) = Σ_t Σ_s d^t(s) Σ_a π_t(a|s) C(s,a)`, with `C = −r`.
fn cost_of(mdp: &Mdp, horizon: usize, pi: &dyn Fn(usize, usize, usize) -> f64) -> f64 {
    let d = forward(mdp, horizon, pi);
    let mut j = 0.0;
    for t in 0..horizon {
        for s in 0..mdp.n_states() {
            for a in 0..mdp.n_actions(s) {
                j += d[t][s] * pi(t, s, a) * -mdp.rewards()[mdp.row(s, a)];
            }
        }
    }
    j
}

/// `Q^E_t(s,a)` (per row) and `V^E_t(s)` of a deterministic stationary expert, by backward
/// recursion with plain loops.
fn expert_q(mdp: &Mdp, horizon: usize, expert: &[u32]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let n = mdp.n_states();
    let mut v = vec![vec![0.0; n]; horizon + 1];
    let mut q = vec![vec![0.0; mdp.n_rows()]; horizon];
    for t in (0..horizon).rev() {
        for s in 0..n {
            for a in 0..mdp.n_actions(s) {
                let row = mdp.row(s, a);
                let (ns, ps) = mdp.successors(row);
                let next: f64 = ns
                    .iter()
                    .zip(ps)
                    .map(|(&j, &p)| p * v[t + 1][j as usize])
                    .sum();
                q[t][row] = -mdp.rewards()[row] + next;
            }
            v[t][s] = q[t][mdp.row(s, expert[s] as usize)];
        }
    }
    (q, v)
}

/// Log-log slope between (t1, j1) and (t2, j2).
fn slope(t1: f64, j1: f64, t2: f64, j2: f64) -> f64 {
    (j2 / j1).ln() / (t2 / t1).ln()
}

fn problem(f: &ImitationFamily) -> ImitationProblem {
    ImitationProblem::new(&f.mdp, None)
        .unwrap()
        .with_observation_map(f.observation.clone())
        .unwrap()
}

fn expert(f: &ImitationFamily) -> DeterministicExpert {
    DeterministicExpert(f.expert.clone())
}

/// A Garnet(n, k, 3) model as an imitation problem: costs C = U(0,1) (the Garnet rewards,
/// negated into the model), γ = 1, horizon T.
fn garnet_problem(n: usize, k: usize, horizon: usize, seed: u64) -> Mdp {
    let m = Garnet::new(n, k, 3).seed(seed).build().unwrap();
    let costs: Vec<f64> = m.rewards().iter().map(|r| -r).collect();
    m.with_horizon(Some(horizon))
        .unwrap()
        .with_discount(1.0)
        .unwrap()
        .with_rewards(costs)
        .unwrap()
}

fn random_stochastic(mdp: &Mdp, r: &mut ChaCha8Rng) -> Policy {
    let mut rows = Vec::with_capacity(mdp.n_rows());
    for s in 0..mdp.n_states() {
        let w: Vec<f64> = (0..mdp.n_actions(s))
            .map(|_| r.random::<f64>() + 0.05)
            .collect();
        let tot: f64 = w.iter().sum();
        rows.extend(w.iter().map(|x| x / tot));
    }
    Policy::Stochastic(rows)
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §2.1 Behaviour cloning (proofs/behaviour_cloning.md)
// ---------------------------------------------------------------------------------------------

/// docs/theory.md §2.1, IL1 StartCliff, `proofs/behaviour_cloning.md` (tight example). BC with the
/// controlled-error classifier (error p = Tε at s0, 0 at g) is trained on the expert's
/// distribution, which is δ_{s0} at t = 1 and δ_g afterwards. Derivation of the expected values:
/// ε_1 = p and ε_t = 0 for t ≥ 2 (the learner is perfect at g), so ε = p/T = ε; the learner pays
/// 1 at t = 1 and then 1 per step at b with probability p, so J − J* = pT = T²ε with J* = 0; the
/// refined bound Σ_t (T − t + 1)ε_t = Tp equals it, and so does T²ε: attained exactly.
/// Tolerance 1e-12·T² (sums of ≤ 3T products of probabilities). Slope in T: exactly 2.
#[test]
fn bc_refined_bound_attained_on_start_cliff() {
    let eps = 0.004;
    let mut points = Vec::new();
    for horizon in [5usize, 10, 20, 40, 80, 160, 250] {
        let il1 = start_cliff(horizon, eps).unwrap();
        let t = horizon as f64;
        let p = t * eps;
        let pb = problem(&il1.family);
        let bc = BehaviourCloning::default()
            .with_classifier(TabularClassifier::controlled_error(vec![p, 0.0, 0.0]))
            .fit(&pb, &expert(&il1.family))
            .unwrap();
        let tol = 1e-12 * t * t;
        assert!((bc.epsilon_t[0] - p).abs() <= 1e-15, "ε_1");
        assert!(bc.epsilon_t[1..].iter().all(|&e| e == 0.0), "ε_t, t ≥ 2");
        assert!((bc.epsilon - eps).abs() <= 1e-15);
        assert_eq!(bc.expert_cost, 0.0);
        assert!(
            (bc.cost - t * t * eps).abs() <= tol,
            "J = T²ε at T = {horizon}"
        );
        assert!(
            (bc.refined_bound - bc.cost).abs() <= tol,
            "refined bound attained"
        );
        assert!((bc.bound - bc.cost).abs() <= tol, "T²ε attained");
        // Independent evaluation of the learned policy.
        let pi = bc.policy.lift();
        let j = cost_of(&il1.family.mdp, horizon, &|_, s, a| {
            pi.prob(&il1.family.mdp, s, a)
        });
        assert!((j - bc.cost).abs() <= tol);
        points.push((t, bc.cost));
    }
    for w in points.windows(2) {
        let k = slope(w[0].0, w[0].1, w[1].0, w[1].1);
        assert!((k - 2.0).abs() <= 1e-9, "slope {k}");
    }
}

/// docs/theory.md §2.1, IL2 UniformCliff, `proofs/behaviour_cloning.md` (scaling). BC with the
/// controlled-error classifier (error ε at g, the only state the expert visits) and "always
/// action 1" where it has no data (b), so it always errs at b. Expected value (derivation in the
/// proof file): the learner is still at g at step t with probability (1−ε)^{t−1} and then pays
/// ε, else it is at b and pays 1, so J_BC = Σ_{t=1}^T (1 − (1−ε)^t) (summed here term by term,
/// not by the closed form the library uses). Bounds: J_BC ≤ εT(T+1)/2 = Σ(T−t+1)ε ≤ T²ε; the
/// ratio J_BC/(εT(T+1)/2) → 1 as εT → 0. **Regime:** ε = 1e-4 and T ∈ {8, …, 128}, so
/// Tε ≤ 0.0128 ≪ 1; the slope between consecutive T is in [1.9, 2.0] (docs/theory.md: 1.986 between 64
/// and 128). Pitfall 1 is checked too: at ε = 0.1, T ∈ {640, 1280} (Tε ≫ 1) J saturates at
/// T − (1−ε)/ε = T − 9 (up to 0.9^{T+1}/ε < 1e-28) and the slope is ln(1271/631)/ln 2 = 1.0102:
/// "linear" with a huge offset, the misreading docs/theory.md warns about.
#[test]
fn bc_slope_on_uniform_cliff_is_quadratic_while_t_eps_small() {
    let run = |horizon: usize, eps: f64| {
        let il2 = uniform_cliff(horizon, eps).unwrap();
        let pb = problem(&il2.family);
        let bc = BehaviourCloning::default()
            .with_classifier(
                TabularClassifier::controlled_error(vec![eps, 0.0])
                    .with_unlabelled(Unlabelled::Action(1)),
            )
            .fit(&pb, &expert(&il2.family))
            .unwrap();
        let t = horizon as f64;
        let direct: f64 = (1..=horizon)
            .map(|k| 1.0 - (1.0 - eps).powi(k as i32))
            .sum();
        assert!(
            (bc.cost - direct).abs() <= 1e-9 * t,
            "{} vs {direct}",
            bc.cost
        );
        assert!(
            (il2.learner_cost - direct).abs() <= 1e-9 * t,
            "family closed form"
        );
        let refined = eps * t * (t + 1.0) / 2.0;
        assert!((bc.refined_bound - refined).abs() <= 1e-12 * t * t);
        assert!(bc.cost <= bc.refined_bound + 1e-12 && bc.refined_bound <= bc.bound + 1e-12);
        (t, bc.cost, refined)
    };
    let mut pts = Vec::new();
    for horizon in [8usize, 16, 32, 64, 128] {
        pts.push(run(horizon, 1e-4));
    }
    for w in pts.windows(2) {
        let k = slope(w[0].0, w[0].1, w[1].0, w[1].1);
        assert!(
            (1.9..=2.0).contains(&k),
            "slope {k} between T = {} and {}",
            w[0].0,
            w[1].0
        );
    }
    let last = slope(pts[3].0, pts[3].1, pts[4].0, pts[4].1);
    assert!(
        (last - 1.986).abs() < 5e-4,
        "docs/theory.md's measured slope 1.986, got {last}"
    );
    // Ratio to the refined bound → 1 as Tε → 0: at T = 8, 1 − ratio ≈ ε(T−1)/3 < 1e-3.
    assert!(pts[0].1 / pts[0].2 > 0.999 && pts[0].1 / pts[0].2 <= 1.0);
    // Saturation (pitfall 1): slope ≈ 1 when Tε ≫ 1.
    let (a, b) = (run(640, 0.1), run(1280, 0.1));
    let k = slope(a.0, a.1, b.0, b.1);
    let predicted = (1271.0f64 / 631.0).ln() / 2.0f64.ln(); // J = T − 9 up to 0.9^641/0.1
    assert!(
        (k - predicted).abs() < 1e-9 && (k - 1.0).abs() < 0.011,
        "saturated slope {k}"
    );
    assert!((a.1 - (640.0 - 0.9 / 0.1)).abs() < 1e-6, "J ≈ T − (1−ε)/ε");
}

/// docs/theory.md §2.1, FlipChain (Kääriäinen 2006), `proofs/behaviour_cloning.md`. The learner flips
/// with probability ε whatever the state (deviation probabilities (ε, 1 − ε) from the expert
/// "keep at 0, flip back at 1"). Expected mistakes: an error at step t is made iff the number of
/// flips in t independent trials is odd, probability (1 − (1−2ε)^t)/2; we assert the sum and
/// the second closed form T/2 − (1 − (1−2ε)^{T+1})/(4ε) + ½ (both written here). On the expert's
/// distribution (always state 0) ε_t = ε, so the refined BC bound is εT(T+1)/2 ≤ T²ε.
#[test]
fn flip_chain_closed_form_and_bc_bound() {
    for (horizon, eps) in [(10usize, 0.01), (50, 0.001), (200, 0.002), (7, 0.5)] {
        let fc = flip_chain(horizon, eps).unwrap();
        let pb = problem(&fc.family);
        let table = ExpertTable::new(&pb, &expert(&fc.family)).unwrap();
        let learner = ControlledError::new(fc.learner_error.clone())
            .policy(&pb, &table)
            .unwrap();
        let j = pb.cost(&learner).unwrap();
        let t = horizon as f64;
        let x = 1.0 - 2.0 * eps;
        let sum: f64 = (1..=horizon).map(|k| (1.0 - x.powi(k as i32)) / 2.0).sum();
        let other = t / 2.0 - (1.0 - x.powi(horizon as i32 + 1)) / (4.0 * eps) + 0.5;
        assert!((j - sum).abs() <= 1e-9 * t && (sum - other).abs() <= 1e-9 * t);
        let expert_d = pb.distributions(&table.policy()).unwrap();
        let eps_t = table.errors_on(&pb, &learner, &expert_d).unwrap();
        assert!(eps_t.iter().all(|&e| (e - eps).abs() <= 1e-15));
        assert!(j <= eps * t * (t + 1.0) / 2.0 + 1e-12 && eps * t * (t + 1.0) / 2.0 <= t * t * eps);
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §2.2 Forward training / own-distribution bound (proofs/forward_training.md)
// ---------------------------------------------------------------------------------------------

/// docs/theory.md §2.2, IL3 RecoveryChain, `proofs/forward_training.md`. Forward training with the
/// controlled-error classifier (error ε wherever it has data): at every step the learner errs
/// with probability ε whatever the state (g at t = 1; g or b later, both with data), so its own-
/// distribution error is exactly ε_t = ε, and each error costs exactly 1 (u = 1: from b the expert
/// returns to g at no cost). Hence J − J* = Tε = uTε: the bound is attained and the slope in T is
/// exactly 1. u is checked against an independent backward recursion. Tolerance 1e-12·T.
#[test]
fn forward_bound_attained_with_slope_one_on_recovery_chain() {
    let eps = 1e-3;
    let mut pts = Vec::new();
    for horizon in [8usize, 16, 32, 64, 128] {
        let il3 = recovery_chain(horizon, eps).unwrap();
        let pb = problem(&il3.family);
        let out = ForwardTraining::default()
            .with_classifier(TabularClassifier::controlled_error(vec![eps, eps]))
            .run(&pb, &expert(&il3.family))
            .unwrap();
        let t = horizon as f64;
        let (q, v) = expert_q(&il3.family.mdp, horizon, &il3.family.expert);
        let u = (0..horizon)
            .flat_map(|k| (0..2).flat_map(move |s| (0..2).map(move |a| (k, s, a))))
            .map(|(k, s, a)| q[k][2 * s + a] - v[k][s])
            .fold(0.0f64, f64::max);
        assert_eq!(u, 1.0);
        assert_eq!(out.u, 1.0);
        assert!(out.epsilon_t.iter().all(|&e| (e - eps).abs() <= 1e-15));
        assert!((out.cost - t * eps).abs() <= 1e-12 * t, "J = Tε");
        assert!((out.bound - out.cost).abs() <= 1e-12 * t, "uTε attained");
        pts.push((t, out.cost));
    }
    for w in pts.windows(2) {
        let k = slope(w[0].0, w[0].1, w[1].0, w[1].1);
        assert!((k - 1.0).abs() <= 1e-9, "slope {k}");
    }
}

/// docs/theory.md §2.2, IL3′ AbsorbingCliff, `proofs/forward_training.md`. Forward training with the
/// controlled-error classifier (error ε at g, 0 at b, where all actions are equal). Expected:
/// J = Σ_{t=1}^T (1 − (1−ε)^{t−1}) (at b from step t on with that probability, cost 1 per step);
/// the own-distribution error is (1/T) Σ_t (1−ε)^{t−1} ε; u = T − 1 (one deviation at t = 1
/// costs T − 1 later steps). The bound uTε_own holds with ratio J/(uTε_own) → ½ as Tε → 0:
/// expanding to second order, J = εT(T−1)/2 − ε²T³/6 + … and uTε_own = (T−1)(Tε − T²ε²/2 + …),
/// so the ratio is ½(1 + Tε/6 + O(T²ε²)), asserted in [½, ½(1 + Tε/4)].
/// **Regime:** ε = 1e-4, T ∈ {8, …, 128} (Tε ≤ 0.0128): the slope is within 0.01 of the
/// ε-free prediction log(T₂(T₂−1)/(T₁(T₁−1)))/log(T₂/T₁) (2.10 at 8→16, 2.01 at 64→128): slope 2.
#[test]
fn forward_bound_on_absorbing_cliff_has_slope_two() {
    let eps = 1e-4;
    let mut pts = Vec::new();
    for horizon in [8usize, 16, 32, 64, 128] {
        let il3p = absorbing_cliff(horizon, eps).unwrap();
        let pb = problem(&il3p.family);
        let out = ForwardTraining::default()
            .with_classifier(TabularClassifier::controlled_error(vec![eps, 0.0]))
            .run(&pb, &expert(&il3p.family))
            .unwrap();
        let t = horizon as f64;
        let j: f64 = (1..=horizon)
            .map(|k| 1.0 - (1.0 - eps).powi(k as i32 - 1))
            .sum();
        let own: f64 = (1..=horizon)
            .map(|k| (1.0 - eps).powi(k as i32 - 1) * eps)
            .sum::<f64>()
            / t;
        assert!((out.cost - j).abs() <= 1e-12 * t * t);
        assert!((out.epsilon - own).abs() <= 1e-15);
        assert_eq!(out.u, t - 1.0);
        assert!(out.cost <= out.bound + 1e-12);
        let ratio = out.cost / out.bound;
        assert!(
            ratio >= 0.5 && ratio <= 0.5 * (1.0 + t * eps / 4.0),
            "ratio {ratio}"
        );
        pts.push((t, out.cost));
    }
    for w in pts.windows(2) {
        let (t1, t2) = (w[0].0, w[1].0);
        let k = slope(t1, w[0].1, t2, w[1].1);
        let predicted = (t2 * (t2 - 1.0) / (t1 * (t1 - 1.0))).ln() / (t2 / t1).ln();
        assert!((k - predicted).abs() < 0.01, "slope {k} vs {predicted}");
    }
    let last = slope(pts[3].0, pts[3].1, pts[4].0, pts[4].1);
    assert!((last - 2.0).abs() < 0.02, "slope {last}");
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §2.3–2.4 SMILe and SEARN (proofs/smile_searn.md)
// ---------------------------------------------------------------------------------------------

/// docs/theory.md §2.3–2.4, `proofs/smile_searn.md` (D: mixture weights). SMILe's π_N has expert weight
/// (1−α)^N and learner weights α(1−α)^{j−1} (summing with it to 1); its output renormalises them
/// to α(1−α)^{j−1}/(1 − (1−α)^N). SEARN's h_N has reference weight (1−β)^N and weights
/// β(1−β)^{N−j}. Both outputs are checked to be exactly the weighted per-step mixture of the
/// returned learners, and the last recorded `J(π_N)` is recomputed here by the independent
/// forward recursion on the per-step mixture (1−α)^N π* + Σ_j w_j π̂_j. Tolerances 1e-12 on
/// weights (products of ≤ 20 factors), 1e-9·T on costs.
#[test]
fn smile_and_searn_mixture_weights() {
    let il2 = uniform_cliff(12, 0.05).unwrap();
    let pb = problem(&il2.family);
    let ex = expert(&il2.family);
    let mdp = &il2.family.mdp;
    for (alpha, n) in [(0.1f64, 5usize), (0.3, 20), (1.0, 3), (0.5, 1)] {
        let out = Smile::default()
            .with_alpha(alpha)
            .with_max_iterations(n)
            .with_classifier(
                TabularClassifier::controlled_error(vec![0.05, 0.05])
                    .with_unlabelled(Unlabelled::Action(1)),
            )
            .with_data(Data::Exact)
            .run(&pb, &ex)
            .unwrap();
        let ew = (1.0 - alpha).powi(n as i32);
        assert!((out.expert_weight - ew).abs() <= 1e-12);
        let mut total = ew;
        for j in 1..=n {
            let w = alpha * (1.0 - alpha).powi(j as i32 - 1);
            assert!((out.weights[j - 1] - w).abs() <= 1e-12);
            assert!((out.normalised_weights[j - 1] - w / (1.0 - ew)).abs() <= 1e-12);
            total += w;
        }
        assert!((total - 1.0).abs() <= 1e-12, "weights sum to 1");
        // The output is the renormalised mixture.
        for o in 0..2 {
            for a in 0..2 {
                let mix: f64 = (0..n)
                    .map(|j| out.normalised_weights[j] * out.learners[j].prob(o, a))
                    .sum();
                assert!((out.policy.prob(o, a) - mix).abs() <= 1e-12);
            }
        }
        // J(π_N) of the per-step mixture with the expert, recomputed independently.
        let pi_n = |_t: usize, s: usize, a: usize| {
            let e = f64::from(il2.family.expert[s] as usize == a);
            ew * e
                + (0..n)
                    .map(|j| out.weights[j] * out.learners[j].prob(s, a))
                    .sum::<f64>()
        };
        let j_n = cost_of(mdp, 12, &pi_n);
        assert!((out.mixture_costs[n] - j_n).abs() <= 1e-9 * 12.0);
        assert!((out.mixture_costs[0] - 0.0).abs() <= 1e-12, "π_0 = π*");
    }
    for (beta, n) in [(0.1f64, 6usize), (0.5, 4), (1.0, 2)] {
        let out = Searn::default()
            .with_beta(beta)
            .with_max_iterations(n)
            .run(&pb, &ex)
            .unwrap();
        assert!((out.expert_weight - (1.0 - beta).powi(n as i32)).abs() <= 1e-12);
        for j in 1..=n {
            let w = beta * (1.0 - beta).powi((n - j) as i32);
            assert!((out.weights[j - 1] - w).abs() <= 1e-12, "SEARN weight {j}");
        }
        let s: f64 = out.weights.iter().sum::<f64>() + out.expert_weight;
        assert!((s - 1.0).abs() <= 1e-12);
        let ns: f64 = out.normalised_weights.iter().sum();
        assert!((ns - 1.0).abs() <= 1e-12);
    }
}

/// docs/theory.md §2.4 (qualitative), `proofs/smile_searn.md`: SEARN's examples are cost-sensitive, so on
/// IL5 (T = 20, p = 0.05, c_A = 0.1) it learns q = π(0|o) = 0, like AggreVaTe. Derivation: every
/// h_n mixes the expert and q = 0 classifiers, neither of which takes action 0 at B, so h_n never
/// crashes (d^t = (1−p, p) on A, B). At A the cost of action 1 over action 0 is c_A (same next
/// state); at B action 0 costs Q^h(B,0) = T − t and action 1 at most (T − t)(1−p)c_A, so
/// c_t(B,0) ≥ 0.905(T − t). Aggregated: action 0 costs at least p·0.905·Σ_t(T − t) = 8.6, action 1
/// costs (1−p)c_A·T = 1.9 (both before the common 1/T): action 1 at o in every round, and the
/// output's J = T(1−p)c_A = 1.9 (1e-9·T).
#[test]
fn searn_is_cost_sensitive_on_aliased_cliff_edge() {
    let il5 = aliased_cliff_edge(20, 0.05, 0.1).unwrap();
    let pb = problem(&il5.family);
    let out = Searn::default()
        .with_beta(0.3)
        .with_max_iterations(10)
        .run(&pb, &expert(&il5.family))
        .unwrap();
    for l in &out.learners {
        assert_eq!(l.prob(0, 0), 0.0);
    }
    assert!((out.cost - 20.0 * 0.95 * 0.1).abs() <= 1e-9 * 20.0);
    assert!(out.mixture_costs.iter().all(|&j| j <= 1.9 + 1e-9));
}

/// docs/theory.md §2.3 (O, qualitative), `proofs/smile_searn.md`. SMILe with α = 1/T² and
/// N = ⌈T² ln T⌉ on IL2 with a classifier that errs with probability ε = 1e-3 wherever it has data
/// and always errs where it has none (the BC failure at b). Its output π̃_N errs at b only with the
/// small weight of the first learner (trained on the expert's distribution), so J grows about
/// linearly: docs/theory.md's cap is a slope ≤ 1.3 between consecutive T ∈ {4, 8, 16, 32} (Tε ≤ 0.032).
/// BC with the same classifier has, on the same points, the slope of εT(T+1)/2 (§2.1:
/// ln(T₂(T₂+1)/(T₁(T₁+1)))/ln 2 = 1.85, 1.92, 1.96, within 0.02) and at least 0.5 more than
/// SMILe's: the contrast the test makes visible.
#[test]
fn smile_slope_is_near_linear_on_uniform_cliff() {
    let eps = 1e-3;
    let classifier =
        TabularClassifier::controlled_error(vec![eps, eps]).with_unlabelled(Unlabelled::Action(1));
    let mut smile_pts = Vec::new();
    let mut bc_pts = Vec::new();
    for horizon in [4usize, 8, 16, 32] {
        let il2 = uniform_cliff(horizon, eps).unwrap();
        let pb = problem(&il2.family);
        let t = horizon as f64;
        let out = Smile::default()
            .with_alpha(1.0 / (t * t))
            .with_max_iterations((t * t * t.ln()).ceil() as usize)
            .with_classifier(classifier.clone())
            .with_data(Data::Exact)
            .run(&pb, &expert(&il2.family))
            .unwrap();
        smile_pts.push((t, out.cost));
        let bc = BehaviourCloning::default()
            .with_classifier(classifier.clone())
            .fit(&pb, &expert(&il2.family))
            .unwrap();
        bc_pts.push((t, bc.cost));
    }
    for w in smile_pts.windows(2) {
        let k = slope(w[0].0, w[0].1, w[1].0, w[1].1);
        assert!(k <= 1.3, "SMILe slope {k}");
    }
    for (w, v) in bc_pts.windows(2).zip(smile_pts.windows(2)) {
        let (t1, t2) = (w[0].0, w[1].0);
        let k = slope(t1, w[0].1, t2, w[1].1);
        let predicted = (t2 * (t2 + 1.0) / (t1 * (t1 + 1.0))).ln() / (t2 / t1).ln();
        assert!((k - predicted).abs() <= 0.02, "BC slope {k} vs {predicted}");
        assert!(
            k >= slope(t1, v[0].1, t2, v[1].1) + 0.5,
            "BC grows faster than SMILe"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §2.5 DAgger (proofs/dagger.md)
// ---------------------------------------------------------------------------------------------

/// Recomputes every term of Theorem 4.1 for a DAgger run independently and asserts the chain
/// inequality by inequality (docs/theory.md §2.5, `proofs/dagger.md`):
/// 1. the iterate's own loss E_{d_{π̂_i}}[e] and the online loss ℓ_i(π̂_i) = E_{d_{π_i}}[e],
///    recomputed from the test's forward recursion (1e-12), and J(π̂_i) (1e-9·T);
/// 2. Lemma 4.1: ‖d_{π_i} − d_{π̂_i}‖₁ ≤ 2(1 − (1−β_i)^{T−1}) ≤ 2 min(1, Tβ_i);
/// 3. own_i ≤ ℓ_i(π̂_i) + ℓ_max‖d_{π_i} − d_{π̂_i}‖₁ (ℓ_max = 1);
/// 4. min_i own_i ≤ (1/N) Σ own_i (the second is the uniform mixture's own loss);
/// 5. (1/N) Σ ℓ_i(π̂_i) = ε_N + γ_N, with ε_N recomputed by enumerating every deterministic
///    policy over observations (|A|^|O| ≤ 16), so "ε_N without an LP" is checked too;
/// 6. (1/N) Σ_i 2 min(1, Tβ_i) ≤ (2/N)[n_β + T Σ_{i>n_β} β_i] (n_β recomputed here);
/// 7. hence (1/N) Σ own_i ≤ ε_N + γ_N + mixing term;
/// 8. Theorem 3.2: J(π̂_i) − J* ≤ uT·own_i for every iterate, and the best iterate and the uniform
///    mixture are within J* + uT(ε_N + γ_N + mixing).
///
/// Tolerance 1e-12 on the inequalities between losses (probabilities), 1e-9·T on costs.
fn assert_theorem_4_1_chain(f: &ImitationFamily, out: &DaggerOutcome) {
    let mdp = &f.mdp;
    let horizon = f.horizon();
    let t = horizon as f64;
    let n = out.iterates.len();
    let n_obs = f.n_observations;
    let (q, v) = expert_q(mdp, horizon, &f.expert);
    let mut u = 0.0f64;
    for k in 0..horizon {
        for s in 0..mdp.n_states() {
            for row in mdp.rows_of(s) {
                u = u.max(q[k][row] - v[k][s]);
            }
        }
    }
    assert!((out.u - u).abs() <= 1e-9 * t, "u");
    let j_star = v[0]
        .iter()
        .zip(mdp.initial())
        .map(|(a, b)| a * b)
        .sum::<f64>();
    let avg = |d: &[Vec<f64>], s: usize| d.iter().map(|x| x[s]).sum::<f64>() / t;
    let e = |p: &ObservationPolicy, s: usize| {
        1.0 - p.prob(f.observation[s] as usize, f.expert[s] as usize)
    };
    let mut own = Vec::new();
    let mut online = Vec::new();
    for it in &out.iterates {
        let p = &it.policy;
        let pi = |_t: usize, s: usize, a: usize| p.prob(f.observation[s] as usize, a);
        let b = it.beta;
        let mix = |_t: usize, s: usize, a: usize| {
            b * f64::from(f.expert[s] as usize == a)
                + (1.0 - b) * p.prob(f.observation[s] as usize, a)
        };
        let d_own = forward(mdp, horizon, &pi);
        let d_mix = forward(mdp, horizon, &mix);
        let own_i: f64 = (0..mdp.n_states()).map(|s| avg(&d_own, s) * e(p, s)).sum();
        let online_i: f64 = (0..mdp.n_states()).map(|s| avg(&d_mix, s) * e(p, s)).sum();
        let shift: f64 = (0..mdp.n_states())
            .map(|s| (avg(&d_own, s) - avg(&d_mix, s)).abs())
            .sum();
        assert!((it.own_loss - own_i).abs() <= 1e-12, "own loss");
        assert!((it.online_loss - online_i).abs() <= 1e-12, "online loss");
        assert!((it.shift - shift).abs() <= 1e-12, "shift");
        assert!(
            (it.cost - cost_of(mdp, horizon, &pi)).abs() <= 1e-9 * t,
            "J(π̂_i)"
        );
        // 2. Lemma 4.1.
        let refined = 2.0 * (1.0 - (1.0 - b).powi(horizon as i32 - 1));
        assert!(
            shift <= refined + 1e-12,
            "Lemma 4.1 (D): {shift} > {refined}"
        );
        assert!(refined <= 2.0 * (t * b).min(1.0) + 1e-12, "Lemma 4.1");
        // 3. Change of distribution.
        assert!(
            own_i <= online_i + shift + 1e-12,
            "own ≤ online + ℓ_max‖Δd‖₁"
        );
        // 8. Theorem 3.2 per iterate.
        assert!(
            it.cost - j_star <= u * t * own_i + 1e-9 * t,
            "J(π̂_i) − J* ≤ uT·own"
        );
        own.push(own_i);
        online.push(online_i);
    }
    let mean_own = own.iter().sum::<f64>() / n as f64;
    let mean_online = online.iter().sum::<f64>() / n as f64;
    // 4.
    let min_own = own.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(min_own <= mean_own + 1e-15);
    assert!((out.mean_own_loss - mean_own).abs() <= 1e-12);
    // 5. ε_N by enumeration of the deterministic policies over observations.
    let k = mdp.n_actions(0);
    let mut eps_n = f64::INFINITY;
    for code in 0..k.pow(n_obs as u32) {
        let acts: Vec<usize> = (0..n_obs).map(|o| code / k.pow(o as u32) % k).collect();
        let total: f64 = out
            .iterates
            .iter()
            .map(|it| {
                (0..n_obs)
                    .map(|o| it.loss.costs[o * k + acts[o]])
                    .sum::<f64>()
            })
            .sum();
        eps_n = eps_n.min(total / n as f64);
    }
    assert!((out.epsilon_n - eps_n).abs() <= 1e-12, "ε_N");
    let gamma_n = mean_online - eps_n;
    assert!((out.regret - gamma_n).abs() <= 1e-12, "γ_N");
    // 6. Mixing term.
    let betas: Vec<f64> = out.iterates.iter().map(|it| it.beta).collect();
    let n_beta = (1..=n)
        .filter(|&i| betas[i - 1] > 1.0 / t)
        .max()
        .unwrap_or(0);
    let theory_mix = 2.0 / n as f64 * (n_beta as f64 + t * betas[n_beta..].iter().sum::<f64>());
    assert_eq!(out.n_beta, n_beta);
    assert!((out.mixing_term - theory_mix).abs() <= 1e-12);
    let lemma_mix = betas.iter().map(|b| 2.0 * (t * b).min(1.0)).sum::<f64>() / n as f64;
    assert!(lemma_mix <= theory_mix + 1e-12);
    // 7. The chain.
    let shifts = out.iterates.iter().map(|it| it.shift).sum::<f64>() / n as f64;
    assert!(mean_own <= mean_online + shifts + 1e-12);
    assert!(mean_online + shifts <= eps_n + gamma_n + lemma_mix + 1e-12);
    assert!(
        mean_own <= eps_n + gamma_n + theory_mix + 1e-12,
        "Theorem 4.1"
    );
    // 8. J-bounds for the best iterate and the uniform per-episode mixture.
    let bound = j_star + u * t * (eps_n + gamma_n + theory_mix);
    assert!((out.bound - bound).abs() <= 1e-9 * t);
    let mixture = out.iterates.iter().map(|it| it.cost).sum::<f64>() / n as f64;
    assert!((out.mixture_cost - mixture).abs() <= 1e-9 * t);
    assert!(mixture - j_star <= u * t * mean_own + 1e-9 * t);
    assert!(mixture <= bound + 1e-9 * t);
    assert!(out.iterates[out.best].cost <= mixture + 1e-9 * t);
}

/// docs/theory.md §2.5 Theorem 4.1 and Lemma 4.1, `proofs/dagger.md`: the chain of
/// [`assert_theorem_4_1_chain`] on IL2 (realisable; the β schedules inject b), IL4 (aliased) and
/// IL5 (aliased, u = T − 1) under every β schedule: β₁ = 1 then 0, exponential p^{i−1} with
/// p ∈ {0.5, 0.9}, linear over 4 rounds, constant 0.2 and a custom schedule. Also docs/theory.md's form of
/// the exponential schedule's mixing term: with β_i = p^{i−1}, α = 1 − p ∈ (0, 1],
/// (1/N)[n_β + T Σ_{i>n_β} β_i] ≤ (ln T + 1)/(Nα) (derivation in the proof file: n_β = ⌈ln T/L⌉
/// with L = −ln(1−α) ≥ α, and f + e^{−Lf}/α ≤ 1/α on [0, 1] by convexity).
#[test]
fn dagger_theorem_4_1_chain_inequality_by_inequality() {
    let families = [
        uniform_cliff(10, 0.0).unwrap().family,
        oscillator(20).unwrap().family,
        aliased_cliff_edge(20, 0.05, 0.1).unwrap().family,
    ];
    let schedules = [
        BetaSchedule::FirstOnly,
        BetaSchedule::Exponential { p: 0.5 },
        BetaSchedule::Exponential { p: 0.9 },
        BetaSchedule::Linear { rounds: 4 },
        BetaSchedule::Constant { beta: 0.2 },
        BetaSchedule::Custom(vec![
            1.0, 0.5, 0.5, 0.1, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0,
        ]),
    ];
    for f in &families {
        let pb = problem(f);
        for beta in &schedules {
            let out = Dagger::default()
                .with_max_iterations(12)
                .with_beta(beta.clone())
                .run(&pb, &expert(f), &mut DataAggregation::default())
                .unwrap();
            assert_theorem_4_1_chain(f, &out);
            if let BetaSchedule::Exponential { p } = beta {
                let alpha = 1.0 - p;
                let t = f.horizon() as f64;
                let cap = 2.0 * (t.ln() + 1.0) / (12.0 * alpha);
                assert!(
                    out.mixing_term <= cap + 1e-12,
                    "{} > {cap}",
                    out.mixing_term
                );
            }
        }
    }
    // The exponential-schedule bracket on a grid, N → ∞ being the worst case for fixed T, α.
    for horizon in 1..=60usize {
        let t = horizon as f64;
        for k in 1..=50 {
            let alpha = k as f64 / 50.0;
            for n in [1usize, 5, 50, 2000] {
                let betas: Vec<f64> = (0..n).map(|i| (1.0 - alpha).powi(i as i32)).collect();
                let n_beta = betas.iter().filter(|&&b| b > 1.0 / t).count();
                let bracket = n_beta as f64 + t * betas[n_beta..].iter().sum::<f64>();
                assert!(
                    bracket <= (t.ln() + 1.0) / alpha + 1e-9,
                    "T {horizon}, α {alpha}, N {n}"
                );
            }
        }
    }
}

/// docs/theory.md §2.5 IL4 Oscillator, `proofs/dagger.md`: DAgger with deterministic Follow-the-Leader
/// (training on the aggregated data, ties → action 0) is not no-regret on the linear 0-1 loss.
/// Derivation at T = 20 with β₁ = 1 then 0 and the uniform initial policy: round 1 rolls in the
/// expert (A at odd steps, B at even), c₁ = (½, ½), ℓ₁(π̂₁) = ½. From then on FTL plays a
/// deterministic q ∈ {0, 1}: q = 1 gives d = (1/20, 19/20), c = (0.95, 0.05), loss 0.95 and
/// J = 19; q = 0 stays at A, c = (0, 1), loss 1 and J = 20. The first rounds alternate q = 1, 0,
/// 1, 0 (aggregated differences c(0) − c(1) = 0, 0.9, −0.1, 0.8), so at N = 5: ε_N = 2.4/5 = 0.48
/// and γ_N = (0.5 + 0.95 + 1 + 0.95 + 1 − 2.4)/5 = 0.4. For every N: each round adds total mass 1
/// to c(0) + c(1), so min_π Σ_i ℓ_i(π) ≤ N/2, while FTL pays ½ + 0.95(N − 1) at least; hence
/// **γ_N ≥ 0.45(1 − 1/N)** — it stays near ½ and never vanishes (measured values in the proof
/// file). The class optimum is q* = ½ + 1/(4(T−1)) with J ≈ T/2. Theorem 4.1 still holds
/// (because γ_N is large).
#[test]
fn ftl_fails_on_oscillator() {
    let il4 = oscillator(20).unwrap();
    let pb = problem(&il4.family);
    let run = |n: usize| {
        Dagger::default()
            .with_max_iterations(n)
            .run(&pb, &expert(&il4.family), &mut DataAggregation::default())
            .unwrap()
    };
    let five = run(5);
    assert!((five.epsilon_n - 0.48).abs() <= 1e-12 && (five.regret - 0.4).abs() <= 1e-12);
    for (i, q) in [(1usize, 1.0), (2, 0.0), (3, 1.0), (4, 0.0)] {
        assert_eq!(five.iterates[i].policy.prob(0, 0), q, "round {}", i + 1);
    }
    for n in [21usize, 41, 81, 161] {
        let out = run(n);
        let nf = n as f64;
        assert!(
            out.regret >= 0.45 * (1.0 - 1.0 / nf) - 1e-12,
            "γ_N = {} at N = {n}",
            out.regret
        );
        assert!(out.regret <= 0.5 + 1e-12);
        for it in &out.iterates[1..] {
            let q = it.policy.prob(0, 0);
            assert!(q == 0.0 || q == 1.0);
            let j = if q == 1.0 { 19.0 } else { 20.0 };
            assert!((it.cost - j).abs() <= 1e-9);
        }
        assert_theorem_4_1_chain(&il4.family, &out);
    }
    // The stationary class optimum (closed form J(q) = (1−q) + (T−1)[(1−q)² + q²]).
    let q_star = 0.5 + 1.0 / (4.0 * 19.0);
    let jq = |q: f64| (1.0 - q) + 19.0 * ((1.0 - q).powi(2) + q * q);
    let pol = ObservationPolicy::new(pb.observations(), vec![q_star, 1.0 - q_star]).unwrap();
    let j = pb.stationary_cost(&pol.lift()).unwrap();
    assert!((j - jq(q_star)).abs() <= 1e-9 && (j - 10.0).abs() < 0.1);
    assert!((il4.q_star - q_star).abs() <= 1e-15);
}

/// docs/theory.md §2.5 "IL2/IL3 comparison", `proofs/dagger.md`: on IL2 with a realisable tabular class,
/// DAgger with FTL and the exponential schedule β_i = 0.5^{i−1} sees b (the expert's roll-in
/// never does: the mixture's learner part does) and reaches ε_N → 0: after the second round the
/// iterates copy the expert everywhere (J = 0), whereas BC with the majority classifier and
/// "action 1 where unvisited" keeps the BC failure at b. With a learner of own-distribution error
/// ε (IL3) the cost is Tε (slope 1), against BC's ≈ εT²/2 (slope 2): checked in the forward and
/// BC tests above.
#[test]
fn dagger_reaches_the_expert_on_realisable_uniform_cliff() {
    let il2 = uniform_cliff(16, 0.0).unwrap();
    let pb = problem(&il2.family);
    let init = ObservationPolicy::new(pb.observations(), vec![0.9, 0.1, 0.0, 1.0]).unwrap();
    let out = Dagger::default()
        .with_max_iterations(8)
        .with_beta(BetaSchedule::Exponential { p: 0.5 })
        .run(
            &pb,
            &expert(&il2.family),
            &mut DataAggregation::default().with_initial(init),
        )
        .unwrap();
    assert!(out.iterates[0].cost > 1.0, "the initial learner fails at b");
    for it in &out.iterates[1..] {
        assert!(it.cost.abs() <= 1e-12, "copies the expert");
    }
    assert_theorem_4_1_chain(&il2.family, &out);
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §2.6 AggreVaTe (proofs/aggrevate.md)
// ---------------------------------------------------------------------------------------------

/// docs/theory.md §2.6 IL5 AliasedCliffEdge (T = 20, p = 0.05, c_A = 0.1), `proofs/aggrevate.md`.
/// Expected values from the closed form J(q) = Σ_t [n_t(1−p)(1−q)c_A + (1 − n_t)],
/// n_t = (1−pq)^{t−1}, summed here: J(1) = T − (1 − (1−p)^T)/p = 7.170 and J(0) = T(1−p)c_A = 1.9.
/// DAgger (0-1 loss, FTL, β₁ = 1 then 0) prefers q = 1 from round 2 on (disagreement is cheaper
/// on the frequent A): J = 7.170. AggreVaTe (cost-to-go loss, FTL, β ≡ 0) prefers q = 0 since
/// c_A = 0.1 < p(T−1)/(2(1−p)) = 0.5: J = 1.900. Bounds: AggreVaTe's (D) identity
/// (1/N)Σ J(π̂_i) − J* = T(ε_regret + class gap) is asserted (1e-9·T), and since the expert is
/// optimal here (V^E = min_a Q^E on every state, checked with the independent recursion) the class
/// gap equals ε_class, so the bound T(ε_regret + ε_class) is attained; for the converged policy
/// alone J = 1.9 = T·ε_class of its own roll-in. DAgger's bound uTε_N = (T−1)Tp = 19 ≥ 7.17 holds
/// but is loose.
#[test]
fn aggrevate_beats_dagger_on_aliased_cliff_edge() {
    let (horizon, p, c_a) = (20usize, 0.05, 0.1);
    let il5 = aliased_cliff_edge(horizon, p, c_a).unwrap();
    let f = &il5.family;
    let pb = problem(f);
    let t = horizon as f64;
    let jq = |q: f64| {
        (1..=horizon)
            .map(|k| {
                let n_t = (1.0 - p * q).powi(k as i32 - 1);
                n_t * (1.0 - p) * (1.0 - q) * c_a + (1.0 - n_t)
            })
            .sum::<f64>()
    };
    assert!((jq(1.0) - 7.170).abs() < 5e-4 && (jq(0.0) - 1.9).abs() < 1e-12);
    let n = 10;
    let dagger = Dagger::default()
        .with_max_iterations(n)
        .run(&pb, &expert(f), &mut DataAggregation::default())
        .unwrap();
    let aggrevate = Aggrevate::default()
        .with_max_iterations(n)
        .run(&pb, &expert(f), &mut DataAggregation::default())
        .unwrap();
    for i in 1..n {
        assert_eq!(dagger.iterates[i].policy.prob(0, 0), 1.0, "DAgger q = 1");
        assert!((dagger.iterates[i].cost - jq(1.0)).abs() <= 1e-9 * t);
        assert_eq!(
            aggrevate.iterates[i].policy.prob(0, 0),
            0.0,
            "AggreVaTe q = 0"
        );
        assert!((aggrevate.iterates[i].cost - jq(0.0)).abs() <= 1e-9 * t);
    }
    // Ordering of what each returns.
    assert!(aggrevate.iterates[aggrevate.best].cost + 5.0 < dagger.iterates[n - 1].cost);
    assert!(aggrevate.iterates[aggrevate.best].cost <= dagger.iterates[dagger.best].cost);
    assert!(aggrevate.mixture_cost < dagger.mixture_cost);
    assert_theorem_4_1_chain(f, &dagger);
    assert!(
        dagger.iterates[n - 1].cost <= (t - 1.0) * t * p,
        "DAgger's bound 19 holds"
    );
    // AggreVaTe's identity and bound.
    let (q, v) = expert_q(&f.mdp, horizon, &f.expert);
    for k in 0..horizon {
        for s in 0..3 {
            let m = q[k][2 * s].min(q[k][2 * s + 1]);
            assert_eq!(v[k][s], m, "V^E = min_a Q^E (the expert is optimal)");
        }
    }
    let j_star = 0.0;
    assert!(aggrevate.expert_cost.abs() <= 1e-12);
    let lhs = aggrevate.mixture_cost - j_star;
    let rhs = t * (aggrevate.epsilon_regret + aggrevate.class_gap);
    assert!((lhs - rhs).abs() <= 1e-9 * t, "identity {lhs} vs {rhs}");
    assert!((aggrevate.class_gap - aggrevate.epsilon_class).abs() <= 1e-12);
    assert!(
        (aggrevate.bound - aggrevate.mixture_cost).abs() <= 1e-9 * t,
        "attained"
    );
    assert_eq!(aggrevate.mixing_term, 0.0);
    // The converged policy alone: J(q = 0) = T·ε_class of its own roll-in, which never crashes:
    // E_{t,s}[Q^E_t(s, π) − min_a Q^E_t(s, a)] = (1 − p)c_A.
    let single = Aggrevate::default()
        .with_max_iterations(1)
        .run(
            &pb,
            &expert(f),
            &mut DataAggregation::default().with_initial(
                ObservationPolicy::deterministic(pb.observations(), &[1, 0]).unwrap(),
            ),
        )
        .unwrap();
    assert!((single.epsilon_class - (1.0 - p) * c_a).abs() <= 1e-12);
    assert!((single.iterates[0].cost - t * single.epsilon_class).abs() <= 1e-9 * t);
    assert!(single.epsilon_regret.abs() <= 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Lemma 4.1 and docs/theory.md §1.9 on random models
// ---------------------------------------------------------------------------------------------

/// docs/theory.md §2.5 Lemma 4.1 (D refinement), `proofs/dagger.md`: for the per-step mixture
/// π = βπ* + (1−β)π̂, the step-t distributions satisfy ‖d^t_π − d^t_π̂‖₁ ≤ 2(1 − (1−β)^{t−1})
/// (they agree on the event "the expert never acted before t"), hence the step-averaged
/// ‖d_π − d_π̂‖₁ ≤ 2(1 − (1−β)^{T−1}) ≤ 2 min(1, Tβ). Random Garnet(n, 3, 3) models (n ∈ {4, 9}),
/// random stochastic π̂, random deterministic experts, β ∈ {0, 0.01, 0.1, 0.5, 1}, T ∈ {1, 5, 20};
/// distributions by the test's forward recursion; tolerance 1e-12. Tightness: on the two-state
/// "leave" model (the expert's action 1 moves to an absorbing state the learner never reaches)
/// the per-step bound is attained exactly.
#[test]
fn lemma_4_1_distribution_shift_bound() {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    for seed in 0..6u64 {
        for n in [4usize, 9] {
            for horizon in [1usize, 5, 20] {
                let mdp = garnet_problem(n, 3, horizon, seed * 7 + n as u64);
                let learner = random_stochastic(&mdp, &mut rng);
                let ex: Vec<u32> = (0..n).map(|_| rng.random_range(0..3u32)).collect();
                for beta in [0.0, 0.01, 0.1, 0.5, 1.0] {
                    let own = forward(&mdp, horizon, &|_, s, a| learner.prob(&mdp, s, a));
                    let mix = forward(&mdp, horizon, &|_, s, a| {
                        beta * f64::from(ex[s] as usize == a)
                            + (1.0 - beta) * learner.prob(&mdp, s, a)
                    });
                    for k in 0..horizon {
                        let l1: f64 = (0..n).map(|s| (own[k][s] - mix[k][s]).abs()).sum();
                        assert!(l1 <= 2.0 * (1.0 - (1.0 - beta).powi(k as i32)) + 1e-12);
                    }
                    // ‖d_π − d_π̂‖₁ of the step-averaged distributions.
                    let avg_l1: f64 = (0..n)
                        .map(|s| {
                            let diff: f64 = (0..horizon).map(|k| own[k][s] - mix[k][s]).sum();
                            diff.abs() / horizon as f64
                        })
                        .sum();
                    let refined = 2.0 * (1.0 - (1.0 - beta).powi(horizon as i32 - 1));
                    assert!(avg_l1 <= refined + 1e-12, "{avg_l1} > {refined}");
                    assert!(refined <= 2.0 * (horizon as f64 * beta).min(1.0) + 1e-12);
                }
            }
        }
    }
    // Tight: states {0, 1}; the learner takes action 0 (stay at 0), the expert action 1 (→ 1,
    // absorbing). ‖d^t_π − d^t_π̂‖₁ = 2·Pr(the expert acted before t) = 2(1 − (1−β)^{t−1}).
    let mdp = Mdp::builder(2, 2)
        .transitions_rows(vec![
            vec![(0, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
            vec![(1, 1.0)],
        ])
        .rewards(apprentice::mdp::Rewards::PerRow(vec![0.0; 4]))
        .discount(1.0)
        .horizon(Some(10))
        .initial(vec![1.0, 0.0])
        .build()
        .unwrap();
    let beta = 0.1;
    let own = forward(&mdp, 10, &|_, _, a| f64::from(a == 0));
    let mix = forward(&mdp, 10, &|_, s, a| {
        let e = f64::from(a == if s == 0 { 1 } else { 0 });
        beta * e + (1.0 - beta) * f64::from(a == 0)
    });
    for k in 0..10 {
        let l1: f64 = (0..2).map(|s| (own[k][s] - mix[k][s]).abs()).sum();
        assert!((l1 - 2.0 * (1.0 - (1.0 - beta).powi(k as i32))).abs() <= 1e-12);
    }
}

/// docs/theory.md §1.9 (finite horizon, cost form), `proofs/performance_difference.md`, as used by every
/// §2 bound: J(π) − J(E) = Σ_t E_{s∼d^t_π} E_{a∼π_t}[A^E_t(s,a)], exactly. Random Garnet models with
/// costs U(0,1), T ∈ {1, 4, 15}, random non-stationary stochastic π and a random deterministic
/// expert; the left side from the library's exact evaluation ([`ImitationProblem::cost`]), the
/// right side from the library's `ExpertValues` (Q^E, V^E) and `distributions` (d^t_π), and both
/// sides recomputed with the test's independent recursions. Tolerance 1e-10·max(1, T) (docs/theory.md §1.9).
#[test]
fn performance_difference_lemma_cost_form_on_random_models() {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    for seed in 0..8u64 {
        for horizon in [1usize, 4, 15] {
            let mdp = garnet_problem(6, 3, horizon, 100 + seed);
            let pb = ImitationProblem::new(&mdp, None).unwrap();
            let ex: Vec<u32> = (0..6).map(|_| rng.random_range(0..3u32)).collect();
            let table = ExpertTable::new(&pb, &DeterministicExpert(ex.clone())).unwrap();
            let values = table.values(&pb).unwrap();
            let pi = NonStationaryPolicy {
                steps: (0..horizon)
                    .map(|_| random_stochastic(&mdp, &mut rng))
                    .collect(),
            };
            let d = pb.distributions(&pi).unwrap();
            let mut rhs = 0.0;
            for k in 0..horizon {
                for s in 0..6 {
                    for a in 0..3 {
                        rhs += d.states[k][s]
                            * pi.steps[k].prob(&mdp, s, a)
                            * values.advantage(&mdp, k, s, a);
                    }
                }
            }
            let lhs = pb.cost(&pi).unwrap() - values.cost;
            let tol = 1e-10 * (horizon as f64).max(1.0);
            assert!((lhs - rhs).abs() <= tol, "{lhs} vs {rhs}");
            // Independent recomputation of both sides.
            let j_pi = cost_of(&mdp, horizon, &|k, s, a| pi.steps[k].prob(&mdp, s, a));
            let (q, v) = expert_q(&mdp, horizon, &ex);
            let dd = forward(&mdp, horizon, &|k, s, a| pi.steps[k].prob(&mdp, s, a));
            let mut rhs2 = 0.0;
            for k in 0..horizon {
                for s in 0..6 {
                    for a in 0..3 {
                        rhs2 += dd[k][s]
                            * pi.steps[k].prob(&mdp, s, a)
                            * (q[k][mdp.row(s, a)] - v[k][s]);
                    }
                }
            }
            let j_e: f64 = v[0].iter().zip(mdp.initial()).map(|(a, b)| a * b).sum();
            assert!((j_pi - j_e - rhs2).abs() <= tol);
            assert!((j_pi - pb.cost(&pi).unwrap()).abs() <= tol && (rhs - rhs2).abs() <= tol);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sampled variants and settings
// ---------------------------------------------------------------------------------------------

/// docs/theory.md §2.5 Theorem 4.2 (finite samples), `proofs/dagger.md`, and the sampled AggreVaTe loss.
/// Round 1 of sampled DAgger on IL4 and IL5 (β₁ = 1: expert roll-in, π̂_1 uniform in both the exact
/// and the sampled run) gives a loss ĉ₁(o,a) that is a mean of m i.i.d. per-trajectory terms in
/// [0, 1] with mean c₁(o,a) (exact run): Hoeffding gives |ĉ₁ − c₁| ≤ sqrt(ln(2/δ)/(2m)) with
/// probability ≥ 1 − δ; δ = 1e-9 per entry (the seed is fixed, so this is a deterministic check
/// with a margin of about 6 standard deviations). Sampled AggreVaTe (all actions rolled out) has
/// per-episode terms in [0, T·K·…] — each entry c(o,a) is a mean of m terms in [0, T] — so the
/// same bound scaled by T applies. Theorem 4.2 for the whole sampled DAgger run:
/// (1/N) Σ own_i ≤ ε̂_N + γ̂_N + mixing + sqrt(2 ln(1/δ)/(mN)) with δ = 1e-6.
#[test]
fn sampled_losses_concentrate_on_the_exact_ones() {
    let m = 4000;
    let delta: f64 = 1e-9;
    let hoeffding = ((2.0 / delta).ln() / (2.0 * m as f64)).sqrt();
    for f in [
        oscillator(20).unwrap().family,
        aliased_cliff_edge(20, 0.05, 0.1).unwrap().family,
    ] {
        let pb = problem(&f);
        let exact = Dagger::default()
            .with_max_iterations(1)
            .run(&pb, &expert(&f), &mut DataAggregation::default())
            .unwrap();
        let sampled = Dagger::default()
            .with_max_iterations(6)
            .with_data(Data::Sampled {
                episodes: m,
                seed: 3,
            })
            .run(&pb, &expert(&f), &mut DataAggregation::default())
            .unwrap();
        for (a, b) in exact.iterates[0]
            .loss
            .costs
            .iter()
            .zip(&sampled.iterates[0].loss.costs)
        {
            assert!((a - b).abs() <= hoeffding, "{a} vs {b}");
        }
        assert_eq!(sampled.labels, 6 * m * 20);
        let slack = (2.0 * (1.0 / 1e-6f64).ln() / (m as f64 * 6.0)).sqrt();
        assert!(
            sampled.mean_own_loss
                <= sampled.epsilon_n + sampled.regret + sampled.mixing_term + slack,
            "Theorem 4.2"
        );
        let ag_exact = Aggrevate::default()
            .with_max_iterations(1)
            .run(&pb, &expert(&f), &mut DataAggregation::default())
            .unwrap();
        let ag = Aggrevate::default()
            .with_max_iterations(1)
            .with_data(Data::Sampled {
                episodes: m,
                seed: 5,
            })
            .run(&pb, &expert(&f), &mut DataAggregation::default())
            .unwrap();
        let scale = f.horizon() as f64;
        for (a, b) in ag_exact.iterates[0]
            .loss
            .costs
            .iter()
            .zip(&ag.iterates[0].loss.costs)
        {
            assert!((a - b).abs() <= scale * hoeffding, "{a} vs {b}");
        }
    }
    // Sampled BC, forward training, SMILe and SEARN on IL5 find the exact runs' policies.
    let f = aliased_cliff_edge(20, 0.05, 0.1).unwrap().family;
    let pb = problem(&f);
    let data = Data::Sampled {
        episodes: 500,
        seed: 9,
    };
    let bc_e = BehaviourCloning::default().fit(&pb, &expert(&f)).unwrap();
    let bc_s = BehaviourCloning::default()
        .with_data(data)
        .fit(&pb, &expert(&f))
        .unwrap();
    assert_eq!(bc_e.policy.action_probs(0), bc_s.policy.action_probs(0));
    let fw_s = ForwardTraining::default()
        .with_data(data)
        .run(&pb, &expert(&f))
        .unwrap();
    let fw_e = ForwardTraining::default().run(&pb, &expert(&f)).unwrap();
    assert!((fw_s.steps[0].prob(0, 0) - fw_e.steps[0].prob(0, 0)).abs() <= 1e-15);
    let sm = Smile::default()
        .with_data(data)
        .with_max_iterations(3)
        .run(&pb, &expert(&f))
        .unwrap();
    assert_eq!(sm.learners[0].action_probs(0), bc_e.policy.action_probs(0));
    let se = Searn::default()
        .with_data(data)
        .with_max_iterations(2)
        .run(&pb, &expert(&f))
        .unwrap();
    assert!(se.rollouts > 0);
}

/// Settings are checked before work starts (docs/design.md "Algorithm shape"; issue 4 "Done when"):
/// horizon 0, β outside [0, 1], policies for the wrong number of states, malformed experts,
/// discount ≠ 1, costs outside [0, 1], zero iterations or episodes, α or smoothing out of range —
/// each a typed error naming the setting.
#[test]
fn settings_are_validated_with_typed_errors() {
    let f = oscillator(5).unwrap().family;
    let pb = problem(&f);
    let ex = expert(&f);
    let name = |r: Result<(), Error>| match r {
        Err(Error::Setting { name, .. }) => name,
        Err(Error::Policy(_)) => "policy",
        other => panic!("expected a typed error, got {other:?}"),
    };
    assert_eq!(
        name(ImitationProblem::new(&f.mdp, Some(0)).map(|_| ())),
        "horizon"
    );
    assert_eq!(
        name(ImitationProblem::new(&f.mdp.with_discount(0.9).unwrap(), None).map(|_| ())),
        "discount"
    );
    let bad_costs = f.mdp.with_rewards(vec![-2.0, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!(
        name(ImitationProblem::new(&bad_costs, None).map(|_| ())),
        "costs"
    );
    for beta in [
        BetaSchedule::Constant { beta: 1.5 },
        BetaSchedule::Exponential { p: -0.1 },
        BetaSchedule::Custom(vec![0.5, f64::NAN, 0.0]),
        BetaSchedule::Custom(vec![0.5]),
        BetaSchedule::Linear { rounds: 0 },
    ] {
        let d = Dagger::default()
            .with_max_iterations(3)
            .with_beta(beta.clone());
        assert_eq!(
            name(d.run(&pb, &ex, &mut DataAggregation::default()).map(|_| ())),
            "beta"
        );
        let a = Aggrevate::default().with_max_iterations(3).with_beta(beta);
        assert_eq!(
            name(a.run(&pb, &ex, &mut DataAggregation::default()).map(|_| ())),
            "beta"
        );
    }
    let d0 = Dagger::default().with_max_iterations(0);
    assert_eq!(
        name(
            d0.run(&pb, &ex, &mut DataAggregation::default())
                .map(|_| ())
        ),
        "iterations"
    );
    let de = Dagger::default().with_data(Data::Sampled {
        episodes: 0,
        seed: 0,
    });
    assert_eq!(
        name(
            de.run(&pb, &ex, &mut DataAggregation::default())
                .map(|_| ())
        ),
        "episodes"
    );
    // Policies for the wrong number of states.
    assert_eq!(
        name(ExpertTable::from_policy(&pb, &Policy::Deterministic(vec![0, 1, 0])).map(|_| ())),
        "policy"
    );
    assert_eq!(
        name(
            pb.stationary_cost(&Policy::Deterministic(vec![0]))
                .map(|_| ())
        ),
        "policy"
    );
    let table = ExpertTable::new(&pb, &ex).unwrap();
    assert_eq!(
        name(
            ControlledError::new(vec![0.1])
                .policy(&pb, &table)
                .map(|_| ())
        ),
        "error"
    );
    assert_eq!(
        name(pb.clone().with_observation_map(vec![0, 0, 0]).map(|_| ())),
        "observations"
    );
    // Malformed experts.
    let half = |_t: usize, _s: usize, out: &mut [f64]| out.fill(0.4);
    assert_eq!(
        name(BehaviourCloning::default().fit(&pb, &half).map(|_| ())),
        "expert"
    );
    let wrong_action = DeterministicExpert(vec![0, 7]);
    assert_eq!(
        name(
            BehaviourCloning::default()
                .fit(&pb, &wrong_action)
                .map(|_| ())
        ),
        "expert"
    );
    // Other settings.
    assert_eq!(
        name(Smile::default().with_alpha(0.0).run(&pb, &ex).map(|_| ())),
        "alpha"
    );
    assert_eq!(
        name(Searn::default().with_beta(2.0).run(&pb, &ex).map(|_| ())),
        "beta"
    );
    assert_eq!(
        name(
            BehaviourCloning::default()
                .with_classifier(TabularClassifier::log_loss(2.0))
                .fit(&pb, &ex)
                .map(|_| ())
        ),
        "smoothing"
    );
}

/// docs/theory.md §2.5 IL4 Oscillator, `proofs/dagger.md`: DAgger with Hedge per observation
/// ([`PerObservation`]) is no-regret where FTL is not ([`ftl_fails_on_oscillator`]: γ_N ≈ 0.47).
/// Losses: with the aliased map |O| = 1 and |A| = 2; round i's loss is
/// `c_i(o, a) = (1/T) Σ_t Σ_{s: o(s)=o} d^t_{π_i}(s)(1 − E_t(a|s)) ∈ [0, weight_i(o)]`, with
/// `Σ_o weight_i(o) = 1`; it is fed unscaled (loss scale B = 1) to a Hedge with the fixed rate
/// `η = √(8|O| ln|A|/N)` of docs/theory.md §2.5, whose losses must lie in [0, 1]. The Hedge learner pays
/// exactly `ℓ_i(π̂_i)` and its comparator is `min_π Σ_i ℓ_i(π)`, so DAgger's γ_N equals the
/// learner's regret / N (asserted to 1e-12), and Hoeffding's lemma gives
/// `γ_N ≤ |O| ln|A|/(ηN) + η/8 = √(|O| ln|A| / (2N))`, asserted with a rounding tolerance of 1e-12.
#[test]
fn hedge_per_observation_is_no_regret_on_oscillator() {
    let il4 = oscillator(20).unwrap();
    let pb = problem(&il4.family);
    let (n_obs, n_actions) = (1.0f64, 2.0f64);
    assert_eq!(pb.observations().n_observations(), 1);
    let mut last = f64::INFINITY;
    for n in [21usize, 41, 81, 161, 321] {
        let nf = n as f64;
        let eta = (8.0 * n_obs * n_actions.ln() / nf).sqrt();
        let mut hedge = PerObservation::new(move |k| {
            Ok(Box::new(apprentice::online::Hedge::with_eta(k, eta)?) as Box<_>)
        });
        let out = Dagger::default()
            .with_max_iterations(n)
            .run(&pb, &expert(&il4.family), &mut hedge)
            .unwrap();
        let bound = (n_obs * n_actions.ln() / (2.0 * nf)).sqrt();
        assert!(
            (out.regret - hedge.regret() / nf).abs() <= 1e-12,
            "γ_N {} against the learner's {}",
            out.regret,
            hedge.regret() / nf
        );
        assert!(hedge.regret() <= hedge.regret_bound() + 1e-12);
        assert!(
            out.regret <= bound + 1e-12,
            "γ_N = {} > {bound} at N = {n}",
            out.regret
        );
        assert!(out.regret < last, "γ_N decreases with N");
        last = out.regret;
        assert_theorem_4_1_chain(&il4.family, &out);
    }
}

// ---------------------------------------------------------------------------------------------
// Stationary fast path of the interactive rounds (src/imitate/interactive.rs)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// The stationary fast path of DAgger and AggreVaTe (one policy table for all T steps,
    /// streamed forward passes, J accumulated on the own pass) against the general paths, on
    /// random Garnet(n, 3, 3) models with costs U(0,1), a random deterministic expert, a random
    /// stochastic initial policy (FTL's policy where it has no data) and a random β schedule.
    /// (a) The same expert given as a non-stationary expert (T equal steps: the general
    /// per-step code for every mixture) gives the same outcome to the bit, exact and sampled
    /// (the same random numbers are drawn on both paths). (b) Every iterate's
    /// loss c_i, own-distribution loss and shift equal, to the bit, the same quantities formed
    /// from the library's general evaluators on T explicit copies of the policies
    /// (`ImitationProblem::distributions`, `ExpertTable::errors_on`), summed in the documented
    /// order; (c) J(π̂_i) agrees with the backward DP `ImitationProblem::cost` and with the
    /// test's own forward recursion within 1e-12·max(1, T)·T (two summation orders of at most
    /// T·S·A products of numbers in [0, 1]: error ≤ 2·T·S·A·2⁻⁵²·T ≪ 1e-12·T² here). (d) The
    /// extra candidate π̂_{N+1} is Follow-the-Leader's argmin of the summed round losses and the
    /// returned policy is the best on validation.
    #[test]
    fn stationary_fast_path_matches_the_general_path(
        seed in 0u64..1_000,
        n in 3usize..8,
        horizon in 1usize..9,
        iterations in 1usize..5,
        schedule in 0usize..4,
    ) {
        let mdp = garnet_problem(n, 3, horizon, seed);
        let problem = ImitationProblem::new(&mdp, None).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
        let ex: Vec<u32> = (0..n).map(|_| rng.random_range(0..3u32)).collect();
        let initial = match random_stochastic(&mdp, &mut rng) {
            Policy::Stochastic(p) => ObservationPolicy::new(problem.observations(), p).unwrap(),
            Policy::Deterministic(_) => unreachable!(),
        };
        let beta = match schedule {
            0 => BetaSchedule::FirstOnly,
            1 => BetaSchedule::Exponential { p: 0.5 },
            2 => BetaSchedule::Constant { beta: 0.3 },
            _ => BetaSchedule::Constant { beta: 0.0 },
        };
        let stationary = DeterministicExpert(ex.clone());
        let steps = NonStationaryPolicy::repeat(Policy::Deterministic(ex.clone()), horizon);
        let general = non_stationary_expert(&mdp, &steps).unwrap();
        // Each run once with either expert (the learner restarts from the same initial policy).
        let ftl = || DataAggregation::default().with_initial(initial.clone());
        let sampled = Data::Sampled { episodes: 3, seed };
        let mut fast = None;
        for data in [Data::Exact, sampled] {
            let dagger = Dagger::default().with_max_iterations(iterations).with_beta(beta.clone()).with_data(data).with_validation_episodes(5);
            let on = |e: &dyn Expert| dagger.run(&problem, e, &mut ftl()).unwrap();
            let out = on(&stationary);
            prop_assert_eq!(&out, &on(&general));
            fast.get_or_insert(out);
            let aggrevate = Aggrevate::default().with_max_iterations(iterations).with_beta(beta.clone()).with_data(data).with_validation_episodes(5);
            let on = |e: &dyn Expert| aggrevate.run(&problem, e, &mut ftl()).unwrap();
            prop_assert_eq!(on(&stationary), on(&general));
        }
        let fast = fast.unwrap();
        // (b), (c) against the general evaluators on explicit copies.
        let table = ExpertTable::new(&problem, &stationary).unwrap();
        let map = problem.observations();
        let scale = 1.0 / horizon as f64;
        for it in &fast.iterates {
            let lifted = it.policy.lift();
            let own = problem.repeat(&lifted).unwrap();
            let mixed = if it.beta == 0.0 {
                own.clone()
            } else if it.beta == 1.0 {
                table.policy()
            } else {
                let lp = lifted.row_probs(&mdp);
                let ep = Policy::Deterministic(ex.clone()).row_probs(&mdp);
                let rows = ep.iter().zip(&lp).map(|(e, l)| it.beta * e + (1.0 - it.beta) * l);
                NonStationaryPolicy::repeat(Policy::Stochastic(rows.collect()), horizon)
            };
            let d_mix = problem.distributions(&mixed).unwrap();
            let d_own = problem.distributions(&own).unwrap();
            let (mut costs, mut weights) = (vec![0.0; map.n_rows()], vec![0.0; map.n_observations()]);
            for t in 0..horizon {
                for (s, &ds) in d_mix.states[t].iter().enumerate() {
                    if ds == 0.0 {
                        continue;
                    }
                    let w = scale * ds;
                    weights[map.observation(s)] += w;
                    for a in 0..3 {
                        costs[map.row(s, a)] += w * (1.0 - f64::from(ex[s] as usize == a));
                    }
                }
            }
            prop_assert_eq!(&it.loss.costs, &costs);
            prop_assert_eq!(&it.loss.weights, &weights);
            let errors = table.errors_on(&problem, &own, &d_own).unwrap();
            prop_assert_eq!(it.own_loss, errors.iter().sum::<f64>() / horizon as f64);
            prop_assert_eq!(it.shift, apprentice::imitate::average_l1_distance(&d_mix, &d_own));
            let tol = 1e-12 * horizon as f64 * horizon.max(1) as f64;
            let backward = problem.cost(&own).unwrap();
            let independent = cost_of(&mdp, horizon, &|_, s, a| lifted.prob(&mdp, s, a));
            prop_assert!((it.cost - backward).abs() <= tol, "{} vs {}", it.cost, backward);
            prop_assert!((it.cost - independent).abs() <= tol);
        }
        // (d) π̂_{N+1} is FTL's decision on all N rounds: per observation with data, the argmin
        // (lowest action on ties) of Σ_i c_i(o, ·); the initial policy elsewhere. Its J agrees
        // with the test's recursion (tolerance as in (c)); the output is the least validation
        // cost among π̂_1..π̂_{N+1}, preferring an iterate on ties.
        let mut sum = vec![0.0; map.n_rows()];
        let mut mass = vec![0.0; map.n_observations()];
        for it in &fast.iterates {
            for (x, c) in sum.iter_mut().zip(&it.loss.costs) {
                *x += c;
            }
            for (x, w) in mass.iter_mut().zip(&it.loss.weights) {
                *x += w;
            }
        }
        for o in 0..map.n_observations() {
            let rows = map.rows_of(o);
            let got = fast.last.policy.action_probs(o);
            if mass[o] > 0.0 {
                let c = &sum[rows];
                let best = (0..c.len()).fold(0, |b, a| if c[a] < c[b] { a } else { b });
                for a in 0..c.len() {
                    prop_assert_eq!(got[a], f64::from(a == best));
                }
            } else {
                prop_assert_eq!(got, initial.action_probs(o));
            }
        }
        let last = fast.last.policy.lift();
        let independent = cost_of(&mdp, horizon, &|_, s, a| last.prob(&mdp, s, a));
        let tol = 1e-12 * horizon as f64 * horizon.max(1) as f64;
        prop_assert!((fast.last.cost - independent).abs() <= tol);
        let least = fast.iterates.iter().map(|it| it.validation_cost).fold(f64::INFINITY, f64::min);
        let (_, out_cost) = fast.output();
        if fast.last.validation_cost < least {
            prop_assert_eq!(out_cost, fast.last.cost);
        } else {
            prop_assert_eq!(out_cost, fast.iterates[fast.best].cost);
            prop_assert_eq!(fast.iterates[fast.best].validation_cost, least);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Label-budget accounting (docs/navigation.md): one expert query per visited state; episodes
// end at a terminal state, a provable cycle or T; the last episode truncated to the budget.
// ---------------------------------------------------------------------------------------------

/// DAgger's cycle stop, on the 4 × 4 navigation maze with a deterministic learner that always
/// turns left and one round with β = 0: from any non-goal start `(c, h)` it visits the four
/// headings of `c` and returns to `(c, h)` by deterministic steps, so each episode makes exactly
/// 4 queries (derived from the dynamics: turning never moves). A budget of 10 is then spent as
/// 4 + 4 + 2: `m = 3` episodes, each label weighted `1/(mT)`, total weight `10/(3T)`; the
/// labelled states are the start cells' headings, at most 10, never a goal state (the goal is
/// not a start). With the cycle stop missing, one episode would take all 10 queries (T = 50)
/// and the total weight would be `10/T`.
#[test]
fn label_budget_stops_dagger_episodes_at_provable_cycles() {
    use apprentice::envs::navigation::{Navigation, TURN_LEFT};
    let task = Navigation::new()
        .size(4)
        .seed(1)
        .horizon(50)
        .build()
        .unwrap();
    let problem = ImitationProblem::new(&task.mdp, None).unwrap();
    let map = problem.observations();
    let n = task.mdp.n_states();
    let mut probs = vec![0.0; n * 4];
    for s in 0..n {
        probs[4 * s + TURN_LEFT] = 1.0;
    }
    let initial = ObservationPolicy::new(map, probs).unwrap();
    let out = Dagger::default()
        .with_max_iterations(1)
        .with_beta(BetaSchedule::Constant { beta: 0.0 })
        .with_data(Data::Sampled {
            episodes: 1,
            seed: 5,
        })
        .with_label_budget(10)
        .run(
            &problem,
            &DeterministicExpert(task.expert.clone()),
            &mut DataAggregation::default().with_initial(initial),
        )
        .unwrap();
    assert_eq!(out.labels, 10);
    let w = &out.iterates[0].loss.weights;
    let total: f64 = w.iter().sum();
    assert!((total - 10.0 / (3.0 * 50.0)).abs() < 1e-12, "{total}");
    let labelled: Vec<usize> = (0..n).filter(|&s| w[s] > 0.0).collect();
    assert!(labelled.len() <= 10);
    assert!(labelled.iter().all(|&s| task.cell_of(s) != task.goal));
}

/// BC's accounting on the 6 × 6 maze: an expert episode from `s` makes exactly `distance[s]`
/// queries (it ends at the goal, which is terminal: every action costs 0 and stays), so with a
/// budget of 1 the only label is at the start state (one one-hot state, the rest uniform), and
/// with any budget BC reports exactly the budget and never labels a goal state. The settings
/// errors name `label_budget` (exact data; DAgger with fewer labels than rounds).
#[test]
fn label_budget_charges_expert_queries() {
    use apprentice::envs::navigation::Navigation;
    let task = Navigation::new()
        .size(6)
        .seed(2)
        .horizon(200)
        .build()
        .unwrap();
    let problem = ImitationProblem::new(&task.mdp, None).unwrap();
    let expert = DeterministicExpert(task.expert.clone());
    let one_hot = |p: &ObservationPolicy| -> Vec<usize> {
        (0..task.mdp.n_states())
            .filter(|&s| p.action_probs(s).contains(&1.0))
            .collect()
    };
    for budget in [1usize, 7, 150] {
        let bc = BehaviourCloning::default()
            .with_classifier(TabularClassifier::majority())
            .with_data(Data::Sampled {
                episodes: 1,
                seed: 3,
            })
            .with_label_budget(budget)
            .fit(&problem, &expert)
            .unwrap();
        assert_eq!(bc.labels, budget);
        let labelled = one_hot(&bc.policy);
        assert!(!labelled.is_empty() && labelled.len() <= budget);
        assert!(labelled.iter().all(|&s| task.cell_of(s) != task.goal));
        if budget == 1 {
            assert_eq!(labelled.len(), 1);
        }
    }
    let exact = BehaviourCloning::default()
        .with_classifier(TabularClassifier::majority())
        .with_label_budget(10)
        .fit(&problem, &expert);
    assert!(matches!(exact, Err(Error::Setting { name, .. }) if name == "label_budget"));
    let few = Dagger::default()
        .with_max_iterations(4)
        .with_data(Data::Sampled {
            episodes: 1,
            seed: 0,
        })
        .with_label_budget(3)
        .run(&problem, &expert, &mut DataAggregation::default());
    assert!(matches!(few, Err(Error::Setting { name, .. }) if name == "label_budget"));
}

/// Memoised queries (`LabelCost::PerDistinctState`) on the 6 × 6 maze (deterministic BFS
/// expert, majority vote / Follow-the-Leader), each expectation derived without the sampler:
///
/// (a) the charged queries equal the distinct labelled states: with a deterministic expert a
///     state's majority vote is one-hot on the expert's action exactly where it has data and
///     uniform elsewhere, so the one-hot states (each on the expert's action) number
///     `bc.labels`; for DAgger the states with positive loss weight in some round number
///     `dg.labels`, and `π̂_{N+1}` (FTL on the aggregated 0-1 losses, whose argmin at a
///     labelled state is the expert's action, cost 0 against > 0) is one-hot on the expert
///     there. A budget above the maze's size is capped at the non-goal states (every one is a
///     start state, hence reachable; the goal is terminal, never queried): 36·4 − 4 = 140.
/// (b) the policy is that of the per-visit accounting on the same episodes: both accountings
///     draw the same random numbers per step and differ only in when they stop, and the
///     memoised run stops after exactly `bc.visits` answered queries (at the end of an episode
///     or when the charged budget is spent), so per-visit BC with budget `bc.visits` and the
///     same seed draws the same episodes and data: the same policy and the same `J`, exactly.
/// (c) a stochastic expert with memoisation is an `Error::Setting` naming `label_cost` (a
///     cached answer need not be what a new query would return).
#[test]
fn memoised_queries_charge_distinct_states() {
    use apprentice::envs::navigation::Navigation;
    use apprentice::imitate::common::LabelCost;
    let task = Navigation::new()
        .size(6)
        .seed(2)
        .horizon(200)
        .build()
        .unwrap();
    let problem = ImitationProblem::new(&task.mdp, None).unwrap();
    let expert = DeterministicExpert(task.expert.clone());
    let n = task.mdp.n_states();
    let non_goal = (0..n).filter(|&s| task.cell_of(s) != task.goal).count();
    assert_eq!(non_goal, 140);
    let one_hot_on_expert = |p: &ObservationPolicy| -> Vec<usize> {
        (0..n)
            .filter(|&s| p.action_probs(s).contains(&1.0))
            .inspect(|&s| assert_eq!(p.action_probs(s)[task.expert[s] as usize], 1.0))
            .collect()
    };
    for (budget, seed) in [(1usize, 0u64), (7, 1), (40, 2), (100, 3), (1000, 4)] {
        let data = Data::Sampled { episodes: 1, seed };
        let bc = BehaviourCloning::default()
            .with_classifier(TabularClassifier::majority())
            .with_data(data)
            .with_label_budget(budget)
            .with_label_cost(LabelCost::PerDistinctState)
            .fit(&problem, &expert)
            .unwrap();
        // (a)
        let labelled = one_hot_on_expert(&bc.policy);
        assert_eq!(labelled.len(), bc.labels, "budget {budget}");
        assert_eq!(bc.labels, budget.min(non_goal), "budget {budget}");
        assert!(bc.visits >= bc.labels);
        assert!(labelled.iter().all(|&s| task.cell_of(s) != task.goal));
        // (b)
        let replay = BehaviourCloning::default()
            .with_classifier(TabularClassifier::majority())
            .with_data(data)
            .with_label_budget(bc.visits)
            .fit(&problem, &expert)
            .unwrap();
        assert_eq!(replay.labels, bc.visits);
        assert_eq!(replay.policy, bc.policy, "budget {budget}");
        assert_eq!(replay.cost, bc.cost);
        // (a) for DAgger, N = 4 rounds.
        if budget >= 4 {
            let dg = Dagger::default()
                .with_max_iterations(4)
                .with_data(data)
                .with_label_budget(budget)
                .with_label_cost(LabelCost::PerDistinctState)
                .run(&problem, &expert, &mut DataAggregation::default())
                .unwrap();
            let weighted: Vec<usize> = (0..n)
                .filter(|&s| dg.iterates.iter().any(|it| it.loss.weights[s] > 0.0))
                .collect();
            assert_eq!(weighted.len(), dg.labels, "budget {budget}");
            assert!(dg.labels <= budget && dg.visits >= dg.labels);
            assert_eq!(one_hot_on_expert(&dg.last.policy), weighted);
        }
    }
    // (c)
    let uniform = Policy::Stochastic(vec![0.25; n * 4]);
    let noisy = apprentice::imitate::policy_expert(&task.mdp, &uniform).unwrap();
    let data = Data::Sampled {
        episodes: 1,
        seed: 0,
    };
    let bc = BehaviourCloning::default()
        .with_classifier(TabularClassifier::majority())
        .with_data(data)
        .with_label_budget(10)
        .with_label_cost(LabelCost::PerDistinctState)
        .fit(&problem, &noisy);
    assert!(matches!(bc, Err(Error::Setting { name, .. }) if name == "label_cost"));
    let dg = Dagger::default()
        .with_max_iterations(2)
        .with_data(data)
        .with_label_budget(10)
        .with_label_cost(LabelCost::PerDistinctState)
        .run(&problem, &noisy, &mut DataAggregation::default());
    assert!(matches!(dg, Err(Error::Setting { name, .. }) if name == "label_cost"));
    // The per-visit default accepts the stochastic expert.
    assert!(BehaviourCloning::default()
        .with_classifier(TabularClassifier::majority())
        .with_data(data)
        .with_label_budget(10)
        .fit(&problem, &noisy)
        .is_ok());
}

// ---------------------------------------------------------------------------------------------
// The nearest-labelled-observation fallback (`imitate::nearest`, docs/navigation.md): a learner
// that generalises, for BC (TabularClassifier::with_nearest) and DAgger
// (DataAggregation::with_nearest) alike.
// ---------------------------------------------------------------------------------------------

/// A hand-built Euclidean example on the 16 observations (4 actions each) of the 2 × 2 maze:
/// observation `o` sits at `x = o` on a line, observation 15 alone in group 1. Data: `o = 0`
/// action 1; `o = 5` action 2 (weight 0.7) and action 3 (0.3); `o = 9` action 3. Nearest
/// labelled, by hand: 1, 2 → 0 (distances 1, 2 against ≥ 3); 3, 4, 6 → 5; 7 is at distance 2
/// from both 5 and 9, a tie broken to the lowest index, 5; 8, 10..14 → 9; 15 has no labelled
/// observation in its group → the `unvisited` rule (uniform, or action 0 with
/// `Unlabelled::Action(0)`). So the majority policy is action 1 on {0, 1, 2}, 2 on {3..7}, 3 on
/// {8..14}. Labelled observations keep the plain classifier's rows (majority and log loss), and
/// an unlabelled one gets its nearest's row exactly (log loss: `(1 − ε)·labels/weight + ε/K`
/// at observation 5, i.e. (0.05, 0.05, 0.575, 0.325) with ε = 0.2).
#[test]
fn nearest_labelled_fallback_copies_the_nearest_labelled_observation() {
    use apprentice::envs::navigation::Navigation;
    use apprentice::imitate::{LabelledData, NearestLabelled};
    let task = Navigation::new().size(2).seed(0).build().unwrap();
    let problem = ImitationProblem::new(&task.mdp, None).unwrap();
    let map = problem.observations();
    assert_eq!(map.n_observations(), 16);
    let features: Vec<Vec<f64>> = (0..16).map(|o| vec![o as f64, 0.0]).collect();
    let mut groups = vec![0u32; 16];
    groups[15] = 1;
    let nn = NearestLabelled::euclidean(&features, Some(groups)).unwrap();
    let mut data = LabelledData::empty(map);
    data.add_example(map, 0, 1, 1.0);
    data.add_example(map, 5, 2, 0.7);
    data.add_example(map, 5, 3, 0.3);
    data.add_example(map, 9, 3, 1.0);
    let majority = TabularClassifier::majority();
    let plain = majority.fit(map, &data).unwrap();
    let fit = majority
        .clone()
        .with_nearest(nn.clone())
        .fit(map, &data)
        .unwrap();
    let expected = |o: usize| match o {
        0..=2 => Some(1usize),
        3..=7 => Some(2),
        8..=14 => Some(3),
        _ => None,
    };
    for o in 0..16 {
        let mut row = [0.0; 4];
        match expected(o) {
            Some(a) => row[a] = 1.0,
            None => row = [0.25; 4],
        }
        assert_eq!(fit.action_probs(o), &row, "observation {o}");
    }
    for o in [0, 5, 9] {
        assert_eq!(fit.action_probs(o), plain.action_probs(o));
    }
    let fixed = majority
        .clone()
        .with_unlabelled(Unlabelled::Action(0))
        .with_nearest(nn.clone())
        .fit(map, &data)
        .unwrap();
    assert_eq!(fixed.action_probs(15), &[1.0, 0.0, 0.0, 0.0]);
    let smooth = TabularClassifier::log_loss(0.2);
    let ll = smooth.clone().with_nearest(nn).fit(map, &data).unwrap();
    let at5 = [0.05, 0.05, 0.8 * 0.7 + 0.05, 0.8 * 0.3 + 0.05];
    for (x, y) in ll.action_probs(5).iter().zip(at5) {
        assert!((x - y).abs() < 1e-15);
    }
    let plain_ll = smooth.fit(map, &data).unwrap();
    for o in [0, 5, 9] {
        assert_eq!(ll.action_probs(o), plain_ll.action_probs(o));
    }
    assert_eq!(ll.action_probs(7), ll.action_probs(5), "the tie goes to 5");
    assert_eq!(ll.action_probs(15), &[0.25; 4]);
}

/// Nearest labelled states under `NavigationTask::corridor_metric` on the 6 × 6 maze, against
/// an independent reference: for an unlabelled state `(c, h)`, the labelled states of heading
/// `h` at the least cell distance `Maze::cell_distances(c)` (a separate BFS over the walls),
/// the lowest-index one. Checked (a) for random label sets; (b) in BC with the nearest
/// fallback: its policy is, at every state, the expert's action at the reference nearest
/// labelled state (the labelled states are those where plain majority BC on the same seed is
/// one-hot: BC's episodes are the expert's, whatever the learner); (c) in DAgger with
/// `DataAggregation::with_nearest`: `π̂_{N+1}` is the expert's action at the reference nearest
/// of the states with positive loss weight in some round (FTL's argmin of the aggregated 0-1
/// losses is the expert's action where there is data), and every iterate after the first is
/// deterministic (one-hot rows), so the β = 0 rounds execute a deterministic stationary policy.
#[test]
fn corridor_metric_nearest_is_the_maze_cell_distance_within_a_heading() {
    use apprentice::envs::navigation::Navigation;
    let task = Navigation::new()
        .size(6)
        .seed(2)
        .horizon(200)
        .build()
        .unwrap();
    let n = task.mdp.n_states();
    let nn = task.corridor_metric().unwrap();
    let cell_dist: Vec<Vec<Option<usize>>> = (0..task.maze.n_cells())
        .map(|c| task.maze.cell_distances(c))
        .collect();
    let reference = |labelled: &[bool]| -> Vec<Option<usize>> {
        (0..n)
            .map(|s| {
                if labelled[s] {
                    return Some(s);
                }
                let mut best: Option<(usize, usize)> = None;
                for t in (0..n).filter(|&t| labelled[t]) {
                    if task.heading_of(t) != task.heading_of(s) {
                        continue;
                    }
                    let d = cell_dist[task.cell_of(s)][task.cell_of(t)].expect("connected");
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, t));
                    }
                }
                best.map(|(_, t)| t)
            })
            .collect()
    };
    // (a)
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for density in [0.01, 0.05, 0.2, 0.6] {
        let labelled: Vec<bool> = (0..n).map(|_| rng.random::<f64>() < density).collect();
        assert_eq!(nn.nearest(&labelled).unwrap(), reference(&labelled));
    }
    let problem = ImitationProblem::new(&task.mdp, None).unwrap();
    let expert = DeterministicExpert(task.expert.clone());
    let copies_expert = |p: &ObservationPolicy, labelled: &[bool]| {
        for (s, near) in reference(labelled).into_iter().enumerate() {
            let mut row = [0.25; 4];
            if let Some(t) = near {
                row = [0.0; 4];
                row[task.expert[t] as usize] = 1.0;
            }
            assert_eq!(p.action_probs(s), &row, "state {s}");
        }
    };
    for (budget, seed) in [(30usize, 0u64), (120, 1)] {
        let data = Data::Sampled { episodes: 1, seed };
        let bc = |c: TabularClassifier| {
            BehaviourCloning::default()
                .with_classifier(c)
                .with_data(data)
                .with_label_budget(budget)
                .fit(&problem, &expert)
                .unwrap()
        };
        // (b)
        let plain = bc(TabularClassifier::majority());
        let labelled: Vec<bool> = (0..n)
            .map(|s| plain.policy.action_probs(s).contains(&1.0))
            .collect();
        let general = bc(TabularClassifier::majority().with_nearest(nn.clone()));
        assert_eq!(general.labels, budget);
        copies_expert(&general.policy, &labelled);
        // (c)
        let dg = Dagger::default()
            .with_max_iterations(3)
            .with_data(data)
            .with_label_budget(budget)
            .run(
                &problem,
                &expert,
                &mut DataAggregation::default().with_nearest(nn.clone()),
            )
            .unwrap();
        assert_eq!(dg.labels, budget);
        let weighted: Vec<bool> = (0..n)
            .map(|s| dg.iterates.iter().any(|it| it.loss.weights[s] > 0.0))
            .collect();
        copies_expert(&dg.last.policy, &weighted);
        for it in &dg.iterates[1..] {
            assert!((0..n).all(|s| it.policy.action_probs(s).contains(&1.0)));
        }
    }
}

/// Bad input to the fallback is a typed error, never a panic: feature vectors of unequal length
/// or empty (`Setting` naming `features`), a non-finite feature (`NonFinite` naming the
/// observation), `groups` of the wrong length (`Shape`), a graph edge outside the observations
/// (`Setting` naming `edges`; no observation at all, naming `nearest`), a metric for another number of observations (`Shape` naming
/// `nearest`, from BC's fit and from FTL's reset), two observations with different action
/// counts at finite distance (`Setting` naming `nearest`; separated by groups it is accepted).
#[test]
fn nearest_labelled_rejects_bad_input_with_typed_errors() {
    use apprentice::imitate::{NearestLabelled, ObservationMap, PolicyLearner};
    use apprentice::mdp::Rewards;
    let setting = |r: apprentice::Result<NearestLabelled>| match r {
        Err(Error::Setting { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        setting(NearestLabelled::euclidean(
            &[vec![0.0, 1.0], vec![2.0]],
            None
        )),
        "features"
    );
    assert_eq!(setting(NearestLabelled::euclidean(&[], None)), "features");
    assert_eq!(
        setting(NearestLabelled::euclidean(&[vec![]], None)),
        "features"
    );
    for bad in [f64::NAN, f64::INFINITY] {
        match NearestLabelled::euclidean(&[vec![0.0], vec![1.0], vec![bad]], None) {
            Err(Error::NonFinite { context }) => assert!(context.contains("observation 2")),
            other => panic!("{other:?}"),
        }
    }
    assert!(matches!(
        NearestLabelled::euclidean(&[vec![0.0], vec![1.0]], Some(vec![0])),
        Err(Error::Shape {
            what: "groups",
            expected: 2,
            found: 1
        })
    ));
    assert_eq!(
        setting(NearestLabelled::graph(3, &[(0, 1), (1, 3)])),
        "edges"
    );
    assert_eq!(setting(NearestLabelled::graph(0, &[])), "nearest");
    let f = oscillator(3).unwrap().family;
    let problem = ImitationProblem::new(&f.mdp, None).unwrap();
    let three = NearestLabelled::graph(3, &[(0, 1)]).unwrap();
    let bc = BehaviourCloning::default()
        .with_classifier(TabularClassifier::majority().with_nearest(three.clone()))
        .fit(&problem, &DeterministicExpert(f.expert.clone()));
    assert!(
        matches!(
            bc,
            Err(Error::Shape {
                what: "nearest",
                ..
            })
        ),
        "{bc:?}"
    );
    let mut ftl = DataAggregation::default().with_nearest(three.clone());
    assert!(matches!(
        ftl.reset(problem.observations()),
        Err(Error::Shape {
            what: "nearest",
            ..
        })
    ));
    assert!(three.nearest(&[true, false]).is_err());
    let mdp = Mdp::builder_per_state(vec![2, 1])
        .transitions_rows(vec![vec![(0, 1.0)], vec![(1, 1.0)], vec![(1, 1.0)]])
        .rewards(Rewards::PerRow(vec![0.0; 3]))
        .discount(0.9)
        .build()
        .unwrap();
    let map = ObservationMap::identity(&mdp);
    let mismatch = |nn: NearestLabelled| match nn.check(&map.action_counts()) {
        Err(Error::Setting { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        mismatch(NearestLabelled::graph(2, &[(0, 1)]).unwrap()),
        "nearest"
    );
    let line = [vec![0.0], vec![1.0]];
    assert_eq!(
        mismatch(NearestLabelled::euclidean(&line, None).unwrap()),
        "nearest"
    );
    assert!(NearestLabelled::euclidean(&line, Some(vec![0, 1]))
        .unwrap()
        .check(&map.action_counts())
        .is_ok());
}

/// `proofs/aggrevate.md` (sampled data): the bound is computed from the exact losses of the
/// played iterates, so it bounds the mixture's cost `(1/N) Σ_i J(π̂_i)` — recomputed here with
/// the independent forward recursion `cost_of` — for any way the iterates were chosen (here from
/// 2 sampled episodes per round). With an optimal (backward-induction) expert and β ≡ 0 the
/// performance-difference identity makes it an equality (to 1e-9·T); with a random
/// deterministic expert it is an upper bound. (The sampled-loss version of the same formula
/// was negative on the navigation maze.) `online_regret` is the regret on the sampled losses.
#[test]
fn aggrevate_sampled_bound_bounds_the_mixture() {
    use apprentice::plan::finite_horizon::BackwardInduction;
    let horizon = 6;
    for seed in 0..6u64 {
        let mdp = garnet_problem(8, 3, horizon, seed);
        let problem = ImitationProblem::new(&mdp, None).unwrap();
        let settings = Aggrevate::default()
            .with_max_iterations(5)
            .with_data(Data::Sampled { episodes: 2, seed });
        let mixture = |out: &apprentice::imitate::AggrevateOutcome| {
            out.iterates
                .iter()
                .map(|it| {
                    let p = it.policy.lift();
                    cost_of(&mdp, horizon, &|_, s, a| p.action_probs(&mdp, s)[a])
                })
                .sum::<f64>()
                / out.iterates.len() as f64
        };
        let optimal = BackwardInduction::default()
            .with_horizon(horizon)
            .solve(&mdp)
            .unwrap()
            .policy();
        let e = non_stationary_expert(&mdp, &optimal).unwrap();
        let out = settings
            .run(&problem, &e, &mut DataAggregation::default())
            .unwrap();
        let mix = mixture(&out);
        assert!(
            (out.bound - mix).abs() <= 1e-9 * horizon as f64,
            "seed {seed}: bound {} vs mixture {mix}",
            out.bound
        );
        assert!((out.mixture_cost - mix).abs() <= 1e-9 * horizon as f64);
        let mut r = ChaCha8Rng::seed_from_u64(seed + 50);
        let random: Vec<u32> = (0..8).map(|_| r.random_range(0..3)).collect();
        let out = settings
            .run(
                &problem,
                &DeterministicExpert(random),
                &mut DataAggregation::default(),
            )
            .unwrap();
        let mix = mixture(&out);
        assert!(
            out.bound >= mix - 1e-9 * horizon as f64,
            "seed {seed}: bound {} < mixture {mix}",
            out.bound
        );
        assert!(out.epsilon_class >= -1e-12);
    }
}

/// `proofs/dagger.md` (sampled data): ε_N and γ_N come from the exact losses of the played
/// rounds, so Theorem 4.1's chain `(1/N) Σ_i E_{d_{π̂_i}}[e_{π̂_i}] ≤ ε_N + γ_N + mixing` holds
/// (to 1e-12) also when the learner saw 1–3 sampled episodes per round; the mean own loss is
/// recomputed here from the independent forward recursion.
#[test]
fn dagger_sampled_theorem_chain_uses_exact_losses() {
    let horizon = 5;
    for seed in 0..6u64 {
        let mdp = garnet_problem(7, 3, horizon, seed);
        let problem = ImitationProblem::new(&mdp, None).unwrap();
        let mut r = ChaCha8Rng::seed_from_u64(seed + 7);
        let ex: Vec<u32> = (0..7).map(|_| r.random_range(0..3)).collect();
        let out = Dagger::default()
            .with_max_iterations(6)
            .with_data(Data::Sampled {
                episodes: 1 + seed as usize % 3,
                seed,
            })
            .run(
                &problem,
                &DeterministicExpert(ex.clone()),
                &mut DataAggregation::default(),
            )
            .unwrap();
        let own: f64 = out
            .iterates
            .iter()
            .map(|it| {
                let p = it.policy.lift();
                let d = forward(&mdp, horizon, &|_, s, a| p.action_probs(&mdp, s)[a]);
                let mut e = 0.0;
                for t in 0..horizon {
                    for s in 0..7 {
                        e += d[t][s] * (1.0 - p.action_probs(&mdp, s)[ex[s] as usize]);
                    }
                }
                e / horizon as f64
            })
            .sum::<f64>()
            / out.iterates.len() as f64;
        assert!((own - out.mean_own_loss).abs() < 1e-12);
        assert!(
            own <= out.epsilon_n + out.regret + out.mixing_term + 1e-12,
            "seed {seed}: {own} > {} + {} + {}",
            out.epsilon_n,
            out.regret,
            out.mixing_term
        );
        assert!(out.epsilon_n >= 0.0 && out.expert_queries == out.labels);
    }
}

/// Exact data: `expert_queries` counts the (step, state) pairs of positive probability at which
/// the expert's answer was read — for BC on the expert's own distributions, recomputed here by
/// the independent forward recursion; sampled BC counts its labels. A horizon of 10⁹ and 10¹²
/// rounds are refused by the memory budget before anything is allocated.
#[test]
fn exact_expert_queries_and_memory_budget() {
    let horizon = 6;
    let mdp = garnet_problem(9, 2, horizon, 3);
    let problem = ImitationProblem::new(&mdp, None).unwrap();
    let ex: Vec<u32> = (0..9).map(|s| (s % 2) as u32).collect();
    let out = BehaviourCloning::default()
        .with_classifier(TabularClassifier::majority())
        .fit(&problem, &DeterministicExpert(ex.clone()))
        .unwrap();
    let d = forward(&mdp, horizon, &|_, s, a| f64::from(ex[s] as usize == a));
    let support: usize = d
        .iter()
        .map(|dt| dt.iter().filter(|&&x| x > 0.0).count())
        .sum();
    assert_eq!(out.expert_queries, support);
    assert!(support >= horizon);
    let sampled = BehaviourCloning::default()
        .with_classifier(TabularClassifier::majority())
        .with_data(Data::Sampled {
            episodes: 3,
            seed: 1,
        })
        .fit(&problem, &DeterministicExpert(ex.clone()))
        .unwrap();
    assert_eq!(sampled.expert_queries, 3 * horizon);
    let e = ImitationProblem::new(&mdp, Some(1_000_000_000))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("horizon 1000000000") && e.contains("memory budget"),
        "{e}"
    );
    let e = Dagger::default()
        .with_max_iterations(1_000_000_000_000)
        .run(
            &problem,
            &DeterministicExpert(ex),
            &mut DataAggregation::default(),
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("1000000000000") && e.contains("memory budget"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// The reductions over function classes (apprentice::approx; issue 12, item 3).

/// One-hot features of `n` observations as a linear class with `k` outputs.
fn one_hot_linear(n: usize, k: usize) -> std::sync::Arc<dyn apprentice::approx::FunctionClass> {
    use apprentice::approx::{LinearSoftmax, ObservationFeatures};
    std::sync::Arc::new(LinearSoftmax::new(
        std::sync::Arc::new(ObservationFeatures::one_hot(n).unwrap()),
        k,
    ))
}

/// DAgger's Theorem 4.1 chain holds for any sequence of learner policies, so it must hold when
/// the learner is a function class — the linear class over one-hot observations (refitting the
/// aggregate, or projected gradient steps) and a small tanh MLP — on the families of
/// `dagger_theorem_4_1_chain_holds_exactly` (IL2, IL4 and IL5 with their aliased
/// observations); `assert_theorem_4_1_chain` recomputes every term of the chain independently
/// (exact expert Q-values, the iterates' own distributions).
#[test]
fn dagger_over_function_classes_satisfies_theorem_4_1() {
    use apprentice::approx::{Activation, BatchFit, Mlp, ObservationFeatures};
    use apprentice::imitate::{ClassFit, ClassLearner, ClassUpdate};
    let families = [
        uniform_cliff(10, 0.0).unwrap().family,
        oscillator(20).unwrap().family,
        aliased_cliff_edge(20, 0.05, 0.1).unwrap().family,
    ];
    for f in &families {
        let pb = problem(f);
        let k = f.mdp.n_actions(0);
        let n = f.n_observations;
        let fit = BatchFit::default()
            .with_l2(1e-3)
            .with_gradient_tolerance(1e-9);
        let mlp: std::sync::Arc<dyn apprentice::approx::FunctionClass> = std::sync::Arc::new(
            Mlp::new(
                std::sync::Arc::new(ObservationFeatures::one_hot(n).unwrap()),
                &[4],
                k,
                Activation::Tanh,
            )
            .unwrap(),
        );
        let learners = [
            ClassLearner::new(ClassFit::new(one_hot_linear(n, k)).with_fit(fit.clone())),
            ClassLearner::new(ClassFit::new(one_hot_linear(n, k)).with_fit(fit.clone()))
                .with_update(ClassUpdate::GradientStep {
                    radius: 10.0,
                    gradient_bound: 2f64.sqrt(),
                }),
            ClassLearner::new(ClassFit::new(mlp).with_fit(fit.clone().with_seed(3))),
        ];
        for mut learner in learners {
            let out = Dagger::default()
                .with_max_iterations(6)
                .with_beta(BetaSchedule::Exponential { p: 0.5 })
                .run(&pb, &expert(f), &mut learner)
                .unwrap();
            assert_theorem_4_1_chain(f, &out);
        }
    }
}

/// The linear class over one-hot observations fitted by the log-loss without L2 is the tabular
/// log-loss classifier (`proofs/function_classes.md`, part 1): at every labelled observation its
/// policy is the empirical label frequencies, within `(W/W_o)·‖∇L‖₂ ≤ (W/W_o)·1e-10` — checked
/// against `TabularClassifier::log_loss(0)`, which computes the frequencies directly. A class of
/// the wrong width is refused, naming `class`.
#[test]
fn one_hot_linear_class_fits_the_empirical_frequencies() {
    use apprentice::approx::BatchFit;
    use apprentice::imitate::{ClassFit, LabelledData, PolicyClass};
    let f = oscillator(4).unwrap().family;
    let pb = problem(&f);
    let map = pb.observations();
    let mut data = LabelledData::empty(map);
    // Labels at observation 0 only (3 : 1), none at observation 1.
    data.add_example(map, 0, 0, 3.0);
    data.add_example(map, 0, 1, 1.0);
    let k = f.mdp.n_actions(0);
    let class = PolicyClass::from(
        ClassFit::new(one_hot_linear(f.n_observations, k))
            .with_fit(BatchFit::default().with_gradient_tolerance(1e-10)),
    );
    let fitted = class.fit(map, &data).unwrap();
    let table = TabularClassifier::log_loss(0.0).fit(map, &data).unwrap();
    let o = map.observation(0);
    for a in 0..k {
        let (x, y) = (fitted.prob(o, a), table.prob(o, a));
        assert!((x - y).abs() <= 1e-9, "action {a}: {x} vs {y}");
    }
    let wrong = PolicyClass::from(ClassFit::new(one_hot_linear(f.n_observations, k + 1)));
    let err = wrong.fit(map, &data).unwrap_err().to_string();
    assert!(err.contains("class"), "{err}");
}

/// Behaviour cloning accepts any class: on IL1 (start_cliff, every expert state labelled
/// exactly) the one-hot linear class with greedy prediction copies the expert wherever the
/// expert goes, so BC's `ε` is 0 as with the tabular class (the doc example of
/// `behaviour_cloning`), and the refined bound holds.
#[test]
fn behaviour_cloning_over_a_linear_class() {
    use apprentice::approx::BatchFit;
    use apprentice::imitate::{ClassFit, Prediction};
    let il1 = start_cliff(10, 0.01).unwrap();
    let f = &il1.family;
    let pb = ImitationProblem::new(&f.mdp, None).unwrap();
    let n = f.mdp.n_states();
    let k = f.mdp.n_actions(0);
    let class = ClassFit::new(one_hot_linear(n, k))
        .with_fit(BatchFit::default().with_l2(1e-4))
        .with_prediction(Prediction::Greedy);
    let out = BehaviourCloning::default()
        .with_classifier(class)
        .fit(&pb, &expert(f))
        .unwrap();
    assert_eq!(out.epsilon, 0.0);
    assert!(out.cost <= out.refined_bound + 1e-12);
}

/// AggreVaTe over a function class: its bound `J(π*) + T(ε_regret + ε_class) + mixing` sums to
/// `J(π*) + (T/N)[Σ_i ℓ_i(π̂_i) − Σ_i min q_i] + mixing`, which does not depend on the learner,
/// so the mixture's exact cost must stay below it with the linear class and the expected-cost
/// surrogate too (IL2 and IL5). The log-loss surrogate reads labels from 0-1 losses only and
/// must refuse a loss no labels produce (costs 0.3 and 0.5 at unit mass), naming the surrogate
/// to use.
#[test]
fn aggrevate_over_a_function_class_keeps_its_bound() {
    use apprentice::approx::BatchFit;
    use apprentice::imitate::{ClassFit, ClassLearner, Surrogate};
    for f in [
        uniform_cliff(8, 0.0).unwrap().family,
        aliased_cliff_edge(12, 0.05, 0.1).unwrap().family,
    ] {
        let pb = problem(&f);
        let (n, k) = (f.n_observations, f.mdp.n_actions(0));
        let fit = ClassFit::new(one_hot_linear(n, k)).with_fit(BatchFit::default().with_l2(1e-3));
        let mut learner = ClassLearner::new(fit.clone()).with_surrogate(Surrogate::ExpectedCost);
        let out = Aggrevate::default()
            .with_max_iterations(5)
            .run(&pb, &expert(&f), &mut learner)
            .unwrap();
        let t = f.horizon() as f64;
        assert!(
            out.mixture_cost <= out.bound + 1e-9 * t,
            "{} > {}",
            out.mixture_cost,
            out.bound
        );
        // A loss that is not 0-1 (costs 0.3 and 0.5 at a unit mass: no labels give them).
        use apprentice::imitate::{LinearLoss, PolicyLearner};
        let mut log_loss = ClassLearner::new(fit);
        log_loss.reset(pb.observations()).unwrap();
        let mut loss = LinearLoss::zero(pb.observations());
        loss.weights[0] = 1.0;
        loss.costs[0] = 0.3;
        loss.costs[1] = 0.5;
        let err = log_loss.update(&loss).unwrap_err().to_string();
        assert!(err.contains("expected-cost"), "{err}");
    }
}

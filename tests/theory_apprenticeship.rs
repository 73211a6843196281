//! Theory checks for apprenticeship learning by feature matching: Abbeel & Ng (2004) max-margin
//! and projection, MWAL (Syed & Schapire) and its LP form LPAL (Syed, Bowling & Schapire 2008)
//! (docs/theory.md §4.2, §4.3, with the used parts of §1.8 and §3.1; `proofs/abbeel_ng.md`,
//! `proofs/mwal.md`, `proofs/occupancy_identities.md`).
//!
//! Models: Garnet(n, A, 3) (docs/theory.md family P3) with random state features, an 8×8 macro-cell
//! gridworld (docs/theory.md §4.2 "for unit tests"), the k-way choice star (the tight family of
//! `proofs/abbeel_ng.md`) and the goal/mud corridor (docs/theory.md §4.3), the last three built inline
//! below. Experts are random stochastic policies (so μ_E is achievable) or optimal policies for
//! a true reward; μ_E is always computed exactly by an occupancy solve or in closed form.
//! Every expected value comes from a closed form, a certificate (a bound that holds whatever
//! the solver's accuracy) or a second method, never from the output under test. Tolerances:
//! docs/theory.md §0's 1e-9 relative on values of exact solves; clarabel's conic solves (gap and
//! feasibility 1e-9 in scaled units) are checked through certificates, and where a raw solver
//! accuracy enters, the tolerance is stated at the test relative to the natural scale (D, D²
//! or 1/(1−γ)), at least 100× the worst case measured over 200 proptest cases.

// Index loops over states, features and rounds mirror the formulas being checked.
#![allow(clippy::needless_range_loop)]

use std::ops::ControlFlow;
use std::time::Instant;

use apprentice::envs::Garnet;
use apprentice::irl::abbeel_ng::{AbbeelNg, AbbeelNgMethod, AbbeelNgOutcome};
use apprentice::irl::apprenticeship::{Mixture, Planner};
use apprentice::irl::mwal::{mwal_beta, mwal_delta, Mwal};
use apprentice::irl::mwal_lp::Lpal;
use apprentice::irl::Termination;
use apprentice::mdp::{FeatureMap, Mdp, Policy, Rewards};
use apprentice::measure::{feature_expectations, mixture_feature_expectations, stationarise};
use apprentice::plan::{evaluate_policy, LpBackend, PolicyIteration};
use apprentice::Error;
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

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm2(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

fn sup_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// A random stochastic policy with every probability ≥ 0.05/A.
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

/// Garnet(n, a, 3) with state features drawn uniformly from `[lo, hi]^k`.
fn garnet_with_features(
    n: usize,
    a: usize,
    g: f64,
    seed: u64,
    k: usize,
    (lo, hi): (f64, f64),
) -> Mdp {
    let mdp = Garnet::new(n, a, 3).discount(g).seed(seed).build().unwrap();
    let mut r = rng(seed, 11);
    let data: Vec<f64> = (0..n * k)
        .map(|_| lo + (hi - lo) * r.random::<f64>())
        .collect();
    mdp.with_features(Some(FeatureMap::states(n, k, data).unwrap()))
        .unwrap()
}

/// `J_w(π) = ρᵀV^π` for the state reward `w·φ`, by exact policy evaluation (a second method
/// next to `w·μ(π)`).
fn value_under(mdp: &Mdp, w: &[f64], p: &Policy) -> f64 {
    let phi = mdp.features().unwrap();
    let m = mdp.with_state_rewards(&phi.linear(w)).unwrap();
    dot(mdp.initial(), &evaluate_policy(&m, p).unwrap().values)
}

/// An optimal deterministic policy for the state reward `w·φ` (policy iteration).
fn optimal_for(mdp: &Mdp, w: &[f64]) -> Policy {
    let phi = mdp.features().unwrap();
    let m = mdp.with_state_rewards(&phi.linear(w)).unwrap();
    Policy::Deterministic(PolicyIteration::default().solve(&m).unwrap().policy)
}

/// docs/environments.md §1 macro-cell gridworld, built inline: `n × n` cells `s = y·n + x`, one-hot
/// features of the `(n/b)²` macro-cells of `b × b` cells, 4 actions (up, down, left, right);
/// with probability `fail` the move goes in a uniformly random one of the 4 directions instead
/// (so the intended one gets `1 − fail + fail/4`); moves off the grid stay; uniform start.
/// Returns the model and the true weights `w_i = u_i⁸/Σ_j u_j⁸`, `u ~ U(0,1)` (‖w*‖₁ = 1).
fn macro_cell_gridworld(n: usize, b: usize, fail: f64, g: f64, seed: u64) -> (Mdp, Vec<f64>) {
    let cells = n / b;
    let k = cells * cells;
    let moves: [(i64, i64); 4] = [(0, -1), (0, 1), (-1, 0), (1, 0)];
    let mut rows = Vec::with_capacity(n * n * 4);
    for y in 0..n as i64 {
        for x in 0..n as i64 {
            for a in 0..4 {
                let mut probs = std::collections::BTreeMap::<usize, f64>::new();
                for (d, &(dx, dy)) in moves.iter().enumerate() {
                    let p = fail / 4.0 + if d == a { 1.0 - fail } else { 0.0 };
                    let (nx, ny) = (x + dx, y + dy);
                    let next = if (0..n as i64).contains(&nx) && (0..n as i64).contains(&ny) {
                        (ny * n as i64 + nx) as usize
                    } else {
                        (y * n as i64 + x) as usize
                    };
                    *probs.entry(next).or_insert(0.0) += p;
                }
                rows.push(probs.into_iter().collect::<Vec<_>>());
            }
        }
    }
    let mut data = vec![0.0; n * n * k];
    for y in 0..n {
        for x in 0..n {
            data[(y * n + x) * k + (y / b) * cells + x / b] = 1.0;
        }
    }
    let mut r = rng(seed, 5);
    let u: Vec<f64> = (0..k).map(|_| r.random::<f64>().powi(8)).collect();
    let total: f64 = u.iter().sum();
    let w_star: Vec<f64> = u.iter().map(|x| x / total).collect();
    let mdp = Mdp::builder(n * n, 4)
        .transitions_rows(rows)
        .rewards(Rewards::PerState(vec![0.0; n * n]))
        .discount(g)
        .features(FeatureMap::states(n * n, k, data).unwrap())
        .build()
        .unwrap();
    (mdp, w_star)
}

/// The k-way choice star (`proofs/abbeel_ng.md`, tight example): start state 0 (φ = 0) whose
/// action `j` moves to absorbing state `j + 1` with one-hot feature `e_j`; every state has `k`
/// actions; `ρ = δ_0`. Choosing `j` gives `μ = (γ/(1−γ)) e_j`.
fn choice_star(k: usize, g: f64) -> Mdp {
    let mut rows = Vec::with_capacity((k + 1) * k);
    for j in 0..k {
        rows.push(vec![(j + 1, 1.0)]);
    }
    for s in 1..=k {
        for _ in 0..k {
            rows.push(vec![(s, 1.0)]);
        }
    }
    let mut data = vec![0.0; (k + 1) * k];
    for j in 0..k {
        data[(j + 1) * k + j] = 1.0;
    }
    let mut rho = vec![0.0; k + 1];
    rho[0] = 1.0;
    Mdp::builder(k + 1, k)
        .transitions_rows(rows)
        .rewards(Rewards::PerState(vec![0.0; k + 1]))
        .discount(g)
        .initial(rho)
        .features(FeatureMap::states(k + 1, k, data).unwrap())
        .build()
        .unwrap()
}

/// docs/theory.md §4.3's goal/mud corridor, built inline: cells `0..len` in a row; action 0 "left",
/// action 1 "right", each moving the intended way with probability `1 − slip` and the other way
/// with `slip` (walls at both ends: a move off the corridor stays). Cells `0` and `1` are mud
/// (φ₂ = −1), the last cell is the goal (φ₁ = +1), the start is cell 2 (ρ = δ₂). Features lie
/// in `[−1, 1]²` as MWAL requires. Going right never touches mud and reaches the goal; a random
/// walker from cell 2 drifts into the mud and rarely reaches the goal, so it is dominated in
/// both features and v* > 0.
fn goal_mud_corridor(len: usize, slip: f64, g: f64) -> Mdp {
    let mut rows = Vec::with_capacity(2 * len);
    for s in 0..len {
        let left = s.saturating_sub(1);
        let right = (s + 1).min(len - 1);
        for intended in [left, right] {
            let other = if intended == left { right } else { left };
            let mut row = std::collections::BTreeMap::<usize, f64>::new();
            *row.entry(intended).or_insert(0.0) += 1.0 - slip;
            *row.entry(other).or_insert(0.0) += slip;
            rows.push(row.into_iter().collect::<Vec<_>>());
        }
    }
    let mut data = vec![0.0; 2 * len];
    data[2 * (len - 1)] = 1.0;
    data[1] = -1.0;
    data[3] = -1.0;
    let mut rho = vec![0.0; len];
    rho[2] = 1.0;
    Mdp::builder(len, 2)
        .transitions_rows(rows)
        .rewards(Rewards::PerState(vec![0.0; len]))
        .discount(g)
        .initial(rho)
        .features(FeatureMap::states(len, 2, data).unwrap())
        .build()
        .unwrap()
}

/// docs/theory.md §4.3's goal/mud family as a grid with a trade-off, built inline: `n × n` cells
/// `s = y·n + x`, 4 actions (up, down, left, right) each slipping with probability `slip` to a
/// uniformly random direction, walls stay; start (0, 0) (ρ = δ₀), goal (n−1, 0) (φ₁ = +1),
/// mud (φ₂ = −1) on the columns `x ∈ {n/2 − 1, n/2}` for `y < mud_top`. The short way to the
/// goal crosses two mud cells; the detour over the band (through the gap `y ≥ mud_top`) avoids
/// them but arrives later, so the best response depends on `w`.
fn goal_mud_grid(n: usize, slip: f64, g: f64, mud_top: usize) -> Mdp {
    let moves: [(i64, i64); 4] = [(0, 1), (0, -1), (-1, 0), (1, 0)];
    let mut rows = Vec::with_capacity(4 * n * n);
    for y in 0..n as i64 {
        for x in 0..n as i64 {
            for a in 0..4 {
                let mut probs = std::collections::BTreeMap::<usize, f64>::new();
                for (d, &(dx, dy)) in moves.iter().enumerate() {
                    let p = slip / 4.0 + if d == a { 1.0 - slip } else { 0.0 };
                    let (nx, ny) = (x + dx, y + dy);
                    let next = if (0..n as i64).contains(&nx) && (0..n as i64).contains(&ny) {
                        (ny * n as i64 + nx) as usize
                    } else {
                        (y * n as i64 + x) as usize
                    };
                    *probs.entry(next).or_insert(0.0) += p;
                }
                rows.push(probs.into_iter().collect::<Vec<_>>());
            }
        }
    }
    let mut data = vec![0.0; n * n * 2];
    data[(n - 1) * 2] = 1.0;
    for y in 0..mud_top {
        for x in [n / 2 - 1, n / 2] {
            data[(y * n + x) * 2 + 1] = -1.0;
        }
    }
    let mut rho = vec![0.0; n * n];
    rho[0] = 1.0;
    Mdp::builder(n * n, 4)
        .transitions_rows(rows)
        .rewards(Rewards::PerState(vec![0.0; n * n]))
        .discount(g)
        .initial(rho)
        .features(FeatureMap::states(n * n, 2, data).unwrap())
        .build()
        .unwrap()
}

fn apprenticeship_params() -> impl Strategy<Value = (usize, usize, f64, usize, u64)> {
    (
        select(vec![5usize, 8, 20]),
        select(vec![2usize, 3]),
        select(vec![0.5f64, 0.9, 0.99]),
        select(vec![2usize, 3, 4]),
        any::<u64>(),
    )
}

/// The mixture identities shared by both Abbeel–Ng variants and MWAL (docs/theory.md §1.8,
/// `proofs/occupancy_identities.md`): λ is a probability vector; each component's μ is the
/// exact μ of its policy (recomputed through `measure::feature_expectations`); the mixture's μ
/// is `Σλᵢμᵢ`, and equals the mixture measure computed by `measure::mixture_feature_expectations`
/// (a second code path through the occupancies); the stationarised policy equals
/// `measure::stationarise` and its own exact μ equals the mixture μ. Tolerance 1e-9 relative
/// to `max|φ|/(1−γ)` (docs/theory.md §0; each side is one LU solve with residual ≤ 1e-12).
fn check_mixture(mdp: &Mdp, m: &Mixture) {
    let phi = mdp.features().unwrap();
    let fmax = phi
        .data()
        .iter()
        .fold(0.0f64, |a, x| a.max(x.abs()))
        .max(1e-300);
    let sc = fmax / (1.0 - mdp.discount());
    let lsum: f64 = m.weights.iter().sum();
    assert!((lsum - 1.0).abs() <= 1e-12, "Σλ = {lsum}");
    assert!(m.weights.iter().all(|&l| l >= 0.0));
    assert_eq!(m.policies.len(), m.weights.len());
    for (p, mu) in m.policies.iter().zip(&m.component_features) {
        let exact = feature_expectations(mdp, p).unwrap();
        assert!(sup_diff(&exact, mu) <= 1e-9 * sc);
    }
    let mut sum = vec![0.0; phi.dim()];
    for (l, mu) in m.weights.iter().zip(&m.component_features) {
        for (o, x) in sum.iter_mut().zip(mu) {
            *o += l * x;
        }
    }
    assert!(sup_diff(&sum, &m.feature_expectations) <= 1e-12 * sc);
    let via_measure = mixture_feature_expectations(mdp, &m.policies, &m.weights).unwrap();
    assert!(sup_diff(&via_measure, &m.feature_expectations) <= 1e-9 * sc);
    let stationary_mu = feature_expectations(mdp, &m.stationary).unwrap();
    assert!(
        sup_diff(&stationary_mu, &m.feature_expectations) <= 1e-9 * sc,
        "stationarised μ {stationary_mu:?} vs mixture μ {:?}",
        m.feature_expectations
    );
    let pbar = stationarise(mdp, &m.policies, &m.weights).unwrap();
    let (a, b) = (pbar.row_probs(mdp), m.stationary.row_probs(mdp));
    assert!(sup_diff(&a, &b) <= 1e-9);
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §4.2 Abbeel & Ng
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(12), ..ProptestConfig::default() })]

    /// docs/theory.md §4.2 checks 2 (`proofs/abbeel_ng.md`, Theorems 1 and 3): the max-margin `t⁽ⁱ⁾` is
    /// non-increasing (each round adds a constraint to the SOCP) and `t⁽ⁱ⁾ ≤ D/√i` with docs/theory.md's
    /// `D = √k/(1−γ)` for `φ ∈ [0,1]^k`, on Garnet models with a random stochastic expert (μ_E
    /// achievable, planning exact). The exact `t⁽ⁱ⁾` is bracketed by the two certificates the
    /// rounds report (`margin ≤ t⁽ⁱ⁾ ≤ margin_upper`, Theorem 1), so the monotonicity check
    /// `margin⁽ⁱ⁺¹⁾ ≤ t⁽ⁱ⁺¹⁾ ≤ t⁽ⁱ⁾ ≤ margin_upper⁽ⁱ⁾` and the rate check `margin⁽ⁱ⁾ ≤ D/√i` are exact
    /// up to f64 rounding (1e-12·D). The bracket's width is clarabel's accuracy: asserted
    /// ≤ 1e-8·D (measured worst 7e-11·D over 200 cases).
    #[test]
    fn max_margin_margins_non_increasing_and_below_d_over_sqrt_i(
        (n, a, g, k, seed) in apprenticeship_params()
    ) {
        let mdp = garnet_with_features(n, a, g, seed, k, (0.0, 1.0));
        let expert = random_stochastic(&mdp, &mut rng(seed, 1));
        let mu_e = feature_expectations(&mdp, &expert).unwrap();
        let d = (k as f64).sqrt() / (1.0 - g);
        let out = AbbeelNg::max_margin().with_epsilon(1e-9 * d).with_max_iterations(12)
            .fit(&mdp, &mu_e).unwrap();
        prop_assert!(out.diameter <= d * (1.0 + 1e-12));
        let rounds = &out.rounds;
        for (idx, r) in rounds.iter().enumerate() {
            let i = (idx + 1) as f64;
            prop_assert!(r.margin <= r.margin_upper + 1e-12 * d);
            prop_assert!(r.margin_upper - r.margin <= 1e-8 * d,
                "round {}: bracket [{}, {}]", r.round, r.margin, r.margin_upper);
            prop_assert!(r.margin <= d / i.sqrt() + 1e-12 * d);
            prop_assert!(r.margin_upper <= d / i.sqrt() + 1e-8 * d);
            prop_assert!((norm2(&r.weights) - 1.0).abs() <= 1e-9 || r.margin == 0.0);
            if idx + 1 < rounds.len() {
                prop_assert!(rounds[idx + 1].margin <= r.margin_upper + 1e-12 * d,
                    "t⁽{}⁾ = {} > t⁽{}⁾ ≤ {}", idx + 2, rounds[idx + 1].margin, idx + 1, r.margin_upper);
            }
        }
        // t⁽¹⁾ = ‖μ_E − μ⁽⁰⁾‖₂ in closed form (one point: the hull is the point).
        let t1 = norm2(&sub(&mu_e, &out.mixture.component_features[0]));
        prop_assert!((rounds[0].margin - t1).abs() <= 1e-8 * d);
        // The final mixture is at least as near as the last certified bracket.
        prop_assert!(out.distance <= rounds.last().unwrap().margin_upper + 1e-12 * d);
    }

    /// docs/theory.md §4.2 projection version and checks 2 (`proofs/abbeel_ng.md`, Theorems 2 and 3):
    /// with `a = μ_E − μ̄⁽ⁱ⁻¹⁾`, `b = μ⁽ⁱ⁾ − μ̄⁽ⁱ⁻¹⁾` (recomputed here from the rounds), the
    /// unclipped `θᵢ = a·b/‖b‖²` lies in `[‖a‖²/‖b‖², ‖a‖/‖b‖] ⊂ [0, 1]` (so clipping never acts),
    /// `t⁽ⁱ⁾ = ‖a‖` is non-increasing, `t⁽ⁱ⁺¹⁾² ≤ t⁽ⁱ⁾²(1 − t⁽ⁱ⁾²/D²)` and `t⁽ⁱ⁾ ≤ D/√i` with
    /// `D = √k/(1−γ)`. The key inequality `a·b ≥ ‖a‖²` holds up to the planner's and the
    /// occupancy solves' errors, ≈ 1e-12 relative; the tolerance is 1e-9·‖a‖·D (docs/theory.md §0's
    /// 1e-9 relative on values, `a·b` being a value of the reward `a·φ`).
    #[test]
    fn projection_theta_in_unit_interval_and_rate(
        (n, a, g, k, seed) in apprenticeship_params()
    ) {
        let mdp = garnet_with_features(n, a, g, seed, k, (0.0, 1.0));
        let expert = random_stochastic(&mdp, &mut rng(seed, 2));
        let mu_e = feature_expectations(&mdp, &expert).unwrap();
        let d = (k as f64).sqrt() / (1.0 - g);
        let out = AbbeelNg::projection().with_epsilon(1e-9 * d).with_max_iterations(25)
            .fit(&mdp, &mu_e).unwrap();
        let mut point = out.mixture.component_features[0].clone();
        let mut prev_t = f64::INFINITY;
        for (idx, r) in out.rounds.iter().enumerate() {
            let i = (idx + 1) as f64;
            let av = sub(&mu_e, &point);
            let bv = sub(&r.feature_expectations, &point);
            let (na, nb) = (norm2(&av), norm2(&bv));
            let t = na;
            prop_assert!((r.margin - t).abs() <= 1e-12 * d);
            let step = r.projection.as_ref().unwrap();
            let tol = 1e-9 * na * d;
            prop_assert!(dot(&av, &bv) >= na * na - tol, "a·b = {} < ‖a‖² = {}", dot(&av, &bv), na * na);
            if nb > 0.0 {
                let theta = step.theta_unclipped;
                prop_assert!(theta >= (na * na - tol) / (nb * nb) - 1e-12, "θ = {theta}");
                prop_assert!(theta <= na / nb + 1e-12, "θ = {theta} > ‖a‖/‖b‖");
                prop_assert!((-1e-9..=1.0 + 1e-9).contains(&theta));
                prop_assert!((step.theta - theta).abs() <= 1e-9, "clipping acted: {theta}");
            }
            prop_assert!(t <= prev_t * (1.0 + 1e-12) + 1e-12 * d);
            prop_assert!(t <= d / i.sqrt() + 1e-12 * d);
            if prev_t.is_finite() {
                let bound = prev_t * prev_t * (1.0 - prev_t * prev_t / (d * d));
                prop_assert!(t * t <= bound + 1e-9 * d * d, "t² = {} > {bound}", t * t);
            }
            prev_t = t;
            point = step.point.clone();
        }
    }
}

/// docs/theory.md §4.2 check 4 and §1.8 (`proofs/abbeel_ng.md` Theorem 4, `proofs/occupancy_identities.md`):
/// for both variants on Garnet models the mixture's μ equals `Σλᵢμ⁽ⁱ⁾`, the stationarised
/// policy reproduces it (see `check_mixture` for the derivations and the 1e-9 tolerance), and
/// for projection the `λ` of the θ recursion `λ ← ((1−θ)λ, θ)` — replayed here from the
/// rounds' θ — is the outcome's λ (bit-identical arithmetic, 1e-15), while the tracked point
/// `μ̄⁽ᴺ⁾` of the μ̄ recursion equals `Σλᵢμ⁽ⁱ⁾` (a different summation order: 1e-12·D).
#[test]
fn mixture_features_are_weighted_sums_and_stationarisation_reproduces_them() {
    for (n, a, g, k, seed) in [(8, 2, 0.9, 3, 1u64), (20, 3, 0.5, 4, 2), (5, 3, 0.99, 2, 3)] {
        let mdp = garnet_with_features(n, a, g, seed, k, (0.0, 1.0));
        let expert = random_stochastic(&mdp, &mut rng(seed, 3));
        let mu_e = feature_expectations(&mdp, &expert).unwrap();
        let d = (k as f64).sqrt() / (1.0 - g);
        for method in [AbbeelNg::projection(), AbbeelNg::max_margin()] {
            let out = method
                .with_epsilon(1e-9)
                .with_max_iterations(8)
                .fit(&mdp, &mu_e)
                .unwrap();
            check_mixture(&mdp, &out.mixture);
            assert_eq!(out.mixture.policies.len(), out.rounds.len() + 1);
            let dist = norm2(&sub(&mu_e, &out.mixture.feature_expectations));
            assert!((dist - out.distance).abs() <= 1e-12 * d);
            if let Some(last) = out.rounds.last().and_then(|r| r.projection.as_ref()) {
                let mut lambda = vec![1.0];
                for r in &out.rounds {
                    let th = r.projection.as_ref().unwrap().theta;
                    for l in &mut lambda {
                        *l *= 1.0 - th;
                    }
                    lambda.push(th);
                }
                assert!(sup_diff(&lambda, &out.mixture.weights) <= 1e-15);
                assert!(sup_diff(&last.point, &out.mixture.feature_expectations) <= 1e-12 * d);
            }
        }
    }
}

/// docs/theory.md §4.2 (D) "t⁽ⁱ⁾ = dist₂(μ_E, conv{μ⁽⁰⁾…})" (`proofs/abbeel_ng.md`, Theorem 1): the
/// max-margin method's final λ is the nearest point `p` of the hull of the found μ's, which is
/// characterised by the variational inequality `(μ⁽ʲ⁾ − p)·(μ_E − p) ≤ 0` for every `j`
/// (projection onto a convex set). Clarabel's accuracy enters through λ; tolerance 1e-9·D²
/// (the scale of these products; measured worst 2e-13·D²).
#[test]
fn max_margin_final_mixture_is_the_nearest_hull_point() {
    for (n, a, g, k, seed) in [(8, 3, 0.9, 4, 7u64), (20, 2, 0.5, 3, 8), (5, 2, 0.99, 3, 9)] {
        let mdp = garnet_with_features(n, a, g, seed, k, (0.0, 1.0));
        let expert = random_stochastic(&mdp, &mut rng(seed, 4));
        let mu_e = feature_expectations(&mdp, &expert).unwrap();
        let d = (k as f64).sqrt() / (1.0 - g);
        let out = AbbeelNg::max_margin()
            .with_epsilon(1e-9)
            .with_max_iterations(10)
            .fit(&mdp, &mu_e)
            .unwrap();
        let p = &out.mixture.feature_expectations;
        let to_expert = sub(&mu_e, p);
        let worst = out
            .mixture
            .component_features
            .iter()
            .map(|mu| dot(&sub(mu, p), &to_expert))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst <= 1e-9 * d * d,
            "variational inequality violated by {worst}"
        );
        assert!(out.distance <= out.rounds.last().unwrap().margin_upper + 1e-12 * d);
    }
}

/// docs/theory.md §4.2 tight family (`proofs/abbeel_ng.md`, "Tight example"): on the k-way choice
/// star with γ = 0.9 and a uniformly random expert, `μ_E = (γ/(1−γ))·(1/k)·1` (closed form:
/// the expert reaches each absorbing choice with probability 1/k after one step). Starting from
/// "always action 0", both variants pick a new vertex each round, so the hull after `i` rounds
/// is the face spanned by `i` vertices and `t⁽ⁱ⁾ = (γ/(1−γ))·√(1/i − 1/k)` exactly for
/// `i = 1..k` (the distance from the centroid of all `k` vertices to the centroid of `i` of
/// them); the projection method's θᵢ is `1/(i+1)` (it moves μ̄ to the next centroid). This is
/// `≥ (γ/√2)·D'/√i·√(1 − i/k)` for the true diameter `D' = √2/(1−γ)`: the `1/√i` rate is
/// attained up to a constant. Tolerances: projection is exact arithmetic (1e-12 relative);
/// max-margin's margins carry clarabel's accuracy, 1e-9 relative (measured 5e-17: the
/// certificate at a nearly exact direction is exact).
#[test]
fn choice_star_margins_match_closed_form() {
    let (k, g) = (6usize, 0.9);
    let mdp = choice_star(k, g);
    let c = g / (1.0 - g);
    let mut mu_e = vec![c / k as f64; k];
    // Cross-check the closed form against the exact occupancy solve.
    let exact = feature_expectations(&mdp, &Policy::uniform(&mdp)).unwrap();
    assert!(sup_diff(&exact, &mu_e) <= 1e-12 * c);
    mu_e.copy_from_slice(&exact);
    for method in [AbbeelNg::projection(), AbbeelNg::max_margin()] {
        let is_projection = method.method == AbbeelNgMethod::Projection;
        let tol = if is_projection { 1e-12 } else { 1e-9 };
        let out = method
            .with_epsilon(1e-6)
            .with_max_iterations(20)
            .with_initial_policy(Policy::Deterministic(vec![0; k + 1]))
            .fit(&mdp, &mu_e)
            .unwrap();
        assert_eq!(out.termination, Termination::Converged);
        assert_eq!(
            out.rounds.len(),
            k,
            "converges exactly when all k vertices are found"
        );
        for (idx, r) in out.rounds.iter().enumerate() {
            let i = (idx + 1) as f64;
            let expected = c * (1.0 / i - 1.0 / k as f64).sqrt();
            assert!(
                (r.margin - expected).abs() <= tol * c,
                "{}: t⁽{i}⁾ = {} vs {expected}",
                out.method.name(),
                r.margin
            );
            // Round k ends at the centroid (t = 0), where θ is irrelevant.
            if let (Some(step), true) = (&r.projection, idx + 1 < k) {
                assert!(
                    (step.theta - 1.0 / (i + 1.0)).abs() <= 1e-12,
                    "θ{i} = {}",
                    step.theta
                );
            }
        }
        assert!(out.distance <= 1e-6);
        check_mixture(&mdp, &out.mixture);
    }
}

/// docs/theory.md §4.2 check 3 and the setting (P) (`proofs/abbeel_ng.md`, Theorem 5): on the 8×8
/// macro-cell gridworld (16 one-hot macro-cell features, fail 0.3, γ = 0.9, uniform start) with
/// the expert optimal for a sparse true reward `w*` (‖w*‖₁ = 1), both variants stop with
/// `t ≤ ε` within `⌈D²/ε²⌉` rounds, and then for every reward `w·φ` (the true `w*` and random
/// signed `w`), `|J_w(π̄) − J_w(π_E)| ≤ ‖w‖₂·‖μ(π̄) − μ_E‖₂ ≤ ‖w‖₂ ε` (Cauchy–Schwarz, as
/// `J_w = w·μ`), with `J` computed by exact policy evaluation of the stationarised policy and
/// of the expert (a path independent of μ). Tolerance: 1e-9·‖w‖₁/(1−γ) (docs/theory.md §0).
#[test]
fn mixture_value_within_epsilon_of_expert_on_macro_cell_grid() {
    let (mdp, w_star) = macro_cell_gridworld(8, 2, 0.3, 0.9, 21);
    let expert = optimal_for(&mdp, &w_star);
    let mu_e = feature_expectations(&mdp, &expert).unwrap();
    let eps = 0.05;
    let mut r = rng(21, 6);
    let mut rewards = vec![w_star.clone()];
    for _ in 0..10 {
        rewards.push((0..16).map(|_| r.random::<f64>() * 2.0 - 1.0).collect());
    }
    for method in [AbbeelNg::projection(), AbbeelNg::max_margin()] {
        let out = method
            .with_epsilon(eps)
            .with_max_iterations(300)
            .fit(&mdp, &mu_e)
            .unwrap();
        assert_eq!(
            out.termination,
            Termination::Converged,
            "{} did not reach ε = {eps} in 300 rounds (last t = {})",
            out.method.name(),
            out.rounds.last().unwrap().margin
        );
        assert!(out.rounds.len() as f64 <= out.round_bound);
        // Projection's Σλμ differs from its tracked μ̄ by summation rounding (1e-12·D).
        assert!(out.distance <= eps + 1e-12 * out.diameter);
        for w in &rewards {
            let l1: f64 = w.iter().map(|x| x.abs()).sum();
            let tol = 1e-9 * l1 / (1.0 - mdp.discount());
            let gap = (value_under(&mdp, w, &out.mixture.stationary)
                - value_under(&mdp, w, &expert))
            .abs();
            assert!(
                gap <= norm2(w) * out.distance + tol,
                "{gap} > ‖w‖·{}",
                out.distance
            );
            assert!(gap <= norm2(w) * eps + tol);
        }
        check_mixture(&mdp, &out.mixture);
        eprintln!(
            "macro-cell 8×8: {} converged to t = {:.3e} in {} rounds (bound ⌈D²/ε²⌉ = {})",
            out.method.name(),
            out.rounds.last().unwrap().margin,
            out.rounds.len(),
            out.round_bound
        );
    }
}

/// docs/design.md "long loops report progress through an observer that can stop" (`proofs/abbeel_ng.md`
/// Theorem 4: the mixture identities hold after any number of rounds): an observer that breaks
/// after round 3 stops both Abbeel–Ng variants and MWAL with `Termination::Stopped`, three
/// rounds, and a valid mixture; MWAL's slack then uses Freund & Schapire's bound for 3 rounds,
/// which still satisfies `margin ≥ v* − slack` with `v*` from the LP.
#[test]
fn observer_can_stop_every_method() {
    let mdp = garnet_with_features(8, 2, 0.9, 4, 3, (-1.0, 1.0));
    let expert = random_stochastic(&mdp, &mut rng(4, 5));
    let mu_e = feature_expectations(&mdp, &expert).unwrap();
    for method in [AbbeelNg::projection(), AbbeelNg::max_margin()] {
        let mut seen = 0;
        let out = method
            .with_epsilon(1e-12)
            .fit_observed(&mdp, &mu_e, &mut |r| {
                seen = r.round;
                if r.round >= 3 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap();
        assert_eq!(
            (out.termination, out.rounds.len(), seen),
            (Termination::Stopped, 3, 3)
        );
        check_mixture(&mdp, &out.mixture);
    }
    let out = Mwal::default()
        .with_max_iterations(100)
        .fit_observed(&mdp, &mu_e, &mut |r| {
            if r.round >= 3 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(
        (out.termination, out.rounds.len()),
        (Termination::Stopped, 3)
    );
    check_mixture(&mdp, &out.mixture);
    let lp = Lpal::default()
        .with_backend(LpBackend::Microlp)
        .fit(&mdp, &mu_e)
        .unwrap();
    assert!(out.margin >= lp.lower_bound - out.slack);
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §4.3 MWAL and LPAL
// ---------------------------------------------------------------------------------------------

fn mwal_params() -> impl Strategy<Value = (usize, usize, f64, usize, u64)> {
    (
        select(vec![5usize, 8]),
        select(vec![2usize, 3]),
        select(vec![0.5f64, 0.9]),
        select(vec![2usize, 3]),
        any::<u64>(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(8), ..ProptestConfig::default() })]

    /// docs/theory.md §4.3 explicit version (D) and §3.1 (`proofs/mwal.md`, Theorems 1–4) on Garnet
    /// models with features in `[−1,1]^k` and a random stochastic expert, T = 300:
    /// 1. LPAL: both backends agree on v* (1e-7/(1−γ); measured worst 9e-10/(1−γ) over 200
    ///    cases, clarabel's interior-point accuracy), and each lies in its own certified
    ///    bracket `[lower_bound, upper_bound]` (exact policy feature expectations; policy
    ///    iteration at the dual weights), whose width is ≤ 1e-7/(1−γ) (measured worst
    ///    1.4e-9 clarabel, 1.2e-13 microlp);
    /// 2. the update is the exact rule: `w⁽¹⁾` uniform, `G̃ = ((1−γ)(μ_i − μ_E,i) + 2)/4 ∈ [0,1]`
    ///    recomputed from the rounds' μ, `w⁽ᵗ⁺¹⁾ ∝ w⁽ᵗ⁾·β^{G̃}` (1e-12: the library accumulates
    ///    ln W, measured worst 5e-16), `β` and `Δ_T` from their formulas;
    /// 3. the weight player's realised regret is ≤ Δ_T (§3.1, an exact inequality);
    /// 4. each best response has `w⁽ᵗ⁾·(μ⁽ᵗ⁾ − μ_E) ≥ v* − ε_P − ε_F`;
    /// 5. `v* − slack ≤ min_i(μ(ψ̄) − μ_E)_i ≤ v*`, with v* replaced by the certified LP bracket
    ///    (lower end on the left, upper end on the right, plus the proven feature error), so
    ///    no solver tolerance enters; and the game's own upper bound on v* is above v*.
    #[test]
    fn mwal_bounds_hold_against_lp_value((n, a, g, k, seed) in mwal_params()) {
        let mdp = garnet_with_features(n, a, g, seed, k, (-1.0, 1.0));
        let expert = random_stochastic(&mdp, &mut rng(seed, 7));
        let mu_e = feature_expectations(&mdp, &expert).unwrap();
        let scale = 1.0 / (1.0 - g);
        let lc = Lpal::default().with_backend(LpBackend::Clarabel).fit(&mdp, &mu_e).unwrap();
        let lm = Lpal::default().with_backend(LpBackend::Microlp).fit(&mdp, &mu_e).unwrap();
        prop_assert!((lc.value - lm.value).abs() <= 1e-7 * scale, "{} vs {}", lc.value, lm.value);
        for lp in [&lc, &lm] {
            prop_assert!(lp.lower_bound <= lp.value + 1e-7 * scale);
            prop_assert!(lp.value <= lp.upper_bound + 1e-7 * scale);
            prop_assert!(lp.upper_bound - lp.lower_bound <= 1e-7 * scale,
                "bracket [{}, {}]", lp.lower_bound, lp.upper_bound);
            prop_assert!(lp.lower_bound >= -1e-9 * scale, "v* ≥ 0: μ_E is achievable");
        }
        let v_lo = lc.lower_bound.max(lm.lower_bound);
        let v_hi = lc.upper_bound.min(lm.upper_bound);
        let big_t = 300;
        let out = Mwal::default().with_max_iterations(big_t).fit(&mdp, &mu_e).unwrap();
        prop_assert_eq!(out.termination, Termination::Completed);
        prop_assert_eq!(out.rounds.len(), big_t);
        let beta = 1.0 / (1.0 + (2.0 * (k as f64).ln() / big_t as f64).sqrt());
        let delta = (2.0 * (k as f64).ln() / big_t as f64).sqrt() + (k as f64).ln() / big_t as f64;
        prop_assert!((out.beta - beta).abs() <= 1e-15 && (mwal_beta(k, big_t) - beta).abs() <= 1e-15);
        prop_assert!((out.delta - delta).abs() <= 1e-15 && (mwal_delta(k, big_t) - delta).abs() <= 1e-15);
        let mut prev: Option<(Vec<f64>, Vec<f64>)> = None;
        for r in &out.rounds {
            let s: f64 = r.weights.iter().sum();
            prop_assert!((s - 1.0).abs() <= 1e-12 && r.weights.iter().all(|&x| x >= 0.0));
            let losses: Vec<f64> = r.feature_expectations.iter().zip(&mu_e)
                .map(|(m, e)| ((1.0 - g) * (m - e) + 2.0) / 4.0).collect();
            prop_assert!(sup_diff(&losses, &r.losses) <= 1e-12);
            prop_assert!(r.losses.iter().all(|&l| (0.0..=1.0).contains(&l)));
            match &prev {
                None => prop_assert!(r.weights.iter().all(|&x| (x - 1.0 / k as f64).abs() <= 1e-15)),
                Some((w, l)) => {
                    let raw: Vec<f64> = w.iter().zip(l).map(|(wi, li)| wi * beta.powf(*li)).collect();
                    let t: f64 = raw.iter().sum();
                    let next: Vec<f64> = raw.iter().map(|x| x / t).collect();
                    // The library keeps ln W (no underflow); one step's rounding is a few ε_mach.
                    prop_assert!(sup_diff(&next, &r.weights) <= 1e-12);
                }
            }
            prev = Some((r.weights.clone(), r.losses.clone()));
            prop_assert!(r.game_value >= v_lo - r.policy_loss_bound - r.feature_error - 1e-12 * scale,
                "best response value {} < v* ≥ {v_lo}", r.game_value);
        }
        prop_assert!(out.regret <= out.delta + 1e-12, "regret {} > Δ_T {}", out.regret, out.delta);
        check_mixture(&mdp, &out.mixture);
        prop_assert!(out.mixture.weights.iter().all(|&l| (l - 1.0 / big_t as f64).abs() <= 1e-15));
        prop_assert!(out.margin <= v_hi + out.feature_error + 1e-12 * scale, "margin {} > v* ≤ {v_hi}", out.margin);
        prop_assert!(out.margin >= out.lower_bound(v_lo), "margin {} < v* − slack ≥ {}", out.margin, v_lo - out.slack);
        prop_assert!(out.value_upper >= v_lo);
        let slack = out.planning_error + 2.0 * out.feature_error + 4.0 / (1.0 - g) * delta;
        prop_assert!((out.slack - slack).abs() <= 1e-12 * slack);
    }
}

/// docs/theory.md §4.3 family (v* > 0) (`proofs/mwal.md`, "Tight example"/goal-mud): on the corridor of
/// 8 cells (mud at cells 0–1, start 2, goal 7, slip 0.1, γ = 0.9) with a uniformly random
/// expert, "always right" dominates the expert in both features (its exact margin
/// `min_i(μ(right) − μ_E)_i > 0` is a certificate that v* > 0); LPAL's certified bracket
/// gives v* (both backends agree); with T = 4000 rounds the explicit lower bound
/// `v* − slack` is positive, so MWAL's mixture must beat the expert in *every* feature: this is
/// asserted on the exact μ of the stationarised policy, and in true reward
/// `J_{w*}(π̄) − J_{w*}(π_E) ≥ ‖w*‖₁(v* − slack) > 0` for random `w* ≥ 0` by exact policy
/// evaluation. Tolerance 1e-9/(1−γ) on values (docs/theory.md §0). (Here "always right" is a best
/// response to every `w ∈ Δ₂`, so the game is easy; `mwal_beats_expert_on_goal_mud_grid` has
/// a genuine trade-off.)
#[test]
fn mwal_beats_expert_on_goal_mud_corridor() {
    let g = 0.9;
    let mdp = goal_mud_corridor(8, 0.1, g);
    let expert = Policy::uniform(&mdp);
    let mu_e = feature_expectations(&mdp, &expert).unwrap();
    let right = Policy::Deterministic(vec![1; 8]);
    let mu_right = feature_expectations(&mdp, &right).unwrap();
    let right_margin = sub(&mu_right, &mu_e)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    assert!(
        right_margin > 0.0,
        "always-right dominates: {mu_right:?} vs {mu_e:?}"
    );
    let lc = Lpal::default()
        .with_backend(LpBackend::Clarabel)
        .fit(&mdp, &mu_e)
        .unwrap();
    let lm = Lpal::default()
        .with_backend(LpBackend::Microlp)
        .fit(&mdp, &mu_e)
        .unwrap();
    assert!((lc.value - lm.value).abs() <= 1e-7 / (1.0 - g));
    let v_lo = lc.lower_bound.max(lm.lower_bound);
    assert!(
        v_lo >= right_margin - 1e-9 / (1.0 - g),
        "v* ≥ the always-right margin"
    );
    let out = Mwal::default()
        .with_max_iterations(4000)
        .fit(&mdp, &mu_e)
        .unwrap();
    let lower = out.lower_bound(v_lo);
    eprintln!(
        "goal/mud: μ_E = {mu_e:?}, v* ∈ [{v_lo:.6}, {:.6}], slack = {:.4}, v* − slack = {lower:.4}, margin = {:.6}",
        lc.upper_bound.min(lm.upper_bound),
        out.slack,
        out.margin
    );
    assert!(lower > 0.0, "T = 4000 makes the explicit bound positive");
    assert!(out.margin >= lower);
    let mu_bar = feature_expectations(&mdp, &out.mixture.stationary).unwrap();
    for i in 0..2 {
        assert!(
            mu_bar[i] - mu_e[i] >= lower - 1e-9 / (1.0 - g),
            "feature {i}: {} vs expert {}",
            mu_bar[i],
            mu_e[i]
        );
    }
    let mut r = rng(31, 8);
    for _ in 0..10 {
        let w: Vec<f64> = (0..2).map(|_| r.random::<f64>()).collect();
        let l1 = w[0] + w[1];
        let gain = value_under(&mdp, &w, &out.mixture.stationary) - value_under(&mdp, &w, &expert);
        assert!(gain >= l1 * lower - 1e-9 * l1 / (1.0 - g), "gain {gain}");
        assert!(gain > 0.0);
    }
    check_mixture(&mdp, &out.mixture);
}

/// docs/theory.md §4.3 family (v* > 0) with a trade-off (`proofs/mwal.md`, goal/mud example): on the
/// 6×6 goal/mud grid (mud band on columns 2–3 below row 5, slip 0.1, γ = 0.9) with a uniformly
/// random expert, LPAL's certified bracket gives v* (both backends agree, 1e-7/(1−γ)), the
/// LP's optimal weights are interior (both features matter: no single feature's best response
/// solves the game) and MWAL's best responses change with w (several distinct policies in the
/// mixture). With T = 4000 the explicit bound `v* − slack` is positive, so the mixture beats
/// the expert in every feature (exact μ of the stationarised policy) and in true reward for
/// random `w* ≥ 0` (exact policy evaluation), by at least `‖w*‖₁(v* − slack)`. The upper
/// inequality `margin ≤ v*` is checked against the bracket's upper end.
#[test]
fn mwal_beats_expert_on_goal_mud_grid() {
    let g = 0.9;
    let mdp = goal_mud_grid(6, 0.1, g, 5);
    let expert = Policy::uniform(&mdp);
    let mu_e = feature_expectations(&mdp, &expert).unwrap();
    let lc = Lpal::default()
        .with_backend(LpBackend::Clarabel)
        .fit(&mdp, &mu_e)
        .unwrap();
    let lm = Lpal::default()
        .with_backend(LpBackend::Microlp)
        .fit(&mdp, &mu_e)
        .unwrap();
    assert!((lc.value - lm.value).abs() <= 1e-7 / (1.0 - g));
    let v_lo = lc.lower_bound.max(lm.lower_bound);
    let v_hi = lc.upper_bound.min(lm.upper_bound);
    assert!(v_hi - v_lo <= 1e-7 / (1.0 - g));
    assert!(
        lm.reward.weights().unwrap().iter().all(|&w| w > 0.05),
        "interior game weights {:?}",
        lm.reward.weights()
    );
    let out = Mwal::default()
        .with_max_iterations(4000)
        .fit(&mdp, &mu_e)
        .unwrap();
    let mut distinct: Vec<&Policy> = Vec::new();
    for p in &out.mixture.policies {
        if !distinct.contains(&p) {
            distinct.push(p);
        }
    }
    let lower = out.lower_bound(v_lo);
    eprintln!(
        "goal/mud grid: μ_E = {mu_e:?}, v* ∈ [{v_lo:.6}, {v_hi:.6}], game weights {:?}, slack = {:.4}, \
         v* − slack = {lower:.4}, margin = {:.6}, {} distinct best responses",
        lm.reward.weights(),
        out.slack,
        out.margin,
        distinct.len()
    );
    assert!(distinct.len() >= 2);
    assert!(lower > 0.0, "T = 4000 makes the explicit bound positive");
    assert!(out.margin >= lower && out.margin <= v_hi + out.feature_error + 1e-12);
    let mu_bar = feature_expectations(&mdp, &out.mixture.stationary).unwrap();
    for i in 0..2 {
        assert!(mu_bar[i] - mu_e[i] >= lower - 1e-9 / (1.0 - g));
    }
    let mut r = rng(41, 9);
    for _ in 0..10 {
        let w: Vec<f64> = (0..2).map(|_| r.random::<f64>()).collect();
        let l1 = w[0] + w[1];
        let gain = value_under(&mdp, &w, &out.mixture.stationary) - value_under(&mdp, &w, &expert);
        assert!(gain >= l1 * lower - 1e-9 * l1 / (1.0 - g), "gain {gain}");
    }
    check_mixture(&mdp, &out.mixture);
}

// ---------------------------------------------------------------------------------------------
// Inputs and settings
// ---------------------------------------------------------------------------------------------

/// docs/design.md "settings are checked before work starts; typed errors name the setting"
/// (`proofs/abbeel_ng.md` and `proofs/mwal.md` state their preconditions: features present,
/// μ_E ∈ R^k, ε > 0, N ≥ 1, T ≥ 1, φ ∈ [−1,1]^k and |μ_E,i| ≤ 1/(1−γ) for MWAL). Each bad
/// input gives the named error variant, never a panic or a late solver failure.
#[test]
fn bad_inputs_give_typed_errors() {
    let mdp = garnet_with_features(6, 2, 0.9, 1, 3, (0.0, 1.0));
    let mu_e = feature_expectations(&mdp, &Policy::uniform(&mdp)).unwrap();
    let bare = Garnet::new(6, 2, 3).seed(1).build().unwrap();
    let setting = |e: Error, want: &str| match e {
        Error::Setting { name, .. } => assert_eq!(name, want),
        other => panic!("expected a setting error naming {want}, got {other:?}"),
    };
    for method in [AbbeelNg::projection(), AbbeelNg::max_margin()] {
        setting(method.fit(&mdp, &mu_e[..2]).unwrap_err(), "expert_features");
        setting(
            method.fit(&mdp, &[mu_e[0], f64::NAN, mu_e[2]]).unwrap_err(),
            "expert_features",
        );
        assert!(matches!(
            method.fit(&bare, &mu_e),
            Err(Error::Unsupported(_))
        ));
        for eps in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            setting(
                method
                    .clone()
                    .with_epsilon(eps)
                    .fit(&mdp, &mu_e)
                    .unwrap_err(),
                "epsilon",
            );
        }
        setting(
            method
                .clone()
                .with_max_iterations(0)
                .fit(&mdp, &mu_e)
                .unwrap_err(),
            "max_iterations",
        );
        setting(
            method
                .clone()
                .with_planner(Planner::ValueIteration { tolerance: 0.0 })
                .fit(&mdp, &mu_e)
                .unwrap_err(),
            "planner_tolerance",
        );
        let bad_start = method
            .clone()
            .with_initial_policy(Policy::Deterministic(vec![0; 5]));
        assert!(matches!(bad_start.fit(&mdp, &mu_e), Err(Error::Policy(_))));
        let tol = method.clone().with_conic_tolerance(-1.0);
        setting(tol.fit(&mdp, &mu_e).unwrap_err(), "conic_tolerance");
    }
    setting(
        Mwal::default()
            .with_max_iterations(0)
            .fit(&mdp, &mu_e)
            .unwrap_err(),
        "max_iterations",
    );
    setting(
        Mwal::default()
            .with_max_iterations(10)
            .fit(&mdp, &mu_e[..1])
            .unwrap_err(),
        "expert_features",
    );
    assert!(matches!(
        Mwal::default().with_max_iterations(10).fit(&bare, &mu_e),
        Err(Error::Unsupported(_))
    ));
    setting(
        Mwal::default()
            .with_max_iterations(10)
            .fit(&mdp, &[11.0, 0.0, 0.0])
            .unwrap_err(),
        "expert_features",
    );
    let wide = garnet_with_features(6, 2, 0.9, 1, 3, (0.0, 2.0));
    assert!(matches!(
        Mwal::default().with_max_iterations(10).fit(&wide, &mu_e),
        Err(Error::Model(apprentice::ModelError::BadFeatures { .. }))
    ));
    setting(
        Lpal::default()
            .with_backend(LpBackend::Microlp)
            .fit(&mdp, &mu_e[..2])
            .unwrap_err(),
        "expert_features",
    );
    assert!(matches!(
        Lpal::default()
            .with_backend(LpBackend::Clarabel)
            .fit(&bare, &mu_e),
        Err(Error::Unsupported(_))
    ));
}

// ---------------------------------------------------------------------------------------------
// Cost (measured and reported, not asserted)
// ---------------------------------------------------------------------------------------------

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let out = f();
    (out, start.elapsed().as_secs_f64() * 1e3)
}

/// Cost of one Abbeel–Ng round on the 16×16 macro-cell gridworld of docs/environments.md §1 (64
/// one-hot 2×2 macro-cell features, 4 actions, fail 0.3, γ = 0.99), built inline: exact μ
/// (one occupancy solve), planning (policy iteration) and the max-margin SOCP. Times are
/// printed, not asserted (docs/design.md: timings are never asserted). The assertions check the round
/// against closed forms (`proofs/abbeel_ng.md` Theorem 1): `t⁽¹⁾ = ‖μ_E − μ⁽⁰⁾‖₂` (one point,
/// clarabel accuracy 1e-8·D) and `t⁽ⁱ⁾ ≤ D/√i`.
#[test]
fn macro_cell_16x16_round_cost() {
    let (mdp, w_star) = macro_cell_gridworld(16, 2, 0.3, 0.99, 1);
    let expert = optimal_for(&mdp, &w_star);
    let mu_e = feature_expectations(&mdp, &expert).unwrap();
    let (mu0, t_mu) = timed(|| feature_expectations(&mdp, &Policy::uniform(&mdp)).unwrap());
    let w: Vec<f64> = {
        let a = sub(&mu_e, &mu0);
        let na = norm2(&a);
        a.iter().map(|x| x / na).collect()
    };
    let (_, t_plan) = timed(|| optimal_for(&mdp, &w));
    let (one, t_one) = timed(|| {
        AbbeelNg::max_margin()
            .with_epsilon(1e-9)
            .with_max_iterations(1)
            .fit(&mdp, &mu_e)
            .unwrap()
    });
    let (ten, t_ten): (AbbeelNgOutcome, f64) = timed(|| {
        AbbeelNg::max_margin()
            .with_epsilon(1e-9)
            .with_max_iterations(10)
            .fit(&mdp, &mu_e)
            .unwrap()
    });
    let (proj, t_proj) = timed(|| {
        AbbeelNg::projection()
            .with_epsilon(1e-9)
            .with_max_iterations(10)
            .fit(&mdp, &mu_e)
            .unwrap()
    });
    let d = one.diameter;
    assert!(d <= 8.0 / (1.0 - 0.99) * (1.0 + 1e-12));
    assert!((one.rounds[0].margin - norm2(&sub(&mu_e, &mu0))).abs() <= 1e-8 * d);
    for out in [&ten, &proj] {
        for (idx, r) in out.rounds.iter().enumerate() {
            assert!(r.margin <= d / ((idx + 1) as f64).sqrt() + 1e-12 * d);
        }
    }
    eprintln!(
        "16×16 macro-cell (S = 256, k = 64, γ = 0.99): exact μ {t_mu:.2} ms; policy iteration {t_plan:.2} ms; \
         max-margin run with 1 round (2 μ solves + 1 PI + 1 SOCP + final mixture) {t_one:.2} ms; \
         10 rounds {t_ten:.1} ms ({:.2} ms/round, SOCP iterations {:?}); projection 10 rounds {t_proj:.1} ms ({:.2} ms/round); \
         t⁽¹⁰⁾ max-margin {:.4}, projection {:.4}",
        t_ten / 10.0,
        ten.rounds.iter().map(|r| r.solver_iterations).collect::<Vec<_>>(),
        t_proj / 10.0,
        ten.rounds.last().unwrap().margin,
        proj.rounds.last().unwrap().margin,
    );
}

/// `μ_T(π) = Σ_{t<T} γ^t Σ_s d_t(s) φ(s)` by forward DP written out here (one-hot φ), with
/// `d_{t+1}(s') = Σ_{s,a} d_t(s) π(a|s) P(s'|s,a)`.
fn horizon_features(mdp: &Mdp, p: &Policy, horizon: usize) -> Vec<f64> {
    let n = mdp.n_states();
    let mut d = mdp.initial().to_vec();
    let (mut mu, mut w) = (vec![0.0; n], 1.0);
    for _ in 0..horizon {
        let mut next = vec![0.0; n];
        for s in 0..n {
            mu[s] += w * d[s];
            for (a, pa) in p.action_probs(mdp, s).iter().enumerate() {
                let (ns, ps) = mdp.successors(mdp.row(s, a));
                for (&t, &q) in ns.iter().zip(ps) {
                    next[t as usize] += d[s] * pa * q;
                }
            }
        }
        d = next;
        w *= mdp.discount();
    }
    mu
}

/// Issue 11 item 3, library side: on a model with a horizon (Garnet(8, 3, 2), T = 6,
/// γ = 0.9, one-hot features) the per-episode mixture returned by projection, max-margin and
/// MWAL, learning from an expert that is an even mixture of two deterministic policies, has
/// `μ_T = Σλᵢ μ_T(πᵢ)` (each component's μ_T by the DP above) and the reported
/// distance / margin is that mixture's, to 1e-12 (sums of ≤ 6 terms ≤ 1 per feature). The
/// stationarised policy is a different object over a finite horizon: for projection its μ_T
/// is not the mixture's here (the gap is far above rounding), which is why the CLI writes the
/// mixture itself.
#[test]
fn finite_horizon_mixture_numbers_are_the_mixtures() {
    let n = 8;
    let mdp = Garnet::new(n, 3, 2)
        .discount(0.9)
        .seed(5)
        .build()
        .unwrap()
        .with_features(Some(FeatureMap::one_hot_states(n)))
        .unwrap()
        .with_horizon(Some(6))
        .unwrap();
    // The expert is itself an even per-episode mixture of "always 0" and "always 1", so the
    // learned mixture must have several components.
    let (a0, a1) = (
        horizon_features(&mdp, &Policy::Deterministic(vec![0; n]), 6),
        horizon_features(&mdp, &Policy::Deterministic(vec![1; n]), 6),
    );
    let mu_e: Vec<f64> = a0.iter().zip(&a1).map(|(x, y)| 0.5 * (x + y)).collect();
    let mixed = |policies: &[Policy], weights: &[f64]| {
        let mut mu = vec![0.0; n];
        for (p, w) in policies.iter().zip(weights) {
            for (o, x) in mu.iter_mut().zip(horizon_features(&mdp, p, 6)) {
                *o += w * x;
            }
        }
        mu
    };
    let dist = |mu: &[f64]| {
        mu.iter()
            .zip(&mu_e)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
    };
    for method in [AbbeelNg::projection(), AbbeelNg::max_margin()] {
        let out = method.clone().with_epsilon(1e-3).fit(&mdp, &mu_e).unwrap();
        let mu = mixed(&out.mixture.policies, &out.mixture.weights);
        for (a, b) in out.mixture.feature_expectations.iter().zip(&mu) {
            assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
        }
        assert!((out.distance - dist(&mu)).abs() <= 1e-12);
        if method.method == AbbeelNgMethod::Projection {
            let stat = horizon_features(&mdp, &out.mixture.stationary, 6);
            let gap: f64 = stat.iter().zip(&mu).map(|(a, b)| (a - b).abs()).sum();
            assert!(gap > 1e-6, "stationarised μ_T equals the mixture's: {gap}");
        }
    }
    let out = Mwal::default()
        .with_max_iterations(50)
        .fit(&mdp, &mu_e)
        .unwrap();
    let mu = mixed(&out.mixture.policies, &out.mixture.weights);
    let margin = mu
        .iter()
        .zip(&mu_e)
        .map(|(a, b)| a - b)
        .fold(f64::INFINITY, f64::min);
    assert!((out.margin - margin).abs() <= 1e-12);
}

/// Issue 18 (one shape for every IRL method): the LP and apprenticeship methods through the
/// common [`IrlMethod`] view. Given the expert's (deterministic) policy, each returns its own
/// name, a reward on the model's states, a policy of the model and a termination its module
/// documents (the LPs `Solved`, MWAL `Completed` after its `T` rounds, the iterative ones
/// `Converged`/`NoNewPolicy`/`MaxIterations`). Given weighted visits — a form none of them can
/// use, since they learn from the policy or from `μ_E` and visits determine neither — each
/// refuses with `Error::Unsupported` naming itself. And the policy form is exactly the
/// feature-expectation form at the policy's exact `μ_E` (the same reward, bit for bit: both
/// paths feed the same numbers to the same computation).
#[test]
fn lp_family_methods_share_one_shape() {
    use apprentice::irl::ng_russell::NgRussell;
    use apprentice::irl::ng_russell_trajectories::NgRussellTrajectories;
    use apprentice::irl::{ExpertData, IrlMethod, Visit};
    use apprentice::measure::exact_feature_expectations;
    let mdp = garnet_with_features(6, 2, 0.9, 1, 3, (0.0, 1.0));
    let expert = Policy::Deterministic(PolicyIteration::default().solve(&mdp).unwrap().policy);
    let methods: Vec<Box<dyn IrlMethod>> = vec![
        Box::new(NgRussell::default()),
        Box::new(NgRussellTrajectories::default()),
        Box::new(AbbeelNg::projection().with_max_iterations(20)),
        Box::new(AbbeelNg::max_margin().with_max_iterations(20)),
        Box::new(Mwal::default().with_max_iterations(20)),
        Box::new(Lpal::default()),
    ];
    let visits = vec![vec![Visit::new(0, 0, 0, 1.0)]];
    for m in &methods {
        let name = m.name();
        let fit = m.fit_expert(&mdp, ExpertData::from(&expert)).unwrap();
        assert_eq!(fit.method, name);
        assert_eq!(fit.reward.n_states(), mdp.n_states(), "{name}");
        assert_eq!(fit.reward.row_rewards().len(), mdp.n_rows(), "{name}");
        fit.policy.check(&mdp).unwrap();
        let expected: &[Termination] = match name {
            "ng-russell" | "lpal" => &[Termination::Solved],
            "mwal" => &[Termination::Completed],
            "ng-russell-trajectories" => &[Termination::NoNewPolicy, Termination::MaxIterations],
            _ => &[Termination::Converged, Termination::MaxIterations],
        };
        assert!(
            expected.contains(&fit.termination),
            "{name}: {:?}",
            fit.termination
        );
        match m.fit_expert(&mdp, ExpertData::from(&visits)) {
            Err(Error::Unsupported(msg)) => assert!(msg.contains(name), "{name}: {msg}"),
            other => panic!("{name}: expected Unsupported, got {other:?}"),
        }
    }
    // Ng–Russell's LP needs the expert's action in every state: μ_E alone is refused, naming
    // the method and the variant that accepts it.
    let mu_e = exact_feature_expectations(&mdp, &expert).unwrap();
    match NgRussell::default().fit(&mdp, &mu_e) {
        Err(Error::Unsupported(msg)) => {
            assert!(
                msg.contains("ng-russell") && msg.contains("NgRussellTrajectories"),
                "{msg}"
            )
        }
        other => panic!("expected Unsupported, got {other:?}"),
    }
    let from_policy = AbbeelNg::projection().fit(&mdp, &expert).unwrap();
    let from_mu = AbbeelNg::projection().fit(&mdp, &mu_e).unwrap();
    assert_eq!(from_policy.reward, from_mu.reward);
    assert_eq!(from_policy.mixture, from_mu.mixture);
}

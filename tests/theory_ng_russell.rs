//! Theory checks for Ng & Russell (ICML 2000): the finite-state characterisation of the rewards
//! that make a policy optimal, the LP with `λ‖R‖₁` penalty and `|R| ≤ R_max` (state and
//! state-action rewards, both backends, both formulations), the penalty threshold λ₀, the
//! degenerate rewards, and the trajectory-based linear-feature variant (docs/theory.md §4.1, §4.8;
//! `proofs/ng_russell.md`).
//!
//! Random models are Garnet(n, k, 3) (docs/theory.md family P3) with n ∈ {5, 8, 20}, k ∈ {2, 3},
//! γ ∈ {0.5, 0.9, 0.99}; the named family is the paper's 5×5 gridworld (4 moves, each replaced
//! by a uniformly random move with probability 0.3, reward 1 in the top-right cell, γ = 0.9),
//! built here. Every expected value comes from the theorem, a closed form or a computation in
//! this file that is independent of the library's (dense Gaussian elimination on the matrices
//! read from the CSR rows; policy iteration for optimality), never from the output of the code
//! under test. Solver accuracies (docs/theory.md §1.7, `proofs/lp_duality.md`): microlp's simplex
//! ≈ 1e-12 relative, clarabel's interior point ≈ 1e-9 relative at its default tolerances
//! (gap 1e-8, feasibility 1e-9). The margin scale is `R_max/(1−γ)`: a margin is
//! `(p − q)·V` with `‖V‖∞ ≤ ‖R‖∞/(1−γ)` and `‖p − q‖₁ ≤ 2`, so `|m| ≤ 2R_max/(1−γ)`.

// Index loops over states and rows mirror the formulas (Σ_s, Σ_j) being checked.
#![allow(clippy::needless_range_loop)]

use apprentice::envs::Garnet;
use apprentice::irl::ng_russell::{
    characterise, expert_from_pairs, Formulation, NgRussell, RewardKind,
};
use apprentice::irl::ng_russell_trajectories::NgRussellTrajectories;
use apprentice::irl::Termination;
use apprentice::mdp::{FeatureMap, Mdp, Policy, Rewards};
use apprentice::measure::feature_expectations;
use apprentice::plan::{q_from_v, LpBackend, PolicyIteration, Solution};
use apprentice::{Error, ModelError, PolicyError};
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

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ 0x5DEE_CE66_D1CE_4E5B)
}

/// A state reward with entries U[0, 1].
fn random_state_reward(n: usize, seed: u64) -> Vec<f64> {
    let mut r = rng(seed);
    (0..n).map(|_| r.random::<f64>()).collect()
}

/// The paper's gridworld: `size × size` cells, state `row·size + col` with row 0 at the
/// bottom; actions N, E, S, W; the intended move with probability `1 − slip`, otherwise a
/// uniformly random move (of the four); moves into a wall stay. Reward 1 in the top-right
/// cell, γ = 0.9, ρ = the bottom-left cell. One-hot state features.
fn gridworld(size: usize, slip: f64) -> Mdp {
    let n = size * size;
    let step = |s: usize, dir: usize| -> usize {
        let (r, c) = (s / size, s % size);
        match dir {
            0 if r + 1 < size => s + size,
            1 if c + 1 < size => s + 1,
            2 if r > 0 => s - size,
            3 if c > 0 => s - 1,
            _ => s,
        }
    };
    let mut b = Mdp::builder(n, 4);
    for s in 0..n {
        for a in 0..4 {
            b = b.transition(s, a, step(s, a), 1.0 - slip);
            for d in 0..4 {
                b = b.transition(s, a, step(s, d), slip / 4.0);
            }
        }
    }
    let mut reward = vec![0.0; n];
    reward[n - 1] = 1.0;
    let mut rho = vec![0.0; n];
    rho[0] = 1.0;
    b.rewards(Rewards::PerState(reward))
        .discount(0.9)
        .initial(rho)
        .features(FeatureMap::one_hot_states(n))
        .build()
        .unwrap()
}

fn optimal(mdp: &Mdp) -> Solution {
    PolicyIteration::default().solve(mdp).unwrap()
}

/// The optimal policy of `mdp` under the state reward `r`.
fn optimal_for(mdp: &Mdp, r: &[f64]) -> Vec<u32> {
    optimal(&mdp.with_state_rewards(r).unwrap()).policy
}

/// Dense `P(·|row)` read from the CSR rows.
fn dense_row(mdp: &Mdp, row: usize) -> Vec<f64> {
    let mut out = vec![0.0; mdp.n_states()];
    let (ns, ps) = mdp.successors(row);
    for (&j, &p) in ns.iter().zip(ps) {
        out[j as usize] += p;
    }
    out
}

/// Solves `A x = b` by Gaussian elimination with partial pivoting (the test's own solver).
fn gauss(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for i in c + 1..n {
            let f = a[i][c] / a[c][c];
            if f != 0.0 {
                for j in c..n {
                    a[i][j] -= f * a[c][j];
                }
                b[i] -= f * b[c];
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

/// `I − γP_π` densely.
fn resolvent_matrix(mdp: &Mdp, pi: &[u32]) -> Vec<Vec<f64>> {
    let n = mdp.n_states();
    let g = mdp.discount();
    (0..n)
        .map(|s| {
            let p = dense_row(mdp, mdp.row(s, pi[s] as usize));
            (0..n)
                .map(|j| f64::from(u8::from(s == j)) - g * p[j])
                .collect()
        })
        .collect()
}

/// `V^π = (I − γP_π)⁻¹ R_π` by the test's own dense solve.
fn dense_values(mdp: &Mdp, pi: &[u32], r_pi: &[f64]) -> Vec<f64> {
    gauss(resolvent_matrix(mdp, pi), r_pi.to_vec())
}

/// Paper margins `(P_π(s) − P_a(s))·(I − γP_π)⁻¹R` per row (0 at the expert's rows).
fn dense_state_margins(mdp: &Mdp, pi: &[u32], r: &[f64]) -> Vec<f64> {
    let v = dense_values(mdp, pi, r);
    let mut m = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let pe = dense_row(mdp, mdp.row(s, pi[s] as usize));
        for (a, row) in mdp.rows_of(s).enumerate() {
            if a != pi[s] as usize {
                let pa = dense_row(mdp, row);
                m[row] = (0..v.len()).map(|j| (pe[j] - pa[j]) * v[j]).sum();
            }
        }
    }
    m
}

/// State-action margins `Q^π(s,π(s)) − Q^π(s,a)` per row, `Q^π = R + γ P V^π`.
fn dense_advantage_margins(mdp: &Mdp, pi: &[u32], r: &[f64]) -> Vec<f64> {
    let r_pi: Vec<f64> = (0..mdp.n_states())
        .map(|s| r[mdp.row(s, pi[s] as usize)])
        .collect();
    let v = dense_values(mdp, pi, &r_pi);
    let g = mdp.discount();
    let q = |row: usize| -> f64 {
        let p = dense_row(mdp, row);
        r[row] + g * (0..v.len()).map(|j| p[j] * v[j]).sum::<f64>()
    };
    let mut m = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let qe = q(mdp.row(s, pi[s] as usize));
        for (a, row) in mdp.rows_of(s).enumerate() {
            if a != pi[s] as usize {
                m[row] = qe - q(row);
            }
        }
    }
    m
}

/// The a posteriori λ₀ bound of the proof: `‖Σ_s M_{s,a_s}‖∞` with `a_s` the lowest action
/// other than `π(s)`, `M_{s,a} = (P_π(s) − P_a(s)) N`, computed column by column from
/// `N e_j` (the test's own solves).
fn selection_bound(mdp: &Mdp, pi: &[u32]) -> f64 {
    let n = mdp.n_states();
    let a = resolvent_matrix(mdp, pi);
    let mut c = vec![0.0; n];
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        let col = gauss(a.clone(), e); // N e_j
        for s in 0..n {
            if mdp.n_actions(s) < 2 {
                continue;
            }
            let other = if pi[s] == 0 { 1 } else { 0 };
            let pe = dense_row(mdp, mdp.row(s, pi[s] as usize));
            let pa = dense_row(mdp, mdp.row(s, other));
            c[j] += (0..n).map(|k| (pe[k] - pa[k]) * col[k]).sum::<f64>();
        }
    }
    c.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn min_margin(mdp: &Mdp, pi: &[u32], m: &[f64]) -> f64 {
    let mut out = f64::INFINITY;
    for s in 0..mdp.n_states() {
        for (a, row) in mdp.rows_of(s).enumerate() {
            if a != pi[s] as usize {
                out = out.min(m[row]);
            }
        }
    }
    out
}

fn sup_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

fn l1(x: &[f64]) -> f64 {
    x.iter().map(|v| v.abs()).sum()
}

fn linf(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Largest `max_a Q*(s,a) − Q*(s,π(s))` under per-row rewards `rows`, with `Q*` from policy
/// iteration (independent of the LP), and PI's certified bound.
fn q_gap(mdp: &Mdp, pi: &[u32], rows: Vec<f64>) -> (f64, f64) {
    let m = mdp.with_rewards(rows).unwrap();
    let sol = optimal(&m);
    let q = q_from_v(&m, &sol.values);
    let mut gap = 0.0f64;
    for s in 0..mdp.n_states() {
        let r = mdp.rows_of(s);
        let best = q[r.clone()]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        gap = gap.max(best - q[r.start + pi[s] as usize]);
    }
    (gap, sol.bound)
}

/// Relative accuracy of a backend's answers (docs/theory.md §1.7), times 10 as a safety factor.
fn accuracy(backend: LpBackend) -> f64 {
    match backend {
        LpBackend::Clarabel => 1e-8,
        LpBackend::Microlp => 1e-11,
    }
}

const BACKENDS: [LpBackend; 2] = [LpBackend::Clarabel, LpBackend::Microlp];

// ---------------------------------------------------------------------------------------------
// Characterisation (Theorem 3)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// docs/theory.md §4.1 check 1 (`proofs/ng_russell.md`, Statement 1 and Numerical check 1): the
    /// optimal policy π* of a random state reward R ~ U[0,1]ⁿ satisfies
    /// `(P_π(s) − P_a(s))(I − γP_π)⁻¹R ≥ 0`; for the Garnet's own per-row rewards it satisfies
    /// the state-action form `Q^π(s,π(s)) − Q^π(s,a) ≥ 0`. π* comes from policy iteration,
    /// which switches only on advantages above 1e-12·R_max/(1−γ), so the exact margins are
    /// ≥ −1e-12·R_max/((1−γ)γ); docs/theory.md's tolerance is −1e-9 (relative to R_max/(1−γ)). The
    /// margins also equal this file's dense computation (Gaussian elimination, κ∞ ≤ 2/(1−γ),
    /// so ≲ 1e-12 relative), asserted at 1e-10 relative, and lie within the reported
    /// `error_bound` of it plus that dense error.
    #[test]
    fn optimal_policy_satisfies_characterisation((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let r = random_state_reward(n, seed);
        let pi = optimal_for(&mdp, &r);
        let sc = 1.0 / (1.0 - g);
        let c = characterise(&mdp, &Policy::Deterministic(pi.clone()), RewardKind::State, &r)
            .unwrap();
        let w = c.worst.unwrap();
        prop_assert!(w.value >= -1e-9 * sc, "worst margin {w:?}");
        prop_assert!(c.holds_within(1e-9 * sc));
        let dense = dense_state_margins(&mdp, &pi, &r);
        let d = sup_diff(&c.margins, &dense);
        prop_assert!(d <= 1e-10 * sc, "margins differ from the dense solve by {d:e}");
        prop_assert!((w.value - min_margin(&mdp, &pi, &dense)).abs() <= 1e-10 * sc);
        // State-action form with the Garnet's own rewards r(s,a) ∈ [0,1].
        let pi_sa = optimal(&mdp).policy;
        let c = characterise(&mdp, &Policy::Deterministic(pi_sa.clone()),
            RewardKind::StateAction, mdp.rewards()).unwrap();
        prop_assert!(c.worst.unwrap().value >= -1e-9 * sc);
        let dense = dense_advantage_margins(&mdp, &pi_sa, mdp.rewards());
        prop_assert!(sup_diff(&c.margins, &dense) <= 1e-10 * sc);
    }

    /// docs/theory.md §4.1 check 1, second half (`proofs/ng_russell.md`, Statement 1 "only if"): a
    /// policy π' that differs from π* at one state by an action whose Q* is lower by more than
    /// 1e-6·R_max/(1−γ) is not optimal, so the characterisation must report a negative
    /// margin. The reported worst pair is checked against this file's dense margins (the
    /// minimum over all pairs, same value to 1e-10 relative), and its meaning is checked with
    /// the advantage: `Q^{π'}(s,π'(s)) − Q^{π'}(s,a) = γ·m(s,a)` from the dense `V^{π'}`.
    #[test]
    fn characterisation_rejects_suboptimal_policy((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let r = random_state_reward(n, seed);
        let rm = mdp.with_state_rewards(&r).unwrap();
        let sol = optimal(&rm);
        let q = q_from_v(&rm, &sol.values);
        let sc = 1.0 / (1.0 - g);
        // The (state, action) pair with the largest loss Q*(s,π*(s)) − Q*(s,a).
        let mut best = (0usize, 0usize, 0.0f64);
        for s in 0..n {
            for (a, row) in mdp.rows_of(s).enumerate() {
                let loss = sol.values[s] - q[row];
                if loss > best.2 {
                    best = (s, a, loss);
                }
            }
        }
        prop_assume!(best.2 > 1e-6 * sc);
        let mut bad = sol.policy.clone();
        bad[best.0] = best.1 as u32;
        let c = characterise(&mdp, &Policy::Deterministic(bad.clone()), RewardKind::State, &r)
            .unwrap();
        prop_assert!(!c.holds(), "a non-optimal policy passed: worst {:?}", c.worst);
        let w = c.worst.unwrap();
        let dense = dense_state_margins(&mdp, &bad, &r);
        prop_assert!((w.value - min_margin(&mdp, &bad, &dense)).abs() <= 1e-10 * sc);
        prop_assert!((dense[mdp.row(w.state, w.action)] - w.value).abs() <= 1e-10 * sc);
        prop_assert!(w.action as u32 != bad[w.state]);
        let v = dense_values(&mdp, &bad, &r);
        let qv = |row: usize| r[w.state] + g * dense_row(&mdp, row).iter().zip(&v).map(|(p, x)| p * x).sum::<f64>();
        let adv = qv(mdp.row(w.state, bad[w.state] as usize)) - qv(mdp.row(w.state, w.action));
        prop_assert!((adv - g * w.value).abs() <= 1e-10 * sc, "{adv} vs γ·{}", w.value);
    }
}

/// docs/theory.md §4.1 check 2 (`proofs/ng_russell.md`, Statement 3): `R = 0` and `R = c·1` satisfy the
/// characterisation with equality for *every* policy, because `(P_π(s) − P_a(s))·1 = 0`.
/// `R = 0`: `V^π = 0` is computed exactly (a linear solve of a zero right-hand side), so every
/// margin is exactly 0.0. `R = c·1`: `V^π = c/(1−γ)·1`; the computed `V̂` is checked against
/// that closed form to 1e-12 relative, and each margin `(p − q)·V̂` may differ from 0 by at
/// most `‖p − q‖₁‖V̂ − c/(1−γ)‖∞ + 2·4(b+2)ε‖V̂‖∞` (the rounding of the two dot products of
/// length ≤ b), asserted. The same holds for constant state-action rewards. Garnets and the
/// 5×5 gridworld, random policies.
#[test]
fn degenerate_rewards_have_zero_margins() {
    let mut models: Vec<Mdp> = (0..6)
        .map(|i| {
            garnet(
                [5, 8, 20][i % 3],
                2 + i % 2,
                [0.5, 0.9, 0.99][i % 3],
                i as u64,
            )
        })
        .collect();
    models.push(gridworld(5, 0.3));
    for (i, mdp) in models.iter().enumerate() {
        let n = mdp.n_states();
        let g = mdp.discount();
        let mut r = rng(100 + i as u64);
        let pi: Vec<u32> = (0..n)
            .map(|s| r.random_range(0..mdp.n_actions(s)) as u32)
            .collect();
        let policy = Policy::Deterministic(pi.clone());
        for kind in [RewardKind::State, RewardKind::StateAction] {
            let zero = vec![0.0; kind.len(mdp)];
            let c = characterise(mdp, &policy, kind, &zero).unwrap();
            assert!(
                c.margins.iter().all(|&m| m == 0.0),
                "model {i}: R = 0 margins not 0"
            );
            for cst in [-3.0, 0.7, 5.0] {
                let one = vec![cst; kind.len(mdp)];
                let c = characterise(mdp, &policy, kind, &one).unwrap();
                let exact = cst / (1.0 - g);
                let verr = c
                    .values
                    .iter()
                    .fold(0.0f64, |m, v| m.max((v - exact).abs()));
                assert!(verr <= 1e-12 * exact.abs(), "model {i}: V error {verr:e}");
                let b = mdp.max_row_len() as f64;
                let vmax = linf(&c.values);
                let tol = 2.0 * verr + 2.0 * 4.0 * (b + 2.0) * f64::EPSILON * (vmax + cst.abs());
                let worst = c.margins.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(
                    worst <= tol,
                    "model {i} {kind:?} c = {cst}: |margin| {worst:e} > {tol:e}"
                );
                assert!(c.holds(), "equality must count as satisfied");
                assert!(
                    !c.is_strict(),
                    "a degenerate reward cannot prove uniqueness"
                );
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// docs/theory.md §4.8 invariances seen through the characterisation (`proofs/ng_russell.md`,
    /// Statement 3): (a) potential shaping of a state-action reward,
    /// `R'(s,a) = R(s,a) + γP(·|s,a)·Φ − Φ(s)`, gives `Q'^π = Q^π − Φ(s)` for every π, so every
    /// advantage margin is unchanged; (b) for state rewards, `R' = cR + d·1` with c > 0 gives
    /// margins `c·m` (linearity and `(P_π(s) − P_a(s))·1 = 0`). Random Garnet, random policy,
    /// random Φ ∈ [−5, 5]ⁿ. Tolerance: each margin is computed to ≈ 1e-12 of the value scale
    /// (R_max + 2‖Φ‖∞)/(1−γ) (policy evaluation's residual target 1e-12·R_max, κ∞ ≤ 2/(1−γ));
    /// asserted at 1e-10 of it.
    #[test]
    fn shaping_and_scaling_preserve_margins((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let mut r = rng(seed ^ 1);
        let pi: Vec<u32> = (0..n).map(|s| r.random_range(0..mdp.n_actions(s)) as u32).collect();
        let policy = Policy::Deterministic(pi);
        let phi: Vec<f64> = (0..n).map(|_| 10.0 * r.random::<f64>() - 5.0).collect();
        let base = mdp.rewards().to_vec();
        let mut shaped = base.clone();
        for s in 0..n {
            for row in mdp.rows_of(s) {
                let p = dense_row(&mdp, row);
                shaped[row] += g * (0..n).map(|j| p[j] * phi[j]).sum::<f64>() - phi[s];
            }
        }
        let c0 = characterise(&mdp, &policy, RewardKind::StateAction, &base).unwrap();
        let c1 = characterise(&mdp, &policy, RewardKind::StateAction, &shaped).unwrap();
        let sc = (1.0 + 2.0 * linf(&phi)) / (1.0 - g);
        prop_assert!(sup_diff(&c0.margins, &c1.margins) <= 1e-10 * sc);
        let rs = random_state_reward(n, seed);
        let (c, d) = (2.5, -3.0);
        let affine: Vec<f64> = rs.iter().map(|x| c * x + d).collect();
        let m0 = characterise(&mdp, &policy, RewardKind::State, &rs).unwrap().margins;
        let m1 = characterise(&mdp, &policy, RewardKind::State, &affine).unwrap().margins;
        let scaled: Vec<f64> = m0.iter().map(|m| c * m).collect();
        let sc = (c + d.abs()) / (1.0 - g);
        prop_assert!(sup_diff(&m1, &scaled) <= 1e-10 * sc);
    }
}

// ---------------------------------------------------------------------------------------------
// The LP
// ---------------------------------------------------------------------------------------------

/// Checks an LP answer against the theorem without trusting the library: (a) the box
/// `|R_i| ≤ R_max` exactly (the library clamps); (b) the LP's constraints `m ≥ 0` up to the
/// solver's feasibility accuracy, with margins from this file's dense computation; (c) π is
/// optimal for R by policy iteration: `max_a Q*(s,a) − Q*(s,π(s)) ≤ η_Q/(1−γ) + 2γ·bound +
/// 1e-12·scale`, where `η_Q` is the largest advantage the LP's constraint violation allows
/// (`proofs/ng_russell.md`, Statement 4) and `bound` PI's certified error.
fn assert_lp_answer(mdp: &Mdp, pi: &[u32], kind: RewardKind, r: &[f64], r_max: f64, acc: f64) {
    let g = mdp.discount();
    let sc = r_max / (1.0 - g);
    assert!(r.iter().all(|x| x.abs() <= r_max), "box violated");
    let (m, rows) = match kind {
        RewardKind::State => (dense_state_margins(mdp, pi, r), mdp.expand_state_values(r)),
        RewardKind::StateAction => (dense_advantage_margins(mdp, pi, r), r.to_vec()),
    };
    let worst = min_margin(mdp, pi, &m);
    assert!(
        worst >= -acc * sc,
        "LP constraint m ≥ 0 violated: {worst:e}"
    );
    let eta = (-worst).max(0.0) * if kind == RewardKind::State { g } else { 1.0 };
    let (gap, bound) = q_gap(mdp, pi, rows);
    let tol = eta / (1.0 - g) + 2.0 * g * bound + 1e-12 * sc;
    assert!(
        gap <= tol,
        "π is not optimal for the LP's reward: Q gap {gap:e} > {tol:e}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(12), ..ProptestConfig::default() })]

    /// docs/theory.md §4.1 check 3 (`proofs/ng_russell.md`, Statement 4): the LP's reward satisfies all
    /// constraints and makes the given policy optimal, re-solved by policy iteration and
    /// compared through Q values ([`assert_lp_answer`]). The policy is optimal for a random
    /// state reward (so the feasible cone is not only the degenerate rewards); both backends,
    /// state and state-action rewards, λ ∈ {0, 0.05, 0.5}, R_max ∈ {1, 2.5}. The library's own
    /// re-solve check must agree. Accuracy: [`accuracy`] of each backend.
    #[test]
    fn lp_reward_makes_policy_optimal((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let pi = optimal_for(&mdp, &random_state_reward(n, seed));
        let expert = Policy::Deterministic(pi.clone());
        for backend in BACKENDS {
            for kind in [RewardKind::State, RewardKind::StateAction] {
                for (lambda, r_max) in [(0.0, 1.0), (0.05, 2.5), (0.5, 1.0)] {
                    let out = NgRussell::default().with_backend(backend).with_reward(kind).with_lambda(lambda)
                        .with_r_max(r_max).fit(&mdp, &expert).unwrap();
                    assert_lp_answer(&mdp, &pi, kind, out.reward_values(), r_max, accuracy(backend));
                    prop_assert!(out.resolve.optimal, "{backend:?} {kind:?} λ={lambda}: {:?}", out.resolve);
                    prop_assert_eq!(out.reward_values().len(), kind.len(&mdp));
                }
            }
        }
    }

    /// docs/theory.md §4.1 LP (`proofs/ng_russell.md`, Statement 4, "two formulations"): the paper's
    /// dense formulation and the value-variable formulation are the same LP in other
    /// variables, so their optimal values agree, and so do the two backends (the optimal
    /// *value* is unique even where the optimal reward is not). The objective of each answer
    /// is recomputed here (dense margins, ‖R‖₁); all four must agree with the microlp/paper
    /// one to 2·acc·(1 + n·R_max/(1−γ)), the scale of the objective.
    #[test]
    fn lp_formulations_and_backends_agree((n, k, g, seed) in garnet_params()) {
        let mdp = garnet(n, k, g, seed);
        let pi = optimal_for(&mdp, &random_state_reward(n, seed));
        let expert = Policy::Deterministic(pi.clone());
        for kind in [RewardKind::State, RewardKind::StateAction] {
            let lambda = 0.1;
            let objective = |r: &[f64]| -> f64 {
                let m = match kind {
                    RewardKind::State => dense_state_margins(&mdp, &pi, r),
                    RewardKind::StateAction => dense_advantage_margins(&mdp, &pi, r),
                };
                let mut total = 0.0;
                for s in 0..n {
                    let mins = mdp.rows_of(s).enumerate()
                        .filter(|&(a, _)| a != pi[s] as usize)
                        .map(|(_, row)| m[row]).fold(f64::INFINITY, f64::min);
                    total += mins;
                }
                total - lambda * l1(r)
            };
            let reference = NgRussell::default().with_backend(LpBackend::Microlp).with_reward(kind)
                .with_lambda(lambda).with_formulation(Formulation::Paper)
                .fit(&mdp, &expert).unwrap();
            let f0 = objective(reference.reward_values());
            prop_assert!((f0 - reference.objective).abs() <= 1e-9 * (1.0 + f0.abs()));
            for backend in BACKENDS {
                for formulation in [Formulation::Paper, Formulation::Values] {
                    let out = NgRussell::default().with_backend(backend).with_reward(kind).with_lambda(lambda)
                        .with_formulation(formulation).fit(&mdp, &expert).unwrap();
                    let f = objective(out.reward_values());
                    let tol = 2.0 * accuracy(backend) * (1.0 + n as f64 / (1.0 - g));
                    prop_assert!((f - f0).abs() <= tol,
                        "{backend:?} {formulation:?} {kind:?}: objective {f} vs {f0}");
                }
            }
        }
    }
}

/// docs/theory.md §4.1 check 4 (`proofs/ng_russell.md`, Statements 5–6): ‖R(λ)‖₁ is non-increasing in
/// λ, and R(λ) = 0 exactly beyond λ₀ while ‖R(λ)‖∞ = R_max below it. docs/theory.md only asserts that a
/// threshold exists; the proof gives `λ₀ = max{Σ_s min_a m(s,a) : m ≥ 0, ‖R‖₁ ≤ 1}` and the
/// bounds `λ₀ ≤ ‖Σ_s M_{s,a_s}‖∞ ≤ n/(1−γ)` (state rewards), the middle one computed here by
/// the test's own dense solves. λ₀ is found numerically by bisection on the LP
/// (‖R‖∞ ≥ R_max/2 means λ < λ₀), starting from [0, n/(1−γ)], and compared with the library's
/// threshold LP: the two agree to 1e-6 relative (near λ₀ the objective is
/// `(λ₀ − λ)‖R‖₁`, which the solver resolves only down to ≈ acc·scale). The sweep uses
/// 24 λ on [0, 1.2λ₀]. Monotonicity tolerance (proof of Statement 5 with ε-optimal answers):
/// `‖R(λ₂)‖₁ ≤ ‖R(λ₁)‖₁ + 2δ/(λ₂ − λ₁)` with δ = acc·(1 + n·R_max/(1−γ)) the objective
/// accuracy; the margin term `f` is non-increasing as well, `f₂ ≤ f₁ + δ + λ₁·2δ/(λ₂ − λ₁)`;
/// zero tolerance: ‖R‖₁ ≤ n·acc·R_max; R_max attained to acc relative.
#[test]
fn l1_norm_non_increasing_and_zero_past_threshold() {
    let mut cases: Vec<(Mdp, Vec<u32>)> = (0..4)
        .map(|i| {
            let m = garnet(
                [5, 8, 20, 8][i],
                2 + i % 2,
                [0.5, 0.9, 0.9, 0.99][i],
                40 + i as u64,
            );
            let pi = optimal_for(&m, &random_state_reward(m.n_states(), i as u64));
            (m, pi)
        })
        .collect();
    let grid = gridworld(5, 0.3);
    let gpi = optimal(&grid).policy;
    cases.push((grid, gpi));
    let r_max = 1.0;
    for (ci, (mdp, pi)) in cases.iter().enumerate() {
        let n = mdp.n_states() as f64;
        let g = mdp.discount();
        let expert = Policy::Deterministic(pi.clone());
        let a_priori = n / (1.0 - g);
        let sel = selection_bound(mdp, pi);
        assert!(
            sel <= a_priori * (1.0 + 1e-12),
            "case {ci}: selection bound {sel} > n/(1−γ)"
        );
        for backend in BACKENDS {
            let acc = accuracy(backend);
            let lp = NgRussell::default().with_backend(backend).with_r_max(r_max);
            let th = lp.threshold(mdp, &expert).unwrap();
            assert!((th.a_priori_bound - a_priori).abs() <= 1e-12 * a_priori);
            assert!(
                th.lambda0 > 0.0,
                "case {ci}: the expert has strict margins, λ₀ > 0"
            );
            assert!(
                th.lambda0 <= sel * (1.0 + 1e-9),
                "case {ci}: λ₀ {} > bound {sel}",
                th.lambda0
            );
            assert!((th.lambda0 - th.solver_objective).abs() <= acc * (1.0 + th.lambda0));
            // Bisection for the numerical threshold.
            let (mut lo, mut hi) = (0.0, a_priori);
            let r_hi = lp
                .with_lambda(hi)
                .fit(mdp, &expert)
                .unwrap()
                .reward_values()
                .to_vec();
            assert!(
                l1(&r_hi) <= n * acc * r_max,
                "case {ci}: R ≠ 0 at λ = n/(1−γ)"
            );
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                let r = lp
                    .with_lambda(mid)
                    .fit(mdp, &expert)
                    .unwrap()
                    .reward_values()
                    .to_vec();
                if linf(&r) >= 0.5 * r_max {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let numeric = 0.5 * (lo + hi);
            assert!(
                (numeric - th.lambda0).abs() <= 1e-6 * th.lambda0,
                "case {ci} {backend:?}: bisection λ₀ {numeric} vs LP λ₀ {}",
                th.lambda0
            );
            // Sweep.
            let lam0 = th.lambda0;
            let lambdas: Vec<f64> = (0..24).map(|i| 1.2 * lam0 * i as f64 / 23.0).collect();
            let delta = acc * (1.0 + n * r_max / (1.0 - g));
            let mut prev: Option<(f64, f64, f64)> = None;
            for &lambda in &lambdas {
                let out = lp.with_lambda(lambda).fit(mdp, &expert).unwrap();
                let norm = l1(out.reward_values());
                if let Some((pl, pn, pf)) = prev {
                    let tol = 2.0 * delta / (lambda - pl);
                    assert!(
                        norm <= pn + tol,
                        "case {ci} {backend:?}: ‖R‖₁ rose from {pn} to {norm} (λ {pl} → {lambda})"
                    );
                    // The margin term is non-increasing too: f₁ − f₂ ≥ λ₁(n₁ − n₂) − δ.
                    let ftol = delta + pl * tol;
                    assert!(
                        out.margin_term <= pf + ftol,
                        "case {ci} {backend:?}: margin term rose from {pf} to {}",
                        out.margin_term
                    );
                }
                if lambda > lam0 * (1.0 + 1e-6) {
                    assert!(
                        norm <= n * acc * r_max,
                        "case {ci}: R ≠ 0 at λ = {lambda} > λ₀"
                    );
                } else if lambda < lam0 * (1.0 - 1e-6) {
                    assert!(
                        linf(out.reward_values()) >= r_max * (1.0 - acc),
                        "case {ci}: ‖R‖∞ = {} < R_max below λ₀",
                        linf(out.reward_values())
                    );
                }
                prev = Some((lambda, norm, out.margin_term));
            }
        }
    }
}

/// docs/theory.md §4.1 "Family" (`proofs/ng_russell.md`, Tight example): on the paper's 5×5 gridworld
/// with the optimal policy of the goal reward, the LP's reward makes that policy optimal
/// (re-solved, [`assert_lp_answer`]) and peaks at the goal (top-right cell), as the paper's
/// Figure 1 shows (its right panel, λ = 1.05), for penalties λ ∈ {0.3, 0.5, 0.9}·λ₀ on both
/// backends; with state-action rewards too. Peak: the goal's reward is the strict maximum over
/// states. For small λ (≲ 0.1λ₀ on this grid) the box binds at several cells and the goal
/// ties with a neighbour at R_max, like the paper's noisy λ = 0 panel; that regime only gets
/// the optimality check.
#[test]
fn gridworld_reward_peaks_at_goal() {
    let grid = gridworld(5, 0.3);
    let n = grid.n_states();
    let goal = n - 1;
    let pi = optimal(&grid).policy;
    let expert = Policy::Deterministic(pi.clone());
    for backend in BACKENDS {
        let lam0 = NgRussell::default()
            .with_backend(backend)
            .threshold(&grid, &expert)
            .unwrap()
            .lambda0;
        for frac in [0.0, 0.1, 0.3, 0.5, 0.9] {
            let out = NgRussell::default()
                .with_backend(backend)
                .with_lambda(frac * lam0)
                .fit(&grid, &expert)
                .unwrap();
            assert_lp_answer(
                &grid,
                &pi,
                RewardKind::State,
                out.reward_values(),
                1.0,
                accuracy(backend),
            );
            let r = out.reward_values();
            if frac < 0.3 {
                continue;
            }
            for s in 0..goal {
                assert!(
                    r[goal] > r[s],
                    "{backend:?} λ = {frac}λ₀: R[{s}] = {} ≥ R[goal] = {}",
                    r[s],
                    r[goal]
                );
            }
        }
        let out = NgRussell::default()
            .with_backend(backend)
            .with_reward(RewardKind::StateAction)
            .with_lambda(0.5)
            .fit(&grid, &expert)
            .unwrap();
        assert_lp_answer(
            &grid,
            &pi,
            RewardKind::StateAction,
            out.reward_values(),
            1.0,
            accuracy(backend),
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Trajectory-based variant (§5 of the paper)
// ---------------------------------------------------------------------------------------------

/// The trajectory variant (`proofs/ng_russell.md`, "Trajectory variant") on the 5×5
/// gridworld with one-hot features and the expert's exact μ_E (the limit of many
/// demonstrations), both backends. Assertions: (1) every round's policy is optimal for that
/// round's w, hence at least as good under w as every policy found (J_w(π) = w·μ(π)):
/// `w_k·μ(π_{k+1}) ≥ w_k·μ(π_i) − tol`, tol = 2·(PI's certified bound + 1e-12·1/(1−γ) for
/// the occupancy solve)·max(1, ‖w‖₁); in particular J_{w_final}(final policy) ≥
/// J_{w_final}(first policy); (2) the best
/// match to μ_E over the policies found so far improves: the final `min_i ‖μ_E − μ(π_i)‖₂` is
/// below the initial random policy's distance (here by a factor > 2, a qualitative claim:
/// the paper reports convergence in a few iterations); (3) |w_j| ≤ 1; (4) the iteration
/// stops with no new policy or after N rounds, and round counts are consistent.
#[test]
fn trajectory_variant_improves_and_matches_expert_better() {
    let grid = gridworld(5, 0.3);
    let expert = Policy::Deterministic(optimal(&grid).policy);
    let mu_e = feature_expectations(&grid, &expert).unwrap();
    let phi = grid.features().unwrap().clone();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    for backend in BACKENDS {
        let out = NgRussellTrajectories::default()
            .with_max_iterations(40)
            .with_backend(backend)
            .fit(&grid, &mu_e)
            .unwrap();
        assert!(!out.rounds.is_empty());
        let new_count = out.rounds.iter().filter(|r| r.new_policy).count();
        assert_eq!(out.policies.len(), 1 + new_count);
        match out.termination {
            Termination::NoNewPolicy => assert!(!out.rounds.last().unwrap().new_policy),
            Termination::MaxIterations => assert_eq!(out.rounds.len(), 40),
            other => panic!("unexpected termination {other:?}"),
        }
        let scale = 1.0 / (1.0 - grid.discount());
        for (k, round) in out.rounds.iter().enumerate() {
            assert!(round.weights.iter().all(|w| w.abs() <= 1.0));
            let w = &round.weights;
            // Optimal for w_k: at least as good as every policy ever found.
            let chosen = dot(w, &out.feature_expectations[round.policy]);
            for (i, mu) in out.feature_expectations.iter().enumerate() {
                let tol = 2.0 * (round.planner_bound + 1e-12 * scale) * l1(w).max(1.0);
                assert!(
                    chosen >= dot(w, mu) - tol,
                    "{backend:?} round {k}: policy {i} beats the optimal one"
                );
            }
        }
        let w_final = out.reward.weights().unwrap();
        assert_eq!(
            out.reward.state_rewards().unwrap(),
            phi.linear(w_final),
            "the reward is w·φ"
        );
        assert_eq!(
            w_final,
            &out.rounds.last().unwrap().weights[..],
            "the last round's w"
        );
        let j = |i: usize| dot(w_final, &out.feature_expectations[i]);
        let last = out.rounds.last().unwrap().policy;
        assert!(
            j(last) >= j(0) - 1e-9 * scale,
            "{backend:?}: final policy worse than the first"
        );
        let first = out.distances[0];
        let best = out.distances.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(best < 0.5 * first, "{backend:?}: distance {first} → {best}");
        let mut running = f64::INFINITY;
        for &d in &out.distances {
            let next = running.min(d);
            assert!(next <= running);
            running = next;
        }
    }
}

/// The trajectory variant from *sampled* demonstrations (`proofs/ng_russell.md`, "Trajectory
/// variant"): μ̂_E is the empirical discounted feature sum of 300 expert trajectories of length
/// 80 from ρ (truncation γ⁸⁰ ≈ 2e-4 of the mass), drawn here with ChaCha8. The claim is
/// qualitative, as in the paper: the policy the method reports as closest to μ̂_E is also
/// closer to the *true* μ_E than the initial random policy, by a factor > 2. Also
/// `closest_policy` is the argmin of the reported distances.
#[test]
fn trajectory_variant_from_sampled_demonstrations() {
    let grid = gridworld(5, 0.3);
    let pi = optimal(&grid).policy;
    let expert = Policy::Deterministic(pi.clone());
    let mu_e = feature_expectations(&grid, &expert).unwrap();
    let g = grid.discount();
    let mut r = rng(7);
    let mut mu_hat = vec![0.0; grid.n_states()];
    let (n_traj, len) = (300, 80);
    for _ in 0..n_traj {
        let mut s = 0usize; // ρ = δ_0
        let mut w = 1.0;
        for _ in 0..len {
            mu_hat[s] += w / n_traj as f64; // one-hot φ(s)
            w *= g;
            let (ns, ps) = grid.successors(grid.row(s, pi[s] as usize));
            let u: f64 = r.random();
            let mut acc = 0.0;
            let mut next = ns[ns.len() - 1] as usize;
            for (&j, &p) in ns.iter().zip(ps) {
                acc += p;
                if u < acc {
                    next = j as usize;
                    break;
                }
            }
            s = next;
        }
    }
    let out = NgRussellTrajectories::default()
        .fit(&grid, &mu_hat)
        .unwrap();
    let dist = |mu: &[f64]| {
        mu.iter()
            .zip(&mu_e)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
    };
    let c = out.closest_policy;
    assert!(out.distances.iter().all(|&d| d >= out.distances[c]));
    let first = dist(&out.feature_expectations[0]);
    let best = dist(&out.feature_expectations[c]);
    assert!(best < 0.5 * first, "true distance {first} → {best}");
}

// ---------------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------------

/// docs/design.md "settings are checked before work starts" and issue 3 "rejects inconsistent
/// inputs": each bad input gives the typed error naming the setting or the state.
#[test]
fn bad_inputs_give_typed_errors() {
    let mdp = garnet(5, 2, 0.9, 1);
    let good = Policy::Deterministic(vec![0; 5]);
    let lp = NgRussell::default();
    // Settings.
    for (s, name) in [
        (lp.with_lambda(-1.0), "lambda"),
        (lp.with_lambda(f64::NAN), "lambda"),
        (lp.with_r_max(0.0), "r_max"),
        (lp.with_r_max(f64::INFINITY), "r_max"),
        (lp.with_clarabel_tolerance(0.0), "clarabel_tolerance"),
    ] {
        match s.fit(&mdp, &good) {
            Err(Error::Setting { name: n, .. }) => assert_eq!(n, name),
            other => panic!("expected a setting error for {name}, got {other:?}"),
        }
    }
    // Expert: non-deterministic, wrong length, action out of range.
    let mixed = Policy::uniform(&mdp);
    assert!(matches!(
        lp.fit(&mdp, &mixed),
        Err(Error::Policy(PolicyError::BadDistribution { state: 0, .. }))
    ));
    assert!(matches!(
        lp.fit(&mdp, &Policy::Deterministic(vec![0; 4])),
        Err(Error::Policy(PolicyError::Length {
            expected: 5,
            found: 4,
            ..
        }))
    ));
    assert!(matches!(
        lp.fit(&mdp, &Policy::Deterministic(vec![0, 0, 2, 0, 0])),
        Err(Error::Policy(PolicyError::ActionOutOfRange {
            state: 2,
            action: 2,
            ..
        }))
    ));
    // Expert from demonstrations that miss a state or disagree.
    assert!(matches!(
        expert_from_pairs(&mdp, [(0, 0), (1, 1), (2, 0), (3, 0)]),
        Err(Error::Policy(PolicyError::BadDistribution { state: 4, .. }))
    ));
    assert!(matches!(
        expert_from_pairs(&mdp, [(0, 0), (0, 1)]),
        Err(Error::Policy(PolicyError::BadDistribution { state: 0, .. }))
    ));
    // Reward of the wrong length or non-finite.
    assert!(matches!(
        characterise(&mdp, &good, RewardKind::State, &[0.0; 4]),
        Err(Error::Model(ModelError::Length {
            field: "reward",
            expected: 5,
            found: 4
        }))
    ));
    assert!(matches!(
        characterise(&mdp, &good, RewardKind::StateAction, &[0.0; 5]),
        Err(Error::Model(ModelError::Length {
            field: "reward",
            expected: 10,
            found: 5
        }))
    ));
    assert!(matches!(
        characterise(
            &mdp,
            &good,
            RewardKind::State,
            &[0.0, f64::NAN, 0.0, 0.0, 0.0]
        ),
        Err(Error::NonFinite { .. })
    ));
    // γ = 0 for state rewards; no discount below 1.
    let g0 = mdp.with_discount(0.0).unwrap();
    assert!(matches!(lp.fit(&g0, &good), Err(Error::Unsupported(_))));
    assert!(lp
        .with_reward(RewardKind::StateAction)
        .fit(&g0, &good)
        .is_ok());
    let fh = mdp
        .with_horizon(Some(3))
        .unwrap()
        .with_discount(1.0)
        .unwrap();
    assert!(matches!(lp.fit(&fh, &good), Err(Error::Unsupported(_))));
    // Trajectory variant.
    let grid = gridworld(3, 0.2);
    let t = NgRussellTrajectories::default();
    assert!(
        matches!(t.fit(&mdp, &[0.0; 5]), Err(Error::Unsupported(_))),
        "no features"
    );
    assert!(matches!(
        t.fit(&grid, &[0.0; 4]),
        Err(Error::Setting {
            name: "expert_feature_expectations",
            ..
        })
    ));
    let mut nan = vec![0.0; 9];
    nan[3] = f64::INFINITY;
    assert!(matches!(t.fit(&grid, &nan), Err(Error::NonFinite { .. })));
    let zero_it = NgRussellTrajectories::default().with_max_iterations(0);
    assert!(matches!(
        zero_it.fit(&grid, &[0.0; 9]),
        Err(Error::Setting {
            name: "max_iterations",
            ..
        })
    ));
    let concave = NgRussellTrajectories::default().with_penalty(0.5);
    assert!(matches!(
        concave.fit(&grid, &[0.0; 9]),
        Err(Error::Setting {
            name: "penalty",
            ..
        })
    ));
    let bad_start =
        NgRussellTrajectories::default().with_initial_policy(Policy::Deterministic(vec![7; 9]));
    assert!(matches!(
        bad_start.fit(&grid, &[0.0; 9]),
        Err(Error::Policy(_))
    ));
}

// ---------------------------------------------------------------------------------------------
// Timing (benchmark, not asserted): `cargo test --release --test theory_ng_russell -- --ignored
// --nocapture`
// ---------------------------------------------------------------------------------------------

/// Measures the Ng–Russell LP on a 10×10 slip gridworld (100 states, 4 actions; issue 3
/// target: under 1 s per backend). Prints, asserts nothing about time.
#[test]
#[ignore]
fn timing_ng_russell_lp_10x10() {
    let grid = gridworld(10, 0.3);
    let expert = Policy::Deterministic(optimal(&grid).policy);
    for formulation in [Formulation::Paper, Formulation::Values] {
        for backend in BACKENDS {
            for kind in [RewardKind::State, RewardKind::StateAction] {
                let mut times = Vec::new();
                let mut lp_times = Vec::new();
                let mut last = None;
                for _ in 0..5 {
                    let out = NgRussell::default()
                        .with_backend(backend)
                        .with_lambda(0.1)
                        .with_reward(kind)
                        .with_formulation(formulation)
                        .fit(&grid, &expert)
                        .unwrap();
                    times.push(out.elapsed.as_secs_f64());
                    lp_times.push(out.lp_elapsed.as_secs_f64());
                    last = Some(out);
                }
                times.sort_by(f64::total_cmp);
                lp_times.sort_by(f64::total_cmp);
                let out = last.unwrap();
                println!(
                    "{formulation:?} {backend:?} {kind:?}: LP {:.4}–{:.4} s, total {:.4}–{:.4} s (min–max of 5), size {:?}, iterations {}, optimal {}",
                    lp_times[0], lp_times[4], times[0], times[4], out.lp_size, out.iterations, out.resolve.optimal
                );
            }
        }
    }
}

/// Measures the worst solver errors over 300 Garnets (the evidence behind [`accuracy`]):
/// constraint violation relative to 1/(1−γ), objective error relative to 1 + n/(1−γ), λ₀
/// error relative to 1 + λ₀, re-solve Q gap relative to 1/(1−γ). Prints, asserts nothing.
#[test]
#[ignore]
fn measure_solver_accuracy() {
    let mut worst_viol = [0.0f64; 2];
    let mut worst_obj = [0.0f64; 2];
    let mut worst_l0 = [0.0f64; 2];
    let mut worst_rs = [0.0f64; 2];
    for seed in 0..300u64 {
        let n = [5, 8, 20][(seed % 3) as usize];
        let k = 2 + (seed / 3 % 2) as usize;
        let g = [0.5, 0.9, 0.99][(seed / 6 % 3) as usize];
        let mdp = garnet(n, k, g, seed);
        let pi = optimal_for(&mdp, &random_state_reward(n, seed));
        let expert = Policy::Deterministic(pi.clone());
        let sc = 1.0 / (1.0 - g);
        for kind in [RewardKind::State, RewardKind::StateAction] {
            let reference = NgRussell::default()
                .with_backend(LpBackend::Microlp)
                .with_reward(kind)
                .with_lambda(0.1)
                .with_formulation(Formulation::Paper)
                .fit(&mdp, &expert)
                .unwrap();
            for (bi, backend) in BACKENDS.iter().enumerate() {
                for formulation in [Formulation::Paper, Formulation::Values] {
                    let out = NgRussell::default()
                        .with_backend(*backend)
                        .with_reward(kind)
                        .with_lambda(0.1)
                        .with_formulation(formulation)
                        .fit(&mdp, &expert)
                        .unwrap();
                    let m = match kind {
                        RewardKind::State => dense_state_margins(&mdp, &pi, out.reward_values()),
                        RewardKind::StateAction => {
                            dense_advantage_margins(&mdp, &pi, out.reward_values())
                        }
                    };
                    worst_viol[bi] = worst_viol[bi].max(-min_margin(&mdp, &pi, &m) / sc);
                    worst_obj[bi] = worst_obj[bi].max(
                        (out.objective - reference.objective).abs() / (1.0 + n as f64 / (1.0 - g)),
                    );
                    worst_rs[bi] = worst_rs[bi].max(out.resolve.q_gap / sc);
                }
            }
        }
        for (bi, backend) in BACKENDS.iter().enumerate() {
            let a = NgRussell::default()
                .with_backend(*backend)
                .threshold(&mdp, &expert)
                .unwrap();
            let b = NgRussell::default()
                .with_backend(LpBackend::Microlp)
                .with_formulation(Formulation::Values)
                .threshold(&mdp, &expert)
                .unwrap();
            worst_l0[bi] = worst_l0[bi].max((a.lambda0 - b.lambda0).abs() / (1.0 + b.lambda0));
        }
    }
    println!("violation/sc {worst_viol:?}\nobjective rel {worst_obj:?}\nlambda0 rel {worst_l0:?}\nq_gap/sc {worst_rs:?}");
}

/// Issue 11: on a model with a horizon `T`, Ng–Russell from trajectories compares the
/// demonstrations' `T`-step estimate with the candidates' `T`-step feature expectations (it
/// used the infinite-horizon ones, a different quantity). Each returned `μ(π_i)` is checked
/// against a forward DP written here, `μ_T = Σ_{t<T} γ^t Σ_s d_t(s) φ(s)` with
/// `d_{t+1}(s') = Σ_s d_t(s) P(s'|s, π_i(s))`, to 1e-12 (sums of at most 4 terms ≤ 1).
#[test]
fn trajectory_variant_uses_horizon_feature_expectations() {
    let n = 6;
    let mdp = Garnet::new(n, 2, 3)
        .discount(0.9)
        .seed(11)
        .build()
        .unwrap()
        .with_features(Some(FeatureMap::one_hot_states(n)))
        .unwrap()
        .with_horizon(Some(4))
        .unwrap();
    let mu_t = |p: &Policy| -> Vec<f64> {
        let mut d = mdp.initial().to_vec();
        let (mut mu, mut w) = (vec![0.0; n], 1.0);
        for _ in 0..4 {
            let mut next = vec![0.0; n];
            for s in 0..n {
                mu[s] += w * d[s]; // one-hot φ(s)
                for (a, pa) in p.action_probs(&mdp, s).iter().enumerate() {
                    let (ns, ps) = mdp.successors(mdp.row(s, a));
                    for (&t, &q) in ns.iter().zip(ps) {
                        next[t as usize] += d[s] * pa * q;
                    }
                }
            }
            d = next;
            w *= 0.9;
        }
        mu
    };
    // An expert target: the T-step features of "always action 1".
    let expert = mu_t(&Policy::Deterministic(vec![1; n]));
    let out = NgRussellTrajectories::default().fit(&mdp, &expert).unwrap();
    assert_eq!(out.policies.len(), out.feature_expectations.len());
    for (p, mu) in out.policies.iter().zip(&out.feature_expectations) {
        for (a, b) in mu.iter().zip(mu_t(p)) {
            assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
        }
    }
    // T-step features sum to Σ_{t<4} 0.9^t = 3.439, not 1/(1 − 0.9) = 10.
    let total: f64 = out.feature_expectations[0].iter().sum();
    assert!((total - 3.439).abs() < 1e-12, "{total}");
}

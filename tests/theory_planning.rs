//! Theory checks for planning (docs/theory.md §1.1–1.6 and §1.10), each naming the `proofs/` file it
//! checks. Expected values come from closed forms or from an independent dense LU solve
//! (`faer`'s dense partial-pivoting LU on `I − γP_π`, written here without the library's sparse
//! code), never from the implementation's own output.

// The checks compare several per-state arrays entry by entry; indexing by state is clearer.
#![allow(clippy::needless_range_loop)]

use apprentice::envs::theory::{geometric_state, greedy_loss_pair, leak, pi_staircase};
use apprentice::envs::Garnet;
use apprentice::mdp::{Mdp, Policy, Rewards};
use apprentice::plan::bellman::{sup_norm, sweep};
use apprentice::plan::linear::LinearSolver;
use apprentice::plan::lp::{LinearProgramming, LpBackend};
use apprentice::plan::{
    certify, evaluate_policy, ModifiedPolicyIteration, PolicyEvaluation, PolicyIteration, Solution,
    StoppingRule, ValueIteration,
};
use faer::linalg::solvers::Solve;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Independent reference computations.

/// `V^π` by a dense LU of `I − γP_π`, assembled entry by entry from the raw successor lists.
fn dense_value(mdp: &Mdp, policy: &[u32]) -> Vec<f64> {
    let n = mdp.n_states();
    let g = mdp.discount();
    let mut a = faer::Mat::<f64>::zeros(n, n);
    let mut b = faer::Col::<f64>::zeros(n);
    for s in 0..n {
        a[(s, s)] += 1.0;
        let row = mdp.offsets()[s] + policy[s] as usize;
        let (ns, ps) = mdp.successors(row);
        for (&j, &p) in ns.iter().zip(ps) {
            a[(s, j as usize)] -= g * p;
        }
        b[s] = mdp.rewards()[row];
    }
    let x = a.partial_piv_lu().solve(&b);
    x.iter().copied().collect()
}

/// `Q(s,a)` by plain loops over the successor lists.
fn dense_q(mdp: &Mdp, v: &[f64]) -> Vec<f64> {
    (0..mdp.n_rows())
        .map(|row| {
            let (ns, ps) = mdp.successors(row);
            let e: f64 = ns.iter().zip(ps).map(|(&j, &p)| p * v[j as usize]).sum();
            mdp.rewards()[row] + mdp.discount() * e
        })
        .collect()
}

/// `(T v)(s)` by plain loops.
fn dense_t(mdp: &Mdp, v: &[f64]) -> Vec<f64> {
    let q = dense_q(mdp, v);
    (0..mdp.n_states())
        .map(|s| {
            q[mdp.rows_of(s)]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect()
}

/// `V*`: the value of the policy PI returns, computed by dense LU, *and checked optimal* by
/// verifying every Bellman inequality `Q(s,a) ≤ V(s)` with the dense Q (so the reference does not
/// trust the solver it checks).
fn v_star(mdp: &Mdp) -> Vec<f64> {
    let pi = PolicyIteration::default().solve(mdp).unwrap();
    let v = dense_value(mdp, &pi.policy);
    let q = dense_q(mdp, &v);
    let scale = scale(mdp);
    for s in 0..mdp.n_states() {
        for row in mdp.rows_of(s) {
            assert!(
                q[row] <= v[s] + 1e-11 * scale,
                "reference policy not optimal at state {s}"
            );
        }
    }
    v
}

/// `R_max/(1−γ)`, the natural scale of values (at least 1).
fn scale(mdp: &Mdp) -> f64 {
    (mdp.reward_scale() / (1.0 - mdp.discount())).max(1.0)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Garnet family P3 (docs/theory.md §6): n ∈ {5, 8, 20}, k ∈ {2, 3}, b = 3, γ ∈ {0.5, 0.9, 0.99}.
fn garnet() -> impl Strategy<Value = Mdp> {
    (
        prop::sample::select(vec![5usize, 8, 20]),
        prop::sample::select(vec![2usize, 3]),
        prop::sample::select(vec![0.5f64, 0.9, 0.99]),
        any::<u64>(),
    )
        .prop_map(|(n, k, g, seed)| Garnet::new(n, k, 3).discount(g).seed(seed).build().unwrap())
}

fn random_values(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n)
        .map(|_| scale * (2.0 * rng.random::<f64>() - 1.0))
        .collect()
}

fn random_stochastic_policy(rng: &mut ChaCha8Rng, mdp: &Mdp) -> Policy {
    let mut p = Vec::with_capacity(mdp.n_rows());
    for s in 0..mdp.n_states() {
        let w: Vec<f64> = (0..mdp.n_actions(s))
            .map(|_| rng.random::<f64>() + 1e-3)
            .collect();
        let t: f64 = w.iter().sum();
        p.extend(w.iter().map(|x| x / t));
    }
    Policy::stochastic(mdp, p).unwrap()
}

/// 24 cases per property, or `PROPTEST_CASES` when it is set.
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24);
    ProptestConfig {
        cases,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §1.1 Contraction (proofs/bellman_contraction.md)

proptest! {
    #![proptest_config(config())]

    /// docs/theory.md §1.1: `‖TV − TU‖∞ ≤ γ‖V − U‖∞` and the same for `T_π` (random stochastic π), plus
    /// monotonicity `V ≤ U ⇒ TV ≤ TU`. Tolerance 1e-12·scale covers rounding of the sums.
    #[test]
    fn bellman_operator_is_sup_norm_contraction(mdp in garnet(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = mdp.n_states();
        let sc = scale(&mdp);
        let v = random_values(&mut rng, n, sc);
        let u = random_values(&mut rng, n, sc);
        let g = mdp.discount();
        let (tv, tu) = (dense_t(&mdp, &v), dense_t(&mdp, &u));
        prop_assert!(max_abs_diff(&tv, &tu) <= g * max_abs_diff(&v, &u) + 1e-12 * sc);
        let pi = random_stochastic_policy(&mut rng, &mdp);
        let (mut tpv, mut tpu) = (vec![0.0; n], vec![0.0; n]);
        pi.apply_bellman(&mdp, &v, &mut tpv);
        pi.apply_bellman(&mdp, &u, &mut tpu);
        prop_assert!(max_abs_diff(&tpv, &tpu) <= g * max_abs_diff(&v, &u) + 1e-12 * sc);
        // Monotonicity with W = max(V, U) ≥ V.
        let w: Vec<f64> = v.iter().zip(&u).map(|(a, b)| a.max(*b)).collect();
        let tw = dense_t(&mdp, &w);
        for s in 0..n {
            prop_assert!(tv[s] <= tw[s] + 1e-12 * sc);
        }
        // The library's parallel sweep computes the same operator.
        let (mut out, mut pol) = (vec![0.0; n], vec![0u32; n]);
        sweep(&mdp, &v, &mut out, &mut pol);
        prop_assert!(max_abs_diff(&out, &tv) <= 1e-12 * sc);
    }

    /// docs/theory.md §1.1 tightness: for `U = V + c·1`, `TU − TV = γc·1` (shift equivariance), so the
    /// contraction inequality holds with equality. Tolerance 1e-12·scale for rounding.
    #[test]
    fn contraction_is_tight_for_constant_shift(mdp in garnet(), seed in any::<u64>(), c in -5.0f64..5.0) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sc = scale(&mdp);
        let v = random_values(&mut rng, mdp.n_states(), sc);
        let u: Vec<f64> = v.iter().map(|x| x + c).collect();
        let (tv, tu) = (dense_t(&mdp, &v), dense_t(&mdp, &u));
        let g = mdp.discount();
        for s in 0..mdp.n_states() {
            prop_assert!((tu[s] - tv[s] - g * c).abs() <= 1e-12 * sc);
        }
        prop_assert!((max_abs_diff(&tv, &tu) - g * c.abs()).abs() <= 1e-12 * sc);
    }

    /// docs/theory.md §1.3(b) (proofs/greedy_policy_loss.md): for any V with `δ = ‖TV − V‖`, the greedy policy
    /// satisfies `‖V* − V^π‖ ≤ 2γδ/(1−γ)`. V* and V^π by dense LU.
    #[test]
    fn bellman_residual_greedy_loss_bound(mdp in garnet(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sc = scale(&mdp);
        let vs = v_star(&mdp);
        // Values near V* (so the bound is informative) and far from it.
        for spread in [1e-3, 1e-1, 1.0] {
            let v: Vec<f64> = vs.iter().map(|x| x + spread * sc * (2.0 * rng.random::<f64>() - 1.0)).collect();
            let tv = dense_t(&mdp, &v);
            let delta = max_abs_diff(&tv, &v);
            let b = certify(&mdp, &v).unwrap();
            let vpi = dense_value(&mdp, &b.policy);
            let g = mdp.discount();
            let loss = vs.iter().zip(&vpi).map(|(a, b)| a - b).fold(0.0, f64::max);
            prop_assert!(loss <= 2.0 * g * delta / (1.0 - g) + 1e-10 * sc);
        }
    }

    /// docs/theory.md §1.4 (proofs/macqueen_bounds.md): at every sweep of VI from 0, with `Δ_k = T V_k − V_k`,
    /// `L_k ≤ V^{π_{V_k}} ≤ V* ≤ U_k` componentwise, and the width `U_k − L_k = γ/(1−γ)·sp(Δ_k)`
    /// never grows by more than γ per sweep (span contraction, κ ≤ 1). V*, V^π by dense LU;
    /// tolerance 1e-10·scale.
    #[test]
    fn macqueen_bounds_bracket_v_star_every_sweep(mdp in garnet()) {
        let n = mdp.n_states();
        let g = mdp.discount();
        let c = g / (1.0 - g);
        let sc = scale(&mdp);
        let vs = v_star(&mdp);
        let mut v = vec![0.0; n];
        let (mut w, mut pol) = (vec![0.0; n], vec![0u32; n]);
        let mut last_span = f64::INFINITY;
        for _ in 0..60 {
            let st = sweep(&mdp, &v, &mut w, &mut pol);
            let vpi = dense_value(&mdp, &pol);
            for s in 0..n {
                let (l, u) = (w[s] + c * st.min_delta, w[s] + c * st.max_delta);
                prop_assert!(l <= vpi[s] + 1e-10 * sc);
                prop_assert!(vpi[s] <= vs[s] + 1e-10 * sc);
                prop_assert!(vs[s] <= u + 1e-10 * sc);
            }
            prop_assert!(st.span() <= g * last_span + 1e-12 * sc);
            last_span = st.span();
            std::mem::swap(&mut v, &mut w);
        }
    }

    /// docs/theory.md §1.4 check 3: since `sp ≤ 2‖·‖`, the span rule (half-width `c·sp(Δ)/2 ≤ ε`) fires no later
    /// than the sup-norm rule (`c‖Δ‖ ≤ ε`) at the same ε.
    #[test]
    fn span_rule_fires_no_later_than_sup_norm_rule(mdp in garnet()) {
        let tol = 1e-6 * scale(&mdp);
        let span = ValueIteration::default().with_tolerance(tol).solve(&mdp).unwrap();
        let sup = ValueIteration::default().with_tolerance(tol).with_stopping(StoppingRule::SupNorm).solve(&mdp).unwrap();
        prop_assert!(span.iterations <= sup.iterations);
    }

    /// The reported bounds of every solver are true (proofs/macqueen_bounds.md,
    /// proofs/value_iteration_error.md): `|values − V*| ≤ bound`, `lower ≤ V* ≤ upper`, and the
    /// greedy policy's loss `‖V* − V^π‖ ≤ policy_loss_bound` — also when VI is stopped early by an
    /// iteration limit. V* by dense LU with verified optimality; slack 1e-11·scale is the dense
    /// reference's own rounding.
    #[test]
    fn certified_bound_never_lies(mdp in garnet(), limit in 1usize..30) {
        let vs = v_star(&mdp);
        let sc = scale(&mdp);
        let sols: Vec<Solution> = vec![
            ValueIteration::default().solve(&mdp).unwrap(),
            ValueIteration::default().with_stopping(StoppingRule::SupNorm).solve(&mdp).unwrap(),
            ValueIteration::default().with_max_iterations(limit).solve(&mdp).unwrap(),
            ValueIteration::gauss_seidel().solve(&mdp).unwrap(),
            ValueIteration::gauss_seidel().with_max_iterations(limit).solve(&mdp).unwrap(),
            PolicyIteration::default().solve(&mdp).unwrap(),
            ModifiedPolicyIteration::default().with_sweeps(5).solve(&mdp).unwrap(),
            ModifiedPolicyIteration::default().with_sweeps(3).with_max_iterations(limit).solve(&mdp).unwrap(),
        ];
        for sol in sols {
            let vpi = dense_value(&mdp, &sol.policy);
            for s in 0..mdp.n_states() {
                prop_assert!((sol.values[s] - vs[s]).abs() <= sol.bound + 1e-11 * sc, "{}: value bound", sol.method);
                prop_assert!(sol.lower[s] <= vs[s] + 1e-11 * sc && vs[s] <= sol.upper[s] + 1e-11 * sc, "{}: bracket", sol.method);
                prop_assert!(vs[s] - vpi[s] <= sol.policy_loss_bound + 1e-11 * sc, "{}: policy loss", sol.method);
            }
        }
    }

    /// docs/theory.md §1.2 for Gauss–Seidel (proofs/value_iteration_error.md): the GS operator is a
    /// γ-contraction with fixed point V*, so the a posteriori bound certifies the answer; the
    /// solution is within its bound of the dense-LU V*, below the requested tolerance.
    #[test]
    fn gauss_seidel_bound_holds(mdp in garnet()) {
        let vs = v_star(&mdp);
        let sc = scale(&mdp);
        let tol = 1e-7 * sc;
        let sol = ValueIteration::gauss_seidel().with_tolerance(tol)
            .with_stopping(StoppingRule::SupNorm).solve(&mdp).unwrap();
        prop_assert!(sol.bound <= tol);
        prop_assert!(max_abs_diff(&sol.values, &vs) <= sol.bound + 1e-11 * sc);
    }

    /// Exact policy evaluation (proofs/policy_evaluation.md): with LU and with BiCGSTAB the
    /// answer is within its reported bound `residual/(1−γ)` of the dense-LU `V^π`, and the bound
    /// meets the target `1e-12·max(R_max,1)/(1−γ)` (plus rounding allowance).
    #[test]
    fn policy_evaluation_bound_holds_lu_and_krylov(mdp in garnet(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pi = random_stochastic_policy(&mut rng, &mdp);
        let sc = scale(&mdp);
        // Reference: dense LU on the mixed matrix P_π, built from the policy's probabilities.
        let n = mdp.n_states();
        let g = mdp.discount();
        let mut a = faer::Mat::<f64>::identity(n, n);
        let mut b = faer::Col::<f64>::zeros(n);
        for s in 0..n {
            for row in mdp.rows_of(s) {
                let p = pi.prob(&mdp, s, row - mdp.offsets()[s]);
                b[s] += p * mdp.rewards()[row];
                let (ns, ps) = mdp.successors(row);
                for (&j, &q) in ns.iter().zip(ps) {
                    a[(s, j as usize)] -= g * p * q;
                }
            }
        }
        let reference: Vec<f64> = a.partial_piv_lu().solve(&b).iter().copied().collect();
        for solver in [LinearSolver::Lu, LinearSolver::Krylov] {
            let ev = PolicyEvaluation::default().with_solver(solver).solve(&mdp, &pi).unwrap();
            prop_assert_eq!(ev.solver, solver);
            prop_assert!(max_abs_diff(&ev.values, &reference) <= ev.bound + 1e-12 * sc);
            prop_assert!(ev.bound <= 1e-11 * sc);
        }
    }

    /// docs/theory.md §1.5 (proofs/policy_iteration.md): `V^{π_{k+1}} ≥ T V^{π_k} ≥ V^{π_k}` componentwise along
    /// the whole PI trace (T from dense loops; tolerance 1e-10·scale for the evaluations' error).
    #[test]
    fn policy_iteration_is_monotone(mdp in garnet(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start: Vec<u32> = (0..mdp.n_states()).map(|s| rng.random_range(0..mdp.n_actions(s)) as u32).collect();
        let sc = scale(&mdp);
        let pi = PolicyIteration::default().with_initial_policy(start);
        let (_, trace) = pi.solve_traced(&mdp, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
        for k in 0..trace.values.len() - 1 {
            let tv = dense_t(&mdp, &trace.values[k]);
            for s in 0..mdp.n_states() {
                prop_assert!(trace.values[k + 1][s] + 1e-10 * sc >= tv[s]);
                prop_assert!(tv[s] + 1e-10 * sc >= trace.values[k][s]);
            }
        }
    }

    /// docs/theory.md §1.5: the number of improvement steps is at most Scherrer's explicit bound
    /// `(m − n)·⌈(1/(1−γ)) ln(1/(1−γ))⌉` (at least 1 factor, since the ceiling of a positive
    /// number is ≥ 1), from any starting policy.
    #[test]
    fn policy_iteration_within_scherrer_bound(mdp in garnet(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let start: Vec<u32> = (0..mdp.n_states()).map(|s| rng.random_range(0..mdp.n_actions(s)) as u32).collect();
        let g = mdp.discount();
        let factor = ((1.0 / (1.0 - g)) * (1.0 / (1.0 - g)).ln()).ceil().max(1.0);
        let bound = (mdp.n_rows() - mdp.n_states()) as f64 * factor;
        let sol = PolicyIteration::default().with_initial_policy(start).solve(&mdp).unwrap();
        prop_assert!(sol.iterations as f64 <= bound);
    }

    /// docs/theory.md §1.6 (proofs/modified_policy_iteration.md): from `u_0 = (min r/(1−γ))·1`,
    /// `T^k u_0 ≤ u_k ≤ V^{π_k} ≤ V*` and `T u_k ≥ u_k` for m ∈ {1, 2, 5, 50}. `T^k u_0` by dense
    /// loops, V^{π_k} and V* by dense LU; tolerance 1e-10·scale.
    #[test]
    fn mpi_sandwich_holds_every_iteration(mdp in garnet()) {
        let sc = scale(&mdp);
        let vs = v_star(&mdp);
        for m in [1usize, 2, 5, 50] {
            let mpi = ModifiedPolicyIteration::default().with_sweeps(m).with_tolerance(1e-9 * sc);
            let (_, trace) = mpi.solve_traced(&mdp, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
            let mut tk = trace.values[0].clone();
            for k in 0..trace.values.len() {
                let u = &trace.values[k];
                let tu = dense_t(&mdp, u);
                for s in 0..mdp.n_states() {
                    prop_assert!(tk[s] <= u[s] + 1e-10 * sc, "T^k u0 ≤ u_k (m = {m}, k = {k})");
                    prop_assert!(u[s] <= vs[s] + 1e-10 * sc, "u_k ≤ V* (m = {m}, k = {k})");
                    prop_assert!(tu[s] + 1e-10 * sc >= u[s], "T u_k ≥ u_k (m = {m}, k = {k})");
                }
                if k >= 1 {
                    let vpi = dense_value(&mdp, &trace.policies[k - 1]);
                    for s in 0..mdp.n_states() {
                        prop_assert!(u[s] <= vpi[s] + 1e-10 * sc, "u_k ≤ V^π_k (m = {m}, k = {k})");
                        prop_assert!(vpi[s] <= vs[s] + 1e-10 * sc);
                    }
                }
                tk = dense_t(&mdp, &tk);
            }
        }
    }

    /// docs/theory.md §1.6: MPI with m = 1 is value iteration, bit for bit, from the same start with the same
    /// stopping rule (identical values, policy and iteration count).
    #[test]
    fn mpi_with_one_sweep_is_value_iteration(mdp in garnet()) {
        let u0 = vec![0.25; mdp.n_states()];
        let vi = ValueIteration::default().with_initial_values(u0.clone()).solve(&mdp).unwrap();
        let mpi = ModifiedPolicyIteration::default().with_sweeps(1).with_initial_values(u0).solve(&mdp).unwrap();
        prop_assert_eq!(vi.iterations, mpi.iterations);
        prop_assert_eq!(&vi.policy, &mpi.policy);
        for (a, b) in vi.values.iter().zip(&mpi.values) {
            prop_assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    /// docs/theory.md §1.10 (proofs/simulation_lemma.md): for a perturbed model M̂ (same support, perturbed
    /// probabilities and rewards) and a random deterministic π, the identity
    /// `V_M − V_M̂ = (I − γP̂_π)⁻¹[(r_π − r̂_π) + γ(P_π − P̂_π)V_M]` holds to 1e-9·scale (both
    /// sides by dense LU) and `‖V_M − V_M̂‖ ≤ [ε_r + γ ε_P sp(V_M)/2]/(1−γ)`.
    #[test]
    fn simulation_lemma_identity_and_bound(mdp in garnet(), seed in any::<u64>(), size in 0.0f64..0.3) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = mdp.n_states();
        let g = mdp.discount();
        let sc = scale(&mdp);
        // M̂: mix each row with a random distribution on its support; shift rewards.
        let mut rows = Vec::new();
        let mut rewards = Vec::new();
        for row in 0..mdp.n_rows() {
            let (ns, ps) = mdp.successors(row);
            let w: Vec<f64> = ps.iter().map(|_| rng.random::<f64>() + 1e-3).collect();
            let t: f64 = w.iter().sum();
            rows.push(ns.iter().zip(ps).zip(&w).map(|((&j, &p), &wi)| (j as usize, (1.0 - size) * p + size * wi / t)).collect::<Vec<_>>());
            rewards.push(mdp.rewards()[row] + size * (2.0 * rng.random::<f64>() - 1.0));
        }
        let hat = Mdp::builder(n, mdp.n_actions(0)).transitions_rows(rows).rewards(Rewards::PerRow(rewards)).discount(g).build().unwrap();
        let pi: Vec<u32> = (0..n).map(|s| rng.random_range(0..mdp.n_actions(s)) as u32).collect();
        let (v, vh) = (dense_value(&mdp, &pi), dense_value(&hat, &pi));
        // Right-hand side of the identity.
        let mut a = faer::Mat::<f64>::identity(n, n);
        let mut rhs = faer::Col::<f64>::zeros(n);
        let (mut eps_r, mut eps_p) = (0.0f64, 0.0f64);
        for s in 0..n {
            let row = mdp.row(s, pi[s] as usize);
            let (ns, ps) = mdp.successors(row);
            let (nh, ph) = hat.successors(row);
            prop_assert_eq!(ns, nh);
            let mut term = mdp.rewards()[row] - hat.rewards()[row];
            for k in 0..ns.len() {
                a[(s, nh[k] as usize)] -= g * ph[k];
                term += g * (ps[k] - ph[k]) * v[ns[k] as usize];
            }
            rhs[s] = term;
        }
        for row in 0..mdp.n_rows() {
            eps_r = eps_r.max((mdp.rewards()[row] - hat.rewards()[row]).abs());
            let (ps, ph) = (mdp.successors(row).1, hat.successors(row).1);
            eps_p = eps_p.max(ps.iter().zip(ph).map(|(x, y)| (x - y).abs()).sum());
        }
        let diff: Vec<f64> = a.partial_piv_lu().solve(&rhs).iter().copied().collect();
        for s in 0..n {
            prop_assert!((v[s] - vh[s] - diff[s]).abs() <= 1e-9 * sc);
        }
        let span = v.iter().copied().fold(f64::NEG_INFINITY, f64::max) - v.iter().copied().fold(f64::INFINITY, f64::min);
        let bound = (eps_r + g * eps_p * span / 2.0) / (1.0 - g);
        prop_assert!(max_abs_diff(&v, &vh) <= bound + 1e-9 * sc);
    }
}

// ---------------------------------------------------------------------------------------------
// Named families.

/// docs/theory.md §1.1 pitfall (proofs/bellman_contraction.md): T is not a γ-contraction in ℓ2. Both states of
/// a one-action model move to state 0, rewards 0; with `x = V − U = (1, 0)`,
/// `TV − TU = γPx = (γ, γ)`, whose ℓ2 norm `γ√2 > 1 = ‖x‖₂` for γ = 0.9 > 1/√2, while the
/// sup-norm contraction still holds.
#[test]
fn l2_is_not_a_contraction_counterexample() {
    let g = 0.9;
    let mdp = Mdp::builder(2, 1)
        .transition(0, 0, 0, 1.0)
        .transition(1, 0, 0, 1.0)
        .rewards(Rewards::PerRow(vec![0.0, 0.0]))
        .discount(g)
        .build()
        .unwrap();
    let (v, u) = ([1.0, 0.0], [0.0, 0.0]);
    let (tv, tu) = (dense_t(&mdp, &v), dense_t(&mdp, &u));
    let l2 = |x: &[f64]| x.iter().map(|a| a * a).sum::<f64>().sqrt();
    let d: Vec<f64> = tv.iter().zip(&tu).map(|(a, b)| a - b).collect();
    assert!((l2(&d) - g * 2f64.sqrt()).abs() < 1e-15);
    assert!(l2(&d) > l2(&[1.0, 0.0]), "ℓ2 distance grew: no contraction");
    assert!(
        sup_norm(&d) <= g * 1.0 + 1e-15,
        "sup-norm contraction still holds"
    );
}

/// docs/theory.md §1.2 on P1 (proofs/value_iteration_error.md): from V_0 = 0, `V_k = (1−γ^k)/(1−γ)` and both
/// the a priori bound `γ^k‖V_1 − V_0‖/(1−γ)` and the a posteriori bound
/// `γ/(1−γ)‖V_k − V_{k−1}‖` equal the true error `γ^k/(1−γ)` for every k (tolerance 1e-12 of
/// the value scale 1/(1−γ)).
#[test]
fn geometric_state_bounds_are_equalities() {
    for g in [0.5, 0.9, 0.99] {
        let mdp = geometric_state(g).unwrap();
        let vs = 1.0 / (1.0 - g);
        let mut v = vec![0.0];
        let (mut w, mut pol) = (vec![0.0], vec![0u32]);
        let tol = 1e-12 / (1.0 - g);
        for k in 1..=200 {
            sweep(&mdp, &v, &mut w, &mut pol);
            let closed = (1.0 - g.powi(k)) / (1.0 - g);
            assert!((w[0] - closed).abs() <= tol, "V_k closed form at k = {k}");
            let err = (w[0] - vs).abs();
            let a_priori = g.powi(k) * 1.0 / (1.0 - g);
            let a_posteriori = g / (1.0 - g) * (w[0] - v[0]).abs();
            assert!(
                (err - a_priori).abs() <= tol,
                "a priori equality at k = {k}"
            );
            assert!(
                (err - a_posteriori).abs() <= tol,
                "a posteriori equality at k = {k}"
            );
            v[0] = w[0];
        }
    }
}

/// docs/theory.md §1.2 scaling on P1 (ε = 1e-4, so the bound's rounding allowance, ≈3e-9 at γ = 0.999, moves
/// the count by < 0.03 sweeps): under the sup-norm rule at tolerance ε, VI stops at exactly
/// `k* = ⌈ln(ε(1−γ)) / ln γ⌉` sweeps (the a posteriori bound after k sweeps is `γ^k/(1−γ)`), and
/// the count grows like `ln(1/(ε(1−γ)))/(1−γ)`: the log-log slope of k against 1/(1−γ) between
/// γ = 0.9, 0.99 and 0.999 lies in [1, 1.1] (1 plus the slowly growing log factor).
#[test]
fn vi_iterations_scale_with_effective_horizon() {
    let eps = 1e-4;
    let mut counts = Vec::new();
    for g in [0.9f64, 0.99, 0.999] {
        let mdp = geometric_state(g).unwrap();
        let sol = ValueIteration::default()
            .with_tolerance(eps)
            .with_stopping(StoppingRule::SupNorm)
            .solve(&mdp)
            .unwrap();
        let predicted = ((eps * (1.0 - g)).ln() / g.ln()).ceil() as usize;
        assert!(
            sol.iterations.abs_diff(predicted) <= 1,
            "γ = {g}: {} vs {predicted}",
            sol.iterations
        );
        counts.push((1.0 / (1.0 - g), sol.iterations as f64));
    }
    for w in counts.windows(2) {
        let slope = (w[1].1 / w[0].1).ln() / (w[1].0 / w[0].0).ln();
        assert!((1.0..=1.1).contains(&slope), "slope {slope}");
    }
}

/// docs/theory.md §1.3(a) on P2 (proofs/greedy_policy_loss.md) with γ = 0.5, ε = 0.25 (all numbers exact in
/// binary): V* = (γ·2ε/(1−γ), 2ε/(1−γ)) = (0.5, 1); V = V* + ε(1, −1) = (0.75, 0.75) makes "stay"
/// and "go" tie at x; the lowest index ("stay") is chosen and earns 0, so the loss is exactly
/// `2γε/(1−γ) = 0.5` with ‖V − V*‖ = ε.
#[test]
fn greedy_loss_bound_attained_on_two_state_family() {
    let (g, eps) = (0.5, 0.25);
    let mdp = greedy_loss_pair(g, eps).unwrap();
    let v = [0.75, 0.75];
    let b = certify(&mdp, &v).unwrap();
    assert_eq!(b.policy[0], 0, "tie breaks to the lowest action (stay)");
    let vpi = dense_value(&mdp, &b.policy);
    let vs = dense_value(&mdp, &[1, 0]);
    assert_eq!(vs, vec![0.5, 1.0]);
    assert_eq!(vpi[0], 0.0);
    assert_eq!(vs[0] - vpi[0], 2.0 * g * eps / (1.0 - g));
    // The library's own policy-loss bound covers it.
    assert!(vs[0] - vpi[0] <= b.policy_loss_bound);
}

/// docs/theory.md §1.3(c) (proofs/greedy_policy_loss.md): run VI on Garnet models until
/// `‖V_{k+1} − V_k‖ < ε(1−γ)/(2γ)`; then the greedy π w.r.t. V_{k+1} is ε-optimal,
/// `‖V_{k+1} − V*‖ < ε/2`, `‖V^π − V_{k+1}‖ < ε/2`, and the sharper `‖V* − V^π‖ ≤ 2γ²δ/(1−γ)`.
/// V* and V^π by dense LU (tolerance 1e-11·scale for their rounding).
#[test]
fn puterman_stopping_rule_delivers_its_bounds() {
    for (seed, g) in [(1u64, 0.5), (2, 0.9), (3, 0.99), (4, 0.9)] {
        let mdp = Garnet::new(30, 3, 3)
            .discount(g)
            .seed(seed)
            .build()
            .unwrap();
        let sc = scale(&mdp);
        let eps = 1e-4 * sc;
        let vs = v_star(&mdp);
        let n = mdp.n_states();
        let mut v = vec![0.0; n];
        let (mut w, mut pol) = (vec![0.0; n], vec![0u32; n]);
        loop {
            sweep(&mdp, &v, &mut w, &mut pol);
            let delta = max_abs_diff(&w, &v);
            std::mem::swap(&mut v, &mut w);
            if delta < eps * (1.0 - g) / (2.0 * g) {
                // v = V_{k+1}; greedy w.r.t. it:
                let pi = certify(&mdp, &v).unwrap().policy;
                let vpi = dense_value(&mdp, &pi);
                let t = 1e-11 * sc;
                assert!(max_abs_diff(&v, &vs) < eps / 2.0 + t);
                assert!(max_abs_diff(&vpi, &v) < eps / 2.0 + t);
                assert!(max_abs_diff(&vs, &vpi) <= eps + t);
                assert!(max_abs_diff(&vs, &vpi) <= 2.0 * g * g * delta / (1.0 - g) + t);
                break;
            }
        }
    }
}

/// docs/theory.md §1.4 on P1: Δ = T V − V is constant, so one sweep from V_0 = 0 gives
/// `L = U = V* = 1/(1−γ)` (up to rounding of `1 + γ/(1−γ)`), and `certify` reports a bound of
/// (essentially) zero.
#[test]
fn macqueen_bounds_collapse_on_geometric_state() {
    for g in [0.5, 0.9, 0.99] {
        let mdp = geometric_state(g).unwrap();
        let b = certify(&mdp, &[0.0]).unwrap();
        let vs = 1.0 / (1.0 - g);
        let tol = 1e-13 * vs;
        assert!((b.lower[0] - vs).abs() <= tol && (b.upper[0] - vs).abs() <= tol);
        let sol = ValueIteration::default().solve(&mdp).unwrap();
        assert_eq!(sol.iterations, 1, "the span rule fires after one sweep");
        assert!((sol.values[0] - vs).abs() <= tol);
    }
}

/// docs/theory.md §1.5 on P4 (proofs/policy_iteration.md): from "quit everywhere", Howard's PI switches
/// exactly one state per step (the one next to the switched block) and makes exactly n changes,
/// for n = 3…20 and γ ∈ {0.4, 0.9}. For γ = 0.4, ⌈(1/(1−γ)) ln(1/(1−γ))⌉ = 1, so Scherrer's
/// explicit bound (m − n)·1 = n is attained.
#[test]
fn staircase_takes_exactly_n_improvements() {
    for g in [0.4, 0.9] {
        for n in 3..=20 {
            let (mdp, quit) = pi_staircase(n, g).unwrap();
            let pi = PolicyIteration::default().with_initial_policy(quit);
            let (sol, trace) = pi
                .solve_traced(&mdp, &mut |_| std::ops::ControlFlow::Continue(()))
                .unwrap();
            assert_eq!(sol.iterations, n, "γ = {g}, n = {n}");
            assert!(trace.switched.iter().all(|&k| k == 1));
            let factor = ((1.0 / (1.0 - g)) * (1.0 / (1.0 - g)).ln()).ceil();
            let bound = (mdp.n_rows() - mdp.n_states()) as f64 * factor;
            assert!(sol.iterations as f64 <= bound);
            if g == 0.4 {
                assert_eq!(bound, n as f64, "bound attained");
            }
            // Optimal: go right everywhere.
            assert!(sol.policy[..n].iter().all(|&a| a == 0));
        }
    }
}

/// docs/theory.md §1.10 on P5 (proofs/simulation_lemma.md): the exact gap `V_M(g) − V_M̂(g)` equals
/// `γη/((1−γ)(1−γ+γη))` (closed form from the 2-state linear system), the bound with
/// ε_P = 2η, sp(V_M) = 1/(1−γ) is `γη/(1−γ)²`, their ratio is `(1−γ)/(1−γ+γη)` (0.9991 at γ = 0.9,
/// η = 1e-4), and at η ≪ 1−γ the gap grows with slope 2 in 1/(1−γ) (log-log between γ = 0.99
/// and 0.999 at η = 1e-8, within 0.01 of 2).
#[test]
fn leak_family_ratio_tends_to_one() {
    let gap_of = |g: f64, eta: f64| {
        let m = leak(g, 0.0).unwrap();
        let h = leak(g, eta).unwrap();
        let e = evaluate_policy(&m, &Policy::Deterministic(vec![0, 0]))
            .unwrap()
            .values;
        let f = evaluate_policy(&h, &Policy::Deterministic(vec![0, 0]))
            .unwrap()
            .values;
        e[0] - f[0]
    };
    let (g, eta) = (0.9, 1e-4);
    let gap = gap_of(g, eta);
    let exact = g * eta / ((1.0 - g) * (1.0 - g + g * eta));
    assert!((gap - exact).abs() <= 1e-12 * exact.max(1e-3) + 1e-13);
    let bound = g * eta / ((1.0 - g) * (1.0 - g));
    let ratio = gap / bound;
    assert!((ratio - (1.0 - g) / (1.0 - g + g * eta)).abs() < 1e-8);
    assert!(ratio > 0.999 && ratio <= 1.0);
    let eta = 1e-8;
    let gaps: Vec<(f64, f64)> = [0.99, 0.999]
        .iter()
        .map(|&g| (1.0 / (1.0 - g), gap_of(g, eta)))
        .collect();
    let slope = (gaps[1].1 / gaps[0].1).ln() / (gaps[1].0 / gaps[0].0).ln();
    // Predicted: 2 + log(0.999/0.99)/log(10) ≈ 2.004 (the γ in the numerator), minus O(η/(1−γ)).
    assert!((1.99..=2.01).contains(&slope), "slope {slope}");
}

/// All methods agree on V* and on an optimal policy (issue: "solutions agree with an independent exact solve to 1e-8 relative to
/// R_max/(1−γ) on Garnet models up to S = 10⁴"): every method's values are within
/// 1e-8·R_max/(1−γ) of the reference V* and within its own bound; its policy is optimal to the
/// same tolerance. Reference: for S ≤ 500 dense LU of the PI policy (verified optimal by every
/// Bellman inequality); for S = 10⁴, where dense LU is too costly, the PI policy's value by
/// 20 000 plain fixed-point sweeps `V ← r_π + γP_πV` (error ≤ γ^20000·scale, far below 1e-13),
/// again verified optimal by every Bellman inequality.
#[test]
fn solutions_match_independent_dense_solve() {
    let models = [
        (Garnet::new(200, 4, 5).discount(0.9).seed(11), false),
        (Garnet::new(500, 4, 5).discount(0.99).seed(12), false),
        (Garnet::new(10_000, 4, 5).discount(0.99).seed(13), true),
        (
            Garnet::new(10_000, 4, 5).discount(0.9).seed(14).local(32),
            true,
        ),
    ];
    for (garnet, large) in models {
        let mdp = garnet.build().unwrap();
        let sc = scale(&mdp);
        let pi = PolicyIteration::default().solve(&mdp).unwrap();
        let reference = if large {
            let n = mdp.n_states();
            let mut v = vec![0.0; n];
            let mut w = vec![0.0; n];
            let sweeps = if mdp.discount() > 0.95 { 20_000 } else { 2_000 };
            for _ in 0..sweeps {
                for s in 0..n {
                    let row = mdp.row(s, pi.policy[s] as usize);
                    let (ns, ps) = mdp.successors(row);
                    w[s] = mdp.rewards()[row]
                        + mdp.discount()
                            * ns.iter()
                                .zip(ps)
                                .map(|(&j, &p)| p * v[j as usize])
                                .sum::<f64>();
                }
                std::mem::swap(&mut v, &mut w);
            }
            let q = dense_q(&mdp, &v);
            for s in 0..n {
                for row in mdp.rows_of(s) {
                    assert!(q[row] <= v[s] + 1e-11 * sc);
                }
            }
            v
        } else {
            v_star(&mdp)
        };
        let mut methods: Vec<Solution> = vec![
            pi,
            ValueIteration::default().solve(&mdp).unwrap(),
            ValueIteration::gauss_seidel().solve(&mdp).unwrap(),
            ModifiedPolicyIteration::default().solve(&mdp).unwrap(),
        ];
        if mdp.n_states() <= 200 {
            // The LP through both backends (interior point ≈1e-9, simplex ≈1e-12 relative).
            for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
                methods.push(
                    LinearProgramming::default()
                        .with_backend(backend)
                        .solve(&mdp)
                        .unwrap()
                        .solution,
                );
            }
        }
        for sol in methods {
            let d = max_abs_diff(&sol.values, &reference);
            assert!(
                d <= 1e-8 * sc,
                "{}: off by {d:e} (S = {})",
                sol.method,
                mdp.n_states()
            );
            assert!(
                d <= sol.bound + 1e-11 * sc,
                "{}: bound {:e} < error {d:e}",
                sol.method,
                sol.bound
            );
            let vpi = evaluate_policy(&mdp, &Policy::Deterministic(sol.policy.clone())).unwrap();
            let loss = max_abs_diff(&vpi.values, &reference);
            assert!(loss <= 1e-8 * sc, "{}: policy loss {loss:e}", sol.method);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 11: Gauss–Seidel stalls, LP scale invariance and ties, and the randomised cross-check
// against exact rational references.

use apprentice::plan::exact::ExactCertificate;
use apprentice::plan::finite_horizon::{evaluate_finite_horizon, BackwardInduction};
use apprentice::plan::Termination;
use num_rational::BigRational;
use num_traits::{ToPrimitive, Zero};

/// `V*` exactly (rounded to the nearest `f64`): start from policy iteration's policy and, while
/// the exact certificate (rational arithmetic, `proofs/exact_certificate.md`) finds a violated
/// Bellman inequality, switch that state to the violating action — exact policy iteration, so
/// the reference does not trust any floating-point solver. Models here have dyadic numbers, so
/// their decimal reading (what the certificate uses) is the stored binary model itself.
fn exact_v_star(mdp: &Mdp) -> (Vec<f64>, Vec<u32>) {
    let mut pol = PolicyIteration::default().solve(mdp).unwrap().policy;
    for _ in 0..10_000 {
        let out = ExactCertificate::default()
            .solve(mdp, &Policy::Deterministic(pol.clone()))
            .unwrap();
        match out.worst_violation {
            None => return (out.values, pol),
            Some(v) => pol[v.state] = v.action as u32,
        }
    }
    panic!("exact policy iteration did not terminate");
}

/// `V^π` exactly (rounded to `f64`) for any policy, by the exact certificate's rational solve.
fn exact_value(mdp: &Mdp, policy: &Policy) -> Vec<f64> {
    ExactCertificate::default()
        .solve(mdp, policy)
        .unwrap()
        .values
}

/// One unit in the last place of the largest `|x|` (the reference's own rounding).
fn ulp_of(x: &[f64]) -> f64 {
    let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (m * f64::EPSILON).max(f64::MIN_POSITIVE)
}

/// A 30-state reflecting random walk (each step ±1 with probability 1/2, clamped at the ends),
/// two identical actions, reward 1 in the last state, γ = 0.999.
fn random_walk_30() -> Mdp {
    let n = 30;
    let mut b = Mdp::builder(n, 2);
    for s in 0..n {
        for a in 0..2 {
            b = b.transition(s, a, s.saturating_sub(1), 0.5).transition(
                s,
                a,
                (s + 1).min(n - 1),
                0.5,
            );
        }
    }
    let mut r = vec![0.0; n];
    r[n - 1] = 1.0;
    b.rewards(Rewards::PerState(r))
        .discount(0.999)
        .build()
        .unwrap()
}

/// Issue 11 item 2 (`proofs/value_iteration_error.md` §"Stalls"): on the slow random walk at
/// γ = 0.999 Gauss–Seidel used to stop with a false stall at a bound of ≈ 30; it must now
/// certify 1e-8 (termination `Converged`), and its values must agree with the exact rational
/// `V*` (exact policy iteration, independent of every float solver) within the certified
/// bound, both with the span rule and with the sup-norm rule.
#[test]
fn gauss_seidel_certifies_slow_random_walk() {
    let mdp = random_walk_30();
    let (vstar, _) = exact_v_star(&mdp);
    for rule in [StoppingRule::Span, StoppingRule::SupNorm] {
        let sol = ValueIteration::gauss_seidel()
            .with_stopping(rule)
            .with_tolerance(1e-8)
            .solve(&mdp)
            .unwrap();
        assert_eq!(sol.termination, Termination::Converged, "{rule:?}");
        assert!(sol.bound <= 1e-8, "{rule:?}: bound {:e}", sol.bound);
        let err = max_abs_diff(&sol.values, &vstar);
        assert!(
            err <= sol.bound,
            "{rule:?}: error {err:e} > bound {:e}",
            sol.bound
        );
        for s in 0..30 {
            assert!(sol.lower[s] <= vstar[s] && vstar[s] <= sol.upper[s]);
        }
    }
}

/// A small model whose rewards are multiplied by `factor` (values scale by the same factor).
fn scaled(mdp: &Mdp, factor: f64) -> Mdp {
    mdp.with_rewards(mdp.rewards().iter().map(|r| r * factor).collect())
        .unwrap()
}

/// Issue 11 item 4: the LP is scale-invariant. For reward scales 10^k, k = −12..=12, on two
/// Garnets (γ = 0.9 and 0.99), each backend's values are as accurate as policy iteration's:
/// both are compared with the dense-LU reference `V*` of `v_star` (an independent solve), the
/// LP's error must be at most PI's own error plus 1e-12·R_max/(1−γ) (PI's is ≈ 1e-15 relative),
/// within its certified bound, and its bound at most 1e-9 relative (the old clarabel answer
/// was 15 % wrong at 1e-9 and failed at 1e9).
#[test]
fn lp_is_scale_invariant() {
    for (seed, g) in [(21u64, 0.9), (22, 0.99)] {
        let base = Garnet::new(40, 3, 4)
            .discount(g)
            .seed(seed)
            .build()
            .unwrap();
        for k in -12..=12 {
            let mdp = scaled(&base, 10f64.powi(k));
            let sc = mdp.reward_scale() / (1.0 - g);
            let reference = v_star(&mdp);
            let pi = PolicyIteration::default().solve(&mdp).unwrap();
            let pi_err = max_abs_diff(&pi.values, &reference);
            for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
                let out = LinearProgramming::default()
                    .with_backend(backend)
                    .solve(&mdp)
                    .unwrap_or_else(|e| panic!("{backend:?} at 1e{k}: {e}"));
                let err = max_abs_diff(&out.solution.values, &reference);
                assert!(
                    err <= pi_err + 1e-12 * sc,
                    "{backend:?} at 1e{k}: error {err:e}, PI's {pi_err:e}"
                );
                assert!(err <= out.solution.bound + pi_err, "{backend:?} at 1e{k}");
                assert!(out.solution.bound <= 1e-9 * sc, "{backend:?} at 1e{k}");
                assert_eq!(out.solution.policy, pi.policy, "{backend:?} at 1e{k}");
            }
        }
    }
}

/// Issue 11 item 9: ties in the LP are broken by the documented rule, the lowest optimal action
/// index. Model: from state 0, actions 0–2 lead to the absorbing states 1, 2, 3 (equal rewards,
/// so Q*(0,·) ties exactly among 0..=2) and action 3 to the absorbing, worse state 4; from
/// states 1–4 every action is the self-loop. Every action of states 1–4 and actions 0–2 of
/// state 0 are optimal, so the lowest-index rule gives action 0 everywhere (by hand). Checked
/// for both backends, across reward scales and for a permuted copy where the tied block is
/// actions 1..=3 (expected action 1 at state 0).
#[test]
fn lp_breaks_exact_ties_by_lowest_index() {
    for shift in [0usize, 1] {
        let mut b = Mdp::builder(5, 4);
        for a in 0..4 {
            // With shift = 1 the bad action is 0 and the tied ones are 1..=3.
            let target = if shift == 1 {
                if a == 0 {
                    4
                } else {
                    a
                }
            } else if a == 3 {
                4
            } else {
                a + 1
            };
            b = b.transition(0, a, target, 1.0);
            for s in 1..5 {
                b = b.transition(s, a, s, 1.0);
            }
        }
        let base = b
            .rewards(Rewards::PerState(vec![0.0, 1.0, 1.0, 1.0, 0.25]))
            .discount(0.95)
            .build()
            .unwrap();
        for k in [-9, 0, 9] {
            let mdp = scaled(&base, 10f64.powi(k));
            for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
                let out = LinearProgramming::default()
                    .with_backend(backend)
                    .solve(&mdp)
                    .unwrap();
                assert_eq!(
                    out.solution.policy,
                    vec![shift as u32, 0, 0, 0, 0],
                    "{backend:?}, scale 1e{k}"
                );
            }
        }
    }
}

/// Dyadic discounts (exact in binary and as decimals): 1/2, 15/16, 255/256, 1023/1024.
const DYADIC_DISCOUNTS: [f64; 4] = [0.5, 0.9375, 0.99609375, 0.9990234375];

/// A random small model for the cross-check: `S ≤ 60`, `A ≤ 5`, probabilities in sixteenths,
/// rewards `k/64 · unit` (`unit` a power of two from 2⁻²⁰ to 2²⁰), given per state, per row or
/// per transition `r(s,a,s')`; about a tenth of the states absorbing; each action after the
/// first copies its predecessor with probability 0.3 (an exact tie); a horizon 1..=20 on about
/// a third of the models. Every number is dyadic with few bits, so the stored model (including
/// the reduction of transition rewards to `Σ p r`) is exact and its decimal reading, used by
/// the rational certificate, is the same model.
fn random_model(rng: &mut ChaCha8Rng) -> (Mdp, Option<usize>) {
    let n = if rng.random::<f64>() < 0.2 {
        rng.random_range(40..=60)
    } else {
        rng.random_range(2..=25)
    };
    let k = rng.random_range(1..=5);
    let g = DYADIC_DISCOUNTS[rng.random_range(0..4)];
    let unit = 2f64.powi(rng.random_range(-20..=20));
    let kind = rng.random_range(0..3);
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut row_rewards: Vec<f64> = Vec::new();
    let mut trans_rewards: Vec<(usize, usize, usize, f64)> = Vec::new();
    let mut state_rewards: Vec<f64> = Vec::new();
    let reward = |rng: &mut ChaCha8Rng| rng.random_range(-64i32..=64) as f64 / 64.0 * unit;
    for s in 0..n {
        let absorbing = rng.random::<f64>() < 0.1;
        state_rewards.push(reward(rng));
        for a in 0..k {
            let copy = a > 0 && rng.random::<f64>() < 0.3;
            let (succ, r, tr) = if absorbing {
                (vec![(s, 1.0)], reward(rng), vec![(s, reward(rng))])
            } else if copy {
                let prev = rows.last().unwrap().clone();
                let tr: Vec<(usize, f64)> = trans_rewards
                    .iter()
                    .filter(|t| t.0 == s && t.1 == a - 1)
                    .map(|t| (t.2, t.3))
                    .collect();
                (prev, *row_rewards.last().unwrap(), tr)
            } else {
                let b = rng.random_range(1..=3usize);
                let mut counts = vec![1u32; b];
                for _ in b..16 {
                    counts[rng.random_range(0..b)] += 1;
                }
                let mut succ: Vec<(usize, f64)> = Vec::new();
                for c in counts {
                    let j = rng.random_range(0..n);
                    match succ.iter_mut().find(|(x, _)| *x == j) {
                        Some(e) => e.1 += c as f64 / 16.0,
                        None => succ.push((j, c as f64 / 16.0)),
                    }
                }
                let tr = succ.iter().map(|&(j, _)| (j, reward(rng))).collect();
                (succ, reward(rng), tr)
            };
            for (j, x) in tr {
                trans_rewards.push((s, a, j, x));
            }
            rows.push(succ);
            row_rewards.push(r);
        }
    }
    let rewards = match kind {
        0 => Rewards::PerState(state_rewards),
        1 => Rewards::PerRow(row_rewards),
        _ => Rewards::PerTransition(trans_rewards),
    };
    let mdp = Mdp::builder(n, k)
        .transitions_rows(rows)
        .rewards(rewards)
        .discount(g)
        .build()
        .unwrap();
    let horizon = (rng.random::<f64>() < 0.35).then(|| rng.random_range(1..=20));
    (mdp, horizon)
}

/// Exact finite-horizon backward induction in rational arithmetic: `V_0` of the optimal
/// `T`-step values (every model number is dyadic, so `BigRational::from_float` is exact).
fn exact_backward_induction(mdp: &Mdp, horizon: usize) -> Vec<BigRational> {
    let q = |x: f64| BigRational::from_float(x).unwrap();
    let g = q(mdp.discount());
    let n = mdp.n_states();
    let mut v = vec![BigRational::zero(); n];
    for _ in 0..horizon {
        let mut next = Vec::with_capacity(n);
        for s in 0..n {
            let mut best: Option<BigRational> = None;
            for row in mdp.rows_of(s) {
                let (ns, ps) = mdp.successors(row);
                let mut e = BigRational::zero();
                for (&j, &p) in ns.iter().zip(ps) {
                    e += q(p) * &v[j as usize];
                }
                let x = q(mdp.rewards()[row]) + &g * e;
                if best.as_ref().is_none_or(|b| x > *b) {
                    best = Some(x);
                }
            }
            next.push(best.unwrap());
        }
        v = next;
    }
    v
}

/// Exact `T`-step value `V^π_0` of a deterministic non-stationary policy (rational arithmetic).
fn exact_finite_value(mdp: &Mdp, actions: &[Vec<u32>]) -> Vec<BigRational> {
    let q = |x: f64| BigRational::from_float(x).unwrap();
    let g = q(mdp.discount());
    let n = mdp.n_states();
    let mut v = vec![BigRational::zero(); n];
    for t in (0..actions.len()).rev() {
        v = (0..n)
            .map(|s| {
                let row = mdp.row(s, actions[t][s] as usize);
                let (ns, ps) = mdp.successors(row);
                let mut e = BigRational::zero();
                for (&j, &p) in ns.iter().zip(ps) {
                    e += q(p) * &v[j as usize];
                }
                q(mdp.rewards()[row]) + &g * e
            })
            .collect();
    }
    v
}

/// Largest `|x − exact|` with the exact side rounded to `f64` (error ≤ ½ ulp, added by callers).
fn diff_exact(x: &[f64], exact: &[BigRational]) -> f64 {
    x.iter()
        .zip(exact)
        .map(|(a, b)| (a - b.to_f64().unwrap()).abs())
        .fold(0.0, f64::max)
}

/// Issue 11 "Done when": the randomised cross-check. 200 random small models
/// ([`random_model`]: S ≤ 60, A ≤ 5, γ up to 1023/1024, state / state-action / transition
/// rewards, exact ties, absorbing states, reward units 2^±20). Every method — VI (span and
/// sup-norm rules), Gauss–Seidel, MPI, PI, the LP with each backend, exact policy evaluation of
/// a random stochastic policy, and, where a horizon is drawn, backward induction and the
/// finite-horizon evaluation of its policy — is checked against an exact rational reference
/// (exact policy iteration through the rational certificate; rational backward induction):
/// every certified bound must hold (`‖values − V*‖ ≤ bound`, `lower ≤ V* ≤ upper`, the greedy
/// policy's loss `≤ policy_loss_bound` by its exact value), and no method may fail or stop
/// short at the tolerance `1e-8 · R_max/(1−γ)`. The references are rounded to `f64` (½ ulp),
/// which the comparison allows for with one ulp of the largest value. The largest observed
/// ratio error/bound is printed (`--nocapture`).
#[test]
fn randomised_cross_check_against_exact_references() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261218);
    let mut worst_ratio = 0.0f64;
    let mut worst_what = String::new();
    let mut note = |ratio: f64, what: String| {
        if ratio > worst_ratio {
            worst_ratio = ratio;
            worst_what = what;
        }
    };
    for case in 0..200 {
        let (mdp, horizon) = random_model(&mut rng);
        let g = mdp.discount();
        let sc = (mdp.reward_scale() / (1.0 - g)).max(f64::MIN_POSITIVE);
        let tol = 1e-8 * sc;
        let (vstar, _) = exact_v_star(&mdp);
        let ulp = ulp_of(&vstar);
        let tag = |m: &str| {
            format!(
                "case {case} (S = {}, A = {}, γ = {g}, unit {:e}): {m}",
                mdp.n_states(),
                mdp.n_actions(0),
                mdp.reward_scale()
            )
        };
        let mut solutions: Vec<(String, Solution)> = vec![
            (
                "vi-span".into(),
                ValueIteration::default()
                    .with_tolerance(tol)
                    .solve(&mdp)
                    .unwrap(),
            ),
            (
                "vi-sup".into(),
                ValueIteration::default()
                    .with_tolerance(tol)
                    .with_stopping(StoppingRule::SupNorm)
                    .solve(&mdp)
                    .unwrap(),
            ),
            (
                "gs".into(),
                ValueIteration::gauss_seidel()
                    .with_tolerance(tol)
                    .solve(&mdp)
                    .unwrap(),
            ),
            (
                "mpi".into(),
                ModifiedPolicyIteration::default()
                    .with_tolerance(tol)
                    .solve(&mdp)
                    .unwrap(),
            ),
            ("pi".into(), PolicyIteration::default().solve(&mdp).unwrap()),
        ];
        for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
            let out = LinearProgramming::default()
                .with_backend(backend)
                .solve(&mdp)
                .unwrap_or_else(|e| panic!("{}", tag(&format!("{backend:?}: {e}"))));
            solutions.push((format!("lp-{backend:?}"), out.solution));
        }
        let mut policy_values: std::collections::HashMap<Vec<u32>, Vec<f64>> = Default::default();
        for (name, sol) in &solutions {
            let what = tag(name);
            if name != "pi" && !name.starts_with("lp") {
                assert_eq!(sol.termination, Termination::Converged, "{what}");
                assert!(
                    sol.bound <= tol,
                    "{what}: bound {:e} > tol {tol:e}",
                    sol.bound
                );
            }
            let err = max_abs_diff(&sol.values, &vstar);
            assert!(
                err <= sol.bound + ulp,
                "{what}: error {err:e} > bound {:e}",
                sol.bound
            );
            if sol.bound > 0.0 {
                note(
                    err / sol.bound,
                    format!("{what} err {err:e} bound {:e}", sol.bound),
                );
            }
            for s in 0..mdp.n_states() {
                assert!(sol.lower[s] <= vstar[s] + ulp, "{what}: lower at {s}");
                assert!(sol.upper[s] >= vstar[s] - ulp, "{what}: upper at {s}");
            }
            let vpi = policy_values
                .entry(sol.policy.clone())
                .or_insert_with(|| exact_value(&mdp, &Policy::Deterministic(sol.policy.clone())));
            let loss = vstar
                .iter()
                .zip(vpi.iter())
                .map(|(a, b)| a - b)
                .fold(0.0, f64::max);
            assert!(
                loss <= sol.policy_loss_bound + ulp,
                "{what}: policy loss {loss:e} > bound {:e}",
                sol.policy_loss_bound
            );
        }
        // Exact policy evaluation of a random stochastic policy with probabilities in 16ths.
        let mut probs = Vec::new();
        for s in 0..mdp.n_states() {
            let k = mdp.n_actions(s);
            let mut c = vec![0u32; k];
            for _ in 0..16 {
                c[rng.random_range(0..k)] += 1;
            }
            probs.extend(c.iter().map(|&x| x as f64 / 16.0));
        }
        let policy = Policy::stochastic(&mdp, probs).unwrap();
        let ev = evaluate_policy(&mdp, &policy).unwrap();
        let exact = exact_value(&mdp, &policy);
        let err = max_abs_diff(&ev.values, &exact);
        assert!(err <= ev.bound + ulp_of(&exact), "{}", tag("evaluation"));
        if ev.bound > 0.0 {
            note(err / ev.bound, tag("evaluation"));
        }
        // Finite horizon: backward induction and the evaluation of its policy.
        if let Some(t) = horizon {
            let fm = mdp.with_horizon(Some(t)).unwrap();
            let bi = BackwardInduction::default().solve(&fm).unwrap();
            let exact = exact_backward_induction(&fm, t);
            let ex64: Vec<f64> = exact.iter().map(|x| x.to_f64().unwrap()).collect();
            let eps = ulp_of(&ex64);
            let err = diff_exact(&bi.values[0], &exact);
            assert!(err <= bi.bound + eps, "{}", tag("backward induction"));
            if bi.bound > 0.0 {
                note(err / bi.bound, tag("backward induction"));
            }
            let ev = evaluate_finite_horizon(&fm, &bi.policy()).unwrap();
            let exact = exact_finite_value(&fm, &bi.actions);
            let err = diff_exact(&ev.values[0], &exact);
            assert!(
                err <= ev.bound + eps,
                "{}",
                tag("finite-horizon evaluation")
            );
            // The policy is optimal: its exact value equals the exact optimum.
            assert!(exact
                .iter()
                .zip(exact_backward_induction(&fm, t))
                .all(|(a, b)| *a == b));
        }
    }
    eprintln!("randomised cross-check: max error/bound = {worst_ratio:.9} ({worst_what})");
    assert!(worst_ratio <= 1.0);
}

// ---------------------------------------------------------------------------------------------
// Settings checks.

/// Every planner's `check()` refuses an out-of-domain setting with `Error::Setting` naming the
/// field, and `solve` reports that same error before touching the model. The expected field name
/// is the one the invalid value was put in (by construction: each case changes exactly one
/// setting of a default that passes `check()`), so the test fails if a check names another field,
/// accepts the value, or is not called by `solve`.
#[test]
fn every_planner_check_names_the_invalid_setting() {
    use apprentice::plan::exact::ExactCertificate;
    use apprentice::plan::{BackwardInduction, SoftFiniteHorizon, SoftValueIteration};
    use apprentice::Error;
    let mdp = Garnet::new(4, 2, 2).discount(0.9).seed(1).build().unwrap();
    let fh = mdp.with_horizon(Some(3)).unwrap();
    let named = |r: apprentice::Result<()>| match r {
        Err(Error::Setting { name, .. }) => name,
        other => panic!("expected a setting error, got {other:?}"),
    };
    // The defaults are valid.
    assert!(ValueIteration::default().check().is_ok());
    assert!(PolicyIteration::default().check().is_ok());
    assert!(ModifiedPolicyIteration::default().check().is_ok());
    assert!(SoftValueIteration::default().check().is_ok());
    assert!(SoftFiniteHorizon::default().check().is_ok());
    assert!(BackwardInduction::default().check().is_ok());
    assert!(LinearProgramming::default().check().is_ok());
    assert!(ExactCertificate::default().check().is_ok());
    assert!(PolicyEvaluation::default().check().is_ok());

    let cases: Vec<(&str, apprentice::Result<()>, apprentice::Result<()>)> = vec![
        {
            let s = ValueIteration::default().with_tolerance(-1.0);
            ("tolerance", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = ValueIteration::gauss_seidel().with_max_iterations(0);
            ("max_iterations", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = PolicyIteration::default().with_improvement_threshold(f64::NAN);
            ("improvement_threshold", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = PolicyIteration::default().with_max_iterations(0);
            ("max_iterations", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = PolicyIteration::default()
                .with_evaluation(PolicyEvaluation::default().with_relative_residual(0.0));
            ("relative_residual", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = ModifiedPolicyIteration::default().with_sweeps(0);
            ("sweeps", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = ModifiedPolicyIteration::default().with_tolerance(f64::INFINITY);
            ("tolerance", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = SoftValueIteration::default().with_temperature(0.0);
            ("temperature", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = SoftValueIteration::default().with_max_iterations(0);
            ("max_iterations", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = SoftFiniteHorizon::default().with_temperature(-2.0);
            ("temperature", s.check(), s.solve(&fh).map(drop))
        },
        {
            let s = SoftFiniteHorizon::default().with_horizon(0);
            ("horizon", s.check(), s.solve(&fh).map(drop))
        },
        {
            let s = BackwardInduction::default().with_horizon(0);
            ("horizon", s.check(), s.solve(&fh).map(drop))
        },
        {
            let s = LinearProgramming::default().with_max_iterations(0);
            ("max_iterations", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = LinearProgramming::default().with_clarabel_tolerance(-1e-9);
            ("clarabel_tolerance", s.check(), s.solve(&mdp).map(drop))
        },
        {
            let s = ExactCertificate::default().with_max_states(0);
            let pi = Policy::Deterministic(vec![0; 4]);
            ("max_states", s.check(), s.solve(&mdp, &pi).map(drop))
        },
        {
            let s = PolicyEvaluation::default().with_relative_residual(-1.0);
            let pi = Policy::Deterministic(vec![0; 4]);
            ("relative_residual", s.check(), s.solve(&mdp, &pi).map(drop))
        },
    ];
    for (field, check, solve) in cases {
        assert_eq!(named(check), field);
        assert_eq!(named(solve), field);
    }
}

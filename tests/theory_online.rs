//! Theory checks for the online learners (docs/theory.md §3.1–3.4, and the §2.5 IL4 oscillator seen
//! as an online problem). Each test names the docs/theory.md item and the `proofs/` file it checks.
//!
//! Independence from the implementation: the learner's cumulative loss and the best fixed
//! decision in hindsight are recomputed here from the loss sequence and the plays (plain sums,
//! closed-form minimisers), the bounds are closed forms written from the proofs, and exact
//! regrets (FTL's T/2, Hedge's cyclic-adversary regret, IL4's limit) are derived in the doc
//! comments. The tracker's own numbers are compared against these, never used as the expected
//! value.
//!
//! Tolerances: a regret is a difference of two sums of T terms of size ≤ B (loss range); each
//! term carries a relative rounding error ≤ K·u (u = 2^-53, a K-term dot product), so the
//! difference is off by at most ≈ 2TKu·B ≈ 2.2e-16·TK·B. Tests use `TOL·T·K·B` with
//! TOL = 1e-12, a margin of ≈ 4500× over that worst case, and far below every bound's size
//! (≥ 0.1 in all cases checked).

// Loss sequences are indexed by round alongside adaptive choices; indexing is clearer here.
#![allow(clippy::needless_range_loop)]

use apprentice::online::{
    project_onto_simplex, Domain, FollowTheLeader, Ftrl, Hedge, HedgeRate, LearnerSpec, Loss,
    MultiplicativeWeights, OnlineGradientDescent, OnlineLearner, StepSize,
};
use apprentice::Error;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOL: f64 = 1e-12;

fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    ProptestConfig {
        cases,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Independent bookkeeping.

/// Plays a linear-loss sequence, recomputing the regret independently: the learner pays
/// `p_t·ℓ_t` with `p_t` read *before* `ℓ_t` is chosen; the best fixed action is
/// `min_i Σ_t ℓ_{t,i}` (a linear function on the simplex is minimised at a vertex).
struct Run {
    learner_loss: f64,
    action_loss: Vec<f64>,
    rounds: usize,
}

impl Run {
    fn new(k: usize) -> Self {
        Run {
            learner_loss: 0.0,
            action_loss: vec![0.0; k],
            rounds: 0,
        }
    }
    fn step(&mut self, learner: &mut dyn OnlineLearner, loss: &[f64]) {
        let p = learner.play().to_vec();
        self.learner_loss += p.iter().zip(loss).map(|(a, b)| a * b).sum::<f64>();
        for (a, l) in self.action_loss.iter_mut().zip(loss) {
            *a += l;
        }
        self.rounds += 1;
        learner.update(loss).unwrap();
    }
    fn best(&self) -> f64 {
        self.action_loss
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }
    fn regret(&self) -> f64 {
        self.learner_loss - self.best()
    }
}

/// The "most likely action" adversary: loss 1 on the action of largest probability (ties →
/// lowest index), 0 elsewhere.
fn most_likely_action_loss(p: &[f64]) -> Vec<f64> {
    let mut i = 0;
    for j in 1..p.len() {
        if p[j] > p[i] {
            i = j;
        }
    }
    let mut l = vec![0.0; p.len()];
    l[i] = 1.0;
    l
}

fn run_adversary(learner: &mut dyn OnlineLearner, t: usize) -> Run {
    let mut run = Run::new(learner.dim());
    for _ in 0..t {
        let l = most_likely_action_loss(learner.play());
        run.step(learner, &l);
    }
    run
}

fn random_losses(k: usize, t: usize, seed: u64, binary: bool) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..t)
        .map(|_| {
            (0..k)
                .map(|_| {
                    if binary {
                        f64::from(u8::from(rng.random::<bool>()))
                    } else {
                        rng.random::<f64>()
                    }
                })
                .collect()
        })
        .collect()
}

/// Least-squares slope of ln y against ln x.
fn log_log_slope(x: &[f64], y: &[f64]) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Bisection projection onto the simplex (an algorithm independent of the library's sort-based
/// one): θ solves Σ max(v_i − θ, 0) = 1 on [min v − 1, max v].
fn bisection_projection(v: &[f64]) -> Vec<f64> {
    let mut lo = v.iter().copied().fold(f64::INFINITY, f64::min) - 1.0;
    let mut hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let s: f64 = v.iter().map(|x| (x - mid).max(0.0)).sum();
        if s > 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta = 0.5 * (lo + hi);
    v.iter().map(|x| (x - theta).max(0.0)).collect()
}

fn hedge_tuned_bound(t: usize, k: usize) -> f64 {
    (t as f64 / 2.0 * (k as f64).ln()).sqrt()
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §3.1 Hedge.

proptest! {
    #![proptest_config(config())]

    /// docs/theory.md §3.1, `proofs/hedge.md` (Theorem H1, tuned corollary): with η = √(8 ln K/T) and
    /// losses in [0,1]^K, `Σ_t p_t·ℓ_t − min_i L_{T,i} ≤ √((T/2) ln K)`, an exact inequality for
    /// every sequence. Random uniform and random 0/1 losses; the regret is recomputed here.
    /// Also: the tracker agrees with the recomputation to TOL·TK, and the data-dependent bound
    /// `ln K/η + (η/8)Σ b_t²` (recomputed here from the widths) lies between the regret and the
    /// closed form.
    #[test]
    fn hedge_tuned_regret_within_sqrt_half_t_ln_k_on_random_losses(
        k in 1usize..9, t in 1usize..400, seed in any::<u64>(), binary in any::<bool>()
    ) {
        let losses = random_losses(k, t, seed, binary);
        let mut h = Hedge::tuned(k, t).unwrap();
        let mut run = Run::new(k);
        let mut width_sq = 0.0;
        for l in &losses {
            let (mn, mx) = l.iter().fold((1.0f64, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
            width_sq += (mx - mn) * (mx - mn);
            run.step(&mut h, l);
        }
        let tol = TOL * (t * k) as f64;
        let bound = hedge_tuned_bound(t, k);
        prop_assert!(run.regret() <= bound + tol, "regret {} > {}", run.regret(), bound);
        let r = h.regret();
        prop_assert!((r.regret - run.regret()).abs() <= tol);
        prop_assert!((r.best_fixed - run.best()).abs() <= tol);
        let data_bound = if k == 1 {
            0.0
        } else {
            let eta = (8.0 * (k as f64).ln() / t as f64).sqrt();
            (k as f64).ln() / eta + eta / 8.0 * width_sq
        };
        prop_assert!((h.regret_bound() - data_bound).abs() <= tol);
        prop_assert!(run.regret() <= data_bound + tol && data_bound <= bound + tol);
    }
}

/// Exact regret of Hedge (constant η) on the cyclic sequence e_0, e_1, …, e_{K−1}, e_0, … for
/// T a multiple of K (derived in `proofs/hedge.md`, "Tight example"): at stage j of a cycle the
/// j actions already hit have cumulative loss one higher, so the next action in the cycle has
/// the largest probability `1/(K − j + j e^{−η})`, and the best action pays T/K:
/// `R_T = (T/K)[Σ_{j=0}^{K−1} 1/(K − j(1 − e^{−η})) − 1]`; for K = 2, `(T/4) tanh(η/2)`.
fn cyclic_regret(k: usize, t: usize, eta: f64) -> f64 {
    let a = 1.0 - (-eta).exp();
    let cycle: f64 = (0..k).map(|j| 1.0 / (k as f64 - j as f64 * a)).sum::<f64>() - 1.0;
    (t / k) as f64 * cycle
}

/// docs/theory.md §3.1, `proofs/hedge.md` (Theorem H1 and its tight example). The adversary that puts
/// loss 1 on the learner's most likely action (ties → lowest index) produces, against Hedge,
/// the cyclic sequence e_0, …, e_{K−1} repeated (the probabilities of the actions not yet hit
/// in the cycle are exactly equal, so the tie goes to the next index). Asserted for
/// K ∈ {2, 3, 5, 10, 50}, T ∈ {10, …, 10^5}: the adversary's choice equals the cyclic one every
/// round; regret ≤ √((T/2) ln K); for T a multiple of K the regret equals the closed form
/// `cyclic_regret` to relative 1e-9 (the closed form is a K-term sum; 1e-9 covers the
/// cancellation in `1 − e^{−η}` for η ≈ 0.004, relative error ≲ 1e-13); for K = 2 it equals
/// `(T/4) tanh(η/2)`, between (1 − η²/12)/2 and 1/2 of the bound.
#[test]
fn hedge_tuned_regret_within_bound_on_most_likely_action_adversary() {
    for &k in &[2usize, 3, 5, 10, 50] {
        for &t in &[10usize, 100, 1000, 10_000, 100_000] {
            let mut h = Hedge::tuned(k, t).unwrap();
            let eta = h.eta();
            assert!((eta - (8.0 * (k as f64).ln() / t as f64).sqrt()).abs() <= 1e-15);
            let mut run = Run::new(k);
            for s in 0..t {
                let l = most_likely_action_loss(h.play());
                assert_eq!(
                    l[s % k],
                    1.0,
                    "K={k} T={t} round {s}: adversary is not cyclic"
                );
                run.step(&mut h, &l);
            }
            let tol = TOL * (t * k) as f64;
            let bound = hedge_tuned_bound(t, k);
            assert!(
                run.regret() <= bound + tol,
                "K={k} T={t}: {} > {bound}",
                run.regret()
            );
            assert!(run.regret() <= h.regret_bound() + tol);
            if t % k == 0 {
                let exact = cyclic_regret(k, t, eta);
                assert!(
                    (run.regret() - exact).abs() <= 1e-9 * exact.max(1.0),
                    "K={k} T={t}: regret {} against closed form {exact}",
                    run.regret()
                );
            }
            if k == 2 && t % 2 == 0 {
                let exact = t as f64 / 4.0 * (eta / 2.0).tanh();
                assert!((run.regret() - exact).abs() <= 1e-9 * exact);
                // bound = Tη/4, so regret/bound = tanh(x)/(2x) with x = η/2, which lies in
                // [(1 − x²/3)/2, 1/2] (tanh x ≥ x − x³/3 for x ≥ 0); the lower end is tight
                // to O(x⁴), so the slack is the 1e-9 relative agreement asserted just above.
                let x = eta / 2.0;
                let ratio = run.regret() / bound;
                assert!(
                    ratio <= 0.5 * (1.0 + 1e-9)
                        && ratio >= 0.5 * (1.0 - x * x / 3.0) * (1.0 - 1e-9),
                    "K=2 T={t}: ratio {ratio}"
                );
            }
            if t == 100_000 {
                eprintln!(
                    "hedge tuned, cyclic adversary, K={k} T={t}: regret {:.3}, bound {:.3}",
                    run.regret(),
                    bound
                );
            }
        }
    }
}

/// docs/theory.md §3.1 (time-varying rates), `proofs/hedge.md` (Theorems H2, H3). For every t ≤ 20 000,
/// on the most-likely-action adversary and on random losses (K ∈ {2, 7}):
/// anytime η_t = 2√(ln K/t): `R_t ≤ √(t ln K) − √(ln K)/4`;
/// doubling trick (epochs of 2^m rounds, η_m = √(8 ln K/2^m)):
/// `R_t ≤ (√(t ln K) − √(ln K/2))/(√2 − 1)`;
/// and the learners' data-dependent bounds lie between the regret and these closed forms.
#[test]
fn hedge_anytime_and_doubling_bounds_hold_at_every_round() {
    for &k in &[2usize, 7] {
        let ln_k = (k as f64).ln();
        let t_max = 20_000;
        let random = random_losses(k, t_max, 17 + k as u64, false);
        for adversarial in [true, false] {
            let mut any = Hedge::anytime(k).unwrap();
            let mut dbl = Hedge::doubling(k).unwrap();
            let mut run_any = Run::new(k);
            let mut run_dbl = Run::new(k);
            for s in 0..t_max {
                let t = (s + 1) as f64;
                let (la, ld) = if adversarial {
                    (
                        most_likely_action_loss(any.play()),
                        most_likely_action_loss(dbl.play()),
                    )
                } else {
                    (random[s].clone(), random[s].clone())
                };
                let eta_t = any.eta();
                assert!((eta_t - 2.0 * (ln_k / t).sqrt()).abs() <= 1e-15);
                run_any.step(&mut any, &la);
                run_dbl.step(&mut dbl, &ld);
                let tol = TOL * t * k as f64;
                let b_any = (t * ln_k).sqrt() - ln_k.sqrt() / 4.0;
                let b_dbl = ((t * ln_k).sqrt() - (ln_k / 2.0).sqrt()) / (2f64.sqrt() - 1.0);
                assert!(
                    run_any.regret() <= any.regret_bound() + tol,
                    "anytime t={t}"
                );
                assert!(
                    any.regret_bound() <= b_any + tol,
                    "anytime closed form t={t}"
                );
                assert!(
                    run_dbl.regret() <= dbl.regret_bound() + tol,
                    "doubling t={t}"
                );
                assert!(
                    dbl.regret_bound() <= b_dbl + tol,
                    "doubling closed form t={t}"
                );
            }
            eprintln!(
                "hedge K={k} T={t_max} {}: anytime regret {:.3} (bound {:.3}), doubling {:.3} (bound {:.3})",
                if adversarial { "adversary" } else { "random" },
                run_any.regret(),
                (t_max as f64 * ln_k).sqrt() - ln_k.sqrt() / 4.0,
                run_dbl.regret(),
                ((t_max as f64 * ln_k).sqrt() - (ln_k / 2.0).sqrt()) / (2f64.sqrt() - 1.0)
            );
        }
    }
}

/// docs/theory.md §3.1 "Scaling", `proofs/hedge.md` (tight example). On the most-likely-action
/// adversary, with the tuned η for each horizon T ∈ {2^8, …, 2^16} (regime: a fresh learner per
/// T, K ∈ {2, 5}) and with the anytime rate (one run, regret read at the same T), the regret
/// grows like √T. Expected slope: the closed form `cyclic_regret` with η ∝ T^{-1/2} is
/// `T·c η·(1 + O(η))`, so its log-log slope is ½ + O(η); here η ≤ √(8 ln 5/2^8) = 0.22 (for K = 2
/// the correction is O(η²): (T/4)tanh(η/2) has slope ½ + η²/12), and partial cycles (T = 2^e is
/// not a multiple of 5) add O(K/T). Asserted in [0.4, 0.6].
#[test]
fn hedge_regret_slope_is_one_half_on_the_adversary() {
    let ts: Vec<usize> = (8..=16).map(|e| 1usize << e).collect();
    let tf: Vec<f64> = ts.iter().map(|&t| t as f64).collect();
    for &k in &[2usize, 5] {
        let tuned: Vec<f64> = ts
            .iter()
            .map(|&t| run_adversary(&mut Hedge::tuned(k, t).unwrap(), t).regret())
            .collect();
        let mut any = Hedge::anytime(k).unwrap();
        let mut run = Run::new(k);
        let mut anytime = Vec::new();
        for s in 1..=*ts.last().unwrap() {
            let l = most_likely_action_loss(any.play());
            run.step(&mut any, &l);
            if s.is_power_of_two() && s >= ts[0] {
                anytime.push(run.regret());
            }
        }
        let (s_tuned, s_any) = (log_log_slope(&tf, &tuned), log_log_slope(&tf, &anytime));
        eprintln!("hedge slope K={k}: tuned {s_tuned:.4}, anytime {s_any:.4}");
        assert!((0.4..=0.6).contains(&s_tuned), "tuned slope {s_tuned}");
        assert!((0.4..=0.6).contains(&s_any), "anytime slope {s_any}");
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §3.1 multiplicative weights, β form.

/// docs/theory.md §3.1 (MW form), `proofs/multiplicative_weights.md`. With
/// β = 1/(1 + √(2 ln K/T)) and losses in [0,1]: `(1/T)Σ p_t·ℓ_t ≤ min_i L_{T,i}/T + Δ_T`,
/// Δ_T = √(2 ln K/T) + ln K/T, and the sharper Freund–Schapire form
/// `Σ p_t·ℓ_t ≤ (ln(1/β) L* + ln K)/(1 − β)` for every prefix. Sequences: the most-likely-action
/// adversary, random uniform, and the leader-switching sequence (action t mod K free, the others
/// cost 1). The first 50 plays are also checked against the literal product
/// `W_t(i) = β^{L_{t−1}(i)}` normalised (relative 1e-12: 50 products of exact powers).
#[test]
fn multiplicative_weights_beta_bound() {
    for &k in &[2usize, 4, 16] {
        for &t in &[10usize, 100, 1000, 10_000] {
            let ln_k = (k as f64).ln();
            let beta = 1.0 / (1.0 + (2.0 * ln_k / t as f64).sqrt());
            let random = random_losses(k, t, 5, false);
            for kind in 0..3 {
                let mut mw = MultiplicativeWeights::tuned(k, t).unwrap();
                assert_eq!(mw.beta(), beta);
                let mut run = Run::new(k);
                let mut w = vec![1.0f64; k];
                for s in 0..t {
                    let l = match kind {
                        0 => most_likely_action_loss(mw.play()),
                        1 => random[s].clone(),
                        _ => (0..k).map(|i| if i == s % k { 0.0 } else { 1.0 }).collect(),
                    };
                    if s < 50 {
                        let total: f64 = w.iter().sum();
                        for (p, wi) in mw.play().iter().zip(&w) {
                            assert!((p - wi / total).abs() <= 1e-12 * (wi / total).max(1e-300));
                        }
                        for (wi, li) in w.iter_mut().zip(&l) {
                            *wi *= beta.powf(*li);
                        }
                    }
                    run.step(&mut mw, &l);
                    let fs = ((1.0 / beta).ln() * run.best() + ln_k) / (1.0 - beta);
                    assert!(run.learner_loss <= fs + TOL * ((s + 1) * k) as f64);
                }
                let tol = TOL * (t * k) as f64;
                let delta = (2.0 * ln_k / t as f64).sqrt() + ln_k / t as f64;
                let tf = t as f64;
                assert!(
                    run.learner_loss / tf <= run.best() / tf + delta + tol / tf,
                    "K={k} T={t} kind {kind}: {} > {} + {delta}",
                    run.learner_loss / tf,
                    run.best() / tf
                );
                assert!(run.regret() <= mw.regret_bound() + tol);
                if t == 10_000 && kind == 0 {
                    eprintln!(
                        "MW-β K={k} T={t} adversary: average regret {:.5}, Δ_T {delta:.5}",
                        run.regret() / tf
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §3.2 Follow-the-Leader.

/// docs/theory.md §3.2 (failure on linear losses), `proofs/follow_the_leader.md` (Proposition F1).
/// ℓ_1 = (½, 0), then (0, 1), (1, 0) alternately. FTL plays e_0 at t = 1 (tie → lowest index,
/// pays ½), then always the action that is about to cost 1 (after round 1, L = (½, 0); each
/// later round adds 1 to the action FTL just played). After T rounds L_T = (T/2, (T−1)/2) for
/// T odd and ((T−1)/2, T/2) for T even, so min_i L_{T,i} = (T−1)/2 and
/// **R_T = ½ + (T − 1) − (T − 1)/2 = T/2 exactly**, for every T ≥ 1. All quantities are
/// multiples of ½ below 2^52, so the floating-point sums are exact and the test asserts
/// equality. The be-the-leader bound (Σ f_t(x_t) − f_t(x_{t+1}) = ½ + (T−1)) is checked too.
#[test]
fn ftl_alternating_linear_losses_regret_is_exactly_t_over_two() {
    let mut ftl = FollowTheLeader::new(2).unwrap();
    let mut run = Run::new(2);
    for t in 1..=2000usize {
        let l: &[f64] = if t == 1 {
            &[0.5, 0.0]
        } else if t % 2 == 0 {
            &[0.0, 1.0]
        } else {
            &[1.0, 0.0]
        };
        let expected_play = if t % 2 == 1 { 0 } else { 1 };
        assert_eq!(ftl.leader_index(), Some(expected_play), "round {t}");
        run.step(&mut ftl, l);
        assert_eq!(run.regret(), t as f64 / 2.0, "round {t}");
        assert_eq!(ftl.regret().regret, t as f64 / 2.0);
        assert_eq!(ftl.regret_bound(), t as f64 - 0.5);
    }
}

/// The quadratic family of docs/theory.md §3.2: f_t(x) = (α/2)(x − z_t)² on [−1, 1], z_t ∈ {−1, 1}.
/// Independent regret: the learner pays Σ(α/2)(x_t − z_t)²; the best fixed point is the mean z̄
/// (in [−1, 1]), which pays (α/2)Σ(z̄ − z_t)² = (α/2)T(1 − z̄²) since z_t² = 1.
struct QuadRun {
    alpha: f64,
    paid: f64,
    sum_z: f64,
    rounds: usize,
}

impl QuadRun {
    fn step(&mut self, learner: &mut dyn OnlineLearner, z: f64) {
        let x = learner.play()[0];
        assert!((-1.0..=1.0).contains(&x));
        self.paid += 0.5 * self.alpha * (x - z) * (x - z);
        self.sum_z += z;
        self.rounds += 1;
        learner
            .update_with(Loss::Quadratic {
                curvature: self.alpha,
                center: &[z],
            })
            .unwrap();
    }
    fn regret(&self) -> f64 {
        let t = self.rounds as f64;
        let mean = self.sum_z / t;
        self.paid - 0.5 * self.alpha * t * (1.0 - mean * mean)
    }
}

/// z-sequences for the quadratic family: 0 alternating +1, −1; 1 adversarial against the
/// current play (z_t = −1 if x_t ≥ 0, else +1, the centre farther from x_t); 2 random ±1.
fn next_z(kind: usize, t: usize, x: f64, rng: &mut ChaCha8Rng) -> f64 {
    match kind {
        0 => {
            if t.is_multiple_of(2) {
                1.0
            } else {
                -1.0
            }
        }
        1 => {
            if x >= 0.0 {
                -1.0
            } else {
                1.0
            }
        }
        _ => {
            if rng.random::<bool>() {
                1.0
            } else {
                -1.0
            }
        }
    }
}

/// docs/theory.md §3.2 (strongly convex) and §3.4 (strongly convex OGD),
/// `proofs/follow_the_leader.md` (Theorem F2) and `proofs/online_gradient_descent.md`
/// (Theorem O3). On f_t = (α/2)(x − z_t)² over [−1, 1] (α-strongly convex, G = 2α-Lipschitz),
/// for α ∈ {0.5, 1, 3}, the three z-sequences, and every t ≤ 10^4:
/// FTL: `R_t ≤ (2G²/α) H_t = 8α H_t ≤ 8α(1 + ln t)` (H_t the harmonic number), and the
/// be-the-leader sum is ≥ R_t; OGD with η_t = 1/(αt): `R_t ≤ (G²/(2α)) H_t = 2α H_t`.
/// Regrets are recomputed here (QuadRun); tolerance 1e-12·αt (sums of t terms ≤ 2α). On the
/// adversarial sequence both regrets are also checked against their exact closed forms.
#[test]
fn strongly_convex_quadratic_losses_give_logarithmic_regret() {
    for &alpha in &[0.5, 1.0, 3.0] {
        for kind in 0..3 {
            let dom = Domain::interval(-1.0, 1.0).unwrap();
            let mut ftl = FollowTheLeader::on(dom.clone()).unwrap();
            let mut ogd = OnlineGradientDescent::strongly_convex(dom, alpha).unwrap();
            let mut rf = QuadRun {
                alpha,
                paid: 0.0,
                sum_z: 0.0,
                rounds: 0,
            };
            let mut ro = QuadRun {
                alpha,
                paid: 0.0,
                sum_z: 0.0,
                rounds: 0,
            };
            let mut rng_f = ChaCha8Rng::seed_from_u64(3);
            let mut rng_o = ChaCha8Rng::seed_from_u64(3);
            let mut harmonic = 0.0;
            for t in 1..=10_000usize {
                harmonic += 1.0 / t as f64;
                let zf = next_z(kind, t, ftl.play()[0], &mut rng_f);
                let zo = next_z(kind, t, ogd.play()[0], &mut rng_o);
                rf.step(&mut ftl, zf);
                ro.step(&mut ogd, zo);
                let tol = 1e-12 * alpha * t as f64;
                assert!(
                    rf.regret() <= ftl.regret_bound() + tol,
                    "FTL be-the-leader t={t}"
                );
                assert!(rf.regret() <= 8.0 * alpha * harmonic + tol);
                assert!(8.0 * alpha * harmonic <= 8.0 * alpha * (1.0 + (t as f64).ln()) + 1e-12);
                assert!(
                    ro.regret() <= ogd.regret_bound() + tol,
                    "OGD data bound t={t}"
                );
                assert!(ogd.regret_bound() <= 2.0 * alpha * harmonic + tol);
                assert!((ftl.regret().regret - rf.regret()).abs() <= 1e-9 * alpha * t as f64);
            }
            if kind == 1 {
                // Exact regret on the adversarial sequence (proofs/follow_the_leader.md, F2
                // tight example): FTL starts at x_1 = −1, then S_t = Σz = 0 (t even), −1 (t odd
                // ≥ 3), so for T even R_T = α[3 + Σ_{j=2}^{T/2}(1/(2j−1) + 1/(2(2j−1)²))];
                // OGD starts at x_1 = 0 and pays 3α/2 less. Tolerance 1e-9·αT (sums of T terms).
                let tail: f64 = (2..=5000)
                    .map(|j| {
                        let o = (2 * j - 1) as f64;
                        1.0 / o + 0.5 / (o * o)
                    })
                    .sum();
                assert!((rf.regret() - alpha * (3.0 + tail)).abs() <= 1e-9 * alpha * 1e4);
                assert!((ro.regret() - alpha * (1.5 + tail)).abs() <= 1e-9 * alpha * 1e4);
            }
            eprintln!(
                "quadratic α={alpha} z-kind {kind} T=1e4: FTL regret {:.4} (bound {:.2}), \
                 OGD regret {:.4} (bound {:.2})",
                rf.regret(),
                8.0 * alpha * harmonic,
                ro.regret(),
                2.0 * alpha * harmonic
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §3.3 FTRL.

proptest! {
    #![proptest_config(config())]

    /// docs/theory.md §3.3, `proofs/ftrl.md` (Theorem R1, Shalev-Shwartz 2012 Thm 2.11), on random
    /// linear losses z_t ∈ [0,1]^K: Euclidean FTRL satisfies
    /// `R_T ≤ (1 − 1/K)/(2η) + η Σ_t ‖z_t‖₂²`, entropic FTRL `R_T ≤ ln K/η + η Σ_t ‖z_t‖_∞²`
    /// (both recomputed here). Identities: entropic FTRL plays exactly Hedge's distribution
    /// (same η; ≤ 1e-15 per entry, same formula in a different code path), and Euclidean FTRL
    /// plays `Π_Δ(−ηL_{t−1})` computed here by bisection (≤ 1e-9: 200 halvings of an interval of
    /// width ≤ 1 + range, far past 1e-15, plus the sort-based rounding).
    #[test]
    fn ftrl_regret_within_shalev_shwartz_bound(
        k in 1usize..7, t in 1usize..300, log_eta in -4.0f64..1.0, seed in any::<u64>()
    ) {
        let eta = 10f64.powf(log_eta);
        let losses = random_losses(k, t, seed, false);
        let mut euc = Ftrl::euclidean(k, eta).unwrap();
        let mut ent = Ftrl::entropic(k, eta).unwrap();
        let mut hedge = Hedge::with_eta(k, eta).unwrap();
        let (mut re, mut rn) = (Run::new(k), Run::new(k));
        let (mut sq2, mut sqinf) = (0.0, 0.0);
        let mut cum = vec![0.0; k];
        for l in &losses {
            let target: Vec<f64> = cum.iter().map(|c: &f64| -eta * c).collect();
            let expect = bisection_projection(&target);
            for (a, b) in euc.play().iter().zip(&expect) {
                prop_assert!((a - b).abs() <= 1e-9, "Euclidean play {a} vs {b}");
            }
            for (a, b) in ent.play().iter().zip(hedge.play()) {
                prop_assert!((a - b).abs() <= 1e-15);
            }
            sq2 += l.iter().map(|x| x * x).sum::<f64>();
            sqinf += l.iter().fold(0.0f64, |m, x| m.max(x * x));
            re.step(&mut euc, l);
            rn.step(&mut ent, l);
            hedge.update(l).unwrap();
            for (c, x) in cum.iter_mut().zip(l) {
                *c += x;
            }
        }
        let tol = TOL * (t * k) as f64;
        let kf = k as f64;
        let b_euc = (1.0 - 1.0 / kf) / (2.0 * eta) + eta * sq2;
        let b_ent = kf.ln() / eta + eta * sqinf;
        prop_assert!(re.regret() <= b_euc + tol, "Euclidean {} > {b_euc}", re.regret());
        prop_assert!(rn.regret() <= b_ent + tol, "entropic {} > {b_ent}", rn.regret());
        prop_assert!((euc.regret_bound() - b_euc).abs() <= tol * b_euc.max(1.0));
        prop_assert!((ent.regret_bound() - b_ent).abs() <= tol * b_ent.max(1.0));
    }

    /// `proofs/online_gradient_descent.md` (Lemma P): the sort-based projection returns the
    /// Euclidean projection onto Δ_K. Checked against the optimality (KKT) conditions, which do
    /// not depend on how it was computed: w ∈ Δ_K, and with θ := v_i − w_i on the support,
    /// v_i − w_i = θ for every w_i > 0 and v_i ≤ θ for every w_i = 0 (tolerance 1e-12·(1 + |v|∞):
    /// a few roundings of numbers of that size); and against the bisection projection (1e-9).
    #[test]
    fn simplex_projection_satisfies_the_optimality_conditions(
        v in proptest::collection::vec(-50.0f64..50.0, 1..40), scale in 0.0f64..3.0
    ) {
        let v: Vec<f64> = v.iter().map(|x| x * 10f64.powf(scale - 1.0)).collect();
        let mut w = v.clone();
        project_onto_simplex(&mut w);
        let tol = 1e-12 * (1.0 + v.iter().fold(0.0f64, |m, x| m.max(x.abs())));
        prop_assert!(w.iter().all(|&x| x >= 0.0));
        prop_assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-14);
        let i = (0..w.len()).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap();
        let theta = v[i] - w[i];
        for j in 0..w.len() {
            if w[j] > 0.0 {
                prop_assert!((v[j] - w[j] - theta).abs() <= tol);
            } else {
                prop_assert!(v[j] <= theta + tol);
            }
        }
        for (a, b) in w.iter().zip(bisection_projection(&v)) {
            prop_assert!((a - b).abs() <= 1e-9);
        }
    }
}

/// docs/theory.md §3.3, `proofs/ftrl.md` (tight example). Euclidean FTRL on Δ_2 against the
/// most-likely-action adversary: at L = (c, c) it plays (½, ½) (tie → e_0 is hit), at
/// L = (c + 1, c) it plays Π(−ηL) = ((1 − η)/2, (1 + η)/2) (η ≤ 1) and e_1 is hit; so each pair of
/// rounds costs 1 + η/2 against the best action's 1 and **R_T = Tη/4 exactly** (T even), against
/// the asserted bound 1/(4η) + ηT. Tolerance 1e-12·T·K.
#[test]
fn ftrl_euclidean_regret_on_the_cyclic_adversary_is_t_eta_over_four() {
    for &eta in &[0.01, 0.1, 0.5, 1.0] {
        let mut f = Ftrl::euclidean(2, eta).unwrap();
        let mut run = Run::new(2);
        for s in 0..2000usize {
            let l = most_likely_action_loss(f.play());
            assert_eq!(l[s % 2], 1.0);
            run.step(&mut f, &l);
            let t = (s + 1) as f64;
            if s % 2 == 1 {
                assert!(
                    (run.regret() - t * eta / 4.0).abs() <= TOL * t * 2.0,
                    "η={eta} t={t}"
                );
            }
            assert!(run.regret() <= 1.0 / (4.0 * eta) + eta * t + TOL * t * 2.0);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §3.4 Online gradient descent.

/// docs/theory.md §3.4, `proofs/online_gradient_descent.md` (Theorems O1, O2), on the convex family
/// f_t(x) = |x − z_t| over [−1, 1] (G = 1, D = 2), given to OGD as subgradients. The true regret
/// is recomputed here: for z_t ∈ {±1} and u ∈ [−1, 1], Σ_t|u − z_t| = T − uΣz_t, minimised at
/// T − |Σz_t|. Sequences: adversarial (z_t = −1 if x_t ≥ 0 else +1) and random ±1.
/// Zinkevich η_t = D/(G√t): `R_t ≤ (3/2)GD√t = 3√t` at every t ≤ 10^4; constant
/// η = D/(G√T): `R_T ≤ GD√T = 2√T` at T = 10^4. The tracker's regret (against the linearised
/// models, Remark L) is ≥ the true regret, and the data-dependent bound ≥ the tracker's regret.
#[test]
fn ogd_regret_within_zinkevich_bounds_on_absolute_losses() {
    let t_max = 10_000usize;
    for adversarial in [true, false] {
        let dom = Domain::interval(-1.0, 1.0).unwrap();
        let mut zk = OnlineGradientDescent::convex(dom.clone(), 1.0).unwrap();
        let mut cst = OnlineGradientDescent::tuned(dom, 1.0, t_max).unwrap();
        for (name, learner) in [("zinkevich", &mut zk), ("constant", &mut cst)] {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let (mut paid, mut sum_z) = (0.0, 0.0);
            for t in 1..=t_max {
                let x = learner.play()[0];
                let z = if adversarial {
                    if x >= 0.0 {
                        -1.0
                    } else {
                        1.0
                    }
                } else if rng.random::<bool>() {
                    1.0
                } else {
                    -1.0
                };
                paid += (x - z).abs();
                sum_z += z;
                let g = if x > z { 1.0 } else { -1.0 };
                learner
                    .update_with(Loss::Gradient {
                        value: (x - z).abs(),
                        gradient: &[g],
                        curvature: 0.0,
                    })
                    .unwrap();
                let regret = paid - (t as f64 - sum_z.abs());
                let tol = TOL * t as f64;
                assert!(
                    regret <= learner.regret().regret + tol,
                    "{name} t={t}: linearised"
                );
                assert!(learner.regret().regret <= learner.regret_bound() + tol);
                if name == "zinkevich" {
                    assert!(regret <= 3.0 * (t as f64).sqrt() + tol, "{name} t={t}");
                    assert!(learner.regret_bound() <= 3.0 * (t as f64).sqrt() + tol);
                } else if t == t_max {
                    assert!(regret <= 2.0 * (t as f64).sqrt() + tol, "{name} T={t}");
                    assert!(learner.regret_bound() <= 2.0 * (t as f64).sqrt() + tol);
                }
                if t == t_max {
                    eprintln!(
                        "OGD {name} |x − z| {}: T={t} regret {regret:.3}, bound {:.3}",
                        if adversarial { "adversary" } else { "random" },
                        if name == "zinkevich" { 3.0 } else { 2.0 } * (t as f64).sqrt()
                    );
                }
            }
        }
    }
}

/// docs/theory.md §3.4, `proofs/online_gradient_descent.md` (Theorem O2, any constant step): with a
/// constant η, `R_T ≤ (D²/η + ηG²T)/2` for every T, whatever η. On |x − z_t| over [−1, 1]
/// (D = 2, G = 1), adversarial and random z, η ∈ {0.001, 0.01, 0.1, 1}, every t ≤ 4000; the
/// true regret is recomputed as in the test above. On the adversary the regret is exactly tη/2
/// at even t (x alternates between 0 and −η), so the ηG²T/2 term is attained.
#[test]
fn ogd_constant_step_regret_within_d2_over_eta_plus_eta_g2_t_over_two() {
    for &eta in &[0.001, 0.01, 0.1, 1.0] {
        for adversarial in [true, false] {
            let dom = Domain::interval(-1.0, 1.0).unwrap();
            let mut ogd = OnlineGradientDescent::new(dom, StepSize::Constant(eta))
                .unwrap()
                .with_lipschitz(1.0)
                .unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let (mut paid, mut sum_z) = (0.0, 0.0);
            for t in 1..=4000usize {
                let x = ogd.play()[0];
                let z = if adversarial {
                    if x >= 0.0 {
                        -1.0
                    } else {
                        1.0
                    }
                } else if rng.random::<bool>() {
                    1.0
                } else {
                    -1.0
                };
                paid += (x - z).abs();
                sum_z += z;
                let g = if x > z { 1.0 } else { -1.0 };
                ogd.update_with(Loss::Gradient {
                    value: (x - z).abs(),
                    gradient: &[g],
                    curvature: 0.0,
                })
                .unwrap();
                let regret = paid - (t as f64 - sum_z.abs());
                let bound = (4.0 / eta + eta * t as f64) / 2.0;
                if adversarial && t % 2 == 0 {
                    // Tight example (proof file): x alternates 0, −η (η ≤ 1), z alternates
                    // −1, +1, so the regret is exactly tη/2 at even t.
                    assert!((regret - eta * t as f64 / 2.0).abs() <= TOL * t as f64);
                }
                assert!(
                    regret <= bound + TOL * t as f64,
                    "η={eta} t={t}: {regret} > {bound}"
                );
                assert!(ogd.regret_bound() <= bound + TOL * t as f64);
            }
        }
    }
}

/// docs/theory.md §3.4, `proofs/online_gradient_descent.md` (Theorem O1 with the centred-gradient
/// remark). Linear losses on the simplex Δ_K, K ∈ {2, 5, 20}, from the most-likely-action
/// adversary and random [0,1] losses: the centred gradient has ‖ℓ − ℓ̄𝟙‖₂ ≤ √K/2 =: G, D = √2,
/// so Zinkevich's rate gives `R_t ≤ (3/2)GD√t` at every t ≤ 5000 (regret recomputed here).
#[test]
fn ogd_regret_within_zinkevich_bound_on_the_simplex() {
    for &k in &[2usize, 5, 20] {
        let g = (k as f64).sqrt() / 2.0;
        let d = 2f64.sqrt();
        let random = random_losses(k, 5000, 23, false);
        for adversarial in [true, false] {
            let mut ogd = OnlineGradientDescent::convex(Domain::simplex(k).unwrap(), g).unwrap();
            let mut run = Run::new(k);
            for s in 0..5000 {
                let l = if adversarial {
                    most_likely_action_loss(ogd.play())
                } else {
                    random[s].clone()
                };
                run.step(&mut ogd, &l);
                let t = (s + 1) as f64;
                let tol = TOL * t * k as f64;
                assert!(run.regret() <= 1.5 * g * d * t.sqrt() + tol, "K={k} t={t}");
                assert!(run.regret() <= ogd.regret_bound() + tol);
            }
            eprintln!(
                "OGD simplex K={k} {}: T=5000 regret {:.3}, bound {:.3}",
                if adversarial { "adversary" } else { "random" },
                run.regret(),
                1.5 * g * d * 5000f64.sqrt()
            );
        }
    }
}

/// Slopes (docs/theory.md §3 test-matrix row: "√T against log T slopes"). Regime: T ∈ {2^8, …, 2^16},
/// one run per learner, regret read at those T.
/// - OGD (Zinkevich) on the |x − z| adversary of
///   `ogd_regret_within_zinkevich_bounds_on_absolute_losses`:
///   slope in [0.4, 0.6] (the iterate oscillates around 0 with amplitude ≈ η_t ∝ t^{-1/2}, so the
///   regret Σ|x_t| + |Σz_t| grows like Σ_t t^{-1/2} ∝ √T).
/// - FTL and OGD(1/(αt)) on the adversarial quadratic family (α = 1): the regret is Θ(log T)
///   (upper bound 8H_T resp. 2H_T; the adversary forces |x_t| ≈ 1/t, hence a ln T lower-order
///   growth), so the log-log slope is d ln R/d ln T = b/(a + b ln T) ≈ 1/ln T ≈ 0.1; asserted
///   ≤ 0.25, well separated from ½, and the regret increment per doubling of T stays within a
///   factor 2 of its first value (logarithmic, not polynomial, growth).
#[test]
fn regret_slopes_sqrt_t_for_convex_and_log_t_for_strongly_convex() {
    let ts: Vec<usize> = (8..=16).map(|e| 1usize << e).collect();
    let tf: Vec<f64> = ts.iter().map(|&t| t as f64).collect();
    let t_max = *ts.last().unwrap();
    // OGD on |x − z|, adversarial.
    let mut ogd = OnlineGradientDescent::convex(Domain::interval(-1.0, 1.0).unwrap(), 1.0).unwrap();
    let (mut paid, mut sum_z, mut ogd_r) = (0.0, 0.0, Vec::new());
    for t in 1..=t_max {
        let x = ogd.play()[0];
        let z = if x >= 0.0 { -1.0 } else { 1.0 };
        paid += (x - z).abs();
        sum_z += z;
        let g = if x > z { 1.0 } else { -1.0 };
        ogd.update_with(Loss::Gradient {
            value: (x - z).abs(),
            gradient: &[g],
            curvature: 0.0,
        })
        .unwrap();
        if t.is_power_of_two() && t >= ts[0] {
            ogd_r.push(paid - (t as f64 - sum_z.abs()));
        }
    }
    let s_ogd = log_log_slope(&tf, &ogd_r);
    // Strongly convex: FTL and OGD 1/(αt), adversarial z.
    let dom = Domain::interval(-1.0, 1.0).unwrap();
    let mut ftl = FollowTheLeader::on(dom.clone()).unwrap();
    let mut sc = OnlineGradientDescent::strongly_convex(dom, 1.0).unwrap();
    let mut rf = QuadRun {
        alpha: 1.0,
        paid: 0.0,
        sum_z: 0.0,
        rounds: 0,
    };
    let mut ro = QuadRun {
        alpha: 1.0,
        paid: 0.0,
        sum_z: 0.0,
        rounds: 0,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let (mut ftl_r, mut sc_r) = (Vec::new(), Vec::new());
    for t in 1..=t_max {
        let zf = next_z(1, t, ftl.play()[0], &mut rng);
        let zo = next_z(1, t, sc.play()[0], &mut rng);
        rf.step(&mut ftl, zf);
        ro.step(&mut sc, zo);
        if t.is_power_of_two() && t >= ts[0] {
            ftl_r.push(rf.regret());
            sc_r.push(ro.regret());
        }
    }
    let (s_ftl, s_sc) = (log_log_slope(&tf, &ftl_r), log_log_slope(&tf, &sc_r));
    eprintln!(
        "slopes: OGD |x−z| {s_ogd:.4}; FTL quadratic {s_ftl:.4}; OGD 1/(αt) quadratic {s_sc:.4}"
    );
    eprintln!("  OGD regrets {ogd_r:.3?}\n  FTL regrets {ftl_r:.4?}\n  OGD-sc regrets {sc_r:.4?}");
    assert!((0.4..=0.6).contains(&s_ogd), "OGD slope {s_ogd}");
    for (name, s, r) in [("FTL", s_ftl, &ftl_r), ("OGD-sc", s_sc, &sc_r)] {
        assert!((0.0..=0.25).contains(&s), "{name} slope {s}");
        let incs: Vec<f64> = r.windows(2).map(|w| w[1] - w[0]).collect();
        for inc in &incs {
            assert!(
                *inc <= 2.0 * incs[0].abs().max(1e-3),
                "{name} increments {incs:?}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// docs/theory.md §2.5 IL4 oscillator as an online problem.

/// The IL4 "Oscillator" (docs/theory.md §2.5) seen by DAgger's online learner, with roll-in by the
/// learner (β_i ≡ 0). One observation o shared by A and B, q = π(0|o); from either state action
/// 0 leads to B and action 1 to A; start at A; expert A→0, B→1; loss = expected 0-1 disagreement
/// under d_q = (1/T)Σ_t d^t_q. Forward DP: d^1 = A and d^t(B) = q for t ≥ 2 (the next state only
/// depends on the action), so d_q(B) = (T−1)q/T and the round loss vector over actions (0, 1) is
/// c(q) = (d_q(B), d_q(A)) = ((T−1)q/T, 1 − (T−1)q/T) ∈ [0,1]². `il4_loss` computes d_q by the
/// explicit DP (not the closed form), and the test checks it against the closed form.
fn il4_loss(q: f64, horizon: usize) -> [f64; 2] {
    // Forward DP over the two states (A = 0, B = 1).
    let mut d = [1.0, 0.0];
    let mut avg = [0.0, 0.0];
    for _ in 0..horizon {
        avg[0] += d[0] / horizon as f64;
        avg[1] += d[1] / horizon as f64;
        let mass = d[0] + d[1];
        d = [mass * (1.0 - q), mass * q];
    }
    [avg[1], avg[0]]
}

/// docs/theory.md §2.5 (IL4) and §3.2, `proofs/follow_the_leader.md` (Proposition F3), and
/// `proofs/hedge.md` (DAgger corollary). Horizon T = 20, N ∈ {10, 100, 1000, 10 000} rounds.
/// FTL (argmin of the aggregated losses, ties → action 0) keeps D = L_0 − L_1 ∈ (−1, (T−2)/T],
/// which gives **γ_N = (T−2)/(2(T−1)) + e/N with |e| < T/(2T−2)** (derivation in the proof
/// file): 0.47368… ± 0.5263/N at T = 20 — about ½ and not vanishing. Hedge with
/// η = √(8|O| ln|A|/N) (|O| = 1, |A| = 2) obeys **γ_N ≤ √(|O| ln|A|/(2N))**, which → 0.
#[test]
fn il4_oscillator_ftl_average_regret_stays_half_while_hedge_vanishes() {
    let horizon = 20usize;
    let tf = horizon as f64;
    for q in [0.0, 0.3, 1.0] {
        let c = il4_loss(q, horizon);
        let b = (tf - 1.0) * q / tf;
        assert!((c[0] - b).abs() <= 1e-15 && (c[1] - (1.0 - b)).abs() <= 1e-15);
    }
    let limit = (tf - 2.0) / (2.0 * (tf - 1.0));
    for &n in &[10usize, 100, 1000, 10_000] {
        let mut ftl = FollowTheLeader::new(2).unwrap();
        let eta = (8.0 * 2f64.ln() / n as f64).sqrt();
        let mut hedge = Hedge::with_eta(2, eta).unwrap();
        let (mut rf, mut rh) = (Run::new(2), Run::new(2));
        for _ in 0..n {
            let lf = il4_loss(ftl.play()[0], horizon);
            rf.step(&mut ftl, &lf);
            let lh = il4_loss(hedge.play()[0], horizon);
            rh.step(&mut hedge, &lh);
        }
        let nf = n as f64;
        let (gf, gh) = (rf.regret() / nf, rh.regret() / nf);
        let hedge_bound = (2f64.ln() / (2.0 * nf)).sqrt();
        eprintln!(
            "IL4 T=20 N={n}: FTL γ_N {gf:.5} (limit {limit:.5}), Hedge γ_N {gh:.5} (bound {hedge_bound:.5}), \
             Hedge final q {:.4}",
            hedge.play()[0]
        );
        let tol = TOL * nf * 2.0;
        assert!(
            (gf - limit).abs() < tf / ((2.0 * tf - 2.0) * nf) + tol,
            "FTL γ_N {gf}"
        );
        assert!(
            gh <= hedge_bound + tol / nf,
            "Hedge γ_N {gh} > {hedge_bound}"
        );
        assert!(rh.regret() <= hedge.regret_bound() + tol);
    }
}

// ---------------------------------------------------------------------------------------------
// Settings and inputs.

/// docs/design.md "settings are checked before work starts" and the learners' documented loss ranges:
/// every bad setting is an `Error::Setting` naming it; bad losses are typed errors that leave
/// the learner unchanged (same play, no round recorded).
#[test]
fn bad_settings_and_losses_are_typed_errors() {
    fn setting<T: std::fmt::Debug>(r: Result<T, Error>, expected: &str) {
        match r {
            Err(Error::Setting { name, .. }) => assert_eq!(name, expected),
            other => panic!("expected a `{expected}` setting error, got {other:?}"),
        }
    }
    setting(Hedge::with_eta(3, 0.0), "eta");
    setting(Hedge::with_eta(3, -1.0), "eta");
    setting(Hedge::with_eta(3, f64::NAN), "eta");
    setting(Hedge::with_eta(3, f64::INFINITY), "eta");
    setting(Hedge::tuned(3, 0), "horizon");
    setting(Hedge::tuned(0, 10), "domain");
    setting(Hedge::with_range(2, HedgeRate::Anytime, 0.0), "loss_bound");
    for beta in [0.0, 1.0, -0.5, 1.5, f64::NAN] {
        setting(MultiplicativeWeights::new(2, beta), "beta");
    }
    setting(MultiplicativeWeights::tuned(2, 0), "horizon");
    setting(FollowTheLeader::new(0), "domain");
    setting(
        FollowTheLeader::on(Domain::Box {
            lower: vec![1.0],
            upper: vec![0.0],
        }),
        "domain",
    );
    setting(Ftrl::euclidean(2, 0.0), "eta");
    setting(Ftrl::entropic(2, f64::NAN), "eta");
    let simplex = Domain::simplex(3).unwrap();
    setting(
        OnlineGradientDescent::convex(simplex.clone(), 0.0),
        "lipschitz",
    );
    setting(
        OnlineGradientDescent::strongly_convex(simplex.clone(), -1.0),
        "modulus",
    );
    setting(
        OnlineGradientDescent::new(simplex.clone(), StepSize::Constant(0.0)),
        "eta",
    );
    setting(
        OnlineGradientDescent::tuned(simplex.clone(), 1.0, 0),
        "horizon",
    );
    setting(LearnerSpec::build_named("sgd", 2).map(|_| ()), "learner");
    setting(
        LearnerSpec::Hedge(HedgeRate::Fixed(-2.0))
            .build(2)
            .map(|_| ()),
        "eta",
    );

    // Bad losses leave the learner unchanged.
    let mut learners: Vec<Box<dyn OnlineLearner>> = vec![
        Box::new(Hedge::tuned(3, 10).unwrap()),
        Box::new(MultiplicativeWeights::tuned(3, 10).unwrap()),
        Box::new(FollowTheLeader::new(3).unwrap()),
        Box::new(Ftrl::euclidean(3, 0.1).unwrap()),
        Box::new(Ftrl::entropic(3, 0.1).unwrap()),
        Box::new(OnlineGradientDescent::convex(simplex.clone(), 3f64.sqrt() / 2.0).unwrap()),
    ];
    for l in &mut learners {
        l.update(&[0.2, 0.9, 0.4]).unwrap();
        let before = l.play().to_vec();
        let name = l.name();
        setting(l.update(&[0.1, 0.2]), "loss");
        assert!(
            matches!(
                l.update(&[0.1, f64::NAN, 0.0]),
                Err(Error::NonFinite { .. })
            ),
            "{name}"
        );
        assert!(matches!(
            l.update(&[0.1, f64::INFINITY, 0.0]),
            Err(Error::NonFinite { .. })
        ));
        // Hedge, MW and entropic FTRL take linear losses only: Unsupported is also correct.
        let r = l.update_with(Loss::Quadratic {
            curvature: -1.0,
            center: &[0.0; 3],
        });
        assert!(
            matches!(
                r,
                Err(Error::Setting { name: "loss", .. }) | Err(Error::Unsupported(_))
            ),
            "{name}: {r:?}"
        );
        assert_eq!(
            l.play(),
            &before[..],
            "{name}: play changed after a rejected loss"
        );
        assert_eq!(l.rounds(), 1, "{name}: a rejected loss was recorded");
    }
    // Range checks: Hedge and MW take [0, 1]; OGD checks its declared G.
    setting(learners[0].update(&[0.0, 1.5, 0.0]), "loss");
    setting(learners[0].update(&[0.0, -0.1, 0.0]), "loss");
    setting(learners[1].update(&[0.0, 1.0 + 1e-9, 0.0]), "loss");
    assert!(
        learners[1].update(&[0.0, 1.0 + 1e-13, 0.0]).is_ok(),
        "documented 1e-12 slack"
    );
    setting(learners[5].update(&[0.0, 2.0, 0.0]), "loss");
    // Unsupported kinds.
    let q = Loss::Quadratic {
        curvature: 1.0,
        center: &[0.0; 3],
    };
    assert!(matches!(
        learners[0].update_with(q),
        Err(Error::Unsupported(_))
    ));
    assert!(matches!(
        learners[4].update_with(q),
        Err(Error::Unsupported(_))
    ));
    let mut sc = OnlineGradientDescent::strongly_convex(simplex, 2.0).unwrap();
    setting(sc.update(&[0.0, 1.0, 0.0]), "loss");
    setting(
        sc.update_with(Loss::Quadratic {
            curvature: 1.0,
            center: &[0.0; 3],
        }),
        "loss",
    );
    assert!(sc
        .update_with(Loss::Quadratic {
            curvature: 2.0,
            center: &[0.0; 3]
        })
        .is_ok());
}

//! The small planning families of docs/theory.md §1, as named constructors with their exact
//! parameters. They make bounds tight or scaling visible, and the theory tests use them. Also
//! the IRL families [`risky_lottery`] (docs/theory.md §4.4) and [`bayes_b1`] (§4.7).

use crate::error::Result;
use crate::mdp::{Mdp, Rewards};

/// P1 "geometric state": one state, one action, reward 1, a self-loop. `V* = 1/(1−γ)` and from
/// `V_0 = 0`, `V_k = (1 − γ^k)/(1 − γ)`.
pub fn geometric_state(discount: f64) -> Result<Mdp> {
    Ok(Mdp::builder(1, 1)
        .transition(0, 0, 0, 1.0)
        .rewards(Rewards::PerRow(vec![1.0]))
        .discount(discount)
        .build()?)
}

/// P2 "greedy-loss pair": state 0 (x) has action 0 "stay" (reward 0, stay) and action 1 "go"
/// (reward 0, move to y); state 1 (y) is absorbing with reward `2ε` under both actions.
/// With `V = V* + ε·(1, −1)` the two actions at x tie and the lowest index ("stay") loses
/// exactly `2γε/(1−γ)`.
pub fn greedy_loss_pair(discount: f64, epsilon: f64) -> Result<Mdp> {
    Ok(Mdp::builder(2, 2)
        .transition(0, 0, 0, 1.0)
        .transition(0, 1, 1, 1.0)
        .transition(1, 0, 1, 1.0)
        .transition(1, 1, 1, 1.0)
        .rewards(Rewards::PerRow(vec![
            0.0,
            0.0,
            2.0 * epsilon,
            2.0 * epsilon,
        ]))
        .discount(discount)
        .build()?)
}

/// P4 "PI staircase" with `n` chain states `0..n`, goal `G = n` (absorbing, reward 1) and sink
/// `Z = n + 1` (absorbing, reward 0). Chain state `i` has action 0 "right" (reward 0, to `i+1`,
/// or to G from `n−1`) and action 1 "quit" (reward `c`, to Z), with
/// `c = ½·γⁿ/(1−γ) < γⁿ/(1−γ)`. G and Z have one action each, so `m − n_states = n`.
/// Returns the model and the initial "quit everywhere" policy.
pub fn pi_staircase(n: usize, discount: f64) -> Result<(Mdp, Vec<u32>)> {
    let (g, z) = (n, n + 1);
    let c = 0.5 * discount.powi(n as i32) / (1.0 - discount);
    let mut actions = vec![2; n];
    actions.extend([1, 1]);
    let mut rows = Vec::new();
    let mut rewards = Vec::new();
    for i in 0..n {
        rows.push(vec![(if i + 1 < n { i + 1 } else { g }, 1.0)]);
        rewards.push(0.0);
        rows.push(vec![(z, 1.0)]);
        rewards.push(c);
    }
    rows.push(vec![(g, 1.0)]);
    rewards.push(1.0);
    rows.push(vec![(z, 1.0)]);
    rewards.push(0.0);
    let mdp = Mdp::builder_per_state(actions)
        .transitions_rows(rows)
        .rewards(Rewards::PerRow(rewards))
        .discount(discount)
        .build()?;
    let mut quit = vec![1u32; n];
    quit.extend([0, 0]);
    Ok((mdp, quit))
}

/// P5 "leak": two absorbing states g = 0 (reward 1) and b = 1 (reward 0); with `leak = η > 0`
/// state g moves to b with probability η (the perturbed model M̂). `leak = 0` is M.
pub fn leak(discount: f64, leak: f64) -> Result<Mdp> {
    let mut b = Mdp::builder(2, 1).transition(0, 0, 0, 1.0 - leak);
    if leak > 0.0 {
        b = b.transition(0, 0, 1, leak);
    }
    Ok(b.transition(1, 0, 1, 1.0)
        .rewards(Rewards::PerRow(vec![1.0, 0.0]))
        .discount(discount)
        .build()?)
}

/// The "risky lottery" of docs/theory.md §4.4 (M-pitfall): one decision, then the episode ends.
/// State 0 (start, reward 0) has action 0 "safe" (to state 3, reward 0) and action 1 "risky"
/// (to state 1, reward +2, or state 2, reward −10, with probability ½ each). States 1–3 have
/// one action, a self-loop. Per-state rewards `(0, 2, −10, 0)`, `γ = 1`, horizon 2 (the
/// decision at step 0, the outcome's reward at step 1), `ρ = δ_0`. The non-causal MaxEnt model
/// gives `P(risky) = (½e² + ½e⁻¹⁰)/(½e² + ½e⁻¹⁰ + 1) ≈ 0.787`; the causal (MCE) model
/// `e⁻⁴/(1 + e⁻⁴) ≈ 0.018`.
pub fn risky_lottery() -> Result<Mdp> {
    Ok(Mdp::builder_per_state(vec![2, 1, 1, 1])
        .transitions_rows(vec![
            vec![(3, 1.0)],
            vec![(1, 0.5), (2, 0.5)],
            vec![(1, 1.0)],
            vec![(2, 1.0)],
            vec![(3, 1.0)],
        ])
        .rewards(Rewards::PerState(vec![0.0, 2.0, -10.0, 0.0]))
        .discount(1.0)
        .horizon(Some(2))
        .initial(vec![1.0, 0.0, 0.0, 0.0])
        .build()?)
}

/// Bayesian-IRL family B1 (docs/theory.md §4.7): three states on a line, two actions, γ = 0.8.
/// Action 0 ("left") moves to `max(s − 1, 0)` with probability 0.8 and stays with 0.2; action 1
/// ("right") moves to `min(s + 1, 2)` with probability 0.8 and stays with 0.2 (at an end, the
/// move is a stay). Every reward is 0 (the true reward is unknown to the test: BIRL infers it)
/// and the start distribution is uniform. Returns the model and the six demonstration pairs
/// `(state, action)` of an expert that heads right and once, in the middle, goes left:
/// `(0,1), (1,1), (2,1), (2,1), (1,0), (0,1)`.
///
/// Used with the grid `{−1, −½, 0, ½, 1}³` (δ = ½, `R_max` = 1), a uniform prior and α = 2:
/// 125 rewards, small enough to enumerate the exact posterior.
pub fn bayes_b1() -> Result<(Mdp, Vec<(usize, usize)>)> {
    let mut rows = Vec::new();
    for s in 0..3usize {
        for target in [s.saturating_sub(1), (s + 1).min(2)] {
            if target == s {
                rows.push(vec![(s, 1.0)]);
            } else {
                let mut r = vec![(s, 0.2), (target, 0.8)];
                r.sort_by_key(|x| x.0);
                rows.push(r);
            }
        }
    }
    let mdp = Mdp::builder(3, 2)
        .transitions_rows(rows)
        .rewards(Rewards::PerState(vec![0.0; 3]))
        .discount(0.8)
        .initial(vec![1.0 / 3.0; 3])
        .build()?;
    Ok((mdp, vec![(0, 1), (1, 1), (2, 1), (2, 1), (1, 0), (0, 1)]))
}

//! Choosing the L2 weight `λ` of maximum-causal-entropy IRL by K-fold cross-validation of the
//! held-out causal likelihood.
//!
//! Why: empirical counts under stochastic dynamics usually make the unregularised dual
//! unbounded ([`mce`](super::mce), "When to regularise"), so a fit needs `λ > 0`, and the
//! best `λ` depends on the amount of data. The choice must not look at the true reward (which
//! a user does not have); the held-out likelihood of demonstrated actions is what the MCE
//! model itself claims to maximise (the dual equals the causal log-likelihood when the counts
//! are exact, docs/theory.md §4.5), so it is the natural criterion.
//!
//! **Procedure** ([`select_l2`]): trajectory `i` goes to fold `i mod K`. For each candidate
//! `λ` and each fold `k`, fit on the other folds ([`MaxCausalEntropy::fit`]) and add the
//! held-out log-likelihood [`MceModel::log_likelihood`](super::mce::MceModel::log_likelihood) of fold `k` (`−∞` when a held-out
//! action has probability 0, which happens when a small `λ` lets `θ` drive unvisited states'
//! probabilities below the smallest double). The chosen `λ` has the largest total (ties: the
//! first candidate in the given order); the returned fit is refitted
//! on all demonstrations at that `λ`. Cost: `K · |candidates| + 1` fits.
//!
//! ```
//! use apprentice::demos::Sampling;
//! use apprentice::envs::SlipperyGridworld;
//! use apprentice::irl::mce::MaxCausalEntropy;
//! use apprentice::irl::mce_selection::select_l2;
//! use apprentice::plan::BackwardInduction;
//! let mdp = SlipperyGridworld::new(4).finite_horizon().build()?;
//! let expert = BackwardInduction::default().solve(&mdp)?.policy();
//! let demos = Sampling::new(16, 12).with_seed(1).sample_non_stationary(&mdp, &expert)?;
//! let settings = MaxCausalEntropy::default().with_horizon(12);
//! let chosen = select_l2(&settings, &mdp, &demos, &[1e-2, 1e-1, 1.0], 4)?;
//! assert_eq!(chosen.held_out.len(), 3);
//! assert!(chosen.held_out.iter().all(|l| l.is_finite() && *l < 0.0));
//! assert!([1e-2, 1e-1, 1.0].contains(&chosen.l2));
//! assert_eq!(chosen.fit.theta().len(), mdp.n_states());
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::mce::{MaxCausalEntropy, MceFit};
use super::penalty::check_l2;
use crate::demos::Demonstrations;
use crate::error::{Error, Result};
use crate::mdp::Mdp;

/// A decade grid of λ from 1e-4 to 1, the default candidates of the command line
/// (`apprentice irl mce --l2-folds K`) and of `cargo bench --bench mce_gradient -- --l2 cv`.
pub const L2_GRID: [f64; 5] = [1e-4, 1e-3, 1e-2, 1e-1, 1.0];

/// The answer of [`select_l2`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct L2Selection {
    /// The candidates, in the order given.
    pub candidates: Vec<f64>,
    /// Total held-out log-likelihood over all folds, per candidate (`−∞` if some held-out
    /// action had probability 0).
    pub held_out: Vec<f64>,
    /// The chosen `λ`.
    pub l2: f64,
    /// The fit on all demonstrations at the chosen `λ`.
    pub fit: MceFit,
}

/// Chooses `λ` among `candidates` by `folds`-fold cross-validation (module docs). The other
/// settings (reward model, horizon, tolerances) are taken from `settings`.
///
/// Errors: no candidate, a candidate that is negative or not finite, fewer than 2 folds or
/// more folds than trajectories (each fold needs a trajectory), and any error of a fit or of
/// the likelihood (a demonstrated step outside the model or the horizon).
pub fn select_l2(
    settings: &MaxCausalEntropy,
    mdp: &Mdp,
    demos: &Demonstrations,
    candidates: &[f64],
    folds: usize,
) -> Result<L2Selection> {
    if candidates.is_empty() {
        return Err(Error::setting("candidates", "at least one λ is needed"));
    }
    for &l in candidates {
        check_l2(l)?;
    }
    let n = demos.n_trajectories();
    if folds < 2 || folds > n {
        return Err(Error::setting(
            "folds",
            format!("must be between 2 and the number of trajectories ({n}), got {folds}"),
        ));
    }
    let split = |k: usize| -> Result<(Demonstrations, Demonstrations)> {
        let (mut train, mut test) = (Vec::new(), Vec::new());
        for (i, t) in demos.trajectories().iter().enumerate() {
            if i % folds == k {
                test.push(t.clone());
            } else {
                train.push(t.clone());
            }
        }
        let wrap = |v| Demonstrations::new(v).map_err(|e| Error::setting("demos", e.to_string()));
        Ok((wrap(train)?, wrap(test)?))
    };
    let parts: Vec<_> = (0..folds).map(split).collect::<Result<_>>()?;
    let mut held_out = Vec::with_capacity(candidates.len());
    for &l2 in candidates {
        let with = settings.clone().with_l2(l2);
        let mut total = 0.0;
        for (train, test) in &parts {
            let fit = with.fit(mdp, train)?;
            // A held-out action of probability 0 makes this λ's score −∞: it loses.
            total += fit
                .model
                .log_likelihood_or_impossible(mdp, test)?
                .unwrap_or(f64::NEG_INFINITY);
        }
        held_out.push(total);
    }
    if held_out.iter().all(|&v| v == f64::NEG_INFINITY) {
        return Err(Error::setting(
            "candidates",
            "every λ gives some held-out action probability 0; try larger values",
        ));
    }
    let mut best = 0;
    for (i, &v) in held_out.iter().enumerate() {
        if v > held_out[best] {
            best = i;
        }
    }
    let l2 = candidates[best];
    let fit = settings.clone().with_l2(l2).fit(mdp, demos)?;
    Ok(L2Selection {
        candidates: candidates.to_vec(),
        held_out,
        l2,
        fit,
    })
}

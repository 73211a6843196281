//! The settings MaxEnt IRL ([`maxent`](super::maxent)) and maximum-causal-entropy IRL
//! ([`mce`](super::mce)) share, written once: the reward parameterisation, the horizon, the L2
//! weight and the L-BFGS knobs, with each method's own options in
//! [`EntropyIrl::options`]. [`MaxEnt`](super::maxent::MaxEnt) is
//! `EntropyIrl<MaxEntOptions>` and [`MaxCausalEntropy`](super::mce::MaxCausalEntropy) is
//! `EntropyIrl<MceOptions>`; the `with_*` setters below serve both.
//!
//! Also here: how both read the expert (`EntropyIrl::expert_target`): demonstrations give
//! their empirical counts `f̃` and the model with their empirical start distribution, feature
//! expectations are taken as `f̃` itself on the given model.

use std::borrow::Cow;

use super::penalty::check_l2;
use super::reward_model::RewardModel;
use super::ExpertData;
use crate::demos::empirical_initial;
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::Mdp;
use crate::optim::Lbfgs;

/// A method's own options inside [`EntropyIrl`]: checked by [`EntropyIrl::check`], after the
/// L2 weight and before the optimiser's tolerance.
pub trait EntropyOptions {
    /// Checks the options (a typed error naming the field).
    fn check(&self) -> Result<()>;
}

/// Settings of an entropy-based IRL method (module docs): `Type::default().with_x(v)…`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct EntropyIrl<O> {
    /// Reward parameterisation (default [`RewardModel::States`]).
    pub reward: RewardModel,
    /// Horizon `T`; `None` uses the model's (MaxEnt requires one; MCE solves a model without
    /// one discounted).
    pub horizon: Option<usize>,
    /// L2 regularisation `λ ≥ 0`: the fit maximises its objective minus `(λ/2)‖θ‖²`
    /// (default 0).
    pub l2: f64,
    /// Stop the fit when `‖∇‖₂ ≤ gradient_tolerance` (default 1e-6).
    pub gradient_tolerance: f64,
    /// Most optimiser iterations (default 1000).
    pub max_iterations: usize,
    /// L-BFGS memory (default 10; 0 is plain gradient ascent).
    pub memory: usize,
    /// The method's own options.
    pub options: O,
}

impl<O: Default> Default for EntropyIrl<O> {
    fn default() -> Self {
        EntropyIrl {
            reward: RewardModel::States,
            horizon: None,
            l2: 0.0,
            gradient_tolerance: 1e-6,
            max_iterations: 1000,
            memory: 10,
            options: O::default(),
        }
    }
}

impl<O> EntropyIrl<O> {
    /// Sets the reward parameterisation.
    pub fn with_reward(mut self, reward: RewardModel) -> Self {
        self.reward = reward;
        self
    }
    /// Sets the horizon explicitly.
    pub fn with_horizon(mut self, horizon: usize) -> Self {
        self.horizon = Some(horizon);
        self
    }
    /// Sets the L2 regularisation `λ`.
    pub fn with_l2(mut self, l2: f64) -> Self {
        self.l2 = l2;
        self
    }
    /// Sets the optimiser's gradient tolerance.
    pub fn with_gradient_tolerance(mut self, tol: f64) -> Self {
        self.gradient_tolerance = tol;
        self
    }
    /// Sets the optimiser's iteration limit.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }
    /// Sets the L-BFGS memory.
    pub fn with_memory(mut self, memory: usize) -> Self {
        self.memory = memory;
        self
    }

    /// The optimiser settings of the fit.
    pub fn optimiser(&self) -> Lbfgs {
        Lbfgs::default()
            .with_memory(self.memory)
            .with_gradient_tolerance(self.gradient_tolerance)
            .with_max_iterations(self.max_iterations)
    }

    /// Checks target counts `f̃` against the reward model's dimension (finite entries).
    pub(crate) fn check_target(&self, mdp: &Mdp, target: &[f64]) -> Result<()> {
        let k = self.reward.dim(mdp)?;
        if target.len() != k {
            return Err(Error::Shape {
                what: "target feature counts",
                expected: k,
                found: target.len(),
            });
        }
        ensure_finite(target, "target feature counts f̃")
    }

    /// The model to learn on and the target counts `f̃` of `expert`: for demonstrations their
    /// empirical counts ([`RewardModel::empirical`] with discount `discount`, cut at `cut`) and
    /// the model with their empirical start distribution; for feature expectations `f̃ = μ_E`
    /// itself (in the reward model's coordinates) on `mdp`. Other forms are refused, naming
    /// `method`.
    pub(crate) fn expert_target<'m>(
        &self,
        mdp: &'m Mdp,
        expert: ExpertData<'_>,
        cut: Option<usize>,
        discount: f64,
        method: &str,
    ) -> Result<(Cow<'m, Mdp>, Vec<f64>)> {
        match expert {
            ExpertData::Demonstrations(demos) => {
                let target = self.reward.empirical(mdp, demos, cut, discount)?;
                let learn = mdp.with_initial(empirical_initial(mdp, demos)?)?;
                Ok((Cow::Owned(learn), target))
            }
            ExpertData::FeatureExpectations(mu) => Ok((Cow::Borrowed(mdp), mu.to_vec())),
            other => Err(other.unsupported(method, "demonstrations or feature expectations")),
        }
    }
}

impl<O: EntropyOptions> EntropyIrl<O> {
    /// Checks every setting: `λ ≥ 0` finite, the method's options, a positive finite gradient
    /// tolerance and `max_iterations ≥ 1`. (What depends on the model — the reward's
    /// dimension, the horizon it resolves to, the memory budget — is checked when fitting.)
    pub fn check(&self) -> Result<()> {
        check_l2(self.l2)?;
        self.options.check()?;
        crate::plan::check_tolerance("gradient_tolerance", self.gradient_tolerance)?;
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        Ok(())
    }
}

//! The reductions over any function class of [`crate::approx`]: a classifier for the reductions
//! that fit labelled data (behaviour cloning, Forward training, SMILe, SEARN) and an online
//! learner for those that aggregate losses (DAgger, AggreVaTe).
//!
//! The learner sees observation `o` through the class's input (row `o` of its features), so a
//! linear or MLP class generalises to observations without labels, where the tabular classifier
//! can only fall back to a fixed rule. The class's width must equal the number of actions, the
//! same at every observation (the families and the navigation task have uniform action sets).
//!
//! - [`ClassFit`]: fit `θ` once to the weighted labels by the log-loss
//!   (`proofs/function_classes.md`); the policy is `softmax f_θ(o)` or its greedy action.
//! - [`ClassLearner`]: a [`PolicyLearner`] over the class. Each round's loss (a [`LinearLoss`],
//!   `c(o, a)` with data mass `W_o`) becomes examples — labels for the log-loss surrogate (the
//!   0-1 loss of DAgger: label mass `W_o − c(o, a)`), or the cost vector `c(o, ·)/W_o` with weight
//!   `W_o` for the expected-cost surrogate `Σ_a c(o, a) π_θ(a|o)` (AggreVaTe's cost-to-go) — and
//!   the parameters are updated by refitting the aggregate (Follow the Leader, DAgger's "train on
//!   all data so far") or by one projected online-gradient step (no-regret for the convex
//!   classes, `proofs/online_gradient_descent.md`).

use std::sync::Arc;

use crate::approx::loss::{check_examples, objective, policy_probs, Example, Target};
use crate::approx::online::gradient_step;
use crate::approx::{BatchFit, FunctionClass};
use crate::error::{Error, Result};

use super::aggregation::{LinearLoss, PolicyLearner};
use super::learner::{LabelledData, ObservationPolicy, TabularClassifier};
use super::problem::ObservationMap;

/// How a class's outputs become a policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Prediction {
    /// `π(a|o) = softmax(f_θ(o))_a` (the surrogate's own policy).
    #[default]
    Softmax,
    /// The greedy action `argmax_a f_θ(o)_a` (ties → lowest index), a deterministic policy.
    Greedy,
}

/// The number of actions when it is the same at every observation — the width a function class
/// over `map` must have (an error naming the first observation that differs otherwise).
pub fn uniform_actions(map: &ObservationMap) -> Result<usize> {
    let width = map.n_actions(0);
    match (0..map.n_observations()).find(|&o| map.n_actions(o) != width) {
        None => Ok(width),
        Some(o) => Err(Error::setting(
            "class",
            format!(
                "observation {o} has {} actions and observation 0 has {width}: a function class needs the same actions everywhere",
                map.n_actions(o)
            ),
        )),
    }
}

/// Checks that `class` fits `map`: one input per observation, one output per action, the same
/// number of actions everywhere.
fn check_class(class: &dyn FunctionClass, map: &ObservationMap) -> Result<()> {
    if class.n_observations() != map.n_observations() {
        return Err(Error::setting(
            "class",
            format!(
                "is defined on {} observations, the problem has {}",
                class.n_observations(),
                map.n_observations()
            ),
        ));
    }
    let width = uniform_actions(map)?;
    if width != class.width() {
        return Err(Error::setting(
            "class",
            format!(
                "has {} outputs, the observations have {width} actions",
                class.width()
            ),
        ));
    }
    Ok(())
}

/// The policy of parameters `theta`.
fn policy_of(
    class: &dyn FunctionClass,
    theta: &[f64],
    map: &ObservationMap,
    prediction: Prediction,
) -> Result<ObservationPolicy> {
    let mut probs = Vec::with_capacity(map.n_rows());
    for o in 0..map.n_observations() {
        let p = policy_probs(class, theta, o);
        match prediction {
            Prediction::Softmax => probs.extend_from_slice(&p),
            Prediction::Greedy => {
                let best = (0..p.len()).fold(0, |b, a| if p[a] > p[b] { a } else { b });
                probs.extend((0..p.len()).map(|a| if a == best { 1.0 } else { 0.0 }));
            }
        }
    }
    ObservationPolicy::new(map, probs)
}

/// Fitting a function class to labelled data (the classifier of behaviour cloning, Forward
/// training, SMILe and SEARN over any class): `θ = argmin (1/W)Σ w·(−log π_θ(a|o)) + (λ/2)‖θ‖²`
/// by [`BatchFit`], from `class.init(fit.seed)`.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct ClassFit {
    /// The function class.
    pub class: Arc<dyn FunctionClass>,
    /// The batch fit (L2, gradient tolerance, iteration limit, seed).
    pub fit: BatchFit,
    /// How outputs become a policy (default softmax).
    pub prediction: Prediction,
}

impl PartialEq for ClassFit {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.class, &other.class)
            && self.prediction == other.prediction
            && self.fit == other.fit
    }
}

impl ClassFit {
    /// Fitting `class` with the default [`BatchFit`] and softmax prediction.
    pub fn new(class: Arc<dyn FunctionClass>) -> ClassFit {
        ClassFit {
            class,
            fit: BatchFit::default(),
            prediction: Prediction::Softmax,
        }
    }
    /// Sets the batch fit.
    pub fn with_fit(mut self, fit: BatchFit) -> Self {
        self.fit = fit;
        self
    }
    /// Sets the prediction rule.
    pub fn with_prediction(mut self, prediction: Prediction) -> Self {
        self.prediction = prediction;
        self
    }

    /// Checks the class against the map and the fit's settings.
    pub fn check(&self, map: &ObservationMap) -> Result<()> {
        self.fit.check()?;
        check_class(self.class.as_ref(), map)
    }

    /// Fits the class to the labels (an error when there are none).
    pub fn fit(&self, map: &ObservationMap, data: &LabelledData) -> Result<ObservationPolicy> {
        self.check(map)?;
        let mut examples = Vec::new();
        for o in 0..map.n_observations() {
            for (a, &m) in data.labels[map.rows_of(o)].iter().enumerate() {
                if m > 0.0 {
                    examples.push(Example {
                        observation: o,
                        target: Target::Action(a),
                        weight: m,
                    });
                }
            }
        }
        let fitted = self.fit.fit(self.class.as_ref(), &examples, None)?;
        policy_of(self.class.as_ref(), &fitted.theta, map, self.prediction)
    }
}

/// What a reduction fits on labelled data: the tabular classifier or any function class.
#[derive(Debug, Clone, PartialEq)]
pub enum PolicyClass {
    /// A per-observation table ([`TabularClassifier`]).
    Tabular(TabularClassifier),
    /// A function class of [`crate::approx`] ([`ClassFit`]).
    Approx(ClassFit),
}

impl Default for PolicyClass {
    fn default() -> Self {
        PolicyClass::Tabular(TabularClassifier::default())
    }
}

impl From<TabularClassifier> for PolicyClass {
    fn from(c: TabularClassifier) -> Self {
        PolicyClass::Tabular(c)
    }
}

impl From<ClassFit> for PolicyClass {
    fn from(c: ClassFit) -> Self {
        PolicyClass::Approx(c)
    }
}

impl PolicyClass {
    /// Checks the classifier against the observation map.
    pub fn check(&self, map: &ObservationMap) -> Result<()> {
        match self {
            PolicyClass::Tabular(c) => c.check(map),
            PolicyClass::Approx(c) => c.check(map),
        }
    }
    /// Fits the classifier to weighted labels.
    pub fn fit(&self, map: &ObservationMap, data: &LabelledData) -> Result<ObservationPolicy> {
        match self {
            PolicyClass::Tabular(c) => c.fit(map, data),
            PolicyClass::Approx(c) => c.fit(map, data),
        }
    }
}

/// The surrogate a [`ClassLearner`] minimises for a round's [`LinearLoss`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Surrogate {
    /// The log-loss of the labels a 0-1 loss encodes (`W_o − c(o, a)` of label mass on `a`;
    /// losses that are not 0-1 are refused).
    #[default]
    LogLoss,
    /// The expected cost `Σ_a c(o, a) π_θ(a|o)` itself (any costs; AggreVaTe).
    ExpectedCost,
}

/// How a [`ClassLearner`] updates after a round.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClassUpdate {
    /// Refit the aggregate of all rounds so far (Follow the Leader; warm-started).
    RefitAggregate,
    /// One projected gradient step on the round's surrogate, `η_t = 2R/(G√t)` on the ball
    /// `‖θ‖₂ ≤ R`: regret `≤ (3/2)·G·2R·√T` for the convex classes when `G` bounds the
    /// surrogate's gradients (`proofs/function_classes.md`, part 4).
    GradientStep {
        /// The radius `R`.
        radius: f64,
        /// The gradient bound `G`.
        gradient_bound: f64,
    },
}

/// An online learner over a function class, for DAgger and AggreVaTe (module docs).
#[derive(Debug, Clone)]
pub struct ClassLearner {
    fit: ClassFit,
    surrogate: Surrogate,
    update: ClassUpdate,
    run: Option<Run>,
}

#[derive(Debug, Clone)]
struct Run {
    map: ObservationMap,
    theta: Vec<f64>,
    aggregate: Vec<Example>,
    rounds: usize,
}

impl ClassLearner {
    /// A learner over `fit.class` (refitting the aggregate with the log-loss surrogate).
    pub fn new(fit: ClassFit) -> ClassLearner {
        ClassLearner {
            fit,
            surrogate: Surrogate::LogLoss,
            update: ClassUpdate::RefitAggregate,
            run: None,
        }
    }
    /// Sets the surrogate.
    pub fn with_surrogate(mut self, surrogate: Surrogate) -> Self {
        self.surrogate = surrogate;
        self
    }
    /// Sets the update rule.
    pub fn with_update(mut self, update: ClassUpdate) -> Self {
        self.update = update;
        self
    }

    /// The current parameters (after [`PolicyLearner::reset`]).
    pub fn theta(&self) -> Option<&[f64]> {
        self.run.as_ref().map(|r| r.theta.as_slice())
    }

    /// The round's examples under the surrogate.
    fn examples(&self, map: &ObservationMap, loss: &LinearLoss) -> Result<Vec<Example>> {
        let mut out = Vec::new();
        for o in 0..map.n_observations() {
            let w = loss.weights[o];
            if w <= 0.0 {
                continue;
            }
            let c = &loss.costs[map.rows_of(o)];
            match self.surrogate {
                Surrogate::LogLoss => {
                    let labels: Vec<f64> = c.iter().map(|&x| w - x).collect();
                    let total: f64 = labels.iter().sum();
                    let tol = 1e-9 * w.max(1.0) * c.len() as f64;
                    if labels.iter().any(|&m| m < -tol) || (total - w).abs() > tol {
                        return Err(Error::Unsupported(format!(
                            "the log-loss surrogate reads labels from a 0-1 loss, and the loss at observation {o} is not one (use the expected-cost surrogate)"
                        )));
                    }
                    for (a, &m) in labels.iter().enumerate() {
                        if m > 0.0 {
                            out.push(Example {
                                observation: o,
                                target: Target::Action(a),
                                weight: m,
                            });
                        }
                    }
                }
                Surrogate::ExpectedCost => out.push(Example {
                    observation: o,
                    target: Target::Costs(c.iter().map(|x| x / w).collect()),
                    weight: w,
                }),
            }
        }
        Ok(out)
    }
}

impl PolicyLearner for ClassLearner {
    fn name(&self) -> &'static str {
        self.fit.class.name()
    }

    fn reset(&mut self, map: &ObservationMap) -> Result<()> {
        self.fit.check(map)?;
        if let ClassUpdate::GradientStep {
            radius,
            gradient_bound,
        } = self.update
        {
            crate::error::check_positive_finite("radius", radius)?;
            crate::error::check_positive_finite("gradient_bound", gradient_bound)?;
        }
        let theta = self.fit.class.init(self.fit.fit.seed);
        self.run = Some(Run {
            map: map.clone(),
            theta,
            aggregate: Vec::new(),
            rounds: 0,
        });
        Ok(())
    }

    fn current(&self) -> Result<ObservationPolicy> {
        let run = self
            .run
            .as_ref()
            .ok_or_else(|| Error::Unsupported("ClassLearner: call reset first".into()))?;
        policy_of(
            self.fit.class.as_ref(),
            &run.theta,
            &run.map,
            self.fit.prediction,
        )
    }

    fn update(&mut self, loss: &LinearLoss) -> Result<()> {
        let map = match &self.run {
            Some(r) => r.map.clone(),
            None => return Err(Error::Unsupported("ClassLearner: call reset first".into())),
        };
        if loss.costs.len() != map.n_rows() || loss.weights.len() != map.n_observations() {
            return Err(Error::setting("loss", "does not fit the observation map"));
        }
        crate::error::ensure_finite(&loss.costs, "online loss")?;
        let examples = self.examples(&map, loss)?;
        let class = self.fit.class.clone();
        let fit = self.fit.fit.clone();
        let update = self.update;
        let run = self.run.as_mut().expect("checked above");
        run.rounds += 1;
        if examples.is_empty() {
            return Ok(());
        }
        match update {
            ClassUpdate::RefitAggregate => {
                run.aggregate.extend(examples);
                let start = run.theta.clone();
                run.theta = fit.fit(class.as_ref(), &run.aggregate, Some(start))?.theta;
            }
            ClassUpdate::GradientStep {
                radius,
                gradient_bound,
            } => {
                let total = check_examples(class.as_ref(), &examples)?;
                let mut grad = vec![0.0; run.theta.len()];
                objective(class.as_ref(), &run.theta, &examples, total, 0.0, &mut grad);
                gradient_step(&mut run.theta, &grad, radius, gradient_bound, run.rounds);
            }
        }
        Ok(())
    }
}

//! The per-observation tabular learner class `π(a|o)`, its classifiers (0-1 majority,
//! log-loss with label smoothing, controlled error) and the controlled-error learner of the
//! theory tests.

use crate::error::{Error, Result};
use crate::mdp::policy::POLICY_SUM_TOLERANCE;
use crate::mdp::{NonStationaryPolicy, Policy};

use super::expert::ExpertTable;
use super::problem::{ImitationProblem, ObservationMap};
use crate::measure::nearest::NearestLabelled;

/// A stationary policy over observations, `π(a|o)`, stored observation-major (the rows of
/// [`ObservationMap::rows_of`]). Acting in state `s` it uses `π(·|o(s))`.
///
/// This is the one wrapper for observation-based policies: every imitation algorithm returns
/// its learned policy as an `ObservationPolicy` (Forward Training one per step, with the
/// [`NonStationaryPolicy`] on states beside them), and [`lift`](Self::lift) gives the crate's
/// [`Policy`] on states. (The fully observed class is [`ObservationMap::identity`], where it is
/// that policy exactly.)
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationPolicy {
    map: ObservationMap,
    probs: Vec<f64>,
}

impl ObservationPolicy {
    /// A validated policy from observation-major probabilities (errors name `policy`).
    pub fn new(map: &ObservationMap, probs: Vec<f64>) -> Result<ObservationPolicy> {
        if probs.len() != map.n_rows() {
            return Err(Error::setting(
                "policy",
                format!(
                    "has {} observation-action probabilities, the map has {}",
                    probs.len(),
                    map.n_rows()
                ),
            ));
        }
        for o in 0..map.n_observations() {
            let p = &probs[map.rows_of(o)];
            if let Some(a) = p.iter().position(|x| !x.is_finite() || *x < 0.0) {
                return Err(Error::setting(
                    "policy",
                    format!("observation {o}: action {a} has probability {}", p[a]),
                ));
            }
            let sum: f64 = p.iter().sum();
            if (sum - 1.0).abs() > POLICY_SUM_TOLERANCE {
                return Err(Error::setting(
                    "policy",
                    format!("observation {o}: probabilities sum to {sum}"),
                ));
            }
        }
        Ok(ObservationPolicy {
            map: map.clone(),
            probs,
        })
    }

    /// The uniform policy.
    pub fn uniform(map: &ObservationMap) -> ObservationPolicy {
        let mut probs = Vec::with_capacity(map.n_rows());
        for o in 0..map.n_observations() {
            let k = map.n_actions(o);
            probs.extend(std::iter::repeat_n(1.0 / k as f64, k));
        }
        ObservationPolicy {
            map: map.clone(),
            probs,
        }
    }

    /// The deterministic policy `o ↦ actions[o]` (errors name `policy`).
    pub fn deterministic(map: &ObservationMap, actions: &[u32]) -> Result<ObservationPolicy> {
        if actions.len() != map.n_observations() {
            return Err(Error::setting(
                "policy",
                format!(
                    "has {} actions, the map has {} observations",
                    actions.len(),
                    map.n_observations()
                ),
            ));
        }
        let mut probs = vec![0.0; map.n_rows()];
        for (o, &a) in actions.iter().enumerate() {
            if a as usize >= map.n_actions(o) {
                return Err(Error::setting(
                    "policy",
                    format!("observation {o}: action {a} out of range"),
                ));
            }
            probs[map.rows_of(o).start + a as usize] = 1.0;
        }
        Ok(ObservationPolicy {
            map: map.clone(),
            probs,
        })
    }

    /// The observation map.
    pub fn map(&self) -> &ObservationMap {
        &self.map
    }
    /// Observation-major probabilities.
    pub fn probs(&self) -> &[f64] {
        &self.probs
    }
    /// `π(·|o)`.
    pub fn action_probs(&self, o: usize) -> &[f64] {
        &self.probs[self.map.rows_of(o)]
    }
    /// `π(a|o)`.
    pub fn prob(&self, o: usize, a: usize) -> f64 {
        self.probs[self.map.rows_of(o).start + a]
    }

    /// The policy on states, `π(a|s) = π(a|o(s))` (a stochastic [`Policy`]).
    pub fn lift(&self) -> Policy {
        let mut rows = Vec::with_capacity(self.probs.len());
        for s in 0..self.map.n_states() {
            rows.extend_from_slice(self.action_probs(self.map.observation(s)));
        }
        Policy::Stochastic(rows)
    }

    /// The per-step mixture `Σ_j w_j π_j` of policies on the same map (weights non-negative,
    /// summing to 1 within 1e-9; errors name `weights`).
    pub fn mixture(policies: &[ObservationPolicy], weights: &[f64]) -> Result<ObservationPolicy> {
        check_weights(weights, policies.len())?;
        let map = policies[0].map.clone();
        let mut probs = vec![0.0; map.n_rows()];
        for (p, &w) in policies.iter().zip(weights) {
            if p.map != map {
                return Err(Error::setting(
                    "policies",
                    "are for different observation maps",
                ));
            }
            for (x, y) in probs.iter_mut().zip(&p.probs) {
                *x += w * y;
            }
        }
        Ok(ObservationPolicy { map, probs })
    }
}

pub(crate) fn check_weights(weights: &[f64], n: usize) -> Result<()> {
    if n == 0 || weights.len() != n {
        return Err(Error::setting(
            "weights",
            format!(
                "need one weight per policy ({n} policies, {} weights)",
                weights.len()
            ),
        ));
    }
    if weights.iter().any(|w| !w.is_finite() || *w < 0.0)
        || (weights.iter().sum::<f64>() - 1.0).abs() > 1e-9
    {
        return Err(Error::setting(
            "weights",
            "must be non-negative and sum to 1",
        ));
    }
    Ok(())
}

/// Weighted expert labels per observation: `labels(o, a) = Σ_{s: o(s)=o} w(s) E(a|s)` and the
/// observation weight `weight(o) = Σ_{s: o(s)=o} w(s)`, where `w` is a state distribution (exact
/// variants) or empirical frequencies (sampled variants).
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledData {
    /// Observation-major label mass.
    pub labels: Vec<f64>,
    /// Mass per observation.
    pub weight: Vec<f64>,
}

impl LabelledData {
    /// No data.
    pub fn empty(map: &ObservationMap) -> LabelledData {
        LabelledData {
            labels: vec![0.0; map.n_rows()],
            weight: vec![0.0; map.n_observations()],
        }
    }

    /// Adds `scale · d(s)` of expert labels `E_t(·|s)` for every state.
    pub fn add_distribution(
        &mut self,
        problem: &ImitationProblem,
        expert: &ExpertTable,
        t: usize,
        d: &[f64],
        scale: f64,
    ) {
        let (mdp, map) = (problem.mdp(), problem.observations());
        for (s, &ds) in d.iter().enumerate() {
            if ds == 0.0 {
                continue;
            }
            let w = scale * ds;
            let o = map.observation(s);
            self.weight[o] += w;
            let base = map.rows_of(o).start;
            expert.step(t).for_each_action(mdp, s, |row, e| {
                self.labels[base + row - mdp.offsets()[s]] += w * e;
            });
        }
    }

    /// Adds one labelled example `(s, a)` with weight `w`.
    pub fn add_example(&mut self, map: &ObservationMap, s: usize, a: usize, w: f64) {
        let o = map.observation(s);
        self.weight[o] += w;
        self.labels[map.rows_of(o).start + a] += w;
    }
}

/// What a classifier predicts at an observation it has no data for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Unlabelled {
    /// The uniform distribution.
    #[default]
    Uniform,
    /// Always this action (it must exist at every observation).
    Action(u32),
}

/// The classifier fitted per observation (the class is tabular, so each is the exact minimiser
/// of its loss on the weighted data).
#[derive(Debug, Clone, PartialEq)]
pub enum Classifier {
    /// 0-1 loss: the most heavily labelled action (ties → lowest index). A deterministic policy.
    Majority,
    /// Log loss (cross-entropy) on labels smoothed to `(1 − ε)·y + ε/K` (label smoothing, as in
    /// the THOR report): `π(a|o) = (1 − ε)·labels(o,a)/weight(o) + ε/K`. `smoothing ∈ [0, 1]`.
    LogLoss {
        /// `ε ∈ [0, 1]`.
        smoothing: f64,
    },
    /// The controlled-error learner (for the theory tests): the majority label with probability
    /// `1 − error[o]`, each other action with probability `error[o]/(K − 1)`.
    ControlledError {
        /// One error probability per observation.
        error: Vec<f64>,
    },
}

/// A per-observation tabular classifier.
#[derive(Debug, Clone, PartialEq)]
pub struct TabularClassifier {
    /// The loss it minimises.
    pub classifier: Classifier,
    /// Its answer where it has no data (and, with `nearest`, no labelled observation is at
    /// finite distance).
    pub unlabelled: Unlabelled,
    /// Where it has no data, copy the fitted row of the nearest labelled observation
    /// ([`NearestLabelled`]; default `None`: the `unlabelled` rule everywhere without data).
    pub nearest: Option<NearestLabelled>,
}

impl Default for TabularClassifier {
    fn default() -> Self {
        TabularClassifier {
            classifier: Classifier::Majority,
            unlabelled: Unlabelled::Uniform,
            nearest: None,
        }
    }
}

impl TabularClassifier {
    /// The 0-1 (majority) classifier, uniform where unvisited.
    pub fn majority() -> Self {
        Self::default()
    }
    /// The log-loss classifier with label smoothing `ε`.
    pub fn log_loss(smoothing: f64) -> Self {
        TabularClassifier {
            classifier: Classifier::LogLoss { smoothing },
            ..Self::default()
        }
    }
    /// The controlled-error classifier with one error probability per observation.
    pub fn controlled_error(error: Vec<f64>) -> Self {
        TabularClassifier {
            classifier: Classifier::ControlledError { error },
            ..Self::default()
        }
    }
    /// Sets the answer where there is no data.
    pub fn with_unlabelled(mut self, unvisited: Unlabelled) -> Self {
        self.unlabelled = unvisited;
        self
    }
    /// Generalises: where there is no data, predicts as at the nearest labelled observation
    /// under `metric` (ties → lowest index), falling back to the `unlabelled` rule where none is
    /// at finite distance. Labelled observations keep their own fit. Adds the cost of one
    /// [`NearestLabelled::nearest`] call to [`TabularClassifier::fit`].
    ///
    /// ```
    /// use apprentice::envs::imitation::oscillator;
    /// use apprentice::imitate::{ImitationProblem, LabelledData, NearestLabelled, TabularClassifier};
    /// let f = oscillator(3)?.family;
    /// let problem = ImitationProblem::new(&f.mdp, None)?;
    /// let map = problem.observations();
    /// let mut data = LabelledData::empty(map);
    /// data.add_example(map, 0, 1, 1.0); // observation 0: action 1; observation 1: no data
    /// let nn = NearestLabelled::graph(2, &[(0, 1)])?;
    /// let fit = TabularClassifier::majority().with_nearest(nn).fit(map, &data)?;
    /// assert_eq!(fit.action_probs(1), &[0.0, 1.0]); // copied from observation 0
    /// # Ok::<(), apprentice::Error>(())
    /// ```
    pub fn with_nearest(mut self, metric: NearestLabelled) -> Self {
        self.nearest = Some(metric);
        self
    }

    /// Checks the settings against a map: `smoothing` and `error` entries in `[0, 1]`, one error
    /// per observation, the `unlabelled` action present at every observation, the `nearest`
    /// metric fitting the map ([`NearestLabelled::check`]).
    pub fn check(&self, map: &ObservationMap) -> Result<()> {
        if let Some(nn) = &self.nearest {
            nn.check(&map.action_counts())?;
        }
        match &self.classifier {
            Classifier::Majority => {}
            Classifier::LogLoss { smoothing } => {
                if !(smoothing.is_finite() && (0.0..=1.0).contains(smoothing)) {
                    return Err(Error::setting(
                        "smoothing",
                        format!("must be in [0, 1], got {smoothing}"),
                    ));
                }
            }
            Classifier::ControlledError { error } => {
                if error.len() != map.n_observations() {
                    return Err(Error::setting(
                        "error",
                        format!(
                            "needs one probability per observation ({}), got {}",
                            map.n_observations(),
                            error.len()
                        ),
                    ));
                }
                if let Some(o) = error
                    .iter()
                    .position(|e| !(e.is_finite() && (0.0..=1.0).contains(e)))
                {
                    return Err(Error::setting(
                        "error",
                        format!("observation {o}: {} is not a probability", error[o]),
                    ));
                }
            }
        }
        if let Unlabelled::Action(a) = self.unlabelled {
            if let Some(o) = (0..map.n_observations()).find(|&o| a as usize >= map.n_actions(o)) {
                return Err(Error::setting(
                    "unlabelled",
                    format!("action {a} does not exist at observation {o}"),
                ));
            }
        }
        Ok(())
    }

    /// Fits the classifier to weighted labels. Cost O(|O|·K), plus one
    /// [`NearestLabelled::nearest`] call with a `nearest` metric.
    pub fn fit(&self, map: &ObservationMap, data: &LabelledData) -> Result<ObservationPolicy> {
        self.check(map)?;
        let mut probs = vec![0.0; map.n_rows()];
        let labelled: Vec<bool> = data.weight.iter().map(|&w| w > 0.0).collect();
        let nearest = match &self.nearest {
            Some(nn) => Some(nn.nearest(&labelled)?),
            None => None,
        };
        for o in 0..map.n_observations() {
            let rows = map.rows_of(o);
            let k = rows.len();
            let out = &mut probs[rows.clone()];
            let w = data.weight[o];
            if w <= 0.0 {
                match self.unlabelled {
                    Unlabelled::Uniform => out.fill(1.0 / k as f64),
                    Unlabelled::Action(a) => out[a as usize] = 1.0,
                }
                continue;
            }
            let labels = &data.labels[rows];
            match &self.classifier {
                Classifier::Majority => out[argmax(labels)] = 1.0,
                Classifier::LogLoss { smoothing } => {
                    for (x, l) in out.iter_mut().zip(labels) {
                        *x = (1.0 - smoothing) * l / w + smoothing / k as f64;
                    }
                }
                Classifier::ControlledError { error } => {
                    let best = argmax(labels);
                    if k == 1 {
                        out[0] = 1.0;
                    } else {
                        out.fill(error[o] / (k - 1) as f64);
                        out[best] = 1.0 - error[o];
                    }
                }
            }
        }
        if let Some(nearest) = nearest {
            copy_nearest(map, &nearest, &mut probs);
        }
        crate::error::ensure_finite(&probs, "classifier output")?;
        Ok(ObservationPolicy {
            map: map.clone(),
            probs,
        })
    }
}

/// Overwrites the row of every unlabelled observation `o` with a `nearest(o) = Some(l ≠ o)` by
/// the (already fitted) row of `l` (same action count: [`NearestLabelled::check`]).
pub(crate) fn copy_nearest(map: &ObservationMap, nearest: &[Option<usize>], probs: &mut [f64]) {
    for (o, l) in nearest.iter().enumerate() {
        if let Some(l) = *l {
            if l != o {
                let (to, from) = (map.rows_of(o), map.rows_of(l));
                probs.copy_within(from, to.start);
            }
        }
    }
}

/// Index of the largest entry, ties → lowest index.
pub(crate) fn argmax(x: &[f64]) -> usize {
    crate::mdp::policy::argmax(x)
}

/// Index of the smallest entry, ties → lowest index.
pub(crate) fn argmin(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in x.iter().enumerate().skip(1) {
        if v < x[best] {
            best = i;
        }
    }
    best
}

/// The controlled-error learner (docs/theory.md §2.1–2.2 test beds): in state `s` it follows the
/// deterministic expert with probability `1 − error[s]` and otherwise takes one of the other
/// actions uniformly: `π_t(·|s) = (1 − ε_s)·1[· = π*_t(s)] + ε_s/(K − 1)·1[· ≠ π*_t(s)]`.
///
/// ```
/// use apprentice::envs::imitation::uniform_cliff;
/// use apprentice::imitate::{ControlledError, DeterministicExpert, ExpertTable, ImitationProblem};
/// let il2 = uniform_cliff(10, 0.01)?;
/// let problem = ImitationProblem::new(&il2.family.mdp, None)?;
/// let expert = ExpertTable::new(&problem, &DeterministicExpert(il2.family.expert.clone()))?;
/// let learner = ControlledError::new(il2.learner_error.clone()).policy(&problem, &expert)?;
/// let j = problem.cost(&learner)?;
/// assert!((j - il2.learner_cost).abs() < 1e-12);
/// # Ok::<(), apprentice::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ControlledError {
    /// Deviation probability per state.
    pub error: Vec<f64>,
}

impl ControlledError {
    /// One deviation probability per state.
    pub fn new(error: Vec<f64>) -> Self {
        ControlledError { error }
    }
    /// The same deviation probability everywhere.
    pub fn uniform(n_states: usize, error: f64) -> Self {
        ControlledError {
            error: vec![error; n_states],
        }
    }

    /// The learner's non-stationary policy (stationary when the expert is). Errors: `error` of
    /// the wrong length or outside `[0, 1]`; `expert` not deterministic.
    pub fn policy(
        &self,
        problem: &ImitationProblem,
        expert: &ExpertTable,
    ) -> Result<NonStationaryPolicy> {
        let mdp = problem.mdp();
        if self.error.len() != mdp.n_states() {
            return Err(Error::setting(
                "error",
                format!(
                    "needs one probability per state ({}), got {}",
                    mdp.n_states(),
                    self.error.len()
                ),
            ));
        }
        if let Some(s) = self
            .error
            .iter()
            .position(|e| !(e.is_finite() && (0.0..=1.0).contains(e)))
        {
            return Err(Error::setting(
                "error",
                format!("state {s}: {} is not a probability", self.error[s]),
            ));
        }
        if !expert.is_deterministic() {
            return Err(Error::setting(
                "expert",
                "the controlled-error learner needs a deterministic expert",
            ));
        }
        let n_tables = if expert.is_stationary() {
            1
        } else {
            problem.horizon()
        };
        let tables: Vec<Policy> = (0..n_tables)
            .map(|t| {
                let mut rows = Vec::with_capacity(mdp.n_rows());
                for s in 0..mdp.n_states() {
                    let k = mdp.n_actions(s);
                    let a_star = expert.action(t, s).expect("deterministic") as usize;
                    let e = if k == 1 { 0.0 } else { self.error[s] };
                    for a in 0..k {
                        rows.push(if a == a_star {
                            1.0 - e
                        } else {
                            e / (k - 1) as f64
                        });
                    }
                }
                Policy::Stochastic(rows)
            })
            .collect();
        Ok(NonStationaryPolicy {
            steps: (0..problem.horizon())
                .map(|t| tables[if n_tables == 1 { 0 } else { t }].clone())
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::imitation::oscillator;

    #[test]
    fn classifiers_minimise_their_losses() {
        let f = oscillator(3).unwrap().family;
        let p = ImitationProblem::new(&f.mdp, None).unwrap();
        let map = p.observations().clone();
        let mut data = LabelledData::empty(&map);
        data.add_example(&map, 0, 0, 0.75);
        data.add_example(&map, 0, 1, 0.25);
        let maj = TabularClassifier::majority().fit(&map, &data).unwrap();
        assert_eq!(maj.action_probs(0), &[1.0, 0.0]);
        let ll = TabularClassifier::log_loss(0.2).fit(&map, &data).unwrap();
        assert!((ll.prob(0, 0) - (0.8 * 0.75 + 0.1)).abs() < 1e-15);
        let ce = TabularClassifier::controlled_error(vec![0.1, 0.3])
            .fit(&map, &data)
            .unwrap();
        assert_eq!(ce.action_probs(0), &[0.9, 0.1]);
        // State 1 has no data.
        assert_eq!(ce.action_probs(1), &[0.5, 0.5]);
        let ce = TabularClassifier::controlled_error(vec![0.1, 0.3])
            .with_unlabelled(Unlabelled::Action(1))
            .fit(&map, &data)
            .unwrap();
        assert_eq!(ce.action_probs(1), &[0.0, 1.0]);
        for (c, name) in [
            (TabularClassifier::log_loss(1.5), "smoothing"),
            (TabularClassifier::controlled_error(vec![0.1]), "error"),
            (
                TabularClassifier::majority().with_unlabelled(Unlabelled::Action(2)),
                "unlabelled",
            ),
        ] {
            match c.fit(&map, &data) {
                Err(Error::Setting { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{other:?}"),
            }
        }
        let lifted = maj.lift();
        assert_eq!(lifted.prob(p.mdp(), 0, 0), 1.0);
        assert_eq!(lifted.prob(p.mdp(), 1, 0), 0.5);
        let mix = ObservationPolicy::mixture(&[maj, ll], &[0.5, 0.5]).unwrap();
        assert!((mix.prob(0, 0) - 0.5 * (1.0 + 0.7)).abs() < 1e-15);
    }
}

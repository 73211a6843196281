//! Aggregation as online learning: the per-round linear losses of DAgger and AggreVaTe, the
//! learner trait over policies on observations ([`PolicyLearner`]) and its two
//! implementations: [`DataAggregation`] (Follow-the-Leader on the aggregated losses, i.e.
//! training on the aggregated data set) and [`PerObservation`] (one no-regret learner of
//! [`crate::online`] per observation).
//!
//! **Two traits, two jobs.** [`crate::online::OnlineLearner`] plays a point of a simplex or a box
//! and is fed loss vectors; [`PolicyLearner`] plays a whole policy over observations and is fed a
//! round's [`LinearLoss`]. [`PerObservation`] builds the second from the first.
//!
//! A round's loss is linear in the policy over observations:
//! `ℓ_i(π) = Σ_{o,a} c_i(o, a) π(a|o)`, with `weight_i(o)` the mass of the round's data at `o`
//! (the loss at `o` ranges over `[min_a c_i(o,·), max_a c_i(o,·)] ⊂ [0, ℓ_max·weight_i(o)]`).
//! **Follow-the-Leader** plays `π̂_{i+1}(·|o) = 1[· = argmin_a Σ_{j ≤ i} c_j(o, a)]` (ties →
//! lowest index) where the aggregated weight is positive and its initial policy elsewhere:
//! training on the aggregated data set (docs/theory.md §2.5). With
//! [`DataAggregation::with_nearest`] it plays, where it has no data, its choice at the nearest
//! observation that has data ([`NearestLabelled`]), and the initial policy only where none is
//! at finite distance. It is no-regret only for strongly convex
//! losses; on linear losses it can have linear regret (docs/theory.md §3.2, family IL4).

use crate::error::{Error, Result};

use super::learner::{argmin, copy_nearest, ObservationPolicy};
use super::problem::{ImitationProblem, ObservationMap};
use crate::demos::Demonstrations;
use crate::measure::nearest::NearestLabelled;

/// A linear loss over policies on observations.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearLoss {
    /// `c(o, a)`, observation-major.
    pub costs: Vec<f64>,
    /// Data mass per observation.
    pub weights: Vec<f64>,
}

impl LinearLoss {
    /// The zero loss.
    pub fn zero(map: &ObservationMap) -> LinearLoss {
        LinearLoss {
            costs: vec![0.0; map.n_rows()],
            weights: vec![0.0; map.n_observations()],
        }
    }
    /// `ℓ(π) = Σ_{o,a} c(o,a) π(a|o)`.
    pub fn value(&self, policy: &ObservationPolicy) -> f64 {
        self.costs
            .iter()
            .zip(policy.probs())
            .map(|(c, p)| c * p)
            .sum()
    }
    /// `min_π ℓ(π) = Σ_o min_a c(o, a)` (the class is every policy on observations).
    pub fn minimum(&self, map: &ObservationMap) -> f64 {
        (0..map.n_observations())
            .map(|o| {
                self.costs[map.rows_of(o)]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
            })
            .sum()
    }
    /// The deterministic minimiser (ties → lowest action).
    pub fn minimiser(&self, map: &ObservationMap) -> Vec<u32> {
        (0..map.n_observations())
            .map(|o| argmin(&self.costs[map.rows_of(o)]) as u32)
            .collect()
    }
    /// Adds one label `label` at state `s` with weight `w` to the 0-1 loss: `w` at `o(s)` and at
    /// every action of `s` other than `label`.
    pub fn add_label(&mut self, map: &ObservationMap, s: usize, label: usize, w: f64) {
        let o = map.observation(s);
        self.weights[o] += w;
        for a in 0..map.n_actions(o) {
            if a != label {
                self.costs[map.row(s, a)] += w;
            }
        }
    }

    /// The 0-1 loss of demonstrations, DAgger's `D_0`: every acted pair `(s_t, a_t)` with
    /// `t < T` of the `m` trajectories is a label of weight `1/(mT)` (the weighting of sampled
    /// expert labels, so the demonstrations weigh as much as one sampled round). Returns the loss
    /// and the number of pairs used. Errors: the demonstrations do not fit the model
    /// ([`Demonstrations::validate`](crate::demos::Demonstrations::validate)).
    pub fn from_demonstrations(
        problem: &ImitationProblem,
        demos: &Demonstrations,
    ) -> Result<(LinearLoss, usize)> {
        demos.validate(problem.mdp())?;
        let map = problem.observations();
        let w = 1.0 / (demos.n_trajectories() * problem.horizon()) as f64;
        let mut loss = LinearLoss::zero(map);
        let mut pairs = 0;
        for traj in demos.trajectories() {
            for (s, a) in traj.pairs().take(problem.horizon()) {
                loss.add_label(map, s as usize, a as usize, w);
                pairs += 1;
            }
        }
        Ok((loss, pairs))
    }

    /// `self += other`.
    pub fn add(&mut self, other: &LinearLoss) {
        for (x, y) in self.costs.iter_mut().zip(&other.costs) {
            *x += y;
        }
        for (x, y) in self.weights.iter_mut().zip(&other.weights) {
            *x += y;
        }
    }
}

/// An online learner over policies on observations, fed one [`LinearLoss`] per round (what
/// DAgger and AggreVaTe aggregate their rounds with; module docs).
pub trait PolicyLearner {
    /// A short name for reports.
    fn name(&self) -> &'static str;
    /// Starts a run on `map` (forgets earlier rounds).
    fn reset(&mut self, map: &ObservationMap) -> Result<()>;
    /// The policy played in the next round, `π̂_{i+1}`.
    fn current(&self) -> Result<ObservationPolicy>;
    /// Observes the round's loss.
    fn update(&mut self, loss: &LinearLoss) -> Result<()>;
}

/// Follow-the-Leader over the aggregated losses (training on the aggregated data set), the
/// aggregation of DAgger's and AggreVaTe's papers. Built as `DataAggregation::default()` (uniform
/// where no data) and configured with [`with_initial`](Self::with_initial) and
/// [`with_nearest`](Self::with_nearest). (Its one-simplex counterpart is
/// [`crate::online::FollowTheLeader`].)
#[derive(Debug, Clone, Default)]
pub struct DataAggregation {
    /// The policy played where no data has been seen (default: uniform).
    pub initial: Option<ObservationPolicy>,
    /// Where no data has been seen, play the leader's choice at the nearest observation with
    /// data (default `None`: the initial policy).
    pub nearest: Option<NearestLabelled>,
    run: Option<(ObservationMap, LinearLoss)>,
}

impl DataAggregation {
    /// Plays `initial` where no data has been seen (it must be for the run's map).
    pub fn with_initial(mut self, initial: ObservationPolicy) -> Self {
        self.initial = Some(initial);
        self
    }
    /// Generalises where there is no data: plays the leader's action of the nearest observation
    /// with positive aggregated weight under `metric` (ties → lowest index; the initial policy
    /// where none is at finite distance). For the 0-1 loss of DAgger the leader's action is the
    /// majority label, so this is [`TabularClassifier::with_nearest`](super::TabularClassifier::with_nearest)
    /// trained on the aggregated data. Adds one [`NearestLabelled::nearest`] call to
    /// [`PolicyLearner::current`].
    ///
    /// ```
    /// use apprentice::envs::imitation::oscillator;
    /// use apprentice::imitate::{DataAggregation, ImitationProblem, LinearLoss, NearestLabelled, PolicyLearner};
    /// let f = oscillator(3)?.family;
    /// let map = ImitationProblem::new(&f.mdp, None)?.observations().clone();
    /// let mut ftl = DataAggregation::default().with_nearest(NearestLabelled::graph(2, &[(0, 1)])?);
    /// ftl.reset(&map)?;
    /// // Data at observation 0 only, where action 1 has the lower aggregated cost.
    /// ftl.update(&LinearLoss { costs: vec![1.0, 0.0, 0.0, 0.0], weights: vec![1.0, 0.0] })?;
    /// assert_eq!(ftl.current()?.action_probs(1), &[0.0, 1.0]);
    /// # Ok::<(), apprentice::Error>(())
    /// ```
    pub fn with_nearest(mut self, metric: NearestLabelled) -> Self {
        self.nearest = Some(metric);
        self
    }
    /// The aggregated loss so far.
    pub fn aggregated(&self) -> Option<&LinearLoss> {
        self.run.as_ref().map(|(_, l)| l)
    }
}

impl PolicyLearner for DataAggregation {
    fn name(&self) -> &'static str {
        "ftl"
    }

    fn reset(&mut self, map: &ObservationMap) -> Result<()> {
        if let Some(p) = &self.initial {
            if p.map() != map {
                return Err(Error::setting(
                    "initial",
                    "the initial policy is for another observation map",
                ));
            }
        }
        if let Some(nn) = &self.nearest {
            nn.check(&map.action_counts())?;
        }
        self.run = Some((map.clone(), LinearLoss::zero(map)));
        Ok(())
    }

    fn current(&self) -> Result<ObservationPolicy> {
        let (map, total) = self
            .run
            .as_ref()
            .ok_or_else(|| Error::Unsupported("DataAggregation: call reset first".into()))?;
        let start = match &self.initial {
            Some(p) => p.clone(),
            None => ObservationPolicy::uniform(map),
        };
        let mut probs = start.probs().to_vec();
        for o in 0..map.n_observations() {
            if total.weights[o] > 0.0 {
                let rows = map.rows_of(o);
                let best = argmin(&total.costs[rows.clone()]);
                let out = &mut probs[rows];
                out.fill(0.0);
                out[best] = 1.0;
            }
        }
        if let Some(nn) = &self.nearest {
            let labelled: Vec<bool> = total.weights.iter().map(|&w| w > 0.0).collect();
            copy_nearest(map, &nn.nearest(&labelled)?, &mut probs);
        }
        ObservationPolicy::new(map, probs)
    }

    fn update(&mut self, loss: &LinearLoss) -> Result<()> {
        let (map, total) = self
            .run
            .as_mut()
            .ok_or_else(|| Error::Unsupported("DataAggregation: call reset first".into()))?;
        if loss.costs.len() != map.n_rows() || loss.weights.len() != map.n_observations() {
            return Err(Error::setting("loss", "does not fit the observation map"));
        }
        crate::error::ensure_finite(&loss.costs, "online loss")?;
        total.add(loss);
        Ok(())
    }
}

/// A learner whose every run starts from data: after [`reset`](PolicyLearner::reset) the inner
/// learner is fed `seed` once, so DAgger's aggregated data set starts as `D_0 = seed` (e.g.
/// [`LinearLoss::from_demonstrations`]) and `π̂_1` is trained on it; the rounds then add the
/// expert's labels as usual. DAgger's bound stays a true statement: Theorem 4.1 holds for any
/// sequence `π̂_1..π̂_N`, and its `ε_N`, `γ_N` are computed on the played rounds' losses only.
#[derive(Debug, Clone)]
pub struct Seeded<L> {
    /// The learner.
    pub learner: L,
    /// The loss fed after every reset.
    pub seed: LinearLoss,
}

impl<L: PolicyLearner> PolicyLearner for Seeded<L> {
    fn name(&self) -> &'static str {
        self.learner.name()
    }
    fn reset(&mut self, map: &ObservationMap) -> Result<()> {
        self.learner.reset(map)?;
        self.learner.update(&self.seed)
    }
    fn current(&self) -> Result<ObservationPolicy> {
        self.learner.current()
    }
    fn update(&mut self, loss: &LinearLoss) -> Result<()> {
        self.learner.update(loss)
    }
}

impl PolicyLearner for Box<dyn PolicyLearner> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn reset(&mut self, map: &ObservationMap) -> Result<()> {
        (**self).reset(map)
    }
    fn current(&self) -> Result<ObservationPolicy> {
        (**self).current()
    }
    fn update(&mut self, loss: &LinearLoss) -> Result<()> {
        (**self).update(loss)
    }
}

/// Builds one no-regret learner over `k` actions (for [`PerObservation`]).
pub type LearnerFactory =
    Box<dyn Fn(usize) -> Result<Box<dyn crate::online::OnlineLearner + Send + Sync>> + Send + Sync>;

/// One [`crate::online`] learner per observation, playing the product of their distributions.
///
/// **Rule.** At [`reset`](PolicyLearner::reset) a fresh learner over the `|A(o)|` actions of
/// each observation `o` is built (from a [`LearnerSpec`](crate::online::LearnerSpec) or a
/// closure). The policy played is `π̂(·|o) = play_o` for every `o` (the product policy). A
/// round's loss is fed to learner `o` as `ℓ_{i,o} = c_i(o, ·) / B`, with `B > 0` the
/// **loss scale** ([`PerObservation::with_scale`], default 1): the learners of
/// `src/online/` take losses in `[0, 1]` (Hedge: `[0, loss_bound]`), and the DAgger 0-1 loss has
/// `c_i(o, a) ≤ weight_i(o) ≤ 1`, so `B = 1` fits it; for costs in `[0, C]` (AggreVaTe's
/// costs-to-go) use `B = C`. Rounds in which `c_i(o, ·)` is identically zero are not fed to
/// learner `o` (for linear losses they change neither its loss nor its comparator's, so the
/// regret is the same; only a learner's round count, e.g. Hedge's anytime rate, would differ).
///
/// **Regret.** The best policy in hindsight decomposes over observations,
/// `min_π Σ_i ℓ_i(π) = Σ_o min_a Σ_i c_i(o, a)`, so the regret on the unscaled losses is
/// `B · Σ_o R_o` ([`PerObservation::regret`]), `R_o` being learner `o`'s regret on the scaled
/// losses, and it is bounded by `B · Σ_o bound_o` ([`PerObservation::regret_bound`]). For
/// Hedge with a fixed η on every learner (losses in `[0, 1]` after scaling, widths `b_{i,o}`),
/// `Σ_o R_o ≤ |O| ln|A|/η + (η/8) Σ_{i,o} b_{i,o}²`; with `B = 1` and `Σ_o b_{i,o}² ≤
/// Σ_o weight_i(o)² ≤ 1` and `η = √(8|O| ln|A|/N)` this is docs/theory.md §2.5's
/// `γ_N ≤ √(|O| ln|A| / (2N))`.
/// On an [`update`](PolicyLearner::update) error (a loss outside a learner's range) the
/// learners of lower observations may already have been updated: reset before reusing it.
pub struct PerObservation {
    factory: LearnerFactory,
    scale: f64,
    run: Option<(
        ObservationMap,
        Vec<Box<dyn crate::online::OnlineLearner + Send + Sync>>,
    )>,
}

impl std::fmt::Debug for PerObservation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PerObservation")
            .field("scale", &self.scale)
            .field("learners", &self.run.as_ref().map(|(_, l)| l))
            .finish_non_exhaustive()
    }
}

impl PerObservation {
    /// One learner per observation from `factory(k)` (k = the observation's actions), loss
    /// scale 1.
    pub fn new<F>(factory: F) -> Self
    where
        F: Fn(usize) -> Result<Box<dyn crate::online::OnlineLearner + Send + Sync>>
            + Send
            + Sync
            + 'static,
    {
        PerObservation {
            factory: Box::new(factory),
            scale: 1.0,
            run: None,
        }
    }

    /// One learner per observation built by [`LearnerSpec::build`](crate::online::LearnerSpec::build).
    pub fn from_spec(spec: crate::online::LearnerSpec) -> Self {
        PerObservation::new(move |k| spec.build(k))
    }

    /// Sets the loss scale `B > 0`: learner `o` receives `c_i(o, ·) / B` (type docs).
    pub fn with_scale(mut self, scale: f64) -> Result<Self> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::setting(
                "scale",
                format!("must be a finite number > 0, got {scale}"),
            ));
        }
        self.scale = scale;
        Ok(self)
    }

    /// The loss scale `B`.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The learners of the current run, one per observation.
    pub fn learners(&self) -> &[Box<dyn crate::online::OnlineLearner + Send + Sync>] {
        self.run.as_ref().map_or(&[], |(_, l)| l.as_slice())
    }

    /// The regret on the unscaled losses, `B · Σ_o R_o` (0 before any round).
    pub fn regret(&self) -> f64 {
        self.scale
            * self
                .learners()
                .iter()
                .map(|l| l.regret().regret)
                .sum::<f64>()
    }

    /// The proven bound on [`regret`](Self::regret): `B · Σ_o bound_o`.
    pub fn regret_bound(&self) -> f64 {
        self.scale
            * self
                .learners()
                .iter()
                .map(|l| l.regret_bound())
                .sum::<f64>()
    }
}

impl PolicyLearner for PerObservation {
    fn name(&self) -> &'static str {
        self.learners()
            .first()
            .map_or("per-observation", |l| l.name())
    }

    fn reset(&mut self, map: &ObservationMap) -> Result<()> {
        let learners = (0..map.n_observations())
            .map(|o| (self.factory)(map.n_actions(o)))
            .collect::<Result<Vec<_>>>()?;
        if let Some(o) = (0..map.n_observations()).find(|&o| learners[o].dim() != map.n_actions(o))
        {
            return Err(Error::setting(
                "learner",
                format!(
                    "observation {o}: learner of dimension {} for {} actions",
                    learners[o].dim(),
                    map.n_actions(o)
                ),
            ));
        }
        self.run = Some((map.clone(), learners));
        Ok(())
    }

    fn current(&self) -> Result<ObservationPolicy> {
        let (map, learners) = self
            .run
            .as_ref()
            .ok_or_else(|| Error::Unsupported("PerObservation: call reset first".into()))?;
        let mut probs = Vec::with_capacity(map.n_rows());
        for l in learners {
            probs.extend_from_slice(l.play());
        }
        ObservationPolicy::new(map, probs)
    }

    fn update(&mut self, loss: &LinearLoss) -> Result<()> {
        let scale = self.scale;
        let (map, learners) = self
            .run
            .as_mut()
            .ok_or_else(|| Error::Unsupported("PerObservation: call reset first".into()))?;
        if loss.costs.len() != map.n_rows() || loss.weights.len() != map.n_observations() {
            return Err(Error::setting("loss", "does not fit the observation map"));
        }
        crate::error::ensure_finite(&loss.costs, "online loss")?;
        let scaled: Vec<Vec<f64>> = (0..map.n_observations())
            .map(|o| {
                loss.costs[map.rows_of(o)]
                    .iter()
                    .map(|c| c / scale)
                    .collect()
            })
            .collect();
        // A learner rejects a bad loss without changing, but the learners of the observations
        // before it have been updated: after an error the run should be reset.
        for (o, l) in scaled.iter().enumerate() {
            if l.iter().any(|&c| c != 0.0) {
                learners[o]
                    .update(l)
                    .map_err(|e| Error::setting("loss", format!("observation {o}: {e}")))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::imitation::oscillator;
    use crate::imitate::ImitationProblem;

    #[test]
    fn follow_the_leader_plays_the_aggregated_argmin() {
        let f = oscillator(3).unwrap().family;
        let p = ImitationProblem::new(&f.mdp, None).unwrap();
        let map = p.observations().clone();
        let mut ftl = DataAggregation::default();
        assert!(ftl.current().is_err(), "reset first");
        ftl.reset(&map).unwrap();
        assert_eq!(ftl.current().unwrap(), ObservationPolicy::uniform(&map));
        let loss = LinearLoss {
            costs: vec![0.375, 0.125, 0.0, 0.0],
            weights: vec![1.0, 0.0],
        };
        ftl.update(&loss).unwrap();
        let pi = ftl.current().unwrap();
        assert_eq!(pi.action_probs(0), &[0.0, 1.0]);
        assert_eq!(pi.action_probs(1), &[0.5, 0.5], "no data: initial policy");
        assert_eq!(loss.value(&pi), 0.125);
        assert_eq!(loss.minimum(&map), 0.125);
        // An exact tie (0.375 against 0.125 + 0.25) breaks to the lowest action.
        ftl.update(&LinearLoss {
            costs: vec![0.0, 0.25, 0.0, 0.0],
            weights: vec![1.0, 0.0],
        })
        .unwrap();
        assert_eq!(ftl.current().unwrap().action_probs(0), &[1.0, 0.0]);
        assert!(ftl
            .update(&LinearLoss::zero(
                &ObservationMap::new(&f.mdp, vec![0, 0]).unwrap()
            ))
            .is_err());
    }

    fn il4_map() -> ObservationMap {
        let f = oscillator(3).unwrap().family;
        ImitationProblem::new(&f.mdp, None)
            .unwrap()
            .observations()
            .clone()
    }

    #[test]
    fn per_observation_ftl_reproduces_follow_the_leader_without_ties() {
        let map = il4_map();
        let mut ours = PerObservation::from_spec(crate::online::LearnerSpec::FollowTheLeader);
        assert!(ours.current().is_err(), "reset first");
        let mut ftl = DataAggregation::default();
        ours.reset(&map).unwrap();
        ftl.reset(&map).unwrap();
        // Observation 1 gets data from round 3 on; cumulative costs never tie.
        let rounds = [
            ([0.3, 0.1, 0.0, 0.0], [1.0, 0.0]),
            ([0.0, 0.5, 0.0, 0.0], [1.0, 0.0]),
            ([0.1, 0.2, 0.7, 0.2], [0.5, 0.5]),
            ([0.6, 0.05, 0.0, 0.9], [0.4, 0.6]),
            ([0.0, 0.45, 0.25, 0.0], [0.5, 0.5]),
        ];
        let mut seen = [false; 2];
        let mut played = 0.0;
        let mut total = LinearLoss::zero(&map);
        for (costs, weights) in rounds {
            let loss = LinearLoss {
                costs: costs.to_vec(),
                weights: weights.to_vec(),
            };
            played += loss.value(&ours.current().unwrap());
            ours.update(&loss).unwrap();
            ftl.update(&loss).unwrap();
            total.add(&loss);
            for (o, w) in weights.iter().enumerate() {
                seen[o] |= *w > 0.0;
            }
            let (a, b) = (ours.current().unwrap(), ftl.current().unwrap());
            for o in (0..2).filter(|&o| seen[o]) {
                assert_eq!(a.action_probs(o), b.action_probs(o), "observation {o}");
            }
        }
        assert_eq!(ours.name(), "ftl");
        let regret = played - total.minimum(&map);
        assert!((ours.regret() - regret).abs() <= 1e-12);
        assert!(ours.regret() <= ours.regret_bound() + 1e-12);
    }

    #[test]
    fn per_observation_hedge_is_closed_form_exponential_weights() {
        let map = il4_map();
        let eta = 0.7;
        for scale in [1.0, 2.5] {
            let mut h = PerObservation::new(move |k| {
                Ok(Box::new(crate::online::Hedge::with_eta(k, eta)?) as Box<_>)
            })
            .with_scale(scale)
            .unwrap();
            h.reset(&map).unwrap();
            assert_eq!(h.current().unwrap(), ObservationPolicy::uniform(&map));
            let seq = [[0.2, 0.9], [1.0, 0.0], [0.4, 0.4], [0.0, 0.6]];
            let mut cum = [0.0f64; 2];
            for l in seq {
                h.update(&LinearLoss {
                    costs: vec![l[0], l[1], 0.0, 0.0],
                    weights: vec![1.0, 0.0],
                })
                .unwrap();
                cum[0] += l[0];
                cum[1] += l[1];
                let w: Vec<f64> = cum.iter().map(|c| (-eta * c / scale).exp()).collect();
                let z = w[0] + w[1];
                let pi = h.current().unwrap();
                for (a, wa) in w.iter().enumerate() {
                    assert!((pi.prob(0, a) - wa / z).abs() <= 1e-12, "scale {scale}");
                }
                assert_eq!(pi.action_probs(1), &[0.5, 0.5], "no data: uniform");
            }
            assert!(h.regret() <= h.regret_bound() + 1e-12);
            assert_eq!(h.learners()[1].rounds(), 0, "zero rounds are not fed");
        }
        assert!(
            PerObservation::from_spec(crate::online::LearnerSpec::FollowTheLeader)
                .with_scale(0.0)
                .is_err()
        );
        let mut h = PerObservation::from_spec(crate::online::LearnerSpec::Hedge(
            crate::online::HedgeRate::Anytime,
        ));
        h.reset(&map).unwrap();
        let bad = LinearLoss {
            costs: vec![2.0, 0.0, 0.0, 0.0],
            weights: vec![1.0, 0.0],
        };
        assert!(h.update(&bad).is_err(), "outside Hedge's [0, 1]");
        assert!(h
            .update(&LinearLoss::zero(
                &ObservationMap::new(&oscillator(3).unwrap().family.mdp, vec![0, 0]).unwrap()
            ))
            .is_err());
    }
}

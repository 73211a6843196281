//! The reward format `apprentice.reward/1` (docs/formats.md, "Rewards"): the same keys for every
//! IRL method.
//!
//! * the reward: `reward_form` (`"state"`, `"state-action"` or `"linear"`) and its values —
//!   `state_rewards` (one per state), `rewards` (one per state-action row), `weights` (one per
//!   feature of the model's feature map, `r = w·φ`; a linear reward also writes its values
//!   `w·φ` as `state_rewards` or `rewards`);
//! * the learned policy `policy_probs` (`[S][A]`) and, for the apprenticeship methods that
//!   return a per-episode mixture of policies, the mixture itself as `mixture`: a list of
//!   `{"weight": λᵢ, "policy_probs": πᵢ}` whose weights sum to 1 and whose `policy_probs` is
//!   `[S][A]` (stationary) or `[T][S][A]` (one table per step), with `stationarised` (the
//!   written stationarised policy's own numbers);
//! * the run's summary: `termination` (kebab-case), `iterations`, `evd`, `evd_normalised`,
//!   `evd_note`, `normalised_performance`, `seconds`, `warnings`;
//! * everything else the method reports under one object, `diagnostics`.
//!
//! [`RewardFile::from_learned`] builds the reward part from an [`LearnedReward`];
//! [`RewardFile::learned_reward`] gives it back for a model (e.g. `apprentice solve --reward`).
//! Reading also accepts files written before `diagnostics` existed, whose method diagnostics
//! are top-level keys: unknown top-level keys are kept as diagnostics.

use std::io::Write;

use serde_json::{Map, Value};

use super::PolicyProbs;
use crate::error::{ensure_finite, Error, Result};
use crate::irl::{LearnedReward, RewardForm};
use crate::mdp::features::FeatureDomain;
use crate::mdp::Mdp;

/// The format tag.
pub const REWARD_FORMAT: &str = "apprentice.reward/1";

/// How the reward of a file is parameterised (`"reward_form"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardFormName {
    /// `r(s, a) = r(s)`: `state_rewards`.
    State,
    /// One value per state-action row: `rewards`.
    StateAction,
    /// `r = w·φ` in the model's features: `weights` (with the values `w·φ` as
    /// `state_rewards` or `rewards`).
    Linear,
}

impl RewardFormName {
    /// The spelling in files: `"state"`, `"state-action"`, `"linear"`.
    pub fn as_str(self) -> &'static str {
        match self {
            RewardFormName::State => "state",
            RewardFormName::StateAction => "state-action",
            RewardFormName::Linear => "linear",
        }
    }

    /// Reads the spelling in files.
    pub fn parse(s: &str) -> Option<RewardFormName> {
        match s {
            "state" => Some(RewardFormName::State),
            "state-action" => Some(RewardFormName::StateAction),
            "linear" => Some(RewardFormName::Linear),
            _ => None,
        }
    }
}

/// A learned reward with its policy, summary and diagnostics (`apprentice.reward/1`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RewardFile {
    /// Method name, kebab-case as on the command line ("ng-russell", "projection", ...).
    pub method: String,
    /// The reward's form; `None`: inferred from the fields present ([`RewardFile::form`]).
    pub reward_form: Option<RewardFormName>,
    /// Reward per state.
    pub state_rewards: Option<Vec<f64>>,
    /// Reward per state-action row.
    pub rewards: Option<Vec<f64>>,
    /// Weights of the model's features (`r = w·φ`).
    pub weights: Option<Vec<f64>>,
    /// The learned (stationary) policy, one distribution per state.
    pub policy_probs: Option<Vec<Vec<f64>>>,
    /// The learned per-episode mixture (draw component `i` with probability `weight` at the
    /// start of an episode, then follow it), when the method returns one.
    pub mixture: Option<Vec<MixtureComponent>>,
    /// With a mixture: the numbers of the written stationarised `policy_probs` on its own
    /// (`distance` or `margin`, `evd`, `evd_normalised`, `normalised_performance`, `note`).
    pub stationarised: Option<Map<String, Value>>,
    /// Why the method stopped, kebab-case (`converged`, `solved`, `completed`,
    /// `max-iterations`, `max-evaluations`, `no-progress`, `stopped`, ...).
    pub termination: Option<String>,
    /// Iterations (rounds, optimiser iterations, EM iterations) the method ran.
    pub iterations: Option<u64>,
    /// `J* − J(π̂)` under the model's own reward (`None` is written as `null`).
    pub evd: Option<f64>,
    /// `evd / (J* − J(uniform))` (`None` is written as `null`).
    pub evd_normalised: Option<f64>,
    /// Why there is no EVD (a model without rewards, or with constant rewards).
    pub evd_note: Option<String>,
    /// `(J(π̂) − J(uniform)) / (J(π_E) − J(uniform))`, when the expert was a policy.
    pub normalised_performance: Option<f64>,
    /// Wall-clock seconds of the fit.
    pub seconds: Option<f64>,
    /// The warnings the run printed (empty when none).
    pub warnings: Option<Vec<String>>,
    /// The method's own diagnostics (written under `"diagnostics"`).
    pub diagnostics: Map<String, Value>,
}

/// One component of a per-episode mixture.
#[derive(Debug, Clone, PartialEq)]
pub struct MixtureComponent {
    /// Its probability `λᵢ ≥ 0` (the weights sum to 1).
    pub weight: f64,
    /// The component policy: one distribution per state, or one table per step.
    pub policy_probs: PolicyProbs,
}

/// Top-level keys of the format (a diagnostic may not use one of these names, except the
/// summary keys below, which are moved to the top level).
const KNOWN: [&str; 9] = [
    "format",
    "method",
    "reward_form",
    "state_rewards",
    "rewards",
    "weights",
    "policy_probs",
    "mixture",
    "diagnostics",
];

/// The summary keys: typed fields of [`RewardFile`], written at the top level. A diagnostic of
/// one of these names (as the IRL commands insert them) is moved to its field when writing.
const SUMMARY: [&str; 9] = [
    "termination",
    "iterations",
    "evd",
    "evd_normalised",
    "evd_note",
    "normalised_performance",
    "seconds",
    "warnings",
    "stationarised",
];

fn is_kebab(s: &str) -> bool {
    !s.is_empty()
        && s.split('-').all(|w| {
            !w.is_empty()
                && w.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit())
        })
}

fn number_or_null(name: &str, v: &Value) -> Result<Option<f64>> {
    match v {
        Value::Null => Ok(None),
        Value::Number(n) => Ok(n.as_f64()),
        other => Err(Error::Format(format!(
            "`{name}` must be a number or null, got {other}"
        ))),
    }
}

impl RewardFile {
    /// The reward part of a document for `reward`, learned by `method` (kebab-case, as on the
    /// command line): `reward_form` and its values — a state reward as `state_rewards`, a
    /// state-action reward as `rewards`, a linear one as `weights` plus its values `w·φ`
    /// (`state_rewards` over state features, `rewards` over state-action features). The
    /// policy, summary and diagnostics are the caller's to fill in.
    pub fn from_learned(method: &str, reward: &LearnedReward) -> RewardFile {
        let mut f = RewardFile {
            method: method.into(),
            ..Default::default()
        };
        match reward.form() {
            RewardForm::State(v) => {
                f.reward_form = Some(RewardFormName::State);
                f.state_rewards = Some(v.clone());
            }
            RewardForm::StateAction => {
                f.reward_form = Some(RewardFormName::StateAction);
                f.rewards = Some(reward.row_rewards().to_vec());
            }
            RewardForm::Linear { weights, domain } => {
                f.reward_form = Some(RewardFormName::Linear);
                f.weights = Some(weights.clone());
                match domain {
                    FeatureDomain::States => f.state_rewards = reward.state_rewards(),
                    FeatureDomain::Rows => f.rewards = Some(reward.row_rewards().to_vec()),
                }
            }
        }
        f
    }

    /// The reward's form: `reward_form` when given, else inferred from the fields present
    /// (files written before `reward_form` existed): `weights` without `rewards` is linear
    /// (the apprenticeship methods wrote `weights` with their state values); otherwise
    /// `rewards` is a state-action reward (also with `weights`: MLIRL wrote the weights of its
    /// own lifted features there) and `state_rewards` a state reward.
    pub fn form(&self) -> Result<RewardFormName> {
        if let Some(f) = self.reward_form {
            return Ok(f);
        }
        match (&self.state_rewards, &self.rewards, &self.weights) {
            (_, None, Some(_)) => Ok(RewardFormName::Linear),
            (_, Some(_), _) => Ok(RewardFormName::StateAction),
            (Some(_), None, None) => Ok(RewardFormName::State),
            (None, None, None) => Err(Error::Format(
                "a reward needs `state_rewards`, `rewards` or `weights`".into(),
            )),
        }
    }

    /// The reward for `mdp`, in the file's form ([`RewardFile::form`]); an error naming the
    /// field when its length does not fit the model (states, state-action rows, features), when
    /// a linear reward meets a model without features, or when the values written with the
    /// weights are not `w·φ` of this model's features (the file was learned on another model).
    pub fn learned_reward(&self, mdp: &Mdp) -> Result<LearnedReward> {
        let fits = |name: &str, v: &[f64], n: usize, what: &str| -> Result<()> {
            if v.len() != n {
                return Err(Error::Format(format!(
                    "`{name}` has {} entries but the model has {n} {what}",
                    v.len()
                )));
            }
            Ok(())
        };
        let missing = |field: &str, form: RewardFormName| {
            Error::Format(format!(
                "`reward_form` is \"{}\" but there is no `{field}`",
                form.as_str()
            ))
        };
        let form = self.form()?;
        match form {
            RewardFormName::State => {
                let r = self
                    .state_rewards
                    .as_ref()
                    .ok_or_else(|| missing("state_rewards", form))?;
                fits("state_rewards", r, mdp.n_states(), "states")?;
                LearnedReward::state(mdp, r.clone())
            }
            RewardFormName::StateAction => {
                let r = self
                    .rewards
                    .as_ref()
                    .ok_or_else(|| missing("rewards", form))?;
                fits("rewards", r, mdp.n_rows(), "state-action rows")?;
                LearnedReward::state_action(mdp, r.clone())
            }
            RewardFormName::Linear => {
                let w = self
                    .weights
                    .as_ref()
                    .ok_or_else(|| missing("weights", form))?;
                let phi = mdp.features().ok_or_else(|| {
                    Error::Format(
                        "`weights`: the reward is linear in the model's features, and the model has none"
                            .into(),
                    )
                })?;
                fits("weights", w, phi.dim(), "features")?;
                let learned = LearnedReward::linear(mdp, w.clone())?;
                let agree = |name: &str, written: &[f64], values: &[f64], what: &str| {
                    fits(name, written, values.len(), what)?;
                    for (i, (a, b)) in written.iter().zip(values).enumerate() {
                        if (a - b).abs() > 1e-9 * a.abs().max(b.abs()).max(1.0) {
                            return Err(Error::Format(format!(
                                "`{name}`[{i}] is {a} but w·φ is {b} on this model: the file was learned on a model with other features"
                            )));
                        }
                    }
                    Ok(())
                };
                if let (Some(sr), Some(v)) = (&self.state_rewards, learned.state_rewards()) {
                    agree("state_rewards", sr, &v, "states")?;
                }
                if let Some(r) = &self.rewards {
                    agree("rewards", r, learned.row_rewards(), "state-action rows")?;
                }
                Ok(learned)
            }
        }
    }

    /// The learned stationary policy `policy_probs`, checked against `mdp`.
    pub fn to_policy(&self, mdp: &Mdp) -> Result<crate::mdp::Policy> {
        let p = self.policy_probs.as_ref().ok_or_else(|| {
            Error::Format("the reward file has no `policy_probs` (no learned policy)".into())
        })?;
        Ok(crate::mdp::Policy::from_state_distributions(mdp, p)?)
    }

    /// Sets the summary field `key` (one of the summary keys) from a JSON value.
    fn set_summary(&mut self, key: &str, v: Value) -> Result<()> {
        let taken = match key {
            "termination" => {
                let Value::String(s) = v else {
                    return Err(Error::Format(format!(
                        "`termination` must be a string, got {v}"
                    )));
                };
                // Files may predate the kebab-case rule.
                self.termination.replace(s.replace('_', "-")).is_some()
            }
            "iterations" => {
                let n = v.as_u64().ok_or_else(|| {
                    Error::Format(format!(
                        "`iterations` must be a non-negative integer, got {v}"
                    ))
                })?;
                self.iterations.replace(n).is_some()
            }
            "evd" => match number_or_null(key, &v)? {
                Some(x) => self.evd.replace(x).is_some(),
                None => false,
            },
            "evd_normalised" => match number_or_null(key, &v)? {
                Some(x) => self.evd_normalised.replace(x).is_some(),
                None => false,
            },
            "normalised_performance" => match number_or_null(key, &v)? {
                Some(x) => self.normalised_performance.replace(x).is_some(),
                None => false,
            },
            "seconds" => match number_or_null(key, &v)? {
                Some(x) => self.seconds.replace(x).is_some(),
                None => false,
            },
            "evd_note" => match v {
                Value::Null => false,
                Value::String(s) => self.evd_note.replace(s).is_some(),
                other => {
                    return Err(Error::Format(format!(
                        "`evd_note` must be a string, got {other}"
                    )))
                }
            },
            "warnings" => {
                let w: Vec<String> = serde_json::from_value(v).map_err(|e| {
                    Error::Format(format!("`warnings` must be a list of strings: {e}"))
                })?;
                self.warnings.replace(w).is_some()
            }
            "stationarised" => {
                let Value::Object(m) = v else {
                    return Err(Error::Format(format!(
                        "`stationarised` must be an object, got {v}"
                    )));
                };
                self.stationarised.replace(m).is_some()
            }
            _ => unreachable!("not a summary key: {key}"),
        };
        if taken {
            return Err(Error::Format(format!("`{key}` is given twice")));
        }
        Ok(())
    }

    /// Moves diagnostics named like a summary field (`termination`, `evd`, `warnings`, ...) to
    /// that field (an error if it is also set): the document [`RewardFile::to_value`] writes;
    /// `reward_form` is filled in from the fields present when it was not given.
    pub fn normalised(&self) -> Result<RewardFile> {
        let mut f = self.clone();
        for key in SUMMARY {
            if let Some(v) = f.diagnostics.remove(key) {
                f.set_summary(key, v)?;
            }
        }
        if f.reward_form.is_none() {
            f.reward_form = f.form().ok();
        }
        Ok(f)
    }

    /// Checks that the document holds its reward form's fields, with finite numbers, a
    /// kebab-case `termination`, a valid mixture, and no diagnostic named like a field.
    pub fn check(&self) -> Result<()> {
        let form = self.form()?;
        let field = match form {
            RewardFormName::State => ("state_rewards", self.state_rewards.is_some()),
            RewardFormName::StateAction => ("rewards", self.rewards.is_some()),
            RewardFormName::Linear => ("weights", self.weights.is_some()),
        };
        if !field.1 {
            return Err(Error::Format(format!(
                "`reward_form` is \"{}\" but there is no `{}`",
                form.as_str(),
                field.0
            )));
        }
        for (name, v) in [
            ("state_rewards", &self.state_rewards),
            ("rewards", &self.rewards),
            ("weights", &self.weights),
        ] {
            if let Some(v) = v {
                ensure_finite(v, name)?;
            }
        }
        if let Some(p) = &self.policy_probs {
            for (s, row) in p.iter().enumerate() {
                ensure_finite(row, &format!("policy_probs[{s}]"))?;
            }
        }
        if let Some(mix) = &self.mixture {
            check_mixture(mix)?;
        }
        if let Some(t) = &self.termination {
            if !is_kebab(t) {
                return Err(Error::Format(format!(
                    "`termination` is \"{t}\": it must be kebab-case (e.g. \"max-iterations\")"
                )));
            }
        }
        for (name, x) in [
            ("evd", self.evd),
            ("evd_normalised", self.evd_normalised),
            ("normalised_performance", self.normalised_performance),
            ("seconds", self.seconds),
        ] {
            if let Some(x) = x {
                if !x.is_finite() {
                    return Err(Error::Format(format!(
                        "`{name}` is {x}, not a finite number"
                    )));
                }
            }
        }
        if let Some(k) = self
            .diagnostics
            .keys()
            .find(|k| KNOWN.contains(&k.as_str()) || SUMMARY.contains(&k.as_str()))
        {
            return Err(Error::Format(format!(
                "diagnostic `{k}` clashes with a field of the reward format"
            )));
        }
        Ok(())
    }

    /// The JSON document (after [`RewardFile::normalised`] and [`RewardFile::check`]).
    pub fn to_value(&self) -> Result<Value> {
        let f = self.normalised()?;
        f.check()?;
        let mut m = Map::new();
        m.insert("format".into(), REWARD_FORMAT.into());
        m.insert("method".into(), f.method.clone().into());
        m.insert("reward_form".into(), f.form()?.as_str().into());
        if let Some(v) = &f.state_rewards {
            m.insert("state_rewards".into(), v.clone().into());
        }
        if let Some(v) = &f.rewards {
            m.insert("rewards".into(), v.clone().into());
        }
        if let Some(v) = &f.weights {
            m.insert("weights".into(), v.clone().into());
        }
        if let Some(p) = &f.policy_probs {
            m.insert("policy_probs".into(), p.clone().into());
        }
        if let Some(mix) = &f.mixture {
            let list = mix
                .iter()
                .map(|c| {
                    let probs = match &c.policy_probs {
                        PolicyProbs::Stationary(t) => Value::from(t.clone()),
                        PolicyProbs::NonStationary(t) => Value::from(t.clone()),
                    };
                    let mut o = Map::new();
                    o.insert("weight".into(), c.weight.into());
                    o.insert("policy_probs".into(), probs);
                    Value::Object(o)
                })
                .collect();
            m.insert("mixture".into(), Value::Array(list));
        }
        if let Some(s) = &f.stationarised {
            m.insert("stationarised".into(), Value::Object(s.clone()));
        }
        if let Some(t) = &f.termination {
            m.insert("termination".into(), t.clone().into());
        }
        if let Some(n) = f.iterations {
            m.insert("iterations".into(), n.into());
        }
        if f.evd.is_some() || f.evd_normalised.is_some() || f.evd_note.is_some() {
            m.insert("evd".into(), f.evd.into());
            m.insert("evd_normalised".into(), f.evd_normalised.into());
        }
        if let Some(n) = &f.evd_note {
            m.insert("evd_note".into(), n.clone().into());
        }
        if let Some(x) = f.normalised_performance {
            m.insert("normalised_performance".into(), x.into());
        }
        if let Some(x) = f.seconds {
            m.insert("seconds".into(), x.into());
        }
        if let Some(w) = &f.warnings {
            m.insert("warnings".into(), w.clone().into());
        }
        m.insert("diagnostics".into(), Value::Object(f.diagnostics));
        Ok(Value::Object(m))
    }

    /// Reads a document (the `format` tag must be `apprentice.reward/1`). The method's
    /// diagnostics are read from `diagnostics`; unknown top-level fields (files written before
    /// `diagnostics` existed) are kept as diagnostics too.
    pub fn from_slice(bytes: &[u8]) -> Result<RewardFile> {
        let v: Value = serde_json::from_slice(bytes)
            .map_err(|e| Error::Format(format!("not a valid reward document: {e}")))?;
        let Value::Object(mut m) = v else {
            return Err(Error::Format(
                "a reward document must be a JSON object".into(),
            ));
        };
        match m.remove("format") {
            Some(Value::String(f)) if f == REWARD_FORMAT => {}
            Some(other) => {
                return Err(Error::Format(format!(
                    "`format` is {other}, expected \"{REWARD_FORMAT}\""
                )))
            }
            None => return Err(Error::Format("missing field `format`".into())),
        }
        let floats = |name: &str, v: Value| -> Result<Vec<f64>> {
            serde_json::from_value(v)
                .map_err(|e| Error::Format(format!("`{name}` must be a list of numbers: {e}")))
        };
        let mut f = RewardFile {
            method: match m.remove("method") {
                Some(Value::String(s)) => s,
                _ => return Err(Error::Format("missing or non-string field `method`".into())),
            },
            ..Default::default()
        };
        if let Some(v) = m.remove("reward_form") {
            let name = v.as_str().and_then(RewardFormName::parse).ok_or_else(|| {
                Error::Format(format!(
                    "`reward_form` is {v}, expected \"state\", \"state-action\" or \"linear\""
                ))
            })?;
            f.reward_form = Some(name);
        }
        if let Some(v) = m.remove("state_rewards") {
            f.state_rewards = Some(floats("state_rewards", v)?);
        }
        if let Some(v) = m.remove("rewards") {
            f.rewards = Some(floats("rewards", v)?);
        }
        if let Some(v) = m.remove("weights") {
            f.weights = Some(floats("weights", v)?);
        }
        if let Some(v) = m.remove("policy_probs") {
            f.policy_probs = Some(serde_json::from_value(v).map_err(|e| {
                Error::Format(format!("`policy_probs` must be lists of numbers: {e}"))
            })?);
        }
        if let Some(v) = m.remove("mixture") {
            f.mixture = Some(parse_mixture(v)?);
        }
        for key in SUMMARY {
            if let Some(v) = m.remove(key) {
                f.set_summary(key, v)?;
            }
        }
        match m.remove("diagnostics") {
            None | Some(Value::Null) => {}
            Some(Value::Object(d)) => f.diagnostics = d,
            Some(other) => {
                return Err(Error::Format(format!(
                    "`diagnostics` must be an object, got {other}"
                )))
            }
        }
        // Files written before `diagnostics`: the method's keys are top-level.
        for (k, v) in m {
            if f.diagnostics.contains_key(&k) {
                return Err(Error::Format(format!(
                    "`{k}` is given both at the top level and under `diagnostics`"
                )));
            }
            f.diagnostics.insert(k, v);
        }
        // Old files may hold summary keys under nothing but the top level; a summary key
        // inside `diagnostics` is moved to its field.
        let f = f.normalised()?;
        f.check()?;
        Ok(f)
    }
}

/// Weights finite, non-negative and summing to 1 (to `1e-9` per component), at least one
/// component, every probability finite.
fn check_mixture(mix: &[MixtureComponent]) -> Result<()> {
    if mix.is_empty() {
        return Err(Error::Format("`mixture` has no components".into()));
    }
    let mut sum = 0.0;
    for (i, c) in mix.iter().enumerate() {
        if !(c.weight.is_finite() && c.weight >= 0.0) {
            return Err(Error::Format(format!(
                "`mixture`[{i}]: weight {} is not a finite number ≥ 0",
                c.weight
            )));
        }
        sum += c.weight;
        let tables: Vec<&Vec<Vec<f64>>> = match &c.policy_probs {
            PolicyProbs::Stationary(t) => vec![t],
            PolicyProbs::NonStationary(ts) => ts.iter().collect(),
        };
        for t in tables {
            for (s, row) in t.iter().enumerate() {
                ensure_finite(row, &format!("mixture[{i}].policy_probs (state {s})"))?;
            }
        }
    }
    if (sum - 1.0).abs() > 1e-9 * mix.len() as f64 {
        return Err(Error::Format(format!(
            "`mixture`: the weights sum to {sum}, not 1"
        )));
    }
    Ok(())
}

fn parse_mixture(v: Value) -> Result<Vec<MixtureComponent>> {
    let Value::Array(items) = v else {
        return Err(Error::Format(
            "`mixture` must be a list of {\"weight\", \"policy_probs\"} objects".into(),
        ));
    };
    items
        .into_iter()
        .enumerate()
        .map(|(i, item)| {
            let Value::Object(mut o) = item else {
                return Err(Error::Format(format!("`mixture`[{i}] must be an object")));
            };
            let weight = o
                .remove("weight")
                .and_then(|w| w.as_f64())
                .ok_or_else(|| Error::Format(format!("`mixture`[{i}] needs a numeric `weight`")))?;
            let probs = o
                .remove("policy_probs")
                .ok_or_else(|| Error::Format(format!("`mixture`[{i}] needs `policy_probs`")))?;
            if let Some(k) = o.keys().next() {
                return Err(Error::Format(format!(
                    "`mixture`[{i}]: unknown field `{k}`"
                )));
            }
            // Depth 3 (one table per step) when the first row's first entry is a list.
            let nested = probs
                .get(0)
                .and_then(|t| t.get(0))
                .is_some_and(Value::is_array);
            let bad = |e: serde_json::Error| {
                Error::Format(format!(
                    "`mixture`[{i}].policy_probs must be [S][A] or [T][S][A] lists of numbers: {e}"
                ))
            };
            let policy_probs = if nested {
                PolicyProbs::NonStationary(serde_json::from_value(probs).map_err(bad)?)
            } else {
                PolicyProbs::Stationary(serde_json::from_value(probs).map_err(bad)?)
            };
            Ok(MixtureComponent {
                weight,
                policy_probs,
            })
        })
        .collect()
}

/// Reads a reward document from a file (`-`: standard input).
pub fn read_reward(path: impl AsRef<std::path::Path>) -> Result<RewardFile> {
    RewardFile::from_slice(&super::read_bytes(path.as_ref())?)
}

/// Writes the document as pretty JSON.
pub fn write_reward(w: &mut dyn Write, f: &RewardFile) -> std::io::Result<()> {
    let v = f.to_value().map_err(std::io::Error::other)?;
    serde_json::to_writer_pretty(&mut *w, &v).map_err(std::io::Error::other)?;
    w.write_all(b"\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Write then read gives the same document; a wrong tag, no reward, or a NaN is an error.
    #[test]
    fn round_trip_and_errors() {
        let mut f = RewardFile {
            method: "mwal".into(),
            state_rewards: Some(vec![0.5, -1.0]),
            ..Default::default()
        };
        f.diagnostics.insert("iterations".into(), 3.into());
        let mut out = Vec::new();
        write_reward(&mut out, &f).unwrap();
        // `iterations` is a summary field: written at the top level, read into its field.
        let read = RewardFile::from_slice(&out).unwrap();
        assert_eq!(read, f.normalised().unwrap());
        assert_eq!(read.iterations, Some(3));
        assert!(read.diagnostics.is_empty());
        let bad = String::from_utf8(out)
            .unwrap()
            .replace("reward/1", "reward/9");
        assert!(RewardFile::from_slice(bad.as_bytes()).is_err());
        let none = br#"{"format": "apprentice.reward/1", "method": "x"}"#;
        assert!(RewardFile::from_slice(none).is_err());
        f.state_rewards = Some(vec![f64::NAN]);
        assert!(f.to_value().is_err());
    }

    /// A mixture of a stationary and a non-stationary component survives a round trip; weights
    /// that do not sum to 1, a negative weight or an unknown component field are errors.
    #[test]
    fn mixture_round_trip_and_errors() {
        let f = RewardFile {
            method: "projection".into(),
            weights: Some(vec![1.0]),
            mixture: Some(vec![
                MixtureComponent {
                    weight: 0.25,
                    policy_probs: PolicyProbs::Stationary(vec![vec![1.0, 0.0]]),
                },
                MixtureComponent {
                    weight: 0.75,
                    policy_probs: PolicyProbs::NonStationary(vec![
                        vec![vec![0.5, 0.5]],
                        vec![vec![0.0, 1.0]],
                    ]),
                },
            ]),
            ..Default::default()
        };
        let mut out = Vec::new();
        write_reward(&mut out, &f).unwrap();
        assert_eq!(
            RewardFile::from_slice(&out).unwrap(),
            f.normalised().unwrap()
        );
        let text = String::from_utf8(out).unwrap();
        for (from, to) in [
            ("0.75", "0.5"),
            ("0.25", "-0.25"),
            ("\"weight\": 0.25", "\"weight\": 0.25, \"extra\": 1"),
        ] {
            let bad = text.replacen(from, to, 1);
            assert!(RewardFile::from_slice(bad.as_bytes()).is_err(), "{bad}");
        }
    }

    /// A 2-state model with 2 and 1 actions (rows 0, 1 at state 0, row 2 at state 1), with the
    /// state features φ(0) = (1, 0), φ(1) = (0.5, 1).
    fn model() -> Mdp {
        use crate::mdp::FeatureMap;
        Mdp::builder_per_state(vec![2, 1])
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 1, 1.0)
            .transition(1, 0, 1, 1.0)
            .rewards(crate::mdp::Rewards::PerRow(vec![0.0; 3]))
            .discount(0.5)
            .build()
            .unwrap()
            .with_features(Some(
                FeatureMap::states(2, 2, vec![1.0, 0.0, 0.5, 1.0]).unwrap(),
            ))
            .unwrap()
    }

    /// Every form survives `from_learned` → file → `learned_reward`: by hand, the state reward
    /// (2, −1) is 2, 2, −1 on the rows; the linear reward w = (2, 4) is w·φ = (2, 5) per state.
    #[test]
    fn learned_rewards_round_trip_in_every_form() {
        let m = model();
        let cases = [
            (
                LearnedReward::state(&m, vec![2.0, -1.0]).unwrap(),
                "state",
                vec![2.0, 2.0, -1.0],
            ),
            (
                LearnedReward::state_action(&m, vec![1.0, 3.0, 7.0]).unwrap(),
                "state-action",
                vec![1.0, 3.0, 7.0],
            ),
            (
                LearnedReward::linear(&m, vec![2.0, 4.0]).unwrap(),
                "linear",
                vec![2.0, 2.0, 5.0],
            ),
        ];
        for (reward, form, rows) in cases {
            let f = RewardFile::from_learned("mwal", &reward);
            let mut out = Vec::new();
            write_reward(&mut out, &f).unwrap();
            let v: Value = serde_json::from_slice(&out).unwrap();
            assert_eq!(v["reward_form"], form);
            assert!(v["diagnostics"].is_object());
            let back = RewardFile::from_slice(&out)
                .unwrap()
                .learned_reward(&m)
                .unwrap();
            assert_eq!(back, reward);
            assert_eq!(back.row_rewards(), rows.as_slice());
        }
        let linear = RewardFile::from_learned(
            "projection",
            &LearnedReward::linear(&m, vec![2.0, 4.0]).unwrap(),
        );
        assert_eq!(linear.state_rewards, Some(vec![2.0, 5.0]));
    }

    /// A file of today's shape (diagnostics at the top level, no `reward_form`) still reads: its
    /// form is inferred (weights with state values: linear), the summary keys go to their
    /// fields, the rest to `diagnostics`; written again, the method's keys are under
    /// `diagnostics` and the values are unchanged.
    #[test]
    fn files_with_top_level_diagnostics_still_read() {
        let old = br#"{"format": "apprentice.reward/1", "method": "mwal",
            "state_rewards": [2, 5], "weights": [2, 4], "margin": 0.5, "rounds": 7,
            "termination": "max-iterations", "evd": null, "evd_normalised": null,
            "evd_note": "no rewards", "warnings": []}"#;
        let f = RewardFile::from_slice(old).unwrap();
        assert_eq!(f.form().unwrap(), RewardFormName::Linear);
        assert_eq!(f.termination.as_deref(), Some("max-iterations"));
        assert_eq!((f.evd, f.evd_note.as_deref()), (None, Some("no rewards")));
        assert_eq!(f.diagnostics["margin"], 0.5);
        assert_eq!(f.diagnostics.len(), 2);
        let v = f.to_value().unwrap();
        assert_eq!(v["diagnostics"]["rounds"], 7);
        assert!(v.get("rounds").is_none());
        assert_eq!(v["evd"], Value::Null);
        assert_eq!(RewardFile::from_slice(v.to_string().as_bytes()).unwrap(), f);
        assert_eq!(
            f.learned_reward(&model()).unwrap().row_rewards(),
            &[2.0, 2.0, 5.0]
        );
    }

    /// Rust `Debug` text or snake case in `termination`, a form without its field, lengths that
    /// do not fit the model and values that are not `w·φ` of the model are errors naming the
    /// field.
    #[test]
    fn bad_forms_and_shapes_are_named() {
        let m = model();
        let mut f = RewardFile {
            method: "x".into(),
            state_rewards: Some(vec![1.0, 2.0, 3.0]),
            termination: Some("MaxIterations".into()),
            ..Default::default()
        };
        assert!(f.to_value().unwrap_err().to_string().contains("kebab-case"));
        f.termination = None;
        let e = f.learned_reward(&m).unwrap_err().to_string();
        assert!(
            e.contains("`state_rewards` has 3 entries but the model has 2 states"),
            "{e}"
        );
        f.reward_form = Some(RewardFormName::StateAction);
        assert!(f.check().unwrap_err().to_string().contains("no `rewards`"));
        let g = RewardFile {
            method: "x".into(),
            weights: Some(vec![1.0]),
            ..Default::default()
        };
        let e = g.learned_reward(&m).unwrap_err().to_string();
        assert!(
            e.contains("`weights` has 1 entries but the model has 2 features"),
            "{e}"
        );
        let h = RewardFile {
            method: "x".into(),
            weights: Some(vec![2.0, 4.0]),
            state_rewards: Some(vec![2.0, 6.0]),
            ..Default::default()
        };
        let e = h.learned_reward(&m).unwrap_err().to_string();
        assert!(e.contains("`state_rewards`[1] is 6 but w·φ is 5"), "{e}");
        let plain = m.with_features(None).unwrap();
        let e = h.learned_reward(&plain).unwrap_err().to_string();
        assert!(e.contains("model has none"), "{e}");
    }
}

//! The reward format `apprentice.reward/1` (docs/formats.md): a learned reward as `state_rewards`
//! (one per state), `rewards` (one per state-action row) or `weights` (one per feature of the
//! model's feature map), plus the method's diagnostics as further top-level fields and,
//! optionally, the learned policy as `policy_probs` (one list of action probabilities per state)
//! and, for the apprenticeship methods that return a per-episode mixture of policies, the
//! mixture itself as `mixture`: a list of `{"weight": λᵢ, "policy_probs": πᵢ}` whose weights
//! sum to 1 and whose `policy_probs` is `[S][A]` (stationary) or `[T][S][A]` (one table per step).

use std::io::Write;

use serde_json::{Map, Value};

use super::PolicyProbs;
use crate::error::{ensure_finite, Error, Result};

/// The format tag.
pub const REWARD_FORMAT: &str = "apprentice.reward/1";

/// A learned reward with its diagnostics.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RewardFile {
    /// Method name ("ng-russell", "projection", "max-margin", "mwal", ...).
    pub method: String,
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
    /// Further diagnostics (iterations, per-round margins, mixture weights, EVD, ...).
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

const KNOWN: [&str; 7] = [
    "format",
    "method",
    "state_rewards",
    "rewards",
    "weights",
    "policy_probs",
    "mixture",
];

impl RewardFile {
    /// Checks that the document holds at least one reward form, with finite numbers.
    pub fn check(&self) -> Result<()> {
        if self.state_rewards.is_none() && self.rewards.is_none() && self.weights.is_none() {
            return Err(Error::Format(
                "a reward needs `state_rewards`, `rewards` or `weights`".into(),
            ));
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
        if let Some(k) = self
            .diagnostics
            .keys()
            .find(|k| KNOWN.contains(&k.as_str()))
        {
            return Err(Error::Format(format!(
                "diagnostic `{k}` clashes with a reward field"
            )));
        }
        Ok(())
    }

    /// The JSON document.
    pub fn to_value(&self) -> Result<Value> {
        self.check()?;
        let mut m = Map::new();
        m.insert("format".into(), REWARD_FORMAT.into());
        m.insert("method".into(), self.method.clone().into());
        if let Some(v) = &self.state_rewards {
            m.insert("state_rewards".into(), v.clone().into());
        }
        if let Some(v) = &self.rewards {
            m.insert("rewards".into(), v.clone().into());
        }
        if let Some(v) = &self.weights {
            m.insert("weights".into(), v.clone().into());
        }
        if let Some(p) = &self.policy_probs {
            m.insert("policy_probs".into(), p.clone().into());
        }
        if let Some(mix) = &self.mixture {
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
        for (k, v) in &self.diagnostics {
            m.insert(k.clone(), v.clone());
        }
        Ok(Value::Object(m))
    }

    /// Reads a document (the `format` tag must be `apprentice.reward/1`; unknown fields are
    /// kept as diagnostics, since methods add their own).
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
        f.diagnostics = m;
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
        assert_eq!(RewardFile::from_slice(&out).unwrap(), f);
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
        assert_eq!(RewardFile::from_slice(&out).unwrap(), f);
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
}

//! MDP JSON documents (`apprentice.mdp/1`, docs/formats.md).
//!
//! Fields: `format` (required, `"apprentice.mdp/1"`), `states` (required), exactly one of
//! `actions` / `actions_per_state`, `transitions` (required; one list of `[next_state,
//! probability]` per row, rows state-major), exactly one of `rewards` (per row) /
//! `state_rewards` (per state) / `transition_rewards` (per transition: one list per row,
//! aligned with that row's `transitions` entries; a next state may appear once per row, and
//! the model's reward of the row is `Σ p · r` over its entries), `discount` (required unless `horizon` is given, when it
//! defaults to 1), and the optional `horizon`, `initial`, `features` (`S` rows of `k`
//! numbers), `state_names`, `action_names` (a list shared by all states, or one list per
//! state), `observations` (one observation index per state: the observation map of an
//! imitation learner, [`MdpFile::observations`]). Optional fields may be `null`. Any other
//! top-level field is rejected.
//!
//! The writer emits the same fields (per-row `rewards`, `actions` when the action count is
//! uniform, `initial` always), one transition row per line, with numbers formatted so that
//! they parse back to the same bits: JSON → model → JSON gives the identical model.

use std::io::{Read, Write};

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};

use super::json::{self, Context, Document, List, Nullable, Plain, UInt};
use super::{ActionNames, Actions, MdpFile, TransitionRewardReducer, MDP_FORMAT};
use crate::error::{Error, ModelError, Result};
use crate::mdp::{FeatureMap, Mdp, Rewards};

/// The raw fields of a document, before the builder sees them.
#[derive(Default)]
struct RawMdp {
    states: Option<usize>,
    actions: Option<usize>,
    actions_per_state: Option<Vec<usize>>,
    discount: Option<f64>,
    horizon: Option<usize>,
    transitions: Option<Vec<Vec<(usize, f64)>>>,
    rewards: Option<Vec<f64>>,
    state_rewards: Option<Vec<f64>>,
    transition_rewards: Option<Vec<Vec<f64>>>,
    initial: Option<Vec<f64>>,
    features: Option<Vec<Vec<f64>>>,
    state_names: Option<Vec<String>>,
    action_names: Option<ActionNames>,
    observations: Option<Vec<u64>>,
}

/// Seed for a count-like `usize` field.
#[derive(Clone)]
struct Count<'c>(&'c Context, &'static str);

impl<'de> DeserializeSeed<'de> for Count<'_> {
    type Value = usize;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> std::result::Result<usize, D::Error> {
        let v = UInt::new(self.0, self.1).deserialize(d)?;
        json::to_usize(self.0, v, self.1)
    }
}

/// Seed for one transition entry `[next_state, probability]`.
#[derive(Clone)]
struct Entry<'c>(&'c Context);

impl<'de> DeserializeSeed<'de> for Entry<'_> {
    type Value = (usize, f64);
    fn deserialize<D: de::Deserializer<'de>>(
        self,
        d: D,
    ) -> std::result::Result<Self::Value, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for Entry<'_> {
    type Value = (usize, f64);

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a transition entry [next_state, probability]")
    }

    fn visit_seq<A: SeqAccess<'de>>(
        self,
        mut seq: A,
    ) -> std::result::Result<Self::Value, A::Error> {
        let ctx = self.0;
        let shape = "a transition entry must be [next_state, probability]";
        let next = seq
            .next_element_seed(Count(ctx, "next state"))?
            .ok_or_else(|| ctx.fail(format_args!("{shape}, got []")))?;
        let p = seq
            .next_element::<f64>()?
            .ok_or_else(|| ctx.fail(format_args!("{shape}, the probability is missing")))?;
        if seq.next_element::<de::IgnoredAny>()?.is_some() {
            return Err(ctx.fail(format_args!("{shape}, got more than two elements")));
        }
        Ok((next, p))
    }
}

/// Seed for `action_names`: a list of strings or a list of lists of strings.
struct Names<'c>(&'c Context);

impl<'de> DeserializeSeed<'de> for Names<'_> {
    type Value = ActionNames;
    fn deserialize<D: de::Deserializer<'de>>(
        self,
        d: D,
    ) -> std::result::Result<ActionNames, D::Error> {
        d.deserialize_seq(self)
    }
}

enum NameOrList {
    Name(String),
    List(Vec<String>),
}

impl<'de> de::Deserialize<'de> for NameOrList {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = NameOrList;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an action name or a list of action names")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<NameOrList, E> {
                Ok(NameOrList::Name(v.to_owned()))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<NameOrList, A::Error> {
                let mut out = Vec::new();
                while let Some(s) = seq.next_element::<String>()? {
                    out.push(s);
                }
                Ok(NameOrList::List(out))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Visitor<'de> for Names<'_> {
    type Value = ActionNames;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a list of action names, or one list of action names per state")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> std::result::Result<ActionNames, A::Error> {
        let ctx = self.0;
        let items = List::new(ctx, Plain::<NameOrList>::new()).visit_seq(seq)?;
        let lists = items
            .iter()
            .filter(|x| matches!(x, NameOrList::List(_)))
            .count();
        if lists == 0 {
            Ok(ActionNames::Shared(
                items
                    .into_iter()
                    .filter_map(|x| match x {
                        NameOrList::Name(s) => Some(s),
                        NameOrList::List(_) => None,
                    })
                    .collect(),
            ))
        } else if lists == items.len() {
            Ok(ActionNames::PerState(
                items
                    .into_iter()
                    .filter_map(|x| match x {
                        NameOrList::List(l) => Some(l),
                        NameOrList::Name(_) => None,
                    })
                    .collect(),
            ))
        } else {
            Err(ctx.fail(
                "mixes names and lists: give one list of names, or one list of names per state",
            ))
        }
    }
}

impl Document for RawMdp {
    const FORMAT: &'static str = MDP_FORMAT;
    const FIELDS: &'static [&'static str] = &[
        "states",
        "actions",
        "actions_per_state",
        "discount",
        "horizon",
        "transitions",
        "rewards",
        "state_rewards",
        "transition_rewards",
        "initial",
        "features",
        "state_names",
        "action_names",
        "observations",
    ];

    fn read_field<'de, A: MapAccess<'de>>(
        &mut self,
        name: &'static str,
        map: &mut A,
        ctx: &Context,
    ) -> std::result::Result<(), A::Error> {
        let floats = || List::new(ctx, Plain::<f64>::new());
        match name {
            "states" => self.states = Some(map.next_value_seed(Count(ctx, "number of states"))?),
            "actions" => self.actions = Some(map.next_value_seed(Count(ctx, "number of actions"))?),
            "actions_per_state" => {
                self.actions_per_state =
                    Some(map.next_value_seed(List::new(ctx, Count(ctx, "number of actions")))?)
            }
            "discount" => self.discount = Some(map.next_value::<f64>()?),
            "horizon" => self.horizon = map.next_value_seed(Nullable(Count(ctx, "horizon")))?,
            "transitions" => {
                self.transitions =
                    Some(map.next_value_seed(List::new(ctx, List::new(ctx, Entry(ctx))))?)
            }
            "rewards" => self.rewards = Some(map.next_value_seed(floats())?),
            "state_rewards" => self.state_rewards = Some(map.next_value_seed(floats())?),
            "transition_rewards" => {
                self.transition_rewards = Some(map.next_value_seed(List::new(ctx, floats()))?)
            }
            "initial" => self.initial = map.next_value_seed(Nullable(floats()))?,
            "features" => {
                self.features = map.next_value_seed(Nullable(List::new(ctx, floats())))?
            }
            "state_names" => {
                self.state_names =
                    map.next_value_seed(Nullable(List::new(ctx, Plain::<String>::new())))?
            }
            "action_names" => self.action_names = map.next_value_seed(Nullable(Names(ctx)))?,
            "observations" => {
                self.observations =
                    map.next_value_seed(Nullable(List::new(ctx, UInt::new(ctx, "observation"))))?
            }
            _ => return Err(ctx.fail(format_args!("field `{name}` has no reader"))),
        }
        Ok(())
    }
}

fn missing(field: &str) -> Error {
    Error::Format(format!("missing field `{field}`"))
}

impl RawMdp {
    /// Maps the fields to the builder (which validates the model) and checks the names.
    fn build(self) -> Result<MdpFile> {
        let states = self.states.ok_or_else(|| missing("states"))?;
        let transitions = self.transitions.ok_or_else(|| missing("transitions"))?;
        let found = transitions.len();
        // Checked before the builder allocates per-state arrays of the claimed size: every
        // state has at least one row, so more states than rows cannot be right.
        let layout = match (self.actions, &self.actions_per_state) {
            (Some(a), _) => Actions::Uniform(a),
            (None, Some(c)) => Actions::PerState(c.clone()),
            (None, None) => Actions::Uniform(0),
        };
        let builder = match (self.actions, self.actions_per_state) {
            (Some(a), None) => {
                // Also keeps the builder's row offsets from overflowing.
                let expected = states.checked_mul(a).ok_or_else(|| {
                    Error::Format(format!("`states` × `actions` = {states} × {a} overflows"))
                })?;
                if states > found && a > 0 {
                    return Err(ModelError::Length {
                        field: "transitions",
                        expected,
                        found,
                    }
                    .into());
                }
                if states > found {
                    return Err(ModelError::NoActions { state: 0 }.into());
                }
                Mdp::builder(states, a)
            }
            (None, Some(per_state)) => {
                if per_state.len() != states {
                    return Err(ModelError::Length {
                        field: "actions_per_state",
                        expected: states,
                        found: per_state.len(),
                    }
                    .into());
                }
                if per_state
                    .iter()
                    .try_fold(0usize, |acc, &a| acc.checked_add(a))
                    .is_none()
                {
                    return Err(Error::Format(
                        "`actions_per_state`: the action counts sum to more than the largest index"
                            .into(),
                    ));
                }
                Mdp::builder_per_state(per_state)
            }
            (Some(_), Some(_)) => {
                return Err(Error::Format(
                    "give either `actions` or `actions_per_state`, not both".into(),
                ))
            }
            (None, None) => {
                return Err(Error::Format(
                    "missing field `actions` (or `actions_per_state`)".into(),
                ))
            }
        };
        let mut aligned = None;
        let rewards = match (self.rewards, self.state_rewards, self.transition_rewards) {
            (Some(r), None, None) => Rewards::PerRow(r),
            (None, Some(r), None) => Rewards::PerState(r),
            (None, None, Some(tr)) => {
                if tr.len() != transitions.len() {
                    return Err(ModelError::Length {
                        field: "transition_rewards",
                        expected: transitions.len(),
                        found: tr.len(),
                    }
                    .into());
                }
                let mut red = TransitionRewardReducer::default();
                for (row, (entries, rs)) in transitions.iter().zip(&tr).enumerate() {
                    if entries.len() != rs.len() {
                        return Err(Error::Format(format!(
                            "`transition_rewards`[{row}] has {} rewards, `transitions`[{row}] \
                             has {} entries",
                            rs.len(),
                            entries.len()
                        )));
                    }
                    red.row(
                        row,
                        layout.state_action(row),
                        entries.iter().zip(rs).map(|(&(c, p), &r)| (c as u64, p, r)),
                    )?;
                }
                aligned = Some(red.aligned);
                Rewards::PerRow(red.expected)
            }
            (None, None, None) => {
                return Err(Error::Format(
                    "missing field `rewards` (or `state_rewards`), or `transition_rewards`".into(),
                ))
            }
            _ => {
                return Err(Error::Format(
                    "give one of `rewards` (per row), `state_rewards` (per state) and \
                     `transition_rewards` (per transition), not both"
                        .into(),
                ))
            }
        };
        let mut builder = builder
            .transitions_rows(transitions)
            .rewards(rewards)
            .horizon(self.horizon);
        if let Some(g) = self.discount {
            builder = builder.discount(g);
        }
        if let Some(init) = self.initial {
            builder = builder.initial(init);
        }
        if let Some(rows) = self.features {
            builder = builder.features(FeatureMap::from_state_vectors(&rows)?);
        }
        let mdp = builder.build()?;
        let observations = match self.observations {
            None => None,
            Some(obs) => {
                if obs.len() != mdp.n_states() {
                    return Err(ModelError::Length {
                        field: "observations",
                        expected: mdp.n_states(),
                        found: obs.len(),
                    }
                    .into());
                }
                super::check_observation_range(obs.iter().copied(), mdp.n_states())?;
                Some(obs.into_iter().map(|o| o as u32).collect())
            }
        };
        let file = MdpFile {
            mdp,
            state_names: self.state_names,
            action_names: self.action_names,
            transition_rewards: aligned,
            observations,
        };
        file.check_names()?;
        file.check_transition_rewards()?;
        file.check_observations()?;
        Ok(file)
    }
}

/// Parses an `apprentice.mdp/1` document.
pub fn from_slice(bytes: &[u8]) -> Result<MdpFile> {
    json::parse_document::<RawMdp>(bytes)?.build()
}

/// Parses an `apprentice.mdp/1` document that may lack `rewards` / `state_rewards` /
/// `transition_rewards` (for
/// inverse RL, where the true reward only serves the evaluation): a model without them gets
/// rewards 0 and the flag `false` (`true` when the document has a reward).
pub fn from_slice_rewards_optional(bytes: &[u8]) -> Result<(MdpFile, bool)> {
    let mut raw = json::parse_document::<RawMdp>(bytes)?;
    let given =
        raw.rewards.is_some() || raw.state_rewards.is_some() || raw.transition_rewards.is_some();
    if !given {
        // One zero per transition row actually present in the document.
        raw.rewards = Some(vec![0.0; raw.transitions.as_ref().map_or(0, Vec::len)]);
    }
    Ok((raw.build()?, given))
}

/// Reads and parses an `apprentice.mdp/1` document.
pub fn from_reader(mut r: impl Read) -> Result<MdpFile> {
    let mut buf = Vec::new();
    r.read_to_end(&mut buf).map_err(|source| Error::Io {
        context: "cannot read the model".into(),
        source,
    })?;
    from_slice(&buf)
}

/// Writes `file` as an `apprentice.mdp/1` document.
pub fn to_writer(mut w: impl Write, file: &MdpFile) -> Result<()> {
    file.check_names()?;
    file.check_transition_rewards()?;
    file.check_observations()?;
    write_doc(&mut w, file).map_err(|e| json::write_error("the model", e))
}

fn write_doc(w: &mut dyn Write, file: &MdpFile) -> std::io::Result<()> {
    let mdp = &file.mdp;
    let n = mdp.n_states();
    let mut o = json::ObjectWriter::begin(w)?;
    json::write_str(o.key("format")?, MDP_FORMAT)?;
    write!(o.key("states")?, "{n}")?;
    match mdp.uniform_actions() {
        Some(a) => write!(o.key("actions")?, "{a}")?,
        None => {
            let counts: Vec<usize> = (0..n).map(|s| mdp.n_actions(s)).collect();
            json::write_uints(o.key("actions_per_state")?, &counts)?;
        }
    }
    json::write_f64(o.key("discount")?, mdp.discount())?;
    if let Some(h) = mdp.horizon() {
        write!(o.key("horizon")?, "{h}")?;
    }
    let w = o.key("transitions")?;
    w.write_all(b"[")?;
    for row in 0..mdp.n_rows() {
        w.write_all(if row == 0 { b"\n    [" } else { b",\n    [" })?;
        let (next, prob) = mdp.successors(row);
        for (k, (&c, &p)) in next.iter().zip(prob).enumerate() {
            if k > 0 {
                w.write_all(b", ")?;
            }
            write!(w, "[{c}, ")?;
            json::write_f64(w, p)?;
            w.write_all(b"]")?;
        }
        w.write_all(b"]")?;
    }
    w.write_all(b"\n  ]")?;
    match &file.transition_rewards {
        None => json::write_f64s(o.key("rewards")?, mdp.rewards())?,
        Some(tr) => {
            // One list per row, aligned with the entries of `transitions`.
            let (row_ptr, _, _) = mdp.csr();
            let w = o.key("transition_rewards")?;
            w.write_all(b"[")?;
            for row in 0..mdp.n_rows() {
                w.write_all(if row == 0 { b"\n    " } else { b",\n    " })?;
                json::write_f64s(w, &tr[row_ptr[row] as usize..row_ptr[row + 1] as usize])?;
            }
            w.write_all(b"\n  ]")?;
        }
    }
    json::write_f64s(o.key("initial")?, mdp.initial())?;
    if let Some(f) = mdp.features() {
        let w = o.key("features")?;
        w.write_all(b"[")?;
        for s in 0..f.len() {
            w.write_all(if s == 0 { b"\n    " } else { b",\n    " })?;
            json::write_f64s(w, f.row(s))?;
        }
        w.write_all(b"\n  ]")?;
    }
    if let Some(names) = &file.state_names {
        json::write_strs(o.key("state_names")?, names)?;
    }
    match &file.action_names {
        None => {}
        Some(ActionNames::Shared(names)) => json::write_strs(o.key("action_names")?, names)?,
        Some(ActionNames::PerState(lists)) => {
            let w = o.key("action_names")?;
            w.write_all(b"[")?;
            for (s, l) in lists.iter().enumerate() {
                w.write_all(if s == 0 { b"\n    " } else { b",\n    " })?;
                json::write_strs(w, l)?;
            }
            w.write_all(b"\n  ]")?;
        }
    }
    if let Some(obs) = &file.observations {
        json::write_uints(o.key("observations")?, obs)?;
    }
    o.end()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example document of docs/formats.md (with its optional fields).
    const EXAMPLE: &str = r#"{
      "format": "apprentice.mdp/1",
      "states": 3,
      "actions": 2,
      "discount": 0.9,
      "horizon": null,
      "transitions": [[[1, 0.5], [2, 0.5]], [[0, 1.0]],
                      [[1, 1.0]], [[2, 1.0]],
                      [[2, 1.0]], [[0, 0.25], [2, 0.75]]],
      "rewards": [0.0, 1.0, 0.5, 0.0, 1.0, 0.0],
      "initial": [1.0, 0.0, 0.0],
      "features": [[1, 0], [0, 1], [1, 1]]
    }"#;

    fn err(text: &str) -> String {
        from_slice(text.as_bytes()).unwrap_err().to_string()
    }

    /// Every field of the docs/formats.md example lands where the text says.
    #[test]
    fn reads_the_formats_example() {
        let f = from_slice(EXAMPLE.as_bytes()).unwrap();
        let m = &f.mdp;
        assert_eq!(
            (m.n_states(), m.n_rows(), m.uniform_actions()),
            (3, 6, Some(2))
        );
        assert_eq!(m.successors(0), (&[1u32, 2][..], &[0.5, 0.5][..]));
        assert_eq!(m.successors(5), (&[0u32, 2][..], &[0.25, 0.75][..]));
        assert_eq!(m.rewards(), &[0.0, 1.0, 0.5, 0.0, 1.0, 0.0]);
        assert_eq!((m.discount(), m.horizon()), (0.9, None));
        assert_eq!(m.initial(), &[1.0, 0.0, 0.0]);
        let phi = m.features().unwrap();
        assert_eq!((phi.dim(), phi.row(2)), (2, &[1.0, 1.0][..]));
    }

    /// Per-state actions, state rewards, horizon without discount, and both forms of names.
    #[test]
    fn reads_optional_forms() {
        let text = r#"{"format": "apprentice.mdp/1", "states": 2, "actions_per_state": [1, 2],
            "horizon": 4, "transitions": [[[1, 1]], [[0, 1]], [[1, 1]]],
            "state_rewards": [1, 2], "state_names": ["a", "b"],
            "action_names": [["stay"], ["go", "stay"]]}"#;
        let f = from_slice(text.as_bytes()).unwrap();
        assert_eq!(f.mdp.rewards(), &[1.0, 2.0, 2.0]);
        assert_eq!((f.mdp.discount(), f.mdp.horizon()), (1.0, Some(4)));
        assert_eq!(
            f.state_names.as_deref(),
            Some(&["a".to_string(), "b".into()][..])
        );
        assert!(matches!(f.action_names, Some(ActionNames::PerState(ref l)) if l[1].len() == 2));
        // Written and read again: the same model, names included.
        let mut out = Vec::new();
        to_writer(&mut out, &f).unwrap();
        let g = from_slice(&out).unwrap();
        assert_eq!(g.mdp.csr(), f.mdp.csr());
        assert_eq!(g.mdp.offsets(), f.mdp.offsets());
        assert_eq!(
            (g.state_names, g.action_names),
            (f.state_names, f.action_names)
        );
    }

    /// Structural errors: each names its field (and index).
    #[test]
    fn structural_errors_name_the_field() {
        let e = err(&EXAMPLE.replace("[[0, 0.25]", "[[-1, 0.25]"));
        assert_eq!(e, "`transitions`[5][0]: next state -1 is negative");
        let e = err(&EXAMPLE.replace("[[0, 0.25]", "[[0.5, 0.25]"));
        assert!(e.contains("`transitions`[5][0]: next state must be a non-negative integer"));
        let e = err(&EXAMPLE.replace("[[0, 0.25]", "[[0, 0.25, 1]"));
        assert!(
            e.contains("`transitions`[5][0]: a transition entry must be"),
            "{e}"
        );
        let e = err(&EXAMPLE.replace(
            "\"actions\": 2",
            "\"actions\": 2, \"actions_per_state\": [2, 2, 2]",
        ));
        assert!(e.contains("not both"), "{e}");
        let e = err(&EXAMPLE.replace("\"rewards\"", "\"reward\""));
        assert!(e.contains("unknown field `reward`"), "{e}");
        let e = err(&EXAMPLE.replace("\"discount\": 0.9", "\"discount\": \"0.9\""));
        assert!(e.starts_with("`discount`: invalid type: string"), "{e}");
        let e = err(&EXAMPLE.replace("\"states\": 3", "\"states\": 1000000000000000"));
        assert!(
            e.contains("`transitions` has length 6, expected 2000000000000000"),
            "{e}"
        );
    }

    /// Model errors come from the builder and name the row, state and action.
    #[test]
    fn model_errors_come_from_the_builder() {
        let e = err(&EXAMPLE.replace("[[2, 1.0]], [[0, 0.25]", "[[2, 1.0]], [[0, 0.35]"));
        assert!(
            e.contains("row 5 (state 2, action 1): probabilities sum to 1.1"),
            "{e}"
        );
        let e = err(&EXAMPLE.replace("[[0, 0.25]", "[[99, 0.25]"));
        assert!(
            e.contains("row 5 (state 2, action 1): next state 99 is out of range"),
            "{e}"
        );
        let e = err(&EXAMPLE.replace("\"states\": 3", "\"states\": 2"));
        assert!(e.contains("`transitions` has length 6, expected 4"), "{e}");
        let e = err(&EXAMPLE.replace("\"discount\": 0.9", "\"discount\": 1.0"));
        assert!(e.contains("discount 1 is not in [0, 1)"), "{e}");
    }

    /// The observation map round-trips through JSON and `.npz` (the same indices), and each
    /// way of getting it wrong — wrong length, an index ≥ S, a gap in the numbering, states of
    /// different action counts sharing an observation, a negative index — is an error naming
    /// `observations`. Expected values: the map written is read back unchanged.
    #[test]
    fn observations_round_trip_and_are_checked() {
        let with = |obs: &str| {
            EXAMPLE.replace(
                "\"horizon\": null",
                &format!("\"horizon\": null, \"observations\": {obs}"),
            )
        };
        let f = from_slice(with("[0, 0, 1]").as_bytes()).unwrap();
        assert_eq!(f.observations.as_deref(), Some(&[0u32, 0, 1][..]));
        let mut out = Vec::new();
        to_writer(&mut out, &f).unwrap();
        let g = from_slice(&out).unwrap();
        assert_eq!(g.observations, f.observations);
        let mut npz = std::io::Cursor::new(Vec::new());
        crate::io::mdp_npz::write(&mut npz, &f).unwrap();
        npz.set_position(0);
        let h = crate::io::mdp_npz::read(npz).unwrap();
        assert_eq!(h.observations, f.observations);
        // Absent and null both mean fully observed, and the writer then omits the field.
        assert_eq!(
            from_slice(with("null").as_bytes()).unwrap().observations,
            None
        );
        let mut out = Vec::new();
        to_writer(&mut out, &from_slice(EXAMPLE.as_bytes()).unwrap()).unwrap();
        assert!(!String::from_utf8(out).unwrap().contains("observations"));
        for (obs, needle) in [
            ("[0, 1]", "`observations` has length 2, expected 3"),
            ("[0, 3, 1]", "`observations`[1] is 3"),
            ("[0, 0, 2]", "observation 1 is the observation of no state"),
            ("[0, -1, 1]", "`observations`[1]"),
            ("[0, 0.5, 1]", "`observations`[1]"),
        ] {
            let e = err(&with(obs));
            assert!(e.contains(needle), "{obs}: {e}");
        }
        let per_state = r#"{"format": "apprentice.mdp/1", "states": 2, "actions_per_state": [1, 2],
            "horizon": 4, "transitions": [[[1, 1]], [[0, 1]], [[1, 1]]],
            "state_rewards": [1, 2], "observations": [0, 0]}"#;
        let e = err(per_state);
        assert!(
            e.contains(
                "`observations`: states 0 and 1 share observation 0 but have 1 and 2 actions"
            ),
            "{e}"
        );
    }
}

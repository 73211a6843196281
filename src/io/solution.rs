//! Solutions (`apprentice.solution/1`, docs/formats.md).
//!
//! Fields: `format` (required), `method`, `values`, `policy` (greedy action per state),
//! `iterations`, `bound` (proven `‖values − V*‖∞`), `lower` / `upper` (proven bounds on `V*`),
//! `certificate` (`"exact"`, `"bound"` or `null`), and the optional additions `policy_probs`
//! (rows of per-action probabilities, or one such list per time step for a non-stationary
//! policy), `termination` (kebab-case: `converged`, `policy-stable`, `direct`,
//! `max-iterations`, `stalled`, `stopped`), `residual` (`‖T values − values‖∞`),
//! `policy_loss_bound` (proven `‖V* − V^policy‖∞`), `solve_seconds`, `problem`
//! (`"finite-horizon"` or `"discounted"`), `horizon` (finite-horizon solutions), `imitation`
//! (an object: the metrics of an `apprentice imitate` run), `warnings` (a list of strings) and
//! `reward_source` (`apprentice solve --reward`: the reward file solved for).
//!
//! The writer always emits `format`, and `certificate` (possibly `null`); every other field is
//! written when present. The reader requires `format` and at least one of `policy` /
//! `policy_probs` (the minimum a policy file needs); all other fields are optional, but when
//! present they must have the right type, per-state arrays must agree in length, and bounds,
//! residuals and times must be non-negative. Unknown fields are rejected.

use std::io::{Read, Write};
use std::path::Path;

use serde::de::{self, MapAccess, SeqAccess, Visitor};

use super::json::{self, Context, Document, List, Nullable, Plain, UInt};
use crate::error::{Error, Result};
use crate::mdp::{Mdp, Policy};
use crate::plan::{Solution, Termination};

/// The `format` tag of solution documents.
pub const SOLUTION_FORMAT: &str = "apprentice.solution/1";

/// What kind of proof stands behind a solution's `bound`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Certificate {
    /// Verified exactly (rational arithmetic): the policy is optimal.
    Exact,
    /// A proven floating-point bound (MacQueen bounds plus a rounding allowance).
    Bound,
}

impl Certificate {
    /// The JSON spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Certificate::Exact => "exact",
            Certificate::Bound => "bound",
        }
    }
}

/// Which problem a solution or evaluation is about (`"problem"` in the files).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Problem {
    /// The `T`-step problem of a model with a horizon: backward induction, non-stationary
    /// policies, values `V_0`.
    FiniteHorizon,
    /// The infinite-horizon discounted problem (stationary policies, `V*` or `V^π`).
    Discounted,
}

impl Problem {
    /// The JSON spelling (`"finite-horizon"`, `"discounted"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Problem::FiniteHorizon => "finite-horizon",
            Problem::Discounted => "discounted",
        }
    }
    /// Reads the JSON spelling.
    pub fn parse(s: &str) -> Option<Problem> {
        match s {
            "finite-horizon" => Some(Problem::FiniteHorizon),
            "discounted" => Some(Problem::Discounted),
            _ => None,
        }
    }
}

/// A stochastic policy as stored in `policy_probs`.
#[derive(Debug, Clone, PartialEq)]
pub enum PolicyProbs {
    /// `probs[s][a] = π(a|s)`.
    Stationary(Vec<Vec<f64>>),
    /// `probs[t][s][a] = π_t(a|s)`, one stationary table per time step.
    NonStationary(Vec<Vec<Vec<f64>>>),
}

/// A solution document. Everything but the format tag is optional when reading (see the
/// module docs); [`SolutionFile::from_solution`] fills every field a planner reports.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolutionFile {
    /// Short method name ("vi", "gs", "pi", "mpi", ...).
    pub method: Option<String>,
    /// Value estimate per state.
    pub values: Option<Vec<f64>>,
    /// Greedy action per state (ties → lowest index).
    pub policy: Option<Vec<u32>>,
    /// A stochastic (possibly non-stationary) policy.
    pub policy_probs: Option<PolicyProbs>,
    /// Iterations of the method.
    pub iterations: Option<u64>,
    /// Proven `‖values − V*‖∞ ≤ bound`.
    pub bound: Option<f64>,
    /// Proven lower bounds on `V*`.
    pub lower: Option<Vec<f64>>,
    /// Proven upper bounds on `V*`.
    pub upper: Option<Vec<f64>>,
    /// What proves the bound (`None` is written as `null`).
    pub certificate: Option<Certificate>,
    /// Why the solver stopped.
    pub termination: Option<Termination>,
    /// `‖T values − values‖∞`.
    pub residual: Option<f64>,
    /// Proven `‖V* − V^policy‖∞ ≤ policy_loss_bound`.
    pub policy_loss_bound: Option<f64>,
    /// Wall-clock seconds of the solve (model reading excluded).
    pub solve_seconds: Option<f64>,
    /// Temperature α of an entropy-regularised (`soft`) solution; its `values` and `bound`
    /// then refer to the soft optimum `V_α`, not the hard `V*`.
    pub temperature: Option<f64>,
    /// The metrics of an `apprentice imitate` run (`J`, `J(π*)`, the bound's terms, expert
    /// queries, rounds, termination; docs/formats.md), an object.
    pub imitation: Option<serde_json::Map<String, serde_json::Value>>,
    /// The problem solved: finite-horizon (`values` are `V_0`) or discounted.
    pub problem: Option<Problem>,
    /// The horizon `T` of a finite-horizon solution.
    pub horizon: Option<u64>,
    /// Warnings of the run that wrote the file (strings; empty when there were none).
    pub warnings: Option<Vec<String>>,
    /// Where the rewards solved for came from, when not from the model: `apprentice solve
    /// --reward R` records the reward file (`"R (method, reward_form)"`).
    pub reward_source: Option<String>,
}

impl SolutionFile {
    /// Everything a planner's [`Solution`] reports, with certificate `"bound"` (the bound is
    /// a proven floating-point bound; `"exact"` is reserved for the rational certificate).
    pub fn from_solution(s: &Solution) -> Self {
        SolutionFile {
            method: Some(s.method.to_string()),
            values: Some(s.values.clone()),
            policy: Some(s.policy.clone()),
            policy_probs: None,
            iterations: Some(s.iterations as u64),
            bound: Some(s.bound),
            lower: Some(s.lower.clone()),
            upper: Some(s.upper.clone()),
            certificate: Some(Certificate::Bound),
            termination: Some(s.termination),
            residual: Some(s.residual),
            policy_loss_bound: Some(s.policy_loss_bound),
            solve_seconds: None,
            temperature: None,
            imitation: None,
            problem: None,
            horizon: None,
            warnings: None,
            reward_source: None,
        }
    }

    /// The stored policy, validated against `mdp`: `policy_probs` when present (it is the
    /// full policy; `policy` is then its greedy summary), else the deterministic `policy`.
    pub fn to_policy(&self, mdp: &Mdp) -> Result<Policy> {
        match (&self.policy_probs, &self.policy) {
            (Some(PolicyProbs::Stationary(rows)), _) => {
                Ok(Policy::from_state_distributions(mdp, rows)?)
            }
            (Some(PolicyProbs::NonStationary(_)), _) => Err(Error::Unsupported(
                "`policy_probs` holds a non-stationary policy (one table per time step) where a stationary one is needed; for a model with a horizon, `apprentice solve --problem discounted` writes the stationary discounted optimum".into(),
            )),
            (None, Some(p)) => Ok(Policy::deterministic(mdp, p.clone())?),
            (None, None) => Err(Error::Format(
                "the solution has neither `policy` nor `policy_probs`".into(),
            )),
        }
    }

    /// Structural checks of a document (see the module docs).
    pub fn check(&self) -> Result<()> {
        if self.policy.is_none() && self.policy_probs.is_none() {
            return Err(Error::Format(
                "missing field `policy` (or `policy_probs`)".into(),
            ));
        }
        let mut lengths: Vec<(&str, usize)> = Vec::new();
        for (name, v) in [
            ("values", &self.values),
            ("lower", &self.lower),
            ("upper", &self.upper),
        ] {
            if let Some(v) = v {
                lengths.push((name, v.len()));
            }
        }
        if let Some(p) = &self.policy {
            lengths.push(("policy", p.len()));
        }
        match &self.policy_probs {
            Some(PolicyProbs::Stationary(rows)) => lengths.push(("policy_probs", rows.len())),
            Some(PolicyProbs::NonStationary(steps)) => {
                for (t, rows) in steps.iter().enumerate() {
                    if rows.len() != steps[0].len() {
                        return Err(Error::Format(format!(
                            "`policy_probs`[{t}] has {} states, `policy_probs`[0] has {}",
                            rows.len(),
                            steps[0].len()
                        )));
                    }
                }
                if let Some(first) = steps.first() {
                    lengths.push(("policy_probs[0]", first.len()));
                }
            }
            None => {}
        }
        if let Some(&(first, n)) = lengths.first() {
            if let Some(&(name, m)) = lengths.iter().find(|(_, m)| *m != n) {
                return Err(Error::Format(format!(
                    "`{name}` has {m} entries, `{first}` has {n}: one per state is expected"
                )));
            }
        }
        for (name, x) in [
            ("bound", self.bound),
            ("residual", self.residual),
            ("policy_loss_bound", self.policy_loss_bound),
            ("solve_seconds", self.solve_seconds),
            ("temperature", self.temperature),
        ] {
            if let Some(x) = x {
                if x.is_nan() || x < 0.0 {
                    return Err(Error::Format(format!(
                        "`{name}` is {x}, it must be non-negative"
                    )));
                }
            }
        }
        Ok(())
    }
}

/// A number, or a list of such (for `policy_probs`, whose depth tells its kind).
enum Node {
    Num(f64),
    List(Vec<Node>),
}

impl<'de> de::Deserialize<'de> for Node {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Node;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a probability or a list")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Node, E> {
                Ok(Node::Num(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Node, E> {
                Ok(Node::Num(v as f64))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Node, E> {
                Ok(Node::Num(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Node, A::Error> {
                let mut out = Vec::new();
                while let Some(n) = seq.next_element::<Node>()? {
                    out.push(n);
                }
                Ok(Node::List(out))
            }
        }
        d.deserialize_any(V)
    }
}

fn numbers(nodes: Vec<Node>) -> Option<Vec<f64>> {
    nodes
        .into_iter()
        .map(|n| match n {
            Node::Num(x) => Some(x),
            Node::List(_) => None,
        })
        .collect()
}

fn table(nodes: Vec<Node>) -> Option<Vec<Vec<f64>>> {
    nodes
        .into_iter()
        .map(|n| match n {
            Node::List(l) => numbers(l),
            Node::Num(_) => None,
        })
        .collect()
}

fn probs_from(nodes: Vec<Node>) -> Option<PolicyProbs> {
    let nested =
        matches!(nodes.first(), Some(Node::List(l)) if matches!(l.first(), Some(Node::List(_))));
    if nested {
        nodes
            .into_iter()
            .map(|n| match n {
                Node::List(l) => table(l),
                Node::Num(_) => None,
            })
            .collect::<Option<Vec<_>>>()
            .map(PolicyProbs::NonStationary)
    } else {
        table(nodes).map(PolicyProbs::Stationary)
    }
}

impl Document for SolutionFile {
    const FORMAT: &'static str = SOLUTION_FORMAT;
    const FIELDS: &'static [&'static str] = &[
        "method",
        "values",
        "policy",
        "policy_probs",
        "iterations",
        "bound",
        "lower",
        "upper",
        "certificate",
        "termination",
        "residual",
        "policy_loss_bound",
        "solve_seconds",
        "temperature",
        "imitation",
        "problem",
        "horizon",
        "warnings",
        "reward_source",
    ];

    fn read_field<'de, A: MapAccess<'de>>(
        &mut self,
        name: &'static str,
        map: &mut A,
        ctx: &Context,
    ) -> std::result::Result<(), A::Error> {
        let floats = || Nullable(List::new(ctx, Plain::<f64>::new()));
        let number = || Nullable(Plain::<f64>::new());
        match name {
            "method" => self.method = map.next_value_seed(Nullable(Plain::<String>::new()))?,
            "values" => self.values = map.next_value_seed(floats())?,
            "lower" => self.lower = map.next_value_seed(floats())?,
            "upper" => self.upper = map.next_value_seed(floats())?,
            "policy" => {
                let acts =
                    map.next_value_seed(Nullable(List::new(ctx, UInt::new(ctx, "action index"))))?;
                self.policy = match acts {
                    None => None,
                    Some(v) => Some(
                        v.into_iter()
                            .map(|a| {
                                u32::try_from(a).map_err(|_| {
                                    ctx.fail(format_args!("action index {a} is too large"))
                                })
                            })
                            .collect::<std::result::Result<Vec<u32>, A::Error>>()?,
                    ),
                };
            }
            "policy_probs" => {
                self.policy_probs = match map.next_value_seed(Nullable(Plain::<Vec<Node>>::new()))? {
                    None => None,
                    Some(nodes) => Some(probs_from(nodes).ok_or_else(|| {
                        ctx.fail("must be one list of per-action probabilities per state (or one such table per time step)")
                    })?),
                };
            }
            "iterations" => {
                self.iterations =
                    map.next_value_seed(Nullable(UInt::new(ctx, "iteration count")))?
            }
            "bound" => self.bound = map.next_value_seed(number())?,
            "residual" => self.residual = map.next_value_seed(number())?,
            "policy_loss_bound" => self.policy_loss_bound = map.next_value_seed(number())?,
            "solve_seconds" => self.solve_seconds = map.next_value_seed(number())?,
            "temperature" => self.temperature = map.next_value_seed(number())?,
            "imitation" => {
                self.imitation = map.next_value_seed(Nullable(Plain::<
                    serde_json::Map<String, serde_json::Value>,
                >::new()))?
            }
            "reward_source" => {
                self.reward_source = map.next_value_seed(Nullable(Plain::<String>::new()))?
            }
            "horizon" => self.horizon = map.next_value_seed(Nullable(UInt::new(ctx, "horizon")))?,
            "warnings" => {
                self.warnings =
                    map.next_value_seed(Nullable(List::new(ctx, Plain::<String>::new())))?
            }
            "problem" => {
                self.problem = match map.next_value_seed(Nullable(Plain::<String>::new()))? {
                    None => None,
                    Some(s) => Some(Problem::parse(&s).ok_or_else(|| {
                        ctx.fail(format_args!(
                            "is \"{s}\", expected \"finite-horizon\" or \"discounted\""
                        ))
                    })?),
                };
            }
            "certificate" => {
                self.certificate = match map.next_value_seed(Nullable(Plain::<String>::new()))? {
                    None => None,
                    Some(s) if s == "exact" => Some(Certificate::Exact),
                    Some(s) if s == "bound" => Some(Certificate::Bound),
                    Some(s) => {
                        return Err(ctx.fail(format_args!(
                            "is \"{s}\", expected \"exact\", \"bound\" or null"
                        )))
                    }
                }
            }
            "termination" => {
                self.termination = map.next_value_seed(Nullable(Plain::<Termination>::new()))?
            }
            _ => return Err(ctx.fail(format_args!("field `{name}` has no reader"))),
        }
        Ok(())
    }
}

/// Parses an `apprentice.solution/1` document (and runs [`SolutionFile::check`]).
pub fn from_slice(bytes: &[u8]) -> Result<SolutionFile> {
    let s = json::parse_document::<SolutionFile>(bytes)?;
    s.check()?;
    Ok(s)
}

/// Reads a solution from `path` (`-` for standard input).
pub fn read_solution(path: impl AsRef<Path>) -> Result<SolutionFile> {
    from_slice(&super::read_bytes(path.as_ref())?)
}

/// Reads a solution from a reader.
pub fn from_reader(mut r: impl Read) -> Result<SolutionFile> {
    let mut buf = Vec::new();
    r.read_to_end(&mut buf).map_err(|source| Error::Io {
        context: "cannot read the solution".into(),
        source,
    })?;
    from_slice(&buf)
}

/// Writes a solution document. Non-finite numbers (which JSON cannot hold) are an error.
pub fn write_solution(mut w: impl Write, s: &SolutionFile) -> Result<()> {
    write_doc(&mut w, s).map_err(|e| json::write_error("the solution", e))
}

fn write_table(w: &mut dyn Write, rows: &[Vec<f64>], indent: &str) -> std::io::Result<()> {
    w.write_all(b"[")?;
    for (i, r) in rows.iter().enumerate() {
        write!(w, "{}\n{indent}", if i == 0 { "" } else { "," })?;
        json::write_f64s(w, r)?;
    }
    if !rows.is_empty() {
        write!(w, "\n{}", &indent[..indent.len().saturating_sub(2)])?;
    }
    w.write_all(b"]")
}

fn write_doc(w: &mut dyn Write, s: &SolutionFile) -> std::io::Result<()> {
    let mut o = json::ObjectWriter::begin(w)?;
    json::write_str(o.key("format")?, SOLUTION_FORMAT)?;
    if let Some(m) = &s.method {
        json::write_str(o.key("method")?, m)?;
    }
    if let Some(v) = &s.values {
        json::write_f64s(o.key("values")?, v)?;
    }
    if let Some(p) = &s.policy {
        json::write_uints(o.key("policy")?, p)?;
    }
    match &s.policy_probs {
        None => {}
        Some(PolicyProbs::Stationary(rows)) => write_table(o.key("policy_probs")?, rows, "    ")?,
        Some(PolicyProbs::NonStationary(steps)) => {
            let w = o.key("policy_probs")?;
            w.write_all(b"[")?;
            for (t, rows) in steps.iter().enumerate() {
                write!(w, "{}\n    ", if t == 0 { "" } else { "," })?;
                write_table(w, rows, "      ")?;
            }
            w.write_all(if steps.is_empty() { b"]" } else { b"\n  ]" })?;
        }
    }
    if let Some(k) = s.iterations {
        write!(o.key("iterations")?, "{k}")?;
    }
    if let Some(b) = s.bound {
        json::write_f64(o.key("bound")?, b)?;
    }
    if let Some(v) = &s.lower {
        json::write_f64s(o.key("lower")?, v)?;
    }
    if let Some(v) = &s.upper {
        json::write_f64s(o.key("upper")?, v)?;
    }
    match s.certificate {
        Some(c) => json::write_str(o.key("certificate")?, c.as_str())?,
        None => o.key("certificate")?.write_all(b"null")?,
    }
    if let Some(p) = s.problem {
        json::write_str(o.key("problem")?, p.as_str())?;
    }
    if let Some(t) = s.horizon {
        write!(o.key("horizon")?, "{t}")?;
    }
    if let Some(t) = s.termination {
        json::write_str(o.key("termination")?, t.as_str())?;
    }
    for (name, x) in [
        ("residual", s.residual),
        ("policy_loss_bound", s.policy_loss_bound),
        ("solve_seconds", s.solve_seconds),
        ("temperature", s.temperature),
    ] {
        if let Some(x) = x {
            json::write_f64(o.key(name)?, x)?;
        }
    }
    if let Some(m) = &s.imitation {
        serde_json::to_writer(o.key("imitation")?, m).map_err(std::io::Error::other)?;
    }
    if let Some(v) = &s.warnings {
        json::write_strs(o.key("warnings")?, v)?;
    }
    if let Some(r) = &s.reward_source {
        json::write_str(o.key("reward_source")?, r)?;
    }
    o.end()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<SolutionFile> {
        from_slice(text.as_bytes())
    }

    /// The docs/formats.md example shape parses; every field survives a write/read round trip.
    #[test]
    fn round_trip() {
        let s = SolutionFile {
            method: Some("pi".into()),
            values: Some(vec![9.0, 10.0]),
            policy: Some(vec![1, 0]),
            policy_probs: Some(PolicyProbs::Stationary(vec![
                vec![0.0, 1.0],
                vec![0.5, 0.5],
            ])),
            iterations: Some(1),
            bound: Some(1e-12),
            lower: Some(vec![8.5, 9.5]),
            upper: Some(vec![9.5, 10.5]),
            certificate: Some(Certificate::Bound),
            termination: Some(Termination::PolicyStable),
            residual: Some(0.0),
            policy_loss_bound: Some(2e-12),
            solve_seconds: Some(0.25),
            temperature: None,
            imitation: Some(
                serde_json::json!({"cost": 2.5, "labels": 5, "data": "exact"})
                    .as_object()
                    .unwrap()
                    .clone(),
            ),
            problem: Some(Problem::Discounted),
            horizon: None,
            warnings: Some(vec!["a \"quoted\" warning".into()]),
            reward_source: Some("learned.json (mwal, linear)".into()),
        };
        let mut out = Vec::new();
        write_solution(&mut out, &s).unwrap();
        assert_eq!(from_slice(&out).unwrap(), s);
        let ns = SolutionFile {
            policy_probs: Some(PolicyProbs::NonStationary(vec![
                vec![vec![1.0]],
                vec![vec![1.0]],
            ])),
            certificate: None,
            ..Default::default()
        };
        let mut out = Vec::new();
        write_solution(&mut out, &ns).unwrap();
        assert_eq!(from_slice(&out).unwrap(), ns);
    }

    /// Minimal policy files, and each structural problem named by field.
    #[test]
    fn checks() {
        let ok = parse(r#"{"format": "apprentice.solution/1", "policy": [0, 1]}"#).unwrap();
        assert_eq!(ok.policy, Some(vec![0, 1]));
        let e = |t: &str| parse(t).unwrap_err().to_string();
        assert!(e(r#"{"format": "apprentice.solution/1", "values": [1]}"#)
            .contains("missing field `policy`"));
        assert!(e(r#"{"format": "apprentice.mdp/1", "policy": [0]}"#).contains("`format`"));
        assert!(
            e(r#"{"format": "apprentice.solution/1", "policy": [0, -1]}"#)
                .contains("`policy`[1]: action index -1 is negative")
        );
        assert!(
            e(r#"{"format": "apprentice.solution/1", "policy": [0], "values": [1, 2]}"#)
                .contains("`policy` has 1 entries, `values` has 2")
        );
        assert!(
            e(r#"{"format": "apprentice.solution/1", "policy": [0], "certificate": "yes"}"#)
                .contains("`certificate`: is \"yes\"")
        );
        assert!(
            e(r#"{"format": "apprentice.solution/1", "policy": [0], "bound": -1}"#)
                .contains("`bound` is -1")
        );
        assert!(
            e(r#"{"format": "apprentice.solution/1", "policy_probs": [1, [0.5]]}"#)
                .contains("`policy_probs`: must be")
        );
        assert!(
            e(r#"{"format": "apprentice.solution/1", "policy": [0], "termination": "done"}"#)
                .contains("`termination`: unknown variant `done`")
        );
    }

    /// Non-finite numbers cannot be written (JSON has no form for them).
    #[test]
    fn non_finite_is_an_error() {
        let s = SolutionFile {
            policy: Some(vec![0]),
            bound: Some(f64::INFINITY),
            ..Default::default()
        };
        let e = write_solution(Vec::new(), &s).unwrap_err();
        assert!(e.to_string().contains("inf"), "{e}");
    }
}

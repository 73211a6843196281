//! Policy evaluations (`apprentice.evaluation/1`): the output of `apprentice evaluate`.
//!
//! Fields: `format`, `policy_kind` (`"deterministic"` or `"stochastic"`), `values` (`V ≈ V^π`
//! per state), `bound` (proven `‖values − V^π‖∞`), `objective` (`J = ρᵀ values`, with
//! `|J − ρᵀV^π| ≤ bound` because `ρ` is a distribution), `residual` (`‖T_π V − V‖∞`),
//! `solver` (`"lu"` or `"krylov"`, or `"dp"` for a finite-horizon evaluation), `iterations`,
//! `problem` (`"finite-horizon"`: `values` are the `T`-step values `V^π_0`, with `horizon` `T`;
//! `"discounted"`: the infinite-horizon discounted `V^π`), and optionally `solve_seconds` and
//! `warnings`.
//! This format is an addition to docs/formats.md (a new tag, as its versioning rule allows).

use std::io::Write;

use super::json;
pub use super::solution::Problem;
use crate::error::Result;
use crate::mdp::{Mdp, Policy};
use crate::plan::Evaluation;

/// The `format` tag of evaluation documents.
pub const EVALUATION_FORMAT: &str = "apprentice.evaluation/1";

/// An exact policy evaluation with its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationFile {
    /// `"deterministic"` or `"stochastic"`.
    pub policy_kind: String,
    /// `V ≈ V^π` per state.
    pub values: Vec<f64>,
    /// Proven `‖values − V^π‖∞ ≤ bound`.
    pub bound: f64,
    /// `J = Σ_s ρ(s) values(s)`, within `bound` of the policy's true objective.
    pub objective: f64,
    /// `‖T_π V − V‖∞` at the returned values.
    pub residual: f64,
    /// Linear solver used (`"lu"`, `"krylov"`).
    pub solver: String,
    /// Krylov iterations and polishing sweeps (0 for a clean LU solve).
    pub iterations: usize,
    /// Wall-clock seconds of the evaluation.
    pub solve_seconds: Option<f64>,
    /// The problem whose value was computed.
    pub problem: Problem,
    /// The horizon `T` of a finite-horizon evaluation.
    pub horizon: Option<usize>,
    /// Warnings of the run (written when present).
    pub warnings: Option<Vec<String>>,
}

impl EvaluationFile {
    /// The document for `evaluation` of `policy` on `mdp` (computes the objective `ρᵀV`).
    pub fn new(mdp: &Mdp, policy: &Policy, evaluation: &Evaluation) -> Self {
        let objective = mdp
            .initial()
            .iter()
            .zip(&evaluation.values)
            .map(|(p, v)| p * v)
            .sum();
        let solver = serde_json::to_value(evaluation.solver)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_else(|| format!("{:?}", evaluation.solver).to_lowercase());
        EvaluationFile {
            policy_kind: if policy.is_deterministic() {
                "deterministic"
            } else {
                "stochastic"
            }
            .into(),
            values: evaluation.values.clone(),
            bound: evaluation.bound,
            objective,
            residual: evaluation.residual,
            solver,
            iterations: evaluation.iterations,
            solve_seconds: None,
            problem: Problem::Discounted,
            horizon: None,
            warnings: None,
        }
    }
}

/// Writes an evaluation document. Non-finite numbers are an error.
pub fn write_evaluation(mut w: impl Write, e: &EvaluationFile) -> Result<()> {
    write_doc(&mut w, e).map_err(|err| json::write_error("the evaluation", err))
}

fn write_doc(w: &mut dyn Write, e: &EvaluationFile) -> std::io::Result<()> {
    let mut o = json::ObjectWriter::begin(w)?;
    json::write_str(o.key("format")?, EVALUATION_FORMAT)?;
    json::write_str(o.key("policy_kind")?, &e.policy_kind)?;
    json::write_f64s(o.key("values")?, &e.values)?;
    json::write_f64(o.key("bound")?, e.bound)?;
    json::write_f64(o.key("objective")?, e.objective)?;
    json::write_f64(o.key("residual")?, e.residual)?;
    json::write_str(o.key("solver")?, &e.solver)?;
    write!(o.key("iterations")?, "{}", e.iterations)?;
    json::write_str(o.key("problem")?, e.problem.as_str())?;
    if let Some(t) = e.horizon {
        write!(o.key("horizon")?, "{t}")?;
    }
    if let Some(t) = e.solve_seconds {
        json::write_f64(o.key("solve_seconds")?, t)?;
    }
    if let Some(ws) = &e.warnings {
        let w = o.key("warnings")?;
        w.write_all(b"[")?;
        for (i, x) in ws.iter().enumerate() {
            if i > 0 {
                w.write_all(b", ")?;
            }
            json::write_str(w, x)?;
        }
        w.write_all(b"]")?;
    }
    o.end()
}

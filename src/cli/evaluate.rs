//! `apprentice evaluate MDP --policy FILE [--problem finite-horizon|discounted] [--stationarised]
//! [--out FILE]`: exact evaluation of the policy any `apprentice` file holds, written as
//! `apprentice.evaluation/1` with the values, their proven bound, `J = ρᵀV` and `"problem"`.
//!
//! **Which policy** (by the file's `format`):
//! * `apprentice.solution/1` (`solve`, `imitate`): `policy_probs` when present, else `policy`;
//! * `apprentice.reward/1` (`irl`): its `mixture` when it has one, evaluated as the per-episode
//!   mixture it is — `V = Σᵢ λᵢ V^{πᵢ}`, `J = Σᵢ λᵢ J(πᵢ)`, `bound = Σᵢ λᵢ boundᵢ`, with
//!   `policy_kind: "mixture"` — else (or with `--stationarised`) its stationary `policy_probs`.
//!
//! **Which problem** follows the rule of `solve` (docs/planning.md, "Finite horizons"): a model
//! that declares a horizon is evaluated over that horizon by backward dynamic programming
//! (`solver: "dp"`, values `V^π_0`), stationary or not, unless `--problem discounted` asks for
//! the infinite-horizon discounted value (exact linear solve; stationary policies only). A
//! non-stationary policy on a model without a horizon is refused unless `--problem
//! finite-horizon` says explicitly to evaluate it over its own number of tables.

use std::path::{Path, PathBuf};
use std::time::Instant;

use apprentice::io::solution::Problem;
use apprentice::io::{self, EvaluationFile, PolicyProbs, RewardFile};
use apprentice::mdp::{NonStationaryPolicy, Policy};
use apprentice::plan::evaluate_policy;
use apprentice::plan::finite_horizon::{
    evaluate_finite_horizon, evaluate_stationary_finite_horizon, FiniteHorizonEvaluation,
};
use apprentice::{Error, Mdp};
use clap::Args;

use super::output::{self, Failure};
use super::solve::{default_problem, ProblemArg};
use super::Global;

/// Arguments of `apprentice evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Model file: .json, .npz, or - (JSON on standard input).
    pub mdp: PathBuf,
    /// File holding the policy (- for standard input): a solution (apprentice.solution/1, from
    /// solve or imitate) or a learned reward (apprentice.reward/1, from irl: its mixture when it
    /// has one, else its policy_probs).
    #[arg(long)]
    pub policy: PathBuf,
    /// The value to compute [default: finite-horizon (the T-step value V_0) for a model that
    /// declares a horizon, discounted otherwise]. `finite-horizon` on a model without a horizon
    /// evaluates a non-stationary policy over its own number of tables.
    #[arg(long, value_enum)]
    pub problem: Option<ProblemArg>,
    /// For a reward file with a mixture: evaluate its stationarised policy_probs instead of the
    /// mixture.
    #[arg(long)]
    pub stationarised: bool,
    /// Output file (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// A policy as a file holds it.
pub(super) enum Held {
    /// One distribution per state (or a deterministic policy).
    Stationary(Policy),
    /// One table per step.
    NonStationary(Vec<Vec<Vec<f64>>>),
}

/// The policy of a stored `policy_probs`.
fn held(mdp: &Mdp, probs: &PolicyProbs) -> apprentice::Result<Held> {
    Ok(match probs {
        PolicyProbs::Stationary(rows) => {
            Held::Stationary(Policy::from_state_distributions(mdp, rows)?)
        }
        PolicyProbs::NonStationary(tables) => Held::NonStationary(tables.clone()),
    })
}

/// What the policy file holds: one policy, or a per-episode mixture `(λᵢ, πᵢ)`.
pub(super) enum Stored {
    One(Held),
    Mixture(Vec<(f64, Held)>),
}

/// The `format` tag of a JSON document, if it has one.
pub(super) fn format_of(bytes: &[u8]) -> Option<String> {
    #[derive(serde::Deserialize)]
    struct Tag {
        format: Option<String>,
    }
    serde_json::from_slice::<Tag>(bytes).ok()?.format
}

/// Reads the policy file (see the module docs).
fn read_any_policy(mdp: &Mdp, path: &Path, stationarised: bool) -> apprentice::Result<Stored> {
    policy_from_bytes(mdp, &io::read_bytes(path)?, stationarised)
}

/// The policy a file's contents hold (see the module docs).
pub(super) fn policy_from_bytes(
    mdp: &Mdp,
    bytes: &[u8],
    stationarised: bool,
) -> apprentice::Result<Stored> {
    match format_of(bytes).as_deref() {
        Some(io::REWARD_FORMAT) => {
            let file = RewardFile::from_slice(bytes)?;
            match (&file.mixture, stationarised) {
                (Some(mix), false) => Ok(Stored::Mixture(
                    mix.iter()
                        .map(|c| Ok((c.weight, held(mdp, &c.policy_probs)?)))
                        .collect::<apprentice::Result<_>>()?,
                )),
                (None, true) => Err(Error::Unsupported(
                    "--stationarised applies to a reward file with a `mixture`, and this one has none".into(),
                )),
                _ => Ok(Stored::One(Held::Stationary(file.to_policy(mdp)?))),
            }
        }
        Some(other) if other != io::SOLUTION_FORMAT => Err(Error::Format(format!(
            "`format` is \"{other}\": a policy is read from {} (solve, imitate) or {} (irl)",
            io::SOLUTION_FORMAT,
            io::REWARD_FORMAT
        ))),
        _ => {
            let solution = io::solution::from_slice(bytes)?;
            if stationarised {
                return Err(Error::Unsupported(
                    "--stationarised applies to a reward file with a `mixture` (apprentice.reward/1), not to a solution".into(),
                ));
            }
            Ok(Stored::One(match &solution.policy_probs {
                Some(p @ PolicyProbs::NonStationary(_)) => held(mdp, p)?,
                _ => Held::Stationary(solution.to_policy(mdp)?),
            }))
        }
    }
}

/// Runs `apprentice evaluate`.
pub fn run(args: EvaluateArgs, _global: Global) -> Result<(), Failure> {
    if io::is_stdio(&args.mdp) && io::is_stdio(&args.policy) {
        return Err(Failure::msg(
            "the model and the policy cannot both come from standard input",
        ));
    }
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = &file.mdp;
    let stored = read_any_policy(mdp, &args.policy, args.stationarised)
        .map_err(|e| Failure::reading(&args.policy, e))?;
    let problem = args
        .problem
        .map(ProblemArg::problem)
        .unwrap_or_else(|| default_problem(mdp));
    let start = Instant::now();
    let mut doc = match stored {
        Stored::One(h) => evaluate_held(mdp, &h, problem, &args)?,
        Stored::Mixture(components) => {
            let docs = components
                .iter()
                .map(|(w, h)| Ok((*w, evaluate_held(mdp, h, problem, &args)?)))
                .collect::<Result<Vec<_>, Failure>>()?;
            mixture_document(&docs)
        }
    };
    doc.solve_seconds = Some(start.elapsed().as_secs_f64());
    output::write_result(args.out.as_deref(), |w| io::write_evaluation(w, &doc))
}

/// The per-episode mixture's evaluation from its components' (weights summing to 1): the
/// component is drawn once, independently of the start state, so `V(s) = Σᵢ λᵢ V^{πᵢ}(s)`,
/// `J = Σᵢ λᵢ Jᵢ` and `‖V − V^mix‖∞ ≤ Σᵢ λᵢ boundᵢ`; `residual` and `iterations` are the
/// largest and the total over the components.
fn mixture_document(docs: &[(f64, EvaluationFile)]) -> EvaluationFile {
    let (_, first) = &docs[0];
    let mut values = vec![0.0; first.values.len()];
    let (mut bound, mut objective, mut residual, mut iterations) = (0.0, 0.0, 0.0_f64, 0);
    for (w, d) in docs {
        for (v, x) in values.iter_mut().zip(&d.values) {
            *v += w * x;
        }
        bound += w * d.bound;
        objective += w * d.objective;
        residual = residual.max(d.residual);
        iterations += d.iterations;
    }
    let solver = if docs.iter().all(|(_, d)| d.solver == first.solver) {
        first.solver.clone()
    } else {
        "mixed".into()
    };
    EvaluationFile {
        policy_kind: "mixture".into(),
        values,
        bound,
        objective,
        residual,
        solver,
        iterations,
        solve_seconds: None,
        problem: first.problem,
        horizon: first.horizon,
        warnings: None,
    }
}

/// Evaluates one stored policy on the problem asked for (see the module docs).
fn evaluate_held(
    mdp: &Mdp,
    held: &Held,
    problem: Problem,
    args: &EvaluateArgs,
) -> Result<EvaluationFile, Failure> {
    Ok(match (held, problem) {
        (Held::NonStationary(tables), Problem::Discounted) => {
            return Err(Failure::msg(format!(
                "{}: the policy is non-stationary ({} per-step tables); the discounted problem needs a stationary policy (evaluate it with --problem finite-horizon)",
                args.policy.display(),
                tables.len()
            )));
        }
        (Held::NonStationary(tables), Problem::FiniteHorizon) => {
            if mdp.horizon().is_none() && args.problem.is_none() {
                return Err(Failure::msg(format!(
                    "{}: the policy has {} per-step tables but the model declares no horizon: pass --problem finite-horizon to evaluate its {}-step value",
                    args.policy.display(),
                    tables.len(),
                    tables.len()
                )));
            }
            let steps = tables
                .iter()
                .map(|t| Policy::from_state_distributions(mdp, t))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| Failure::reading(&args.policy, e.into()))?;
            let policy = NonStationaryPolicy { steps };
            let ev = evaluate_finite_horizon(mdp, &policy)
                .map_err(|e| Failure::reading(&args.mdp, e))?;
            finite_horizon_document("non-stationary", &ev)
        }
        (Held::Stationary(policy), Problem::FiniteHorizon) => {
            if mdp.horizon().is_none() {
                return Err(Failure::msg(format!(
                    "{}: --problem finite-horizon needs a horizon for a stationary policy, and the model declares none",
                    args.mdp.display()
                )));
            }
            let ev = evaluate_stationary_finite_horizon(mdp, policy, None)
                .map_err(|e| Failure::reading(&args.mdp, e))?;
            finite_horizon_document(kind(policy), &ev)
        }
        (Held::Stationary(policy), Problem::Discounted) => {
            if mdp.discount() >= 1.0 {
                return Err(Failure::msg(format!(
                    "{}: the discounted problem needs a discount below 1; this model has discount {}",
                    args.mdp.display(),
                    mdp.discount()
                )));
            }
            let evaluation =
                evaluate_policy(mdp, policy).map_err(|e| Failure::reading(&args.mdp, e))?;
            EvaluationFile::new(mdp, policy, &evaluation)
        }
    })
}

fn kind(p: &Policy) -> &'static str {
    if p.is_deterministic() {
        "deterministic"
    } else {
        "stochastic"
    }
}

/// The evaluation document of a finite-horizon evaluation (values `V_0`; exact DP, so the
/// residual is 0 and the bound is the rounding allowance).
fn finite_horizon_document(policy_kind: &str, ev: &FiniteHorizonEvaluation) -> EvaluationFile {
    EvaluationFile {
        policy_kind: policy_kind.into(),
        values: ev.values[0].clone(),
        bound: ev.bound,
        objective: ev.objective,
        residual: 0.0,
        solver: "dp".into(),
        iterations: ev.horizon,
        solve_seconds: None,
        problem: Problem::FiniteHorizon,
        horizon: Some(ev.horizon),
        warnings: None,
    }
}

//! `apprentice evaluate MDP --policy SOLUTION [--problem finite-horizon|discounted] [--out FILE]`:
//! exact evaluation of a stored policy (`policy_probs` when the solution has it, else
//! `policy`), written as `apprentice.evaluation/1` with the values, their proven bound,
//! `J = ρᵀV` and `"problem"`.
//!
//! The problem follows the rule of `solve` (docs/planning.md, "Finite horizons"): a model that
//! declares a horizon is evaluated over that horizon by backward dynamic programming
//! (`solver: "dp"`, values `V^π_0`), stationary or not, unless `--problem discounted` asks for
//! the infinite-horizon discounted value (exact linear solve; stationary policies only). A
//! non-stationary policy on a model without a horizon is refused unless `--problem
//! finite-horizon` says explicitly to evaluate it over its own number of tables.

use std::path::PathBuf;
use std::time::Instant;

use apprentice::io::solution::Problem;
use apprentice::io::{self, EvaluationFile, PolicyProbs};
use apprentice::mdp::{NonStationaryPolicy, Policy};
use apprentice::plan::evaluate_policy;
use apprentice::plan::finite_horizon::{
    evaluate_finite_horizon, evaluate_stationary_finite_horizon, FiniteHorizonEvaluation,
};
use clap::Args;

use super::output::{self, Failure};
use super::solve::{default_problem, ProblemArg};
use super::Global;

/// Arguments of `apprentice evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Model file: .json, .npz, or - (JSON on standard input).
    pub mdp: PathBuf,
    /// Solution file holding the policy (apprentice.solution/1; - for standard input).
    #[arg(long)]
    pub policy: PathBuf,
    /// The value to compute [default: finite-horizon (the T-step value V_0) for a model that
    /// declares a horizon, discounted otherwise]. `finite-horizon` on a model without a horizon
    /// evaluates a non-stationary policy over its own number of tables.
    #[arg(long, value_enum)]
    pub problem: Option<ProblemArg>,
    /// Output file (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// Runs `apprentice evaluate`.
pub fn run(args: EvaluateArgs, _global: Global) -> Result<(), Failure> {
    if io::is_stdio(&args.mdp) && io::is_stdio(&args.policy) {
        return Err(Failure::msg(
            "the model and the policy cannot both come from standard input",
        ));
    }
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let solution =
        io::read_solution(&args.policy).map_err(|e| Failure::reading(&args.policy, e))?;
    let mdp = &file.mdp;
    let problem = args
        .problem
        .map(ProblemArg::problem)
        .unwrap_or_else(|| default_problem(mdp));
    let start = Instant::now();
    let mut doc = match (&solution.policy_probs, problem) {
        (Some(PolicyProbs::NonStationary(tables)), Problem::Discounted) => {
            return Err(Failure::msg(format!(
                "{}: the policy is non-stationary ({} per-step tables); the discounted problem needs a stationary policy (evaluate it with --problem finite-horizon)",
                args.policy.display(),
                tables.len()
            )));
        }
        (Some(PolicyProbs::NonStationary(tables)), Problem::FiniteHorizon) => {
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
        (_, Problem::FiniteHorizon) => {
            let policy = solution
                .to_policy(mdp)
                .map_err(|e| Failure::reading(&args.policy, e))?;
            if mdp.horizon().is_none() {
                return Err(Failure::msg(format!(
                    "{}: --problem finite-horizon needs a horizon for a stationary policy, and the model declares none",
                    args.mdp.display()
                )));
            }
            let ev = evaluate_stationary_finite_horizon(mdp, &policy, None)
                .map_err(|e| Failure::reading(&args.mdp, e))?;
            finite_horizon_document(kind(&policy), &ev)
        }
        (_, Problem::Discounted) => {
            let policy = solution
                .to_policy(mdp)
                .map_err(|e| Failure::reading(&args.policy, e))?;
            if mdp.discount() >= 1.0 {
                return Err(Failure::msg(format!(
                    "{}: the discounted problem needs a discount below 1; this model has discount {}",
                    args.mdp.display(),
                    mdp.discount()
                )));
            }
            let evaluation =
                evaluate_policy(mdp, &policy).map_err(|e| Failure::reading(&args.mdp, e))?;
            EvaluationFile::new(mdp, &policy, &evaluation)
        }
    };
    doc.solve_seconds = Some(start.elapsed().as_secs_f64());
    output::write_result(args.out.as_deref(), |w| io::write_evaluation(w, &doc))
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

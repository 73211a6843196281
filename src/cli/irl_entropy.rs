//! `apprentice irl maxent|mce --mdp MDP --demos DEMOS [--horizon T] [--reward
//! state|state-action|features] [--tolerance TOL] [--iterations N] [--l2 λ | --l2-folds K]
//! --out REWARD`:
//! MaxEnt IRL (Ziebart et al. 2008) and maximum-causal-entropy IRL (Ziebart et al. 2010),
//! fitted by L-BFGS from the demonstrations' empirical feature counts and start distribution
//! (see `apprentice::irl::mce` and `apprentice::irl::maxent`).
//!
//! The reward document holds `state_rewards` (state and feature rewards, with `weights` for the
//! latter) or per-row `rewards` (state-action rewards), the learned policy as `policy_probs`
//! (the stationary soft policy when discounted, step 0 of the non-stationary one with a
//! horizon), and the diagnostics `iterations`, `evaluations`, `gradient_norm`, `objective`,
//! `termination`, `horizon`, `reward_model` (MaxEnt also `path_model`), `seconds`, and, under the
//! model's own reward, `evd` (the optimal policy of the learned reward, Levine et al. 2011) and
//! `evd_soft_policy` (the learned soft policy itself), `evd_normalised` (EVD / (J* − J^unif),
//! `measure::normalised_evd`), and for the demonstrations `feasibility_gap`,
//! `feasibility_gap_lp` and `counts_mass` (`measure::feasibility`). With `--l2-folds K` (mce) —
//! and by default for mce when neither `--l2` nor `--l2-folds` is given, with
//! K = min(5, trajectories) — λ is chosen by K-fold cross-validation
//! (`irl::mce_selection::select_l2`) and `l2_selection` records the candidates, their held-out
//! log-likelihoods (null for −∞), the choice and whether it was the default; `l2` is the λ
//! used. A fit that stops before the gradient tolerance and a λ at the edge of the grid are
//! warnings (`warnings`; `--strict` makes them errors).

use std::time::Instant;

use apprentice::io::{self, RewardFile};
use apprentice::irl::maxent::{MaxEnt, PathModel};
use apprentice::irl::mce::MaxCausalEntropy;
use apprentice::irl::mce_selection::{select_l2, L2_GRID};
use apprentice::irl::reward_model::RewardModel;
use apprentice::irl::LearnedReward;
use apprentice::measure::{
    demonstrations_feasibility_gap, evd_of_policy, expected_value_difference, normalised_evd,
    PolicyRef,
};
use apprentice::optim::OptimTermination;
use apprentice::{Error, Mdp};
use clap::{Args, ValueEnum};
use serde::Serialize;
use serde_json::{Map, Value};

use super::irl_common::{per_state, IrlCommon, TrueReward};
use super::output::{self, Failure, Warnings};
use super::Global;

/// The two entropy methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntropyMethod {
    /// Ziebart et al. (2008).
    MaxEnt,
    /// Ziebart et al. (2010).
    Mce,
}

/// Reward parameterisations on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RewardArg {
    /// One weight per state.
    State,
    /// One weight per state-action row.
    StateAction,
    /// One weight per feature of the model's state features.
    Features,
}

/// Arguments of `irl maxent` and `irl mce`: the shared ones (read through `Deref`, as
/// `args.mdp`), the fit's horizon, penalty and iteration limit, and [`EntropyArgs`].
#[derive(Debug, Args)]
pub struct EntropyCommand {
    /// The arguments of every `irl` method.
    #[command(flatten)]
    pub common: IrlCommon,
    /// Finite horizon T (default: the model's; mce without one is discounted).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// L2 regularisation λ ≥ 0 (maximise objective − (λ/2)‖θ‖²).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub l2: f64,
    /// Most L-BFGS iterations of the fit (optimiser iterations, at most).
    #[arg(long = "max-iterations", alias = "iterations", default_value_t = 100)]
    pub iterations: usize,
    /// Options of maxent and mce.
    #[command(flatten)]
    pub entropy: EntropyArgs,
}

impl std::ops::Deref for EntropyCommand {
    type Target = IrlCommon;
    fn deref(&self) -> &IrlCommon {
        &self.common
    }
}

/// Options of `irl maxent` and `irl mce`.
#[derive(Debug, Args)]
pub struct EntropyArgs {
    /// Reward parameterisation (maxent, mce).
    #[arg(long, value_enum, default_value = "state")]
    pub reward: RewardArg,
    /// Stop when the gradient norm is at most this (maxent, mce).
    #[arg(long, default_value_t = 1e-6, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// mce only: choose λ by K-fold cross-validation of the held-out likelihood among
    /// 1e-4, 1e-3, 1e-2, 0.1, 1 instead of taking --l2 (`irl::mce_selection`). This is also
    /// the default of `irl mce` when neither --l2 nor --l2-folds is given, with
    /// K = min(5, trajectories) (empirical counts are usually not the occupancy of any
    /// policy, and then the unregularised fit diverges); give `--l2 0` for the unregularised
    /// fit.
    #[arg(long, value_name = "K")]
    pub l2_folds: Option<usize>,
}

/// What a fit returns to the command.
struct Fitted {
    reward: LearnedReward,
    policy_probs: Vec<Vec<f64>>,
    soft_evd: Option<f64>,
    diagnostics: EntropyDiagnostics,
}

/// The fit's diagnostics, written as top-level fields of the reward file.
#[derive(Serialize)]
struct EntropyDiagnostics {
    reward_model: &'static str,
    l2: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    l2_selection: Option<L2SelectionDiagnostics>,
    horizon: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    path_model: Option<&'static str>,
    iterations: usize,
    evaluations: usize,
    gradient_norm: f64,
    objective: f64,
    termination: &'static str,
}

/// `l2_selection`: the cross-validation of λ.
#[derive(Serialize)]
struct L2SelectionDiagnostics {
    folds: usize,
    candidates: Vec<f64>,
    /// `None` (null) for −∞ (a held-out action of probability 0).
    held_out_log_likelihood: Vec<Option<f64>>,
    chosen: f64,
    default: bool,
}

/// The evaluation's diagnostics (against the model's reward and the demonstrations).
#[derive(Serialize)]
struct EvaluationDiagnostics {
    #[serde(skip_serializing_if = "Option::is_none")]
    evd: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    evd_normalised: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    feasibility_gap: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    feasibility_gap_lp: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    counts_mass: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    evd_soft_policy: Option<f64>,
    seconds: f64,
    warnings: Value,
}

/// Adds the fields of a typed diagnostics struct to the reward file's diagnostics.
fn merge(into: &mut Map<String, Value>, diagnostics: &impl Serialize) {
    if let Ok(Value::Object(m)) = serde_json::to_value(diagnostics) {
        into.extend(m);
    }
}

/// Whether `--l2` was given on the command line: `EntropyCommand::l2` has the default 0, so its
/// parsed value cannot tell an explicit `--l2 0` from nothing.
fn l2_given() -> bool {
    output::flag_given(&["--l2"])
}

/// The folds of the cross-validated λ: `--l2-folds K`, or by default (mce, neither `--l2`
/// nor `--l2-folds`) `min(5, trajectories)` — `None` when there are fewer than 2 trajectories
/// (then λ = 0 with a warning).
fn folds(
    method: EntropyMethod,
    args: &EntropyCommand,
    demos: &apprentice::demos::Demonstrations,
    w: &mut Warnings,
) -> Option<usize> {
    if let Some(k) = args.entropy.l2_folds {
        return Some(k);
    }
    if method != EntropyMethod::Mce || l2_given() {
        return None;
    }
    let n = demos.n_trajectories();
    if n < 2 {
        w.push(format!(
            "λ is not cross-validated: {n} trajectory (2 are needed); fitting with λ = 0, \
             which diverges when the counts are not achievable (give --l2)"
        ));
        return None;
    }
    Some(n.min(5))
}

fn fit(
    method: EntropyMethod,
    mdp: &Mdp,
    demos: &apprentice::demos::Demonstrations,
    args: &EntropyCommand,
    w: &mut Warnings,
) -> apprentice::Result<Fitted> {
    let e = &args.entropy;
    let reward = match e.reward {
        RewardArg::State => RewardModel::States,
        RewardArg::StateAction => RewardModel::StateActions,
        RewardArg::Features => RewardModel::Features,
    };
    Ok(match method {
        EntropyMethod::Mce => {
            let mut s = MaxCausalEntropy::default()
                .with_reward(reward)
                .with_l2(args.l2)
                .with_gradient_tolerance(e.tolerance)
                .with_max_iterations(args.iterations);
            if let Some(t) = args.horizon {
                s = s.with_horizon(t);
            }
            let (out, l2, l2_selection) = match folds(method, args, demos, w) {
                Some(folds) => {
                    let sel = select_l2(&s, mdp, demos, &L2_GRID, folds)?;
                    let (first, last) = (L2_GRID[0], L2_GRID[L2_GRID.len() - 1]);
                    if sel.l2 == first || sel.l2 == last {
                        w.push(format!(
                            "the cross-validated λ = {} is at the edge of the grid {first}..{last}; \
                             a better λ may lie outside it (give --l2)",
                            sel.l2
                        ));
                    }
                    let selection = L2SelectionDiagnostics {
                        folds,
                        held_out_log_likelihood: sel
                            .held_out
                            .iter()
                            .map(|v| v.is_finite().then_some(*v))
                            .collect(),
                        candidates: sel.candidates,
                        chosen: sel.l2,
                        default: args.entropy.l2_folds.is_none(),
                    };
                    (sel.fit, sel.l2, Some(selection))
                }
                None => (s.fit(mdp, demos)?, args.l2, None),
            };
            limit_warning(
                w,
                "mce",
                out.optimiser_termination,
                out.iterations,
                out.gradient_norm,
            );
            let eval = match out.model.horizon {
                Some(t) => mdp.with_horizon(Some(t))?,
                None => mdp.clone(),
            };
            let soft_evd = evd_of_policy(&eval, out.learner_policy.as_policy_ref())
                .ok()
                .map(|v| v.value);
            Fitted {
                policy_probs: per_state(mdp, &out.policy),
                soft_evd,
                diagnostics: EntropyDiagnostics {
                    reward_model: reward.name(),
                    l2,
                    l2_selection,
                    horizon: out.model.horizon,
                    path_model: None,
                    iterations: out.iterations,
                    evaluations: out.evaluations,
                    gradient_norm: out.gradient_norm,
                    objective: out.objective,
                    termination: out.optimiser_termination.as_str(),
                },
                reward: out.reward,
            }
        }
        EntropyMethod::MaxEnt => {
            let mut s = MaxEnt::default()
                .with_reward(reward)
                .with_l2(args.l2)
                .with_gradient_tolerance(e.tolerance)
                .with_max_iterations(args.iterations);
            if let Some(t) = args.horizon {
                s = s.with_horizon(t);
            }
            let out = s.fit(mdp, demos)?;
            limit_warning(
                w,
                "maxent",
                out.optimiser_termination,
                out.iterations,
                out.gradient_norm,
            );
            let eval = mdp.with_horizon(Some(out.model.horizon))?;
            let soft_evd = evd_of_policy(&eval, PolicyRef::from(&out.non_stationary_policy))
                .ok()
                .map(|v| v.value);
            Fitted {
                policy_probs: per_state(mdp, &out.policy),
                soft_evd,
                diagnostics: EntropyDiagnostics {
                    reward_model: reward.name(),
                    l2: args.l2,
                    l2_selection: None,
                    horizon: Some(out.model.horizon),
                    path_model: Some(PathModel::of(mdp).name()),
                    iterations: out.iterations,
                    evaluations: out.evaluations,
                    gradient_norm: out.gradient_norm,
                    objective: out.objective,
                    termination: out.optimiser_termination.as_str(),
                },
                reward: out.reward,
            }
        }
    })
}

/// Warns when the optimiser stopped before the gradient tolerance.
fn limit_warning(
    w: &mut Warnings,
    method: &str,
    termination: OptimTermination,
    iterations: usize,
    gradient_norm: f64,
) {
    match termination {
        OptimTermination::GradientTolerance => {}
        OptimTermination::MaxIterations | OptimTermination::MaxEvaluations => w.push(format!(
            "{method}: the fit stopped at its iteration limit ({iterations} iterations, \
             {}) with gradient norm {gradient_norm:.3e} above the tolerance: the reward is not \
             the optimum (raise --max-iterations, or regularise with --l2)",
            termination.as_str()
        )),
        OptimTermination::NoProgress => w.push(format!(
            "{method}: the fit made no progress after {iterations} iterations with gradient norm \
             {gradient_norm:.3e} above the tolerance (the objective is flat to rounding there; \
             a larger --tolerance or --l2 may be needed)"
        )),
    }
}

/// Runs `apprentice irl maxent|mce` (the common arguments were parsed by `irl`).
pub fn run(method: EntropyMethod, args: &EntropyCommand, global: Global) -> Result<(), Failure> {
    let e = &args.entropy;
    if args.horizon == Some(0) {
        return Err(Failure::msg("--horizon must be at least 1"));
    }
    if !(e.tolerance.is_finite() && e.tolerance > 0.0) {
        return Err(Failure::msg(format!(
            "--tolerance must be a positive finite number, got {}",
            e.tolerance
        )));
    }
    if !(args.l2.is_finite() && args.l2 >= 0.0) {
        return Err(Failure::msg(format!(
            "--l2 must be a finite number ≥ 0, got {}",
            args.l2
        )));
    }
    if args.iterations == 0 {
        return Err(Failure::msg("--max-iterations must be at least 1"));
    }
    if let Some(k) = e.l2_folds {
        if method != EntropyMethod::Mce {
            return Err(Failure::msg("--l2-folds is an option of irl mce only"));
        }
        if args.l2 != 0.0 {
            return Err(Failure::msg(
                "give either --l2 or --l2-folds (which chooses λ), not both",
            ));
        }
        if k < 2 {
            return Err(Failure::msg(format!(
                "--l2-folds must be at least 2, got {k}"
            )));
        }
    }
    let Some(demos_path) = &args.demos else {
        return Err(Failure::msg(
            "maxent and mce learn from demonstrations: give --demos",
        ));
    };
    // The model's rewards are only the true reward of the evaluation: a model without them
    // can be learned on (no EVD is then reported).
    let (file, rewards_given) =
        io::read_mdp_rewards_optional(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = &file.mdp;
    let mut demos = io::read_demos(demos_path).map_err(|e| Failure::reading(demos_path, e))?;
    if args.allow_impossible {
        demos = demos.allowing_impossible_transitions();
    }
    demos
        .validate(mdp)
        .map_err(|e| Failure::reading(demos_path, e.into()))?;
    let mut w = Warnings::new(global);
    let start = Instant::now();
    let mut out =
        fit(method, mdp, &demos, args, &mut w).map_err(|e| Failure::reading(&args.mdp, e))?;
    let seconds = start.elapsed().as_secs_f64();
    let mut doc = RewardFile {
        method: match method {
            EntropyMethod::MaxEnt => "maxent",
            EntropyMethod::Mce => "mce",
        }
        .into(),
        policy_probs: Some(out.policy_probs),
        ..RewardFile::default()
    };
    merge(&mut doc.diagnostics, &out.diagnostics);
    let rows = out.reward.row_rewards().to_vec();
    match (e.reward, out.reward.state_rewards()) {
        (RewardArg::StateAction, _) | (_, None) => doc.rewards = Some(rows.clone()),
        (RewardArg::Features, Some(r)) => {
            doc.weights = out.reward.weights().map(<[f64]>::to_vec);
            doc.state_rewards = Some(r);
        }
        (RewardArg::State, Some(r)) => doc.state_rewards = Some(r),
    }
    let horizon = out.diagnostics.horizon;
    let mut evaluation = EvaluationDiagnostics {
        evd: None,
        evd_normalised: None,
        feasibility_gap: None,
        feasibility_gap_lp: None,
        counts_mass: None,
        evd_soft_policy: None,
        seconds,
        warnings: Value::Null,
    };
    // Against the model's own (true) reward, on the model as learned (with its horizon).
    let eval = match horizon {
        Some(t) => mdp.with_horizon(Some(t)).ok(),
        None => Some(mdp.clone()),
    };
    let truth = match &eval {
        Some(eval) => {
            Some(TrueReward::new(eval, rewards_given).map_err(|e| Failure::reading(&args.mdp, e))?)
        }
        None => None,
    };
    if let Some(TrueReward::Absent(_)) = &truth {
        // No true reward: no EVD of either policy (the soft policy's was computed against
        // the placeholder zeros).
        out.soft_evd = None;
        truth.as_ref().unwrap().insert(&mut doc.diagnostics, None);
    } else if let Some(eval) = &eval {
        if let Ok(evd) = expected_value_difference(eval, &rows) {
            evaluation.evd = Some(evd);
            // EVD / (J* − J^unif): omitted when every policy is as good as uniform.
            evaluation.evd_normalised = normalised_evd(eval, evd).ok().map(|n| n.value);
        }
    }
    // How far the demonstrations' counts are from every achievable occupancy (on the model
    // as learned: the demonstrations' start distribution, the fit's horizon).
    match demonstrations_feasibility_gap(mdp, &demos, horizon) {
        Ok(gap) => {
            evaluation.feasibility_gap = Some(gap.gap);
            evaluation.feasibility_gap_lp = Some(gap.lp_value);
            evaluation.counts_mass = Some(gap.counts_mass);
        }
        Err(e) => w.push(format!(
            "the feasibility gap was not computed: {}",
            output::describe(&e)
        )),
    }
    evaluation.evd_soft_policy = out.soft_evd;
    w.check()?;
    evaluation.warnings = w.to_json();
    merge(&mut doc.diagnostics, &evaluation);
    output::write_result(args.out.as_deref(), |w| {
        io::write_reward(w, &doc).map_err(|e| Error::Io {
            context: "writing the reward".into(),
            source: e,
        })
    })
}

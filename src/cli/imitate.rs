//! `apprentice imitate bc|forward|smile|searn|dagger|aggrevate --mdp MDP --horizon T
//! [--expert SOLUTION] [--iterations N] [--beta SCHEDULE] [--episodes M] [--seed S] --out
//! SOLUTION`: imitation learning on a known finite-horizon model (THEORY §2).
//!
//! The model's costs are its negated rewards (in `[0, 1]`, discount 1). The expert defaults to
//! the model's optimal finite-horizon policy (backward induction on the costs); `--expert`
//! takes a solution document instead (deterministic `policy`, stationary or non-stationary
//! `policy_probs`). Data are exact unless `--episodes M` asks for `M` seeded trajectories per
//! iteration. J(π̂), J(π*) and the terms of the algorithm's bound go to stderr (unless
//! `--quiet`); the learned policy is written as a solution document — non-stationary
//! `policy_probs` for Forward Training, stationary `policy_probs` otherwise. DAgger and
//! AggreVaTe write their `output()`: the best on validation among the played iterates
//! `π̂_1..π̂_N` and the final decision `π̂_{N+1}` (trained on all `N` rounds; validation is the
//! exact `J` for exact data, `100` sampled episodes per candidate otherwise); the printed
//! `J(pi_hat)` is that policy's exact `J`.
//!
//! `--beta`: DAgger / AggreVaTe schedule `first` (β₁ = 1 then 0), `exp:P` (β_i = P^{i−1}),
//! `linear:K`, a constant `B`, or a comma-separated list (one per round); SMILe's α and SEARN's
//! β are a single number.

use std::path::PathBuf;

use apprentice::imitate::{
    non_stationary_expert, policy_expert, Aggrevate, BehaviourCloning, BetaSchedule, Dagger, Data,
    Expert, FollowTheLeader, ForwardTraining, ImitationProblem, ObservationPolicy, Searn, Smile,
    TabularClassifier,
};
use apprentice::io::{self, PolicyProbs, SolutionFile};
use apprentice::mdp::NonStationaryPolicy;
use apprentice::plan::finite_horizon::BackwardInduction;
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};

use super::output::{self, Failure};
use super::Global;

/// Imitation algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ImitateMethod {
    /// Behaviour cloning on the expert's state distribution.
    Bc,
    /// Forward Training (one policy per step).
    Forward,
    /// SMILe (stochastic mixing, α = --beta).
    Smile,
    /// SEARN (cost-sensitive roll-outs, β = --beta).
    Searn,
    /// DAgger (dataset aggregation, Follow-the-Leader); writes the best on validation among
    /// π̂_1..π̂_{N+1} (the N played iterates and the final decision trained on all N rounds).
    Dagger,
    /// AggreVaTe (cost-to-go aggregation, Follow-the-Leader); writes the best on validation
    /// among π̂_1..π̂_{N+1}, as DAgger.
    Aggrevate,
}

/// Arguments of `apprentice imitate`.
#[derive(Debug, Args)]
pub struct ImitateArgs {
    /// The algorithm.
    #[arg(value_enum)]
    pub method: ImitateMethod,
    /// Model file (rewards = −costs in [0, 1], discount 1).
    #[arg(long)]
    pub mdp: PathBuf,
    /// Horizon T ≥ 1 [default: the model's].
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Expert policy (apprentice.solution/1) [default: optimal finite-horizon policy].
    #[arg(long)]
    pub expert: Option<PathBuf>,
    /// Iterations N (smile, searn, dagger, aggrevate).
    #[arg(long, default_value_t = 10)]
    pub iterations: usize,
    /// β schedule (see the module docs) [default: first (dagger), 0 (aggrevate), 0.1 (smile,
    /// searn)].
    #[arg(long, allow_negative_numbers = true)]
    pub beta: Option<String>,
    /// Sampled variant: M seeded trajectories per iteration (exact when absent).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Seed of the sampled variant (ChaCha8).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// No-regret learner aggregating the rounds (dagger, aggrevate): Follow-the-Leader on the
    /// aggregated data, or Hedge / projected OGD per observation (`src/online`).
    #[arg(long, value_enum, default_value = "ftl")]
    pub learner: LearnerArg,
    /// Output file for the learned policy (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// The aggregation learners of `--learner`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LearnerArg {
    /// Follow-the-Leader over the aggregated losses (train on the aggregated data set).
    Ftl,
    /// Hedge (anytime rate) per observation.
    Hedge,
    /// Projected online gradient descent on the simplex per observation.
    Ogd,
}

/// The learner for `--learner`; per-round losses are scaled by `scale` (the largest per-round
/// cost: 1 for DAgger's 0-1 loss, the horizon for AggreVaTe's costs-to-go) before they reach
/// Hedge or OGD, whose bounds assume losses in [0, 1].
fn aggregation_learner(
    which: LearnerArg,
    scale: f64,
) -> apprentice::Result<Box<dyn apprentice::imitate::OnlineLearner>> {
    let named =
        |name: &'static str| -> apprentice::Result<Box<dyn apprentice::imitate::OnlineLearner>> {
            Ok(Box::new(
                apprentice::imitate::PerObservation::new(move |k| {
                    apprentice::online::LearnerSpec::build_named(name, k)
                })
                .with_scale(scale)?,
            ))
        };
    match which {
        LearnerArg::Ftl => Ok(Box::new(FollowTheLeader::new())),
        LearnerArg::Hedge => named("hedge"),
        LearnerArg::Ogd => named("ogd"),
    }
}

fn probability(text: &str) -> Result<f64, Failure> {
    let b: f64 = text
        .trim()
        .parse()
        .map_err(|_| Failure::msg(format!("--beta: `{text}` is not a number")))?;
    if !(b.is_finite() && (0.0..=1.0).contains(&b)) {
        return Err(Failure::msg(format!("--beta: {b} is outside [0, 1]")));
    }
    Ok(b)
}

/// Parses a DAgger / AggreVaTe schedule.
fn schedule(text: &str) -> Result<BetaSchedule, Failure> {
    let t = text.trim();
    if t == "first" {
        return Ok(BetaSchedule::FirstOnly);
    }
    if let Some(p) = t.strip_prefix("exp:") {
        return Ok(BetaSchedule::Exponential { p: probability(p)? });
    }
    if let Some(k) = t.strip_prefix("linear:") {
        let rounds: usize = k
            .parse()
            .ok()
            .filter(|&k| k >= 1)
            .ok_or_else(|| Failure::msg(format!("--beta: `linear:{k}` needs K ≥ 1")))?;
        return Ok(BetaSchedule::Linear { rounds });
    }
    if t.contains(',') {
        return Ok(BetaSchedule::Custom(
            t.split(',').map(probability).collect::<Result<_, _>>()?,
        ));
    }
    Ok(BetaSchedule::Constant {
        beta: probability(t)?,
    })
}

/// The expert policy: the stored one, or backward induction's optimum.
enum ExpertPolicy {
    Stationary(Policy),
    NonStationary(NonStationaryPolicy),
}

fn read_expert(path: &PathBuf, mdp: &Mdp, horizon: usize) -> Result<ExpertPolicy, Failure> {
    let bad = |e: Error| Failure::reading(path, e);
    let sol = io::read_solution(path).map_err(bad)?;
    match &sol.policy_probs {
        Some(PolicyProbs::NonStationary(steps)) => {
            if steps.len() != horizon {
                return Err(Failure::reading(
                    path,
                    Error::Format(format!(
                        "the expert has {} time steps, the horizon is {horizon}",
                        steps.len()
                    )),
                ));
            }
            let steps = steps
                .iter()
                .map(|rows| Policy::from_state_distributions(mdp, rows))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| bad(e.into()))?;
            Ok(ExpertPolicy::NonStationary(NonStationaryPolicy { steps }))
        }
        _ => Ok(ExpertPolicy::Stationary(sol.to_policy(mdp).map_err(bad)?)),
    }
}

fn rows(mdp: &Mdp, p: &Policy) -> Vec<Vec<f64>> {
    (0..mdp.n_states())
        .map(|s| p.action_probs(mdp, s))
        .collect()
}

/// What a run reports: the policy to write, J(π̂), J(π*) and the bound's terms.
struct Report {
    probs: PolicyProbs,
    greedy: Option<Vec<u32>>,
    cost: f64,
    expert_cost: f64,
    terms: Vec<(&'static str, f64)>,
}

fn stationary(mdp: &Mdp, p: &ObservationPolicy) -> (PolicyProbs, Option<Vec<u32>>) {
    let lifted = p.lift();
    let probs = rows(mdp, &lifted);
    let greedy = probs
        .iter()
        .map(|r| apprentice::mdp::policy::argmax(r) as u32)
        .collect();
    (PolicyProbs::Stationary(probs), Some(greedy))
}

/// The report of a method with a stationary output policy.
fn stationary_report(
    mdp: &Mdp,
    policy: &ObservationPolicy,
    cost: f64,
    expert_cost: f64,
    terms: Vec<(&'static str, f64)>,
) -> Report {
    let (probs, greedy) = stationary(mdp, policy);
    Report {
        probs,
        greedy,
        cost,
        expert_cost,
        terms,
    }
}

fn learn(
    args: &ImitateArgs,
    problem: &ImitationProblem,
    expert: &dyn Expert,
) -> apprentice::Result<Report> {
    let mdp = problem.mdp();
    let data = match args.episodes {
        Some(episodes) => Data::Sampled {
            episodes,
            seed: args.seed,
        },
        None => Data::Exact,
    };
    let single = |default: f64| -> apprentice::Result<f64> {
        match &args.beta {
            Some(b) => probability(b).map_err(|f| Error::setting("beta", f.message)),
            None => Ok(default),
        }
    };
    let sched = |default: BetaSchedule| -> apprentice::Result<BetaSchedule> {
        match &args.beta {
            Some(b) => schedule(b).map_err(|f| Error::setting("beta", f.message)),
            None => Ok(default),
        }
    };
    Ok(match args.method {
        ImitateMethod::Bc => {
            let out = BehaviourCloning::new(TabularClassifier::majority())
                .with_data(data)
                .fit(problem, expert)?;
            stationary_report(
                mdp,
                &out.policy,
                out.cost,
                out.expert_cost,
                vec![
                    ("epsilon", out.epsilon),
                    ("refined_bound", out.refined_bound),
                    ("bound", out.bound),
                    ("labels", out.labels as f64),
                ],
            )
        }
        ImitateMethod::Forward => {
            let out = ForwardTraining::new(TabularClassifier::majority())
                .with_data(data)
                .fit(problem, expert)?;
            let probs = out.policy.steps.iter().map(|p| rows(mdp, p)).collect();
            Report {
                probs: PolicyProbs::NonStationary(probs),
                greedy: None,
                cost: out.cost,
                expert_cost: out.expert_cost,
                terms: vec![
                    ("epsilon", out.epsilon),
                    ("u", out.u),
                    ("bound", out.bound),
                    ("labels", out.labels as f64),
                ],
            }
        }
        ImitateMethod::Smile => {
            let out = Smile {
                alpha: single(0.1)?,
                iterations: args.iterations,
                classifier: TabularClassifier::majority(),
                data,
            }
            .fit(problem, expert)?;
            stationary_report(
                mdp,
                &out.policy,
                out.cost,
                out.expert_cost,
                vec![
                    ("expert_weight", out.expert_weight),
                    (
                        "mixture_cost",
                        *out.mixture_costs.last().unwrap_or(&f64::NAN),
                    ),
                    ("labels", out.labels as f64),
                ],
            )
        }
        ImitateMethod::Searn => {
            let out = Searn {
                beta: single(0.1)?,
                iterations: args.iterations,
                data,
                ..Default::default()
            }
            .fit(problem, expert)?;
            stationary_report(
                mdp,
                &out.policy,
                out.cost,
                out.expert_cost,
                vec![
                    ("expert_weight", out.expert_weight),
                    (
                        "mixture_cost",
                        *out.mixture_costs.last().unwrap_or(&f64::NAN),
                    ),
                    ("rollouts", out.rollouts as f64),
                ],
            )
        }
        ImitateMethod::Dagger => {
            let mut learner = aggregation_learner(args.learner, 1.0)?;
            let out = Dagger {
                iterations: args.iterations,
                beta: sched(BetaSchedule::FirstOnly)?,
                data,
                ..Default::default()
            }
            .run(problem, expert, learner.as_mut())?;
            let (policy, cost) = out.output();
            stationary_report(
                mdp,
                policy,
                cost,
                out.expert_cost,
                vec![
                    ("mixture_cost", out.mixture_cost),
                    ("epsilon_n", out.epsilon_n),
                    ("regret", out.regret),
                    ("mixing_term", out.mixing_term),
                    ("u", out.u),
                    ("bound", out.bound),
                    ("labels", out.labels as f64),
                ],
            )
        }
        ImitateMethod::Aggrevate => {
            let mut learner = aggregation_learner(args.learner, problem.horizon() as f64)?;
            let out = Aggrevate {
                iterations: args.iterations,
                beta: sched(BetaSchedule::Constant { beta: 0.0 })?,
                data,
                ..Default::default()
            }
            .run(problem, expert, learner.as_mut())?;
            let (policy, cost) = out.output();
            stationary_report(
                mdp,
                policy,
                cost,
                out.expert_cost,
                vec![
                    ("mixture_cost", out.mixture_cost),
                    ("epsilon_class", out.epsilon_class),
                    ("epsilon_regret", out.epsilon_regret),
                    ("mixing_term", out.mixing_term),
                    ("bound", out.bound),
                    ("rollouts", out.rollouts as f64),
                ],
            )
        }
    })
}

/// Runs `apprentice imitate`.
pub fn run(args: ImitateArgs, global: Global) -> Result<(), Failure> {
    if args.horizon == Some(0) {
        return Err(Failure::msg("--horizon must be at least 1"));
    }
    if args.iterations == 0 {
        return Err(Failure::msg("--iterations must be at least 1"));
    }
    if args.episodes == Some(0) {
        return Err(Failure::msg("--episodes must be at least 1"));
    }
    if let Some(b) = &args.beta {
        match args.method {
            ImitateMethod::Dagger | ImitateMethod::Aggrevate => {
                schedule(b)?;
            }
            ImitateMethod::Smile | ImitateMethod::Searn => {
                probability(b)?;
            }
            ImitateMethod::Bc | ImitateMethod::Forward => {
                return Err(Failure::msg(
                    "--beta applies to smile, searn, dagger and aggrevate",
                ))
            }
        }
    }
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let problem = ImitationProblem::new(&file.mdp, args.horizon)
        .map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = problem.mdp();
    let horizon = problem.horizon();
    let expert_policy = match &args.expert {
        Some(p) => read_expert(p, mdp, horizon)?,
        None => ExpertPolicy::NonStationary(
            BackwardInduction::new()
                .with_horizon(horizon)
                .solve(mdp)
                .map_err(|e| Failure::reading(&args.mdp, e))?
                .policy(),
        ),
    };
    let expert_path = args.expert.clone().unwrap_or_else(|| args.mdp.clone());
    let report = match &expert_policy {
        ExpertPolicy::Stationary(p) => {
            let e = policy_expert(mdp, p).map_err(|e| Failure::reading(&expert_path, e))?;
            learn(&args, &problem, &e)
        }
        ExpertPolicy::NonStationary(p) => {
            let e = non_stationary_expert(mdp, p).map_err(|e| Failure::reading(&expert_path, e))?;
            learn(&args, &problem, &e)
        }
    }
    .map_err(|e| Failure::reading(&expert_path, e))?;
    if !global.quiet {
        let terms: Vec<String> = report
            .terms
            .iter()
            .map(|(k, v)| format!("{k} = {}", v + 0.0))
            .collect();
        eprintln!(
            "J(pi_hat) = {}, J(pi*) = {}, {}",
            report.cost + 0.0,
            report.expert_cost + 0.0,
            terms.join(", ")
        );
    }
    let method = match args.method {
        ImitateMethod::Bc => "bc",
        ImitateMethod::Forward => "forward",
        ImitateMethod::Smile => "smile",
        ImitateMethod::Searn => "searn",
        ImitateMethod::Dagger => "dagger",
        ImitateMethod::Aggrevate => "aggrevate",
    };
    let doc = SolutionFile {
        method: Some(method.into()),
        policy: report.greedy,
        policy_probs: Some(report.probs),
        ..Default::default()
    };
    output::write_result(args.out.as_deref(), |w| io::write_solution(w, &doc))
}

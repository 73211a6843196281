//! `apprentice imitate bc|forward|smile|searn|dagger|aggrevate --mdp MDP --horizon T
//! [--expert SOLUTION] [--max-iterations N] [--beta SCHEDULE] [--episodes M] [--seed S]
//! [--learner L [--epsilon ε]] [--unlabelled uniform|A] [--full-state] --out SOLUTION`:
//! imitation learning on a known finite-horizon model (docs/theory.md §2).
//!
//! **Observations.** When the model file has an observation map (`observations`, one index per
//! state, docs/formats.md "Models"; `apprentice env oscillator|aliased-cliff-edge` write theirs)
//! the learner's class is the tabular one over observations, `π(a|o(s))`: states that share an
//! observation get the same action distribution (the library's
//! `ImitationProblem::with_observation_map`). The expert still acts on the state. `--full-state`
//! ignores the map (the learner sees the state). The written policy is on states (each state
//! gets the row of its observation).
//!
//! **Learners.** `--learner` names the classifier of bc, forward and smile — `majority` (the 0-1
//! loss, the default) or `controlled-error` (docs/theory.md's test-bed learner: the majority
//! label with probability `1 − ε_o`, the other actions sharing `ε_o`, `--epsilon` one
//! probability for every observation or one per observation) — or the aggregation learner of
//! dagger and aggrevate — `ftl` (the default), `hedge` or `ogd`. searn has its own
//! cost-sensitive learner. `--unlabelled` is the answer of the classifier (bc, forward, smile,
//! searn) at an observation without data: `uniform` (the default) or an action index.
//!
//! The model's costs are its negated rewards (in `[0, 1]`, discount 1). The expert defaults to
//! the model's optimal finite-horizon policy (backward induction on the costs); `--expert`
//! takes a solution document instead (deterministic `policy`, stationary or non-stationary
//! `policy_probs`). Data are exact unless `--episodes M` asks for `M` seeded trajectories per
//! iteration. With `--progress` (or on a terminal) what will run is said on stderr at the start
//! and progress is shown per round; J(π̂), J(π*) and the terms of the algorithm's bound go
//! to stderr (unless `--quiet`) and into the output file under `imitation` (docs/formats.md),
//! with `warnings`. The learned policy is written as a solution document — non-stationary
//! `policy_probs` for Forward Training, stationary `policy_probs` otherwise, and `policy` (one
//! action per state) only when that policy is deterministic. `labels` counts the expert's
//! answers the run used: sampled labels, or for exact data one per (round, step, state) of
//! positive probability where the exact loss read the expert. The `bound` of DAgger and
//! AggreVaTe bounds the iterates' mixture (`bound_on: "mixture_cost"`), that of BC and Forward
//! Training the written policy (`bound_on: "cost"`). DAgger and
//! AggreVaTe write their `output()`: the best on validation among the played iterates
//! `π̂_1..π̂_N` and the final decision `π̂_{N+1}` (trained on all `N` rounds; validation is the
//! exact `J` for exact data, `100` sampled episodes per candidate otherwise); the printed
//! `J(pi_hat)` is that policy's exact `J`.
//!
//! **Sign convention** (the one of the whole `imitate` family, docs/formats.md): `J` is a
//! **cost**, `J(π) = E[Σ_{t<T} C(s_t, a_t)]` with `C = −r ∈ [0, 1]`, lower is better; it is minus
//! the model's finite-horizon return (the `objective` that `solve` and `evaluate` report, a
//! reward). Every imitation number — `cost`, `expert_cost`, `mixture_cost`, `bound`,
//! `refined_bound` — is a cost, on stderr and in the file alike.
//!
//! `--demos D` (apprentice.demos/1) learns from a user's own demonstrations: `bc` fits the
//! classifier on their acted pairs `(s_t, a_t)`, `t < T` (each weighted `1/(mT)`), and reports
//! `J(π*)` and the bounds against the reference expert (`--expert`, or the optimal policy);
//! `dagger` seeds its aggregated data set with them (`D_0`: the learner is fed their 0-1 loss
//! before round 1, so `π̂_1` is trained on them) and then runs as usual, `--expert` labelling
//! every round — it is required with `--demos` (the demonstrator, not the planner's optimum, is
//! the expert). The file then also holds `demo_trajectories` and `demo_pairs`.
//!
//! `--beta`: DAgger / AggreVaTe schedule `first` (β₁ = 1 then 0), `exp:P` (β_i = P^{i−1}),
//! `linear:K`, a constant `B`, or a comma-separated list (one per round); SMILe's α and SEARN's
//! β are a single number.

use std::path::PathBuf;

use std::sync::Arc;

use apprentice::approx::{
    Activation, BatchFit, FunctionClass, LinearSoftmax, Mlp, ObservationFeatures,
};
use apprentice::demos::Demonstrations;
use apprentice::imitate::class_learner::uniform_actions;
use apprentice::imitate::{
    non_stationary_expert, policy_expert, Aggrevate, BehaviourCloning, BetaSchedule, ClassFit,
    ClassLearner, Dagger, Data, DataAggregation, Expert, ForwardTraining, ImitationProblem,
    LinearLoss, MixingOutcome, ObservationPolicy, PolicyClass, PolicyLearner, Prediction, Searn,
    Seeded, Smile, Surrogate, TabularClassifier, Unlabelled,
};
use apprentice::io::{self, PolicyProbs, SolutionFile};
use apprentice::mdp::NonStationaryPolicy;
use apprentice::plan::finite_horizon::BackwardInduction;
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};
use serde_json::json;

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
#[command(
    after_help = "Sign convention: J is a cost, J(pi) = E[sum_t C(s_t, a_t)] with C = -reward in [0, 1] (lower is better), minus the model's finite-horizon return; cost, expert_cost, mixture_cost and bound on stderr and in the output file are all costs."
)]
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
    /// Iterations (rounds) N of smile, searn, dagger and aggrevate: they run exactly N rounds
    /// (no early stop), so this is also their limit (alias: --iterations).
    #[arg(long = "max-iterations", alias = "iterations", default_value_t = 10)]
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
    /// Demonstrations (apprentice.demos/1) to learn from: bc fits on their (state, action)
    /// pairs; dagger seeds its aggregated data set with them and needs --expert to label its
    /// rounds.
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// The learner: for bc, forward and smile the classifier (majority [default] or
    /// controlled-error with --epsilon); for dagger and aggrevate the no-regret learner
    /// aggregating the rounds (Follow-the-Leader on the aggregated data [default], or Hedge /
    /// projected OGD per observation, the no-regret learners of the library's `online`
    /// module). Not for searn (its learner is cost-sensitive).
    #[arg(long, value_enum)]
    pub learner: Option<LearnerArg>,
    /// Error probability ε ∈ [0, 1] of --learner controlled-error: one number for every
    /// observation, or a comma-separated list with one per observation (e.g. 0.04,0,0).
    #[arg(long, allow_negative_numbers = true)]
    pub epsilon: Option<String>,
    /// What the classifier of bc, forward, smile and searn answers at an observation without
    /// data: `uniform` or an action index.
    #[arg(long, allow_negative_numbers = true)]
    pub unlabelled: Option<String>,
    /// Ignore the model's observation map: the learner sees the state.
    #[arg(long)]
    pub full_state: bool,
    /// The policy class the learner fits: `tabular` (a table over observations, with
    /// --learner), `linear` (multinomial logistic regression over --features) or `mlp` (a tanh
    /// network with --hidden layers over --features). With linear or mlp, bc, forward and smile
    /// fit the class to their labels by the log-loss (L-BFGS), dagger refits it on the
    /// aggregated labels every round and aggrevate on the aggregated costs-to-go (expected-cost
    /// surrogate); searn has its own learner.
    #[arg(long, value_enum, default_value = "tabular")]
    pub class: ClassArg,
    /// Observation features of --class linear|mlp: `onehot` [default], `model` (the model
    /// file's state features; states sharing an observation must have equal rows), or a file: a
    /// .npy float64 matrix of shape (observations, d) or a JSON list of one row per observation.
    #[arg(long)]
    pub features: Option<String>,
    /// Hidden layer widths of --class mlp: one or two, comma-separated [default: 32].
    #[arg(long)]
    pub hidden: Option<String>,
    /// L2 weight λ ≥ 0 of --class linear|mlp [default: 1e-4].
    #[arg(long, allow_negative_numbers = true)]
    pub l2: Option<f64>,
    /// With --class linear|mlp: act with the class's greedy action instead of its softmax
    /// policy.
    #[arg(long)]
    pub greedy: bool,
    /// Output file for the learned policy (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// The policy classes of `--class`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClassArg {
    /// A table over observations (the learners of --learner).
    Tabular,
    /// Multinomial logistic regression over the observation features.
    Linear,
    /// A tanh network with --hidden layers over the observation features.
    Mlp,
}

impl ClassArg {
    fn name(self) -> &'static str {
        match self {
            ClassArg::Tabular => "tabular",
            ClassArg::Linear => "linear",
            ClassArg::Mlp => "mlp",
        }
    }
}

/// The learners of `--learner`: the aggregation learners of dagger and aggrevate, and the
/// classifiers of bc, forward and smile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LearnerArg {
    /// Follow-the-Leader over the aggregated losses (train on the aggregated data set).
    Ftl,
    /// Hedge (anytime rate) per observation.
    Hedge,
    /// Projected online gradient descent on the simplex per observation.
    Ogd,
    /// The 0-1 (majority) classifier (bc, forward, smile).
    Majority,
    /// The controlled-error classifier (bc, forward, smile): the majority label with
    /// probability 1 − ε, each other action with ε/(K − 1); ε from --epsilon.
    ControlledError,
}

impl LearnerArg {
    /// The name on the command line.
    fn name(self) -> &'static str {
        match self {
            LearnerArg::Ftl => "ftl",
            LearnerArg::Hedge => "hedge",
            LearnerArg::Ogd => "ogd",
            LearnerArg::Majority => "majority",
            LearnerArg::ControlledError => "controlled-error",
        }
    }
}

/// The learners a run uses: the classifier (bc, forward, smile, searn's `unlabelled` rule) and
/// the aggregation learner (dagger, aggrevate).
struct Learners {
    /// What `--learner` resolved to (its name goes into the output).
    which: Option<LearnerArg>,
    classifier: TabularClassifier,
    aggregation: LearnerArg,
    /// With `--class linear|mlp`: the class fit.
    class_fit: Option<ClassFit>,
}

impl Learners {
    /// What bc, forward and smile fit.
    fn policy_class(&self) -> PolicyClass {
        match &self.class_fit {
            Some(f) => PolicyClass::from(f.clone()),
            None => PolicyClass::from(self.classifier.clone()),
        }
    }
    /// What dagger (`costs = false`: labels) and aggrevate (`costs = true`) aggregate with.
    fn aggregator(&self, scale: f64, costs: bool) -> apprentice::Result<Box<dyn PolicyLearner>> {
        match &self.class_fit {
            Some(f) => Ok(Box::new(ClassLearner::new(f.clone()).with_surrogate(
                if costs {
                    Surrogate::ExpectedCost
                } else {
                    Surrogate::LogLoss
                },
            ))),
            None => aggregation_learner(self.aggregation, scale),
        }
    }
}

/// Checks the --class options before any file is read.
fn check_class(args: &ImitateArgs) -> Result<(), Failure> {
    let tabular = args.class == ClassArg::Tabular;
    for (given, flag) in [
        (args.features.is_some(), "--features"),
        (args.l2.is_some(), "--l2"),
        (args.greedy, "--greedy"),
    ] {
        if given && tabular {
            return Err(Failure::msg(format!(
                "{flag} applies to --class linear|mlp"
            )));
        }
    }
    if args.hidden.is_some() && args.class != ClassArg::Mlp {
        return Err(Failure::msg("--hidden applies to --class mlp"));
    }
    if tabular {
        return Ok(());
    }
    if args.method == ImitateMethod::Searn {
        return Err(Failure::msg(
            "--class applies to bc, forward, smile, dagger and aggrevate (searn has its own cost-sensitive learner)",
        ));
    }
    if args.learner.is_some() || args.unlabelled.is_some() {
        return Err(Failure::msg(format!(
            "--learner and --unlabelled choose the tabular learners; with --class {} the learner is the class fit (it generalises to observations without data)",
            args.class.name()
        )));
    }
    if let Some(l2) = args.l2 {
        if !(l2.is_finite() && l2 >= 0.0) {
            return Err(Failure::msg(format!(
                "--l2 must be finite and ≥ 0, got {l2}"
            )));
        }
    }
    hidden_widths(args)?;
    Ok(())
}

/// `--hidden` (default one layer of 32).
fn hidden_widths(args: &ImitateArgs) -> Result<Vec<usize>, Failure> {
    let Some(text) = &args.hidden else {
        return Ok(vec![32]);
    };
    let widths = text
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| Failure::msg(format!("--hidden: `{}` is not a width", t.trim())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if widths.is_empty() || widths.len() > 2 {
        return Err(Failure::msg(
            "--hidden takes one or two widths, e.g. 32 or 32,32",
        ));
    }
    if let Some(i) = widths.iter().position(|&w| w == 0) {
        return Err(Failure::msg(format!(
            "--hidden: layer {} has width 0 (each hidden layer needs at least 1 unit)",
            i + 1
        )));
    }
    Ok(widths)
}

/// The observation features of --class linear|mlp (see `--features`).
fn observation_features(
    args: &ImitateArgs,
    problem: &ImitationProblem,
) -> Result<ObservationFeatures, Failure> {
    let map = problem.observations();
    let n = map.n_observations();
    let spec = args.features.as_deref().unwrap_or("onehot");
    let bad = |e: Error| Failure::msg(format!("--features {spec}: {}", output::describe(&e)));
    match spec {
        "onehot" => ObservationFeatures::one_hot(n).map_err(bad),
        "model" => {
            let phi = problem
                .mdp()
                .features()
                .ok_or_else(|| Failure::msg("--features model: the model file has no features"))?;
            if phi.domain() != apprentice::mdp::features::FeatureDomain::States {
                return Err(Failure::msg(
                    "--features model: the model's features are per state-action row; observation features are per state",
                ));
            }
            let mut rows: Vec<Option<&[f64]>> = vec![None; n];
            for s in 0..map.n_states() {
                let o = map.observation(s);
                match rows[o] {
                    None => rows[o] = Some(phi.row(s)),
                    Some(r) if r != phi.row(s) => {
                        return Err(Failure::msg(format!(
                            "--features model: states sharing observation {o} have different feature rows (e.g. state {s})"
                        )))
                    }
                    Some(_) => {}
                }
            }
            let rows: Vec<Vec<f64>> = rows
                .into_iter()
                .map(|r| r.unwrap_or(&[]).to_vec())
                .collect();
            ObservationFeatures::from_rows(&rows).map_err(bad)
        }
        path => {
            let p = std::path::Path::new(path);
            let (rows, d, data) = io::vector::read_matrix(p).map_err(|e| Failure::reading(p, e))?;
            if rows != n {
                return Err(Failure::msg(format!(
                    "--features {path}: {rows} rows, the learner sees {n} observations (one row per observation)"
                )));
            }
            ObservationFeatures::from_matrix(rows, d, data).map_err(bad)
        }
    }
}

/// The class fit of --class linear|mlp for the problem.
fn class_fit(args: &ImitateArgs, problem: &ImitationProblem) -> Result<Option<ClassFit>, Failure> {
    if args.class == ClassArg::Tabular {
        return Ok(None);
    }
    let width = uniform_actions(problem.observations()).map_err(|e| {
        Failure::msg(format!(
            "--class {}: {}",
            args.class.name(),
            output::describe(&e)
        ))
    })?;
    let features = Arc::new(observation_features(args, problem)?);
    let class: Arc<dyn FunctionClass> = match args.class {
        ClassArg::Linear => Arc::new(LinearSoftmax::new(features, width)),
        _ => Arc::new(
            Mlp::new(features, &hidden_widths(args)?, width, Activation::Tanh)
                .map_err(|e| Failure::msg(format!("--hidden: {}", output::describe(&e))))?,
        ),
    };
    let fit = BatchFit::default()
        .with_l2(args.l2.unwrap_or(1e-4))
        .with_seed(args.seed);
    let prediction = if args.greedy {
        Prediction::Greedy
    } else {
        Prediction::Softmax
    };
    Ok(Some(
        ClassFit::new(class)
            .with_fit(fit)
            .with_prediction(prediction),
    ))
}

/// Resolves `--learner` for the method, before any file is read: dagger and aggrevate take
/// ftl (default), hedge or ogd; bc, forward and smile majority (default) or controlled-error;
/// searn none. `--epsilon` only with controlled-error (and required by it), `--unlabelled` not
/// for dagger and aggrevate.
fn check_learner(args: &ImitateArgs) -> Result<Option<LearnerArg>, Failure> {
    use ImitateMethod::*;
    use LearnerArg::*;
    let method = method_name(args.method);
    let which = match (args.method, args.learner) {
        (Dagger | Aggrevate, None) => Some(Ftl),
        (Dagger | Aggrevate, Some(l @ (Ftl | Hedge | Ogd))) => Some(l),
        (Dagger | Aggrevate, Some(l)) => {
            return Err(Failure::msg(format!(
                "--learner {}: {method} aggregates its rounds with ftl, hedge or ogd (majority and controlled-error are the classifiers of bc, forward and smile)",
                l.name()
            )))
        }
        (Bc | Forward | Smile, None) => Some(Majority),
        (Bc | Forward | Smile, Some(l @ (Majority | ControlledError))) => Some(l),
        (Bc | Forward | Smile, Some(l)) => {
            return Err(Failure::msg(format!(
                "--learner {}: {method} fits a classifier, majority or controlled-error (ftl, hedge and ogd are the aggregation learners of dagger and aggrevate)",
                l.name()
            )))
        }
        (Searn, None) => None,
        (Searn, Some(l)) => {
            return Err(Failure::msg(format!(
                "--learner {}: searn has its own cost-sensitive learner (--learner applies to bc, forward, smile, dagger and aggrevate)",
                l.name()
            )))
        }
    };
    match (which, &args.epsilon) {
        (Some(ControlledError), None) => {
            return Err(Failure::msg(
                "--learner controlled-error needs --epsilon ε (one error probability, or one per observation)",
            ))
        }
        (Some(ControlledError), Some(text)) => {
            // The values are checked now; their count once the observations are known.
            epsilons(text, None)?;
        }
        (_, Some(_)) => {
            return Err(Failure::msg(
                "--epsilon applies to --learner controlled-error (bc, forward, smile)",
            ))
        }
        (_, None) => {}
    }
    if args.unlabelled.is_some() && matches!(args.method, Dagger | Aggrevate) {
        return Err(Failure::msg(
            "--unlabelled applies to bc, forward, smile and searn",
        ));
    }
    Ok(which)
}

/// Parses `--epsilon`: one probability, or a comma-separated list; with `observations = Some(k)`
/// a single value is repeated `k` times and a list must have `k` values.
fn epsilons(text: &str, observations: Option<usize>) -> Result<Vec<f64>, Failure> {
    let values = text
        .split(',')
        .map(|t| {
            let e: f64 = t
                .trim()
                .parse()
                .map_err(|_| Failure::msg(format!("--epsilon: `{}` is not a number", t.trim())))?;
            if !(e.is_finite() && (0.0..=1.0).contains(&e)) {
                return Err(Failure::msg(format!(
                    "--epsilon: {e} is outside [0, 1] (the controlled-error learner's error probability)"
                )));
            }
            Ok(e)
        })
        .collect::<Result<Vec<f64>, Failure>>()?;
    match observations {
        Some(k) if values.len() == 1 => Ok(vec![values[0]; k]),
        Some(k) if values.len() != k => Err(Failure::msg(format!(
            "--epsilon has {} values, the learner sees {k} observations (give one value, or one per observation)",
            values.len()
        ))),
        _ => Ok(values),
    }
}

/// The classifier and aggregation learner for the problem (`--epsilon` per observation,
/// `--unlabelled` checked against every observation's actions).
fn learners(
    args: &ImitateArgs,
    which: Option<LearnerArg>,
    problem: &ImitationProblem,
) -> Result<Learners, Failure> {
    let map = problem.observations();
    let mut classifier = match (which, &args.epsilon) {
        (Some(LearnerArg::ControlledError), Some(text)) => {
            TabularClassifier::controlled_error(epsilons(text, Some(map.n_observations()))?)
        }
        _ => TabularClassifier::majority(),
    };
    if let Some(text) = &args.unlabelled {
        let t = text.trim();
        if t != "uniform" {
            let a: u32 = t.parse().map_err(|_| {
                Failure::msg(format!(
                    "--unlabelled: `{t}` is neither `uniform` nor an action index"
                ))
            })?;
            if let Some(o) = (0..map.n_observations()).find(|&o| a as usize >= map.n_actions(o)) {
                return Err(Failure::msg(format!(
                    "--unlabelled {a}: action {a} does not exist at observation {o} ({} actions)",
                    map.n_actions(o)
                )));
            }
            classifier = classifier.with_unlabelled(Unlabelled::Action(a));
        }
    }
    Ok(Learners {
        which,
        classifier,
        aggregation: which.unwrap_or(LearnerArg::Ftl),
        class_fit: class_fit(args, problem)?,
    })
}

/// The method's name on the command line.
fn method_name(method: ImitateMethod) -> &'static str {
    match method {
        ImitateMethod::Bc => "bc",
        ImitateMethod::Forward => "forward",
        ImitateMethod::Smile => "smile",
        ImitateMethod::Searn => "searn",
        ImitateMethod::Dagger => "dagger",
        ImitateMethod::Aggrevate => "aggrevate",
    }
}

/// The learner for `--learner`; per-round losses are scaled by `scale` (the largest per-round
/// cost: 1 for DAgger's 0-1 loss, the horizon for AggreVaTe's costs-to-go) before they reach
/// Hedge or OGD, whose bounds assume losses in [0, 1].
fn aggregation_learner(
    which: LearnerArg,
    scale: f64,
) -> apprentice::Result<Box<dyn PolicyLearner>> {
    let named = |name: &'static str| -> apprentice::Result<Box<dyn PolicyLearner>> {
        Ok(Box::new(
            apprentice::imitate::PerObservation::new(move |k| {
                apprentice::online::LearnerSpec::build_named(name, k)
            })
            .with_scale(scale)?,
        ))
    };
    match which {
        LearnerArg::Hedge => named("hedge"),
        LearnerArg::Ogd => named("ogd"),
        // `check_learner` admits only ftl, hedge and ogd for the aggregating methods.
        LearnerArg::Ftl | LearnerArg::Majority | LearnerArg::ControlledError => {
            Ok(Box::new(DataAggregation::default()))
        }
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
    /// The policy as one action per state, only when `probs` is deterministic (a point mass at
    /// every state): otherwise a list of actions would describe another policy.
    deterministic: Option<Vec<u32>>,
    cost: f64,
    expert_cost: f64,
    terms: Vec<(&'static str, f64)>,
    /// What the `bound` term bounds: `"cost"` (the written policy's J) or `"mixture_cost"`
    /// (the uniform mixture of the iterates).
    bound_on: Option<&'static str>,
}

/// The action of every state when each row is a point mass (exactly 1 on one action).
fn point_masses(probs: &[Vec<f64>]) -> Option<Vec<u32>> {
    probs
        .iter()
        .map(|r| {
            let ones: Vec<usize> = (0..r.len()).filter(|&a| r[a] == 1.0).collect();
            (ones.len() == 1 && r.iter().filter(|&&x| x != 0.0).count() == 1)
                .then(|| ones[0] as u32)
        })
        .collect()
}

fn stationary(mdp: &Mdp, p: &ObservationPolicy) -> (PolicyProbs, Option<Vec<u32>>) {
    let lifted = p.lift();
    let probs = rows(mdp, &lifted);
    let deterministic = point_masses(&probs);
    (PolicyProbs::Stationary(probs), deterministic)
}

/// The report of a method with a stationary output policy.
fn stationary_report(
    mdp: &Mdp,
    policy: &ObservationPolicy,
    cost: f64,
    expert_cost: f64,
    terms: Vec<(&'static str, f64)>,
) -> Report {
    let (probs, deterministic) = stationary(mdp, policy);
    Report {
        probs,
        deterministic,
        cost,
        expert_cost,
        terms,
        bound_on: None,
    }
}

/// The report of SMILe or SEARN: the output mixture `π̃_N`, the expert's weight, `J(π_N)` and
/// the method's own count.
fn mixing_report(mdp: &Mdp, out: &MixingOutcome, count: (&'static str, f64)) -> Report {
    let last = *out.mixture_costs.last().unwrap_or(&f64::NAN);
    stationary_report(
        mdp,
        &out.policy,
        out.cost,
        out.expert_cost,
        vec![
            ("expert_weight", out.expert_weight),
            ("mixture_cost", last),
            count,
        ],
    )
}

/// The report of DAgger or AggreVaTe: their `output()` (the best on validation among
/// `π̂_1..π̂_{N+1}`), with a bound on the iterates' mixture.
fn interactive_report(
    mdp: &Mdp,
    (policy, cost): (&ObservationPolicy, f64),
    expert_cost: f64,
    terms: Vec<(&'static str, f64)>,
) -> Report {
    Report {
        bound_on: Some("mixture_cost"),
        ..stationary_report(mdp, policy, cost, expert_cost, terms)
    }
}

fn learn(
    args: &ImitateArgs,
    learners: &Learners,
    problem: &ImitationProblem,
    expert: &dyn Expert,
    demos: Option<&Demonstrations>,
    progress: &mut dyn FnMut(usize, usize),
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
            let bc = BehaviourCloning::default()
                .with_classifier(learners.policy_class())
                .with_data(data);
            let out = match demos {
                Some(d) => bc.fit_demonstrations(problem, d, expert)?,
                None => bc.fit(problem, expert)?,
            };
            Report {
                bound_on: Some("cost"),
                ..stationary_report(
                    mdp,
                    &out.policy,
                    out.cost,
                    out.expert_cost,
                    vec![
                        ("epsilon", out.epsilon),
                        ("refined_bound", out.refined_bound),
                        ("bound", out.bound),
                        ("labels", out.expert_queries as f64),
                    ],
                )
            }
        }
        ImitateMethod::Forward => {
            let out = ForwardTraining::default()
                .with_classifier(learners.policy_class())
                .with_data(data)
                .run(problem, expert)?;
            let probs = out.policy.steps.iter().map(|p| rows(mdp, p)).collect();
            Report {
                probs: PolicyProbs::NonStationary(probs),
                deterministic: None,
                cost: out.cost,
                expert_cost: out.expert_cost,
                terms: vec![
                    ("epsilon", out.epsilon),
                    ("u", out.u),
                    ("bound", out.bound),
                    ("labels", out.expert_queries as f64),
                ],
                bound_on: Some("cost"),
            }
        }
        ImitateMethod::Smile => {
            let out = Smile::default()
                .with_alpha(single(0.1)?)
                .with_max_iterations(args.iterations)
                .with_classifier(learners.policy_class())
                .with_data(data)
                .run_observed(problem, expert, progress)?;
            mixing_report(mdp, &out, ("labels", out.expert_queries as f64))
        }
        ImitateMethod::Searn => {
            let out = Searn::default()
                .with_beta(single(0.1)?)
                .with_max_iterations(args.iterations)
                .with_unlabelled(learners.classifier.unlabelled)
                .with_data(data)
                .run_observed(problem, expert, progress)?;
            mixing_report(mdp, &out, ("rollouts", out.rollouts as f64))
        }
        ImitateMethod::Dagger => {
            let learner = learners.aggregator(1.0, false)?;
            let mut learner: Box<dyn PolicyLearner> = match demos {
                Some(d) => Box::new(Seeded {
                    learner,
                    seed: LinearLoss::from_demonstrations(problem, d)?.0,
                }),
                None => learner,
            };
            let out = Dagger::default()
                .with_max_iterations(args.iterations)
                .with_beta(sched(BetaSchedule::FirstOnly)?)
                .with_data(data)
                .run_observed(problem, expert, learner.as_mut(), progress)?;
            interactive_report(
                mdp,
                out.output(),
                out.expert_cost,
                vec![
                    ("mixture_cost", out.mixture_cost),
                    ("final_cost", out.last.cost),
                    ("epsilon_n", out.epsilon_n),
                    ("regret", out.regret),
                    ("online_regret", out.online_regret),
                    ("mixing_term", out.mixing_term),
                    ("u", out.u),
                    ("bound", out.bound),
                    ("labels", out.expert_queries as f64),
                ],
            )
        }
        ImitateMethod::Aggrevate => {
            let mut learner = learners.aggregator(problem.horizon() as f64, true)?;
            let out = Aggrevate::default()
                .with_max_iterations(args.iterations)
                .with_beta(sched(BetaSchedule::Constant { beta: 0.0 })?)
                .with_data(data)
                .run_observed(problem, expert, learner.as_mut(), progress)?;
            interactive_report(
                mdp,
                out.output(),
                out.expert_cost,
                vec![
                    ("mixture_cost", out.mixture_cost),
                    ("final_cost", out.last.cost),
                    ("epsilon_class", out.epsilon_class),
                    ("epsilon_regret", out.epsilon_regret),
                    ("online_regret", out.online_regret),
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
        return Err(Failure::msg("--max-iterations must be at least 1"));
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
    check_class(&args)?;
    let which = if args.class == ClassArg::Tabular {
        check_learner(&args)?
    } else {
        None
    };
    if args.demos.is_some() {
        match args.method {
            ImitateMethod::Bc if args.episodes.is_some() => {
                return Err(Failure::msg(
                    "--episodes does not apply to bc --demos: the data are the demonstrations",
                ))
            }
            ImitateMethod::Dagger if args.expert.is_none() => {
                return Err(Failure::msg(
                    "imitate dagger --demos needs --expert SOLUTION: DAgger asks the expert to label every round (the demonstrations only seed its data set)",
                ))
            }
            ImitateMethod::Bc | ImitateMethod::Dagger => {}
            _ => return Err(Failure::msg("--demos applies to bc and dagger")),
        }
    }
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mut problem = ImitationProblem::new(&file.mdp, args.horizon)
        .map_err(|e| Failure::reading(&args.mdp, e))?;
    if let (Some(obs), false) = (&file.observations, args.full_state) {
        problem = problem
            .with_observation_map(obs.clone())
            .map_err(|e| Failure::reading(&args.mdp, e))?;
    }
    let learners = learners(&args, which, &problem)?;
    let mdp = problem.mdp();
    let horizon = problem.horizon();
    let expert_policy = match &args.expert {
        Some(p) => read_expert(p, mdp, horizon)?,
        None => ExpertPolicy::NonStationary(
            BackwardInduction::default()
                .with_horizon(horizon)
                .solve(mdp)
                .map_err(|e| Failure::reading(&args.mdp, e))?
                .policy(),
        ),
    };
    let expert_path = args.expert.clone().unwrap_or_else(|| args.mdp.clone());
    let demos = match &args.demos {
        Some(d) => {
            let demos = io::read_demos(d).map_err(|e| Failure::reading(d, e))?;
            demos
                .validate(mdp)
                .map_err(|e| Failure::reading(d, e.into()))?;
            Some(demos)
        }
        None => None,
    };
    let method = method_name(args.method);
    let iterative = !matches!(args.method, ImitateMethod::Bc | ImitateMethod::Forward);
    let data = match (&args.demos, args.episodes) {
        (Some(d), _) if args.method == ImitateMethod::Bc => {
            format!("demonstrations {}", d.display())
        }
        (_, Some(m)) => format!("{m} sampled episodes per round"),
        (_, None) => "exact data".to_string(),
    };
    if global.progress {
        if iterative {
            eprintln!(
                "{method}: {} rounds, {data}, horizon {horizon}, {} states",
                args.iterations,
                mdp.n_states()
            );
        } else {
            eprintln!(
                "{method}: {data}, horizon {horizon}, {} states",
                mdp.n_states()
            );
        }
    }
    let mut line = output::ProgressLine::new(global);
    let mut progress = |i: usize, n: usize| line.message(&format!("{method}: round {i} of {n}"));
    let report = match &expert_policy {
        ExpertPolicy::Stationary(p) => {
            let e = policy_expert(mdp, p).map_err(|e| Failure::reading(&expert_path, e))?;
            learn(
                &args,
                &learners,
                &problem,
                &e,
                demos.as_ref(),
                &mut progress,
            )
        }
        ExpertPolicy::NonStationary(p) => {
            let e = non_stationary_expert(mdp, p).map_err(|e| Failure::reading(&expert_path, e))?;
            learn(
                &args,
                &learners,
                &problem,
                &e,
                demos.as_ref(),
                &mut progress,
            )
        }
    }
    .map_err(|e| Failure::reading(&expert_path, e))?;
    line.finish();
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
    let mut warnings = output::Warnings::new(global);
    let bound = report
        .terms
        .iter()
        .find(|(k, _)| *k == "bound")
        .map(|&(_, b)| b);
    if let (Some(b), Some("mixture_cost")) = (bound, report.bound_on) {
        // The bound holds for the iterates' mixture (and the best iterate); the written policy
        // is chosen on validation, which with sampled validation can pick a worse one.
        if report.cost > b + 1e-9 * b.abs().max(1.0) {
            warnings.push(format!(
                "{method}: the written policy costs J = {}, above the bound {b} on the iterates' mixture (validation on sampled episodes picked it); more --episodes make the validation more reliable",
                report.cost
            ));
        }
    }
    let mut metrics = serde_json::Map::new();
    metrics.insert("cost".into(), json!(report.cost + 0.0));
    metrics.insert("expert_cost".into(), json!(report.expert_cost + 0.0));
    for (k, v) in &report.terms {
        let v = if *k == "labels" || *k == "rollouts" {
            json!(*v as u64)
        } else {
            json!(v + 0.0)
        };
        metrics.insert((*k).into(), v);
    }
    if let Some(on) = report.bound_on {
        metrics.insert("bound_on".into(), json!(on));
    }
    metrics.insert("horizon".into(), json!(horizon));
    metrics.insert(
        "observations".into(),
        json!(problem.observations().n_observations()),
    );
    metrics.insert(
        "learner".into(),
        json!(learners.which.map(LearnerArg::name)),
    );
    metrics.insert("class".into(), json!(args.class.name()));
    if args.class != ClassArg::Tabular {
        metrics.insert(
            "features".into(),
            json!(args.features.as_deref().unwrap_or("onehot")),
        );
        metrics.insert("l2".into(), json!(args.l2.unwrap_or(1e-4)));
        metrics.insert("greedy".into(), json!(args.greedy));
        if args.class == ClassArg::Mlp {
            metrics.insert("hidden".into(), json!(hidden_widths(&args)?));
        }
    }
    if let Some(text) = &args.epsilon {
        let eps = epsilons(text, Some(problem.observations().n_observations()))?;
        metrics.insert("learner_error".into(), json!(eps));
    }
    let bc_demos = args.demos.is_some() && args.method == ImitateMethod::Bc;
    metrics.insert(
        "data".into(),
        json!(if bc_demos {
            "demonstrations"
        } else if args.episodes.is_some() {
            "sampled"
        } else {
            "exact"
        }),
    );
    if let Some(d) = &demos {
        metrics.insert("demo_trajectories".into(), json!(d.n_trajectories()));
        let pairs: usize = d
            .trajectories()
            .iter()
            .map(|t| t.pairs().take(horizon).count())
            .sum();
        metrics.insert("demo_pairs".into(), json!(pairs));
    }
    metrics.insert("episodes".into(), json!(args.episodes));
    if iterative {
        metrics.insert("rounds".into(), json!(args.iterations));
        metrics.insert("max_iterations".into(), json!(args.iterations));
        // These methods run all N rounds by definition: there is no early stop.
        metrics.insert("termination".into(), json!("max-iterations"));
    }
    metrics.insert(
        "deterministic".into(),
        json!(report.deterministic.is_some()),
    );
    warnings.check()?;
    let doc = SolutionFile {
        method: Some(method.into()),
        policy: report.deterministic,
        policy_probs: Some(report.probs),
        imitation: Some(metrics),
        warnings: Some(warnings.as_slice().to_vec()),
        ..Default::default()
    };
    output::write_result(args.out.as_deref(), |w| io::write_solution(w, &doc))
}

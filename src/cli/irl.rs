//! `apprentice irl METHOD --mdp MDP (--demos DEMOS | --policy SOLUTION) [options] --out REWARD`:
//! inverse reinforcement learning by optimisation — `ng-russell`, `projection`, `max-margin`,
//! `mwal` — writing `apprentice.reward/1` with the learned reward, the learned (stationarised)
//! policy and the per-round diagnostics (margins t⁽ⁱ⁾, mixture weights λ).
//!
//! The expert's feature expectations are exact when a policy is given and the empirical
//! discounted ones (over the model's horizon when it has one) when demonstrations are given;
//! with demonstrations the learner's start distribution is the demonstrations' empirical one,
//! so that start-state sampling noise is not mistaken for behaviour. When the model carries a
//! reward (every `apprentice env` world writes its true reward), the expected value difference
//! of the learned policy under it is reported, and with `--policy` also the normalised
//! performance (expert = 1, uniform = 0).

use std::path::PathBuf;
use std::time::Instant;

use apprentice::demos::{empirical_initial, Demonstrations, FeatureEstimator};
use apprentice::io::{self, RewardFile};
use apprentice::irl::abbeel_ng::AbbeelNg;
use apprentice::irl::mwal::Mwal;
use apprentice::irl::ng_russell::NgRussell;
use apprentice::irl::ng_russell_trajectories::NgRussellTrajectories;
use apprentice::measure::metrics::{
    evd_of_policy, exact_feature_expectations, normalised_performance,
};
use apprentice::plan::lp::LpBackend;
use apprentice::plan::PolicyIteration;
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};
use serde_json::{json, Map, Value};

use super::output::{self, Failure};
use super::solve::Backend;
use super::Global;

/// IRL methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IrlMethod {
    /// Ng & Russell (2000): LP over rewards that make the expert optimal (or, from
    /// demonstrations, the trajectory-based linear-feature variant).
    NgRussell,
    /// Abbeel & Ng (2004), projection method.
    Projection,
    /// Abbeel & Ng (2004), max-margin (SOCP).
    MaxMargin,
    /// Syed & Schapire's multiplicative-weights apprenticeship learning.
    Mwal,
    /// Ziebart et al. (2008) maximum-entropy IRL (src/cli/irl_entropy.rs).
    Maxent,
    /// Ziebart et al. (2010) maximum-causal-entropy IRL (src/cli/irl_entropy.rs).
    Mce,
    /// Maximum-likelihood IRL (Babeş-Vroman et al. 2011), EM over --intentions K.
    Mlirl,
    /// Bayesian IRL by PolicyWalk (Ramachandran & Amir 2007).
    Birl,
}

/// Arguments of `apprentice irl`.
#[derive(Debug, Args)]
pub struct IrlArgs {
    /// The method.
    #[arg(value_enum)]
    pub method: IrlMethod,
    /// Model file (its rewards, if any, are taken as the true reward for EVD).
    #[arg(long)]
    pub mdp: PathBuf,
    /// Expert demonstrations (apprentice.demos/1).
    #[arg(long, conflicts_with = "policy", required_unless_present = "policy")]
    pub demos: Option<PathBuf>,
    /// Expert policy (apprentice.solution/1).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Stop when the margin / distance is at most ε (projection, max-margin).
    #[arg(long, default_value_t = 1e-2, allow_negative_numbers = true)]
    pub epsilon: f64,
    /// Rounds (projection, max-margin: at most; mwal: exactly; ng-russell with demos: at most;
    /// maxent, mce: optimiser iterations, at most).
    #[arg(long, default_value_t = 100)]
    pub iterations: usize,
    /// ℓ1 penalty λ of the Ng–Russell LP.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub lambda: f64,
    /// Reward bound R_max of the Ng–Russell LP.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub rmax: f64,
    /// LP backend (ng-russell).
    #[arg(long, value_enum, default_value = "clarabel")]
    pub lp_backend: Backend,
    /// Output file for the reward (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Finite horizon T of maxent, mce and mlirl (maxent/mce default: the model's, and mce
    /// without one is discounted; mlirl default: the model's, else the longest demonstration).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// L2 regularisation λ ≥ 0 of maxent, mce and mlirl (maximise objective − (λ/2)‖θ‖²).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub l2: f64,
    /// Options of maxent and mce.
    #[command(flatten)]
    pub entropy: super::irl_entropy::EntropyArgs,
    /// Options of mlirl and birl.
    #[command(flatten)]
    pub bayes: super::irl_bayes::BayesArgs,
}

/// The expert as given on the command line.
enum Expert {
    Policy(Policy),
    Demos(Demonstrations),
}

fn per_state(mdp: &Mdp, p: &Policy) -> Vec<Vec<f64>> {
    (0..mdp.n_states())
        .map(|s| p.action_probs(mdp, s))
        .collect()
}

/// The expert's feature expectations and the model to learn on (see the module docs).
fn expert_features(mdp: &Mdp, expert: &Expert) -> apprentice::Result<(Vec<f64>, Mdp)> {
    match expert {
        Expert::Policy(p) => Ok((exact_feature_expectations(mdp, p)?, mdp.clone())),
        Expert::Demos(d) => {
            let phi = mdp.features().ok_or_else(|| {
                Error::Unsupported(
                    "learning from demonstrations needs the model's state features".into(),
                )
            })?;
            let mut est = FeatureEstimator::new(mdp.discount());
            if let Some(h) = mdp.horizon() {
                est = est.with_horizon(h);
            }
            let mu = est.estimate(mdp, d, phi)?.mean;
            let learn = mdp.with_initial(empirical_initial(mdp, d)?)?;
            Ok((mu, learn))
        }
    }
}

/// Runs the method; returns the reward document (without the EVD diagnostics) and the learned
/// policy.
fn learn(
    mdp: &Mdp,
    args: &IrlArgs,
    expert: &Expert,
    global: Global,
    w: &mut output::Warnings,
) -> apprentice::Result<(RewardFile, Policy)> {
    let backend = match args.lp_backend {
        Backend::Clarabel => LpBackend::Clarabel,
        Backend::Microlp => LpBackend::Microlp,
    };
    let mut diag = Map::new();
    let mut file = RewardFile::default();
    let learned = match (args.method, expert) {
        (IrlMethod::NgRussell, Expert::Policy(p)) => {
            let out = NgRussell::new(backend)
                .with_lambda(args.lambda)
                .with_r_max(args.rmax)
                .solve(mdp, p)?;
            diag.insert("objective".into(), json!(out.objective));
            diag.insert("margin_term".into(), json!(out.margin_term));
            diag.insert("l1_norm".into(), json!(out.l1_norm));
            diag.insert("status".into(), json!(out.status));
            diag.insert(
                "expert_optimal_under_reward".into(),
                json!(out.resolve.optimal),
            );
            file.state_rewards = Some(out.reward.clone());
            Policy::Deterministic(out.resolve.planner_policy.clone())
        }
        (IrlMethod::NgRussell, Expert::Demos(_)) => {
            let (mu, learn_mdp) = expert_features(mdp, expert)?;
            let out = NgRussellTrajectories {
                iterations: args.iterations,
                backend,
                ..Default::default()
            }
            .solve(&learn_mdp, &mu)?;
            diag.insert("rounds".into(), json!(out.rounds.len()));
            diag.insert("distances".into(), json!(out.distances));
            diag.insert("closest_policy".into(), json!(out.closest_policy));
            file.weights = Some(out.weights.clone());
            file.state_rewards = Some(out.reward.clone());
            out.policies[out.closest_policy].clone()
        }
        (IrlMethod::Projection | IrlMethod::MaxMargin, _) => {
            let (mu, learn_mdp) = expert_features(mdp, expert)?;
            let settings = if args.method == IrlMethod::Projection {
                AbbeelNg::projection()
            } else {
                AbbeelNg::max_margin()
            };
            let out = settings
                .with_epsilon(args.epsilon)
                .with_max_rounds(args.iterations)
                .run(&learn_mdp, &mu)?;
            diag.insert("rounds".into(), json!(out.rounds.len()));
            diag.insert("margins".into(), json!(out.margins()));
            diag.insert("mixture_weights".into(), json!(out.mixture.weights));
            diag.insert("distance".into(), json!(out.distance));
            diag.insert(
                "termination".into(),
                json!(format!("{:?}", out.termination)),
            );
            let w = out.reward_weights().to_vec();
            file.state_rewards = Some(mdp.features().expect("checked by the method").linear(&w));
            file.weights = Some(w);
            out.mixture.stationary.clone()
        }
        (IrlMethod::Maxent | IrlMethod::Mce, _) => {
            return Err(Error::Unsupported(
                "maxent and mce run in irl_entropy".into(),
            ))
        }
        (IrlMethod::Mwal, _) => {
            let (mu, learn_mdp) = expert_features(mdp, expert)?;
            let out = Mwal {
                rounds: args.iterations,
                ..Mwal::new(args.iterations)
            }
            .run(&learn_mdp, &mu)?;
            diag.insert("rounds".into(), json!(out.rounds.len()));
            diag.insert("margin".into(), json!(out.margin));
            diag.insert(
                "game_values".into(),
                json!(out.rounds.iter().map(|r| r.game_value).collect::<Vec<_>>()),
            );
            let w = out.reward_weights();
            file.state_rewards = Some(mdp.features().expect("checked by the method").linear(&w));
            file.weights = Some(w);
            out.mixture.stationary.clone()
        }
        (IrlMethod::Mlirl | IrlMethod::Birl, e) => {
            let demos = match e {
                Expert::Demos(d) => Some(d),
                Expert::Policy(_) => None,
            };
            super::irl_bayes::learn(mdp, args, demos, &mut diag, &mut file, global, w)?
        }
    };
    file.method = match args.method {
        IrlMethod::NgRussell => "ng-russell",
        IrlMethod::Projection => "projection",
        IrlMethod::MaxMargin => "max-margin",
        IrlMethod::Mwal => "mwal",
        IrlMethod::Maxent => "maxent",
        IrlMethod::Mce => "mce",
        IrlMethod::Mlirl => "mlirl",
        IrlMethod::Birl => "birl",
    }
    .into();
    file.diagnostics = diag;
    Ok((file, learned))
}

/// Runs `apprentice irl`.
pub fn run(args: IrlArgs, _global: Global) -> Result<(), Failure> {
    use super::irl_entropy::{run as run_entropy, EntropyMethod};
    match args.method {
        IrlMethod::Maxent => return run_entropy(EntropyMethod::MaxEnt, &args, _global),
        IrlMethod::Mce => return run_entropy(EntropyMethod::Mce, &args, _global),
        _ => {}
    }
    if !(args.epsilon.is_finite() && args.epsilon > 0.0) {
        return Err(Failure::msg(format!(
            "--epsilon must be a positive finite number, got {}",
            args.epsilon
        )));
    }
    if args.iterations == 0 {
        return Err(Failure::msg("--iterations must be at least 1"));
    }
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = &file.mdp;
    let expert = match (&args.policy, &args.demos) {
        (Some(p), _) => {
            let sol = io::read_solution(p).map_err(|e| Failure::reading(p, e))?;
            Expert::Policy(sol.to_policy(mdp).map_err(|e| Failure::reading(p, e))?)
        }
        (None, Some(d)) => {
            let demos = io::read_demos(d).map_err(|e| Failure::reading(d, e))?;
            demos
                .validate(mdp)
                .map_err(|e| Failure::reading(d, e.into()))?;
            Expert::Demos(demos)
        }
        (None, None) => return Err(Failure::msg("give --demos or --policy")),
    };
    let start = Instant::now();
    let mut warnings = output::Warnings::new(_global);
    let (mut doc, learned) = learn(mdp, &args, &expert, _global, &mut warnings)
        .map_err(|e| Failure::reading(&args.mdp, e))?;
    let seconds = start.elapsed().as_secs_f64();
    doc.policy_probs = Some(per_state(mdp, &learned));
    // Against the model's own (true) reward.
    if let Ok(evd) = evd_of_policy(mdp, &learned) {
        doc.diagnostics.insert("evd".into(), json!(evd.value));
    }
    if let Expert::Policy(p) = &expert {
        if let Ok(perf) = normalised_performance(mdp, &learned, p) {
            doc.diagnostics
                .insert("normalised_performance".into(), json!(perf.value));
        }
    }
    // The greedy policy of the learned reward, for reference.
    if let Some(r) = &doc.state_rewards {
        if let Ok(m) = mdp.with_state_rewards(r) {
            if let Ok(sol) = PolicyIteration::default().solve(&m.with_horizon(None).unwrap_or(m)) {
                doc.diagnostics
                    .insert("greedy_policy".into(), Value::from(sol.policy));
            }
        }
    }
    doc.diagnostics.insert("seconds".into(), json!(seconds));
    doc.diagnostics
        .insert("warnings".into(), warnings.to_json());
    warnings.check()?;
    output::write_result(args.out.as_deref(), |w| {
        io::write_reward(w, &doc).map_err(|e| Error::Io {
            context: "writing the reward".into(),
            source: e,
        })
    })
}

//! `apprentice irl METHOD --mdp MDP (--demos DEMOS | --policy SOLUTION) [options] --out REWARD`:
//! inverse reinforcement learning by optimisation — `ng-russell`, `projection`, `max-margin`,
//! `mwal` — writing `apprentice.reward/1` with the learned reward, the learned policy and the
//! per-round diagnostics (margins t⁽ⁱ⁾, mixture weights λ).
//!
//! The expert's feature expectations are exact when a policy is given and the empirical
//! discounted ones (over the model's horizon when it has one) when demonstrations are given;
//! with demonstrations the learner's start distribution is the demonstrations' empirical one,
//! so that start-state sampling noise is not mistaken for behaviour. Demonstrations must follow
//! the model (every step of positive probability) unless `--allow-impossible` is given.
//!
//! **What the numbers describe.** Projection, max-margin and MWAL return a per-episode
//! *mixture* of deterministic policies; the file holds it as `"mixture"` (one
//! `{"weight", "policy_probs"}` per distinct component), and the top-level `distance` (margin
//! for MWAL), `evd`, `evd_normalised` and `normalised_performance` are the mixture's. The
//! top-level `policy_probs` is the mixture's *stationarised* Markov policy: on a discounted
//! model it has the mixture's occupancy, but over a finite horizon it does not, so its own
//! numbers are written apart under `"stationarised"`. `"termination"` says why the rounds
//! stopped (`converged`, `max-iterations`, `no-new-policy`); stopping at `--max-iterations`
//! short of ε is a warning (an error under `--strict`).
//!
//! **True reward.** The model's rewards, when it has them, are taken as the true reward for the
//! expected value difference `evd = J* − J(π̂)` and `evd_normalised = evd/(J* − J(uniform))`,
//! and with `--policy` for the normalised performance (expert = 1, uniform = 0). A model
//! without rewards is accepted (rewards are not needed to learn); then, as when its rewards are
//! all equal (every policy has the same value), no EVD is reported: `"evd": null` with the
//! reason under `"evd_note"`.

use std::collections::HashMap;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use apprentice::demos::{empirical_initial, Demonstrations, FeatureEstimator};
use apprentice::io::{self, MixtureComponent, PolicyProbs, RewardFile};
use apprentice::irl::abbeel_ng::AbbeelNg;
use apprentice::irl::mwal::Mwal;
use apprentice::irl::ng_russell::NgRussell;
use apprentice::irl::ng_russell_trajectories::{NgRussellTrajectories, TrajectoryTermination};
use apprentice::measure::metrics::{exact_feature_expectations, optimal_values, policy_values};
use apprentice::plan::lp::LpBackend;
use apprentice::plan::{PolicyIteration, Termination};
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};
use serde_json::{json, Map, Value};

use super::output::{self, Failure, ProgressLine, Warnings};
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
    /// Stop when the distance ‖μ − μ_E‖₂ is at most ε (projection, max-margin); mwal: warn
    /// when its certified gap (upper bound on the game value − margin) exceeds ε.
    #[arg(long, default_value_t = 1e-2, allow_negative_numbers = true)]
    pub epsilon: f64,
    /// Most rounds (projection, max-margin: at most; mwal: exactly, β is tuned to it;
    /// ng-russell with demos: at most; maxent, mce, mlirl: optimiser iterations, at most; not
    /// birl, whose chains run exactly --burn-in + --samples steps). Requests
    /// whose per-round storage exceeds the memory budget (APPRENTICE_MEMORY_BUDGET) are refused.
    #[arg(long = "max-iterations", alias = "iterations", default_value_t = 100)]
    pub iterations: usize,
    /// Accept demonstrations with steps of probability 0 under the model (deliberately
    /// mismatched experiments); by default such a step is an error naming it.
    #[arg(long)]
    pub allow_impossible: bool,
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

pub(super) use apprentice::budget::{check_budget, fmt_bytes as human_bytes};

/// Estimated memory of one round of projection, max-margin or MWAL: the round's policy (one
/// index per state), its normalised occupancy (one number per row, kept by projection and
/// max-margin), the round's record (about eight vectors of `k` numbers) and, when written, the
/// component's one-hot policy table (a JSON number of 32 bytes per row).
fn round_bytes(mdp: &Mdp) -> u64 {
    let k = mdp.features().map_or(0, |f| f.dim()) as u64;
    let rows = mdp.n_rows() as u64;
    let states = mdp.n_states() as u64;
    rows.saturating_mul(40)
        .saturating_add(states.saturating_mul(4))
        .saturating_add(k.saturating_mul(64))
        .saturating_add(256)
}

/// `J(π) = ρᵀV^π` under the model's rewards (finite-horizon `V_0` on a model with a horizon).
pub(super) fn return_of(mdp: &Mdp, p: &Policy) -> apprentice::Result<f64> {
    Ok(policy_values(mdp, p)?.objective(mdp))
}

/// The model's rewards as the true reward of the evaluation (see the module docs): shared by
/// every `irl` method.
pub(super) enum TrueReward {
    /// EVD is measured against the optimal return; `uniform` is the uniform policy's.
    Available { optimal: f64, uniform: f64 },
    /// No EVD, for the reason given.
    Absent(String),
}

impl TrueReward {
    /// From the model and whether its file had rewards ([`io::read_mdp_rewards_optional`]).
    pub(super) fn new(mdp: &Mdp, rewards_given: bool) -> apprentice::Result<TrueReward> {
        if !rewards_given {
            return Ok(TrueReward::Absent(
                "the model has no rewards, so there is no true reward to measure the expected value difference against".into(),
            ));
        }
        let r = mdp.rewards();
        if let Some(&first) = r.first() {
            if r.iter().all(|x| *x == first) {
                return Ok(TrueReward::Absent(format!(
                    "the model's rewards are all {first}: every policy has the same value, so the expected value difference says nothing and is not reported"
                )));
            }
        }
        Ok(TrueReward::Available {
            optimal: optimal_values(mdp)?.objective(mdp),
            uniform: return_of(mdp, &Policy::uniform(mdp))?,
        })
    }

    /// `evd = J* − j` (`None` without a true reward).
    pub(super) fn evd(&self, j: f64) -> Option<f64> {
        match self {
            TrueReward::Available { optimal, .. } => Some(optimal - j),
            TrueReward::Absent(_) => None,
        }
    }

    /// Inserts `evd` and `evd_normalised` of a policy with return `j` (`None`: its evaluation
    /// failed) into `into`, and `evd_note` when there is no true reward.
    pub(super) fn insert(&self, into: &mut Map<String, Value>, j: Option<f64>) {
        match self {
            TrueReward::Absent(note) => {
                into.insert("evd".into(), Value::Null);
                into.insert("evd_normalised".into(), Value::Null);
                into.insert("evd_note".into(), note.clone().into());
            }
            TrueReward::Available { optimal, uniform } => {
                let evd = j.and_then(|j| self.evd(j));
                into.insert("evd".into(), json!(evd));
                into.insert(
                    "evd_normalised".into(),
                    json!(evd.and_then(|e| normalised_evd(e, *optimal, *uniform))),
                );
            }
        }
    }
}

/// `EVD/(V* − V^uniform)` (both as returns `ρᵀV`): 0 for an optimal policy, 1 for one no better
/// than uniform; `None` when the uniform policy is optimal (to 1e-9 relative), where it is
/// undefined. The same ratio as `apprentice::measure::normalised_evd`, from the returns this
/// command has already computed on the model as learned (its horizon included).
fn normalised_evd(evd: f64, optimal: f64, uniform: f64) -> Option<f64> {
    let den = optimal - uniform;
    (den > 1e-9 * optimal.abs().max(uniform.abs())).then(|| evd / den)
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

/// A per-episode mixture as learned: its distinct components with their summed weights, the
/// model it was learned on and the expert's feature expectations there.
struct LearnedMixture {
    components: Vec<(Policy, f64)>,
    learn_mdp: Mdp,
    expert_mu: Vec<f64>,
}

/// The distinct components of `policies` with positive weight, weights summed (the mixture is
/// the same distribution over policies).
fn distinct(policies: &[Policy], weights: &[f64]) -> Vec<(Policy, f64)> {
    let mut out: Vec<(Policy, f64)> = Vec::new();
    let mut index: HashMap<&[u32], usize> = HashMap::new();
    for (p, &w) in policies.iter().zip(weights) {
        if w <= 0.0 {
            continue;
        }
        let found = match p {
            Policy::Deterministic(a) => index.get(a.as_slice()).copied(),
            Policy::Stochastic(_) => out.iter().position(|(q, _)| q == p),
        };
        match found {
            Some(i) => out[i].1 += w,
            None => {
                if let Policy::Deterministic(a) = p {
                    index.insert(a.as_slice(), out.len());
                }
                out.push((p.clone(), w));
            }
        }
    }
    out
}

fn termination_name(t: Termination) -> &'static str {
    t.as_str()
}

/// What [`learn`] returns: the reward document (without the evaluation against the true
/// reward), the policy written as `policy_probs`, and the mixture when the method returns one.
struct Learned {
    file: RewardFile,
    policy: Policy,
    mixture: Option<LearnedMixture>,
}

/// Runs the method.
fn learn(
    mdp: &Mdp,
    args: &IrlArgs,
    expert: &Expert,
    global: Global,
    warnings: &mut Warnings,
) -> apprentice::Result<Learned> {
    let backend = match args.lp_backend {
        Backend::Clarabel => LpBackend::Clarabel,
        Backend::Microlp => LpBackend::Microlp,
    };
    let mut diag = Map::new();
    let mut file = RewardFile::default();
    let mut mixture = None;
    let name = method_name(args.method);
    let mut progress = ProgressLine::new(global);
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
            output::announce(
                global,
                &format!(
                    "irl ng-russell: at most {} LP rounds on {} states",
                    args.iterations,
                    mdp.n_states()
                ),
            );
            let out = NgRussellTrajectories {
                iterations: args.iterations,
                backend,
                ..Default::default()
            }
            .solve(&learn_mdp, &mu)?;
            diag.insert("rounds".into(), json!(out.rounds.len()));
            diag.insert("distances".into(), json!(out.distances));
            diag.insert("closest_policy".into(), json!(out.closest_policy));
            let termination = match out.termination {
                TrajectoryTermination::NoNewPolicy => "no-new-policy",
                TrajectoryTermination::MaxIterations => {
                    warnings.push(format!(
                        "ng-russell stopped at --max-iterations {} while the LP still found new policies (raise --max-iterations)",
                        args.iterations
                    ));
                    "max-iterations"
                }
            };
            diag.insert("termination".into(), termination.into());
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
            }
            .with_epsilon(args.epsilon)
            .with_max_rounds(args.iterations);
            settings.check(&learn_mdp, &mu)?;
            check_budget(
                &format!("--max-iterations {}", args.iterations),
                round_bytes(mdp).saturating_mul(args.iterations as u64 + 1),
            )?;
            output::announce(
                global,
                &format!(
                    "irl {name}: at most {} rounds until ‖μ − μ_E‖₂ ≤ ε = {} ({} states, {} features{})",
                    args.iterations,
                    compact(args.epsilon),
                    mdp.n_states(),
                    mu.len(),
                    horizon_text(mdp)
                ),
            );
            let n = args.iterations;
            let out = settings.run_observed(&learn_mdp, &mu, &mut |r| {
                progress.message(&format!(
                    "{name}: round {} of at most {n}, t = {:.3e}",
                    r.round, r.margin_upper
                ));
                ControlFlow::Continue(())
            })?;
            progress.finish();
            diag.insert("rounds".into(), json!(out.rounds.len()));
            diag.insert("margins".into(), json!(out.margins()));
            diag.insert("mixture_weights".into(), json!(out.mixture.weights));
            diag.insert("distance".into(), json!(out.distance));
            diag.insert(
                "termination".into(),
                termination_name(out.termination).into(),
            );
            if out.termination == Termination::MaxIterations {
                warnings.push(format!(
                    "{name} stopped at --max-iterations {n} with distance {:.4e} > ε = {} (raise --max-iterations or --epsilon)",
                    out.distance,
                    compact(args.epsilon)
                ));
            }
            let w = out.reward_weights().to_vec();
            file.state_rewards = Some(mdp.features().expect("checked by the method").linear(&w));
            file.weights = Some(w);
            mixture = Some(LearnedMixture {
                components: distinct(&out.mixture.policies, &out.mixture.weights),
                learn_mdp,
                expert_mu: mu,
            });
            out.mixture.stationary.clone()
        }
        (IrlMethod::Maxent | IrlMethod::Mce, _) => {
            return Err(Error::Unsupported(
                "maxent and mce run in irl_entropy".into(),
            ))
        }
        (IrlMethod::Mwal, _) => {
            let (mu, learn_mdp) = expert_features(mdp, expert)?;
            let settings = Mwal {
                rounds: args.iterations,
                ..Mwal::new(args.iterations)
            };
            settings.check(&learn_mdp, &mu)?;
            check_budget(
                &format!("--max-iterations {}", args.iterations),
                round_bytes(mdp).saturating_mul(args.iterations as u64),
            )?;
            output::announce(
                global,
                &format!(
                    "irl mwal: {} rounds ({} states, {} features{})",
                    args.iterations,
                    mdp.n_states(),
                    mu.len(),
                    horizon_text(mdp)
                ),
            );
            let n = args.iterations;
            let out = settings.run_observed(&learn_mdp, &mu, &mut |r| {
                progress.message(&format!(
                    "mwal: round {} of {n}, game value {:.3e}",
                    r.round, r.game_value
                ));
                ControlFlow::Continue(())
            })?;
            progress.finish();
            // v* ≤ value_upper and margin ≤ v*: the gap bounds how far the mixture is from the
            // game's optimum.
            let gap = out.value_upper - out.margin;
            diag.insert("rounds".into(), json!(out.rounds.len()));
            diag.insert("margin".into(), json!(out.margin));
            diag.insert("value_upper".into(), json!(out.value_upper));
            diag.insert("gap".into(), json!(gap));
            diag.insert("slack".into(), json!(out.slack));
            diag.insert(
                "game_values".into(),
                json!(out.rounds.iter().map(|r| r.game_value).collect::<Vec<_>>()),
            );
            let termination = if gap <= args.epsilon {
                "converged"
            } else {
                warnings.push(format!(
                    "mwal ran its --max-iterations {n} rounds with a certified gap {gap:.4e} > ε = {} between its margin and the game value (raise --max-iterations)",
                    compact(args.epsilon)
                ));
                "max-iterations"
            };
            diag.insert("termination".into(), termination.into());
            let w = out.reward_weights();
            file.state_rewards = Some(mdp.features().expect("checked by the method").linear(&w));
            file.weights = Some(w);
            mixture = Some(LearnedMixture {
                components: distinct(&out.mixture.policies, &out.mixture.weights),
                learn_mdp,
                expert_mu: mu,
            });
            out.mixture.stationary.clone()
        }
        (IrlMethod::Mlirl | IrlMethod::Birl, e) => {
            let demos = match e {
                Expert::Demos(d) => Some(d),
                Expert::Policy(_) => None,
            };
            super::irl_bayes::learn(mdp, args, demos, &mut diag, &mut file, global, warnings)?
        }
    };
    file.method = name.into();
    file.diagnostics = diag;
    Ok(Learned {
        file,
        policy: learned,
        mixture,
    })
}

fn method_name(m: IrlMethod) -> &'static str {
    match m {
        IrlMethod::NgRussell => "ng-russell",
        IrlMethod::Projection => "projection",
        IrlMethod::MaxMargin => "max-margin",
        IrlMethod::Mwal => "mwal",
        IrlMethod::Maxent => "maxent",
        IrlMethod::Mce => "mce",
        IrlMethod::Mlirl => "mlirl",
        IrlMethod::Birl => "birl",
    }
}

/// A number for a message: plain when moderate, `1e-9` style otherwise.
fn compact(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn horizon_text(mdp: &Mdp) -> String {
    mdp.horizon()
        .map(|h| format!(", horizon {h}"))
        .unwrap_or_default()
}

/// Runs `apprentice irl`.
pub fn run(args: IrlArgs, global: Global) -> Result<(), Failure> {
    use super::irl_entropy::{run as run_entropy, EntropyMethod};
    match args.method {
        IrlMethod::Maxent => return run_entropy(EntropyMethod::MaxEnt, &args, global),
        IrlMethod::Mce => return run_entropy(EntropyMethod::Mce, &args, global),
        _ => {}
    }
    if !(args.epsilon.is_finite() && args.epsilon > 0.0) {
        return Err(Failure::msg(format!(
            "--epsilon must be a positive finite number, got {}",
            args.epsilon
        )));
    }
    if args.iterations == 0 {
        return Err(Failure::msg("--max-iterations must be at least 1"));
    }
    if args.method == IrlMethod::Birl && output::flag_given(&["--max-iterations", "--iterations"]) {
        return Err(Failure::msg(
            "--max-iterations does not apply to birl: its chains run exactly --burn-in + \
             --samples PolicyWalk steps each",
        ));
    }
    let (file, rewards_given) =
        io::read_mdp_rewards_optional(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = &file.mdp;
    let expert = match (&args.policy, &args.demos) {
        (Some(p), _) => {
            let sol = io::read_solution(p).map_err(|e| Failure::reading(p, e))?;
            Expert::Policy(sol.to_policy(mdp).map_err(|e| Failure::reading(p, e))?)
        }
        (None, Some(d)) => {
            let mut demos = io::read_demos(d).map_err(|e| Failure::reading(d, e))?;
            if args.allow_impossible {
                demos = demos.allowing_impossible_transitions();
            }
            demos
                .validate(mdp)
                .map_err(|e| Failure::reading(d, e.into()))?;
            Expert::Demos(demos)
        }
        (None, None) => return Err(Failure::msg("give --demos or --policy")),
    };
    let mut warnings = Warnings::new(global);
    let start = Instant::now();
    let Learned {
        file: mut doc,
        policy: learned,
        mixture,
    } = learn(mdp, &args, &expert, global, &mut warnings)
        .map_err(|e| Failure::reading(&args.mdp, e))?;
    let seconds = start.elapsed().as_secs_f64();
    doc.policy_probs = Some(per_state(mdp, &learned));
    // Against the model's own (true) reward.
    let truth = TrueReward::new(mdp, rewards_given).map_err(|e| Failure::reading(&args.mdp, e))?;
    let expert_return = match &expert {
        Expert::Policy(p) => Some(return_of(mdp, p).map_err(|e| Failure::reading(&args.mdp, e))?),
        Expert::Demos(_) => None,
    };
    let performance = |j: f64| -> Option<f64> {
        match (&truth, expert_return) {
            (TrueReward::Available { uniform, .. }, Some(je)) => {
                let den = je - uniform;
                (den.abs() > 1e-9 * je.abs().max(uniform.abs())).then(|| (j - uniform) / den)
            }
            _ => None,
        }
    };
    let mut evaluated = |into: &mut Map<String, Value>, j: apprentice::Result<f64>| {
        let j = match j {
            Ok(j) => Some(j),
            Err(e) => {
                warnings.push(format!(
                    "the learned policy could not be evaluated under the model's reward: {}",
                    output::describe(&e)
                ));
                None
            }
        };
        truth.insert(into, j);
        if expert_return.is_some() {
            into.insert(
                "normalised_performance".into(),
                json!(j.and_then(performance)),
            );
        }
    };
    match &mixture {
        None => evaluated(&mut doc.diagnostics, return_of(mdp, &learned)),
        Some(mix) => {
            // The mixture's return is the weighted sum of its components' returns.
            let j = mix.components.iter().try_fold(0.0, |acc, (p, w)| {
                Ok::<f64, Error>(acc + w * return_of(mdp, p)?)
            });
            evaluated(&mut doc.diagnostics, j);
            // The written stationarised policy, measured on its own.
            let mut stat = Map::new();
            let mu = exact_feature_expectations(&mix.learn_mdp, &learned)
                .map_err(|e| Failure::reading(&args.mdp, e))?;
            let diff: Vec<f64> = mu.iter().zip(&mix.expert_mu).map(|(a, b)| a - b).collect();
            if args.method == IrlMethod::Mwal {
                let margin = diff.iter().copied().fold(f64::INFINITY, f64::min);
                stat.insert("margin".into(), json!(margin));
            } else {
                let distance = diff.iter().map(|x| x * x).sum::<f64>().sqrt();
                stat.insert("distance".into(), json!(distance));
            }
            evaluated(&mut stat, return_of(mdp, &learned));
            stat.insert(
                "note".into(),
                if mdp.horizon().is_some() {
                    "policy_probs is the mixture's stationarised Markov policy; over a finite horizon its feature expectations and value differ from the mixture's, and these numbers are its own"
                } else {
                    "policy_probs is the mixture's stationarised Markov policy: on a discounted model it has the mixture's occupancy, so these numbers equal the mixture's up to rounding"
                }
                .into(),
            );
            doc.diagnostics
                .insert("stationarised".into(), Value::Object(stat));
            doc.mixture = Some(
                mix.components
                    .iter()
                    .map(|(p, w)| MixtureComponent {
                        weight: *w,
                        policy_probs: PolicyProbs::Stationary(per_state(mdp, p)),
                    })
                    .collect(),
            );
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
    warnings.check()?;
    doc.diagnostics
        .insert("warnings".into(), warnings.to_json());
    output::write_result(args.out.as_deref(), |w| {
        io::write_reward(w, &doc).map_err(|e| Error::Io {
            context: "writing the reward".into(),
            source: e,
        })
    })
}

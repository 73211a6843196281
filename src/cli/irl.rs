//! `apprentice irl METHOD --mdp MDP (--demos DEMOS | --policy SOLUTION) [options] --out REWARD`:
//! every method is a subcommand whose arguments are the shared [`IrlCommon`] and its family's
//! own. This file dispatches (`maxent`, `mce` to `irl_entropy`; `mlirl`, `birl` to `irl_bayes`)
//! and runs inverse reinforcement learning by optimisation — `ng-russell`, `projection`,
//! `max-margin`, `mwal` — writing `apprentice.reward/1` with the learned reward, the learned
//! policy and the per-round diagnostics (margins t⁽ⁱ⁾, mixture weights λ).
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
use std::time::Instant;

use apprentice::demos::Demonstrations;
use apprentice::io::{self, MixtureComponent, PolicyProbs, RewardFile};
use apprentice::irl::abbeel_ng::AbbeelNg;
use apprentice::irl::mwal::Mwal;
use apprentice::irl::ng_russell::NgRussell;
use apprentice::irl::ng_russell_trajectories::NgRussellTrajectories;
use apprentice::irl::{ExpertData, ExpertFeatures, Termination};
use apprentice::measure::metrics::exact_feature_expectations;
use apprentice::plan::PolicyIteration;
use apprentice::{Error, Mdp, Policy};
use clap::{Args, Subcommand};
use serde::Serialize;
use serde_json::{json, Map, Value};

use super::irl_bayes::BayesCommand;
use super::irl_common::{check_budget, per_state, return_of, IrlCommon, IrlMethod, TrueReward};
use super::irl_entropy::{EntropyCommand, EntropyMethod};
use super::output::{self, Failure, ProgressLine, Warnings};
use super::solve::Backend;
use super::Global;

/// Arguments of `apprentice irl`: the method, as a subcommand with its own arguments.
#[derive(Debug, Args)]
pub struct IrlArgs {
    /// The method.
    #[command(subcommand)]
    pub method: IrlCommand,
}

/// The methods of `apprentice irl`, each with its family's arguments.
#[derive(Debug, Subcommand)]
pub enum IrlCommand {
    /// Ng & Russell (2000): LP over rewards that make the expert optimal (or, from
    /// demonstrations, the trajectory-based linear-feature variant).
    NgRussell(NgRussellArgs),
    /// Abbeel & Ng (2004), projection method.
    Projection(ApprenticeshipArgs),
    /// Abbeel & Ng (2004), max-margin (SOCP).
    MaxMargin(ApprenticeshipArgs),
    /// Syed & Schapire's multiplicative-weights apprenticeship learning.
    Mwal(ApprenticeshipArgs),
    /// Ziebart et al. (2008) maximum-entropy IRL.
    Maxent(EntropyCommand),
    /// Ziebart et al. (2010) maximum-causal-entropy IRL.
    Mce(EntropyCommand),
    /// Maximum-likelihood IRL (Babeş-Vroman et al. 2011), EM over --intentions K.
    Mlirl(BayesCommand),
    /// Bayesian IRL by PolicyWalk (Ramachandran & Amir 2007).
    Birl(BayesCommand),
}

/// Arguments of `irl ng-russell`.
#[derive(Debug, Args)]
pub struct NgRussellArgs {
    /// The arguments of every `irl` method.
    #[command(flatten)]
    pub common: IrlCommon,
    /// With --demos: most LP rounds of the trajectory variant (each adds the optimal policy
    /// of its reward; it stops earlier when that policy is not new). Not used with --policy
    /// (one LP).
    #[arg(long = "max-iterations", alias = "iterations", default_value_t = 100)]
    pub max_iterations: usize,
    /// ℓ1 penalty λ of the LP (with --policy).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub lambda: f64,
    /// Reward bound R_max of the LP (with --policy).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub rmax: f64,
    /// LP backend.
    #[arg(long, value_enum, default_value = "clarabel")]
    pub lp_backend: Backend,
}

/// Arguments of `irl projection`, `irl max-margin` and `irl mwal`.
#[derive(Debug, Args)]
pub struct ApprenticeshipArgs {
    /// The arguments of every `irl` method.
    #[command(flatten)]
    pub common: IrlCommon,
    /// Stop when the distance ‖μ − μ_E‖₂ is at most ε (projection, max-margin); mwal: warn
    /// when its certified gap (upper bound on the game value − margin) exceeds ε.
    #[arg(long, default_value_t = 1e-2, allow_negative_numbers = true)]
    pub epsilon: f64,
    /// Rounds: projection, max-margin at most; mwal exactly (β is tuned to it). Requests whose
    /// per-round storage exceeds the memory budget (APPRENTICE_MEMORY_BUDGET) are refused.
    #[arg(long = "max-iterations", alias = "iterations", default_value_t = 100)]
    pub max_iterations: usize,
}

/// The expert as given on the command line.
enum Expert {
    Policy(Policy),
    Demos(Demonstrations),
}

impl Expert {
    fn data(&self) -> ExpertData<'_> {
        match self {
            Expert::Policy(p) => ExpertData::from(p),
            Expert::Demos(d) => ExpertData::from(d),
        }
    }
}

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

/// The diagnostics of `irl ng-russell --policy` (the LP).
#[derive(Serialize)]
struct NgRussellDiagnostics {
    objective: f64,
    margin_term: f64,
    l1_norm: f64,
    status: String,
    expert_optimal_under_reward: bool,
}

/// The diagnostics of `irl ng-russell --demos` (the trajectory variant).
#[derive(Serialize)]
struct TrajectoryDiagnostics {
    rounds: usize,
    distances: Vec<f64>,
    closest_policy: usize,
    termination: Termination,
}

/// The diagnostics of `irl projection` and `irl max-margin`.
#[derive(Serialize)]
struct AbbeelNgDiagnostics {
    rounds: usize,
    margins: Vec<f64>,
    mixture_weights: Vec<f64>,
    distance: f64,
    termination: Termination,
}

/// The diagnostics of `irl mwal`.
#[derive(Serialize)]
struct MwalDiagnostics {
    rounds: usize,
    margin: f64,
    value_upper: f64,
    gap: f64,
    slack: f64,
    game_values: Vec<f64>,
    termination: Termination,
}

/// A typed diagnostics record as the reward file's map (same keys and values).
fn diagnostics_map(d: &impl Serialize) -> Map<String, Value> {
    match serde_json::to_value(d) {
        Ok(Value::Object(m)) => m,
        _ => unreachable!("diagnostics serialise to a JSON object"),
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

/// What a method returns: the reward document (without the evaluation against the true
/// reward), the policy written as `policy_probs`, and the mixture when the method returns one.
struct Learned {
    file: RewardFile,
    policy: Policy,
    mixture: Option<LearnedMixture>,
}

impl Learned {
    /// A single learned policy with its document.
    fn single(file: RewardFile, policy: Policy) -> Learned {
        Learned {
            file,
            policy,
            mixture: None,
        }
    }
}

/// Runs `irl ng-russell`: the LP with `--policy`, the trajectory variant with `--demos`.
fn learn_ng_russell(
    mdp: &Mdp,
    args: &NgRussellArgs,
    expert: &Expert,
    global: Global,
    warnings: &mut Warnings,
) -> apprentice::Result<Learned> {
    let backend = args.lp_backend.into();
    let mut file = RewardFile::default();
    let policy = match expert {
        Expert::Policy(p) => {
            let out = NgRussell::default()
                .with_backend(backend)
                .with_lambda(args.lambda)
                .with_r_max(args.rmax)
                .fit(mdp, p)?;
            file.diagnostics = diagnostics_map(&NgRussellDiagnostics {
                objective: out.objective,
                margin_term: out.margin_term,
                l1_norm: out.l1_norm,
                status: output::kebab(&out.status),
                expert_optimal_under_reward: out.resolve.optimal,
            });
            file.state_rewards = Some(out.reward_values().to_vec());
            out.policy
        }
        Expert::Demos(_) => {
            let ExpertFeatures { mu, model } =
                expert.data().feature_expectations(mdp, "ng-russell")?;
            let n = args.max_iterations;
            output::announce(
                global,
                &format!(
                    "irl ng-russell: at most {n} LP rounds on {} states",
                    mdp.n_states()
                ),
            );
            let out = NgRussellTrajectories::default()
                .with_max_iterations(n)
                .with_backend(backend)
                .fit(&model, &mu)?;
            if out.termination == Termination::MaxIterations {
                warnings.push(format!(
                    "ng-russell stopped at --max-iterations {n} while the LP still found new policies (raise --max-iterations)"
                ));
            }
            file.diagnostics = diagnostics_map(&TrajectoryDiagnostics {
                rounds: out.rounds.len(),
                distances: out.distances.clone(),
                closest_policy: out.closest_policy,
                termination: out.termination,
            });
            file.weights = out.reward.weights().map(<[f64]>::to_vec);
            file.state_rewards = out.reward.state_rewards();
            out.policy
        }
    };
    Ok(Learned::single(file, policy))
}

/// Runs `irl projection`, `irl max-margin` or `irl mwal`.
fn learn_apprenticeship(
    mdp: &Mdp,
    method: IrlMethod,
    args: &ApprenticeshipArgs,
    expert: &Expert,
    global: Global,
    warnings: &mut Warnings,
) -> apprentice::Result<Learned> {
    let name = method.name();
    let n = args.max_iterations;
    let ExpertFeatures {
        mu,
        model: learn_mdp,
    } = expert.data().feature_expectations(mdp, name)?;
    let learn_mdp = learn_mdp.into_owned();
    let mut progress = ProgressLine::new(global);
    let mut file = RewardFile::default();
    // Projection and max-margin keep the initial policy and one per round; MWAL one per round.
    let (stored, text) = if method == IrlMethod::Mwal {
        (
            n as u64,
            format!(
                "irl mwal: {n} rounds ({} states, {} features{})",
                mdp.n_states(),
                mu.len(),
                horizon_text(mdp)
            ),
        )
    } else {
        (
            n as u64 + 1,
            format!(
                "irl {name}: at most {n} rounds until ‖μ − μ_E‖₂ ≤ ε = {} ({} states, {} features{})",
                compact(args.epsilon),
                mdp.n_states(),
                mu.len(),
                horizon_text(mdp)
            ),
        )
    };
    check_budget(
        &format!("--max-iterations {n}"),
        round_bytes(mdp).saturating_mul(stored),
    )?;
    output::announce(global, &text);
    let (policies, weights, stationary) = if method == IrlMethod::Mwal {
        let settings = Mwal::default().with_max_iterations(n);
        let out = settings.fit_observed(&learn_mdp, &mu, &mut |r| {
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
        let termination = if gap <= args.epsilon {
            Termination::Converged
        } else {
            warnings.push(format!(
                "mwal ran its --max-iterations {n} rounds with a certified gap {gap:.4e} > ε = {} between its margin and the game value (raise --max-iterations)",
                compact(args.epsilon)
            ));
            Termination::MaxIterations
        };
        file.diagnostics = diagnostics_map(&MwalDiagnostics {
            rounds: out.rounds.len(),
            margin: out.margin,
            value_upper: out.value_upper,
            gap,
            slack: out.slack,
            game_values: out.rounds.iter().map(|r| r.game_value).collect(),
            termination,
        });
        file.weights = out.reward.weights().map(<[f64]>::to_vec);
        file.state_rewards = out.reward.state_rewards();
        (out.mixture.policies, out.mixture.weights, out.policy)
    } else {
        let settings = if method == IrlMethod::Projection {
            AbbeelNg::projection()
        } else {
            AbbeelNg::max_margin()
        }
        .with_epsilon(args.epsilon)
        .with_max_iterations(n);
        let out = settings.fit_observed(&learn_mdp, &mu, &mut |r| {
            progress.message(&format!(
                "{name}: round {} of at most {n}, t = {:.3e}",
                r.round, r.margin_upper
            ));
            ControlFlow::Continue(())
        })?;
        progress.finish();
        file.diagnostics = diagnostics_map(&AbbeelNgDiagnostics {
            rounds: out.rounds.len(),
            margins: out.margins(),
            mixture_weights: out.mixture.weights.clone(),
            distance: out.distance,
            termination: out.termination,
        });
        if out.termination == Termination::MaxIterations {
            warnings.push(format!(
                "{name} stopped at --max-iterations {n} with distance {:.4e} > ε = {} (raise --max-iterations or --epsilon)",
                out.distance,
                compact(args.epsilon)
            ));
        }
        file.weights = out.reward.weights().map(<[f64]>::to_vec);
        file.state_rewards = out.reward.state_rewards();
        (out.mixture.policies, out.mixture.weights, out.policy)
    };
    Ok(Learned {
        file,
        policy: stationary,
        mixture: Some(LearnedMixture {
            components: distinct(&policies, &weights),
            learn_mdp,
            expert_mu: mu,
        }),
    })
}

/// Runs `irl mlirl` or `irl birl` (`irl_bayes`).
fn learn_bayes(
    mdp: &Mdp,
    args: &BayesCommand,
    expert: &Expert,
    global: Global,
    warnings: &mut Warnings,
) -> apprentice::Result<Learned> {
    let demos = match expert {
        Expert::Demos(d) => Some(d),
        Expert::Policy(_) => None,
    };
    let mut file = RewardFile::default();
    let mut diag = Map::new();
    let policy = super::irl_bayes::learn(mdp, args, demos, &mut diag, &mut file, global, warnings)?;
    file.diagnostics = diag;
    Ok(Learned::single(file, policy))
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

fn check_epsilon(epsilon: f64) -> Result<(), Failure> {
    if !(epsilon.is_finite() && epsilon > 0.0) {
        return Err(Failure::msg(format!(
            "--epsilon must be a positive finite number, got {epsilon}"
        )));
    }
    Ok(())
}

fn check_max_iterations(n: usize) -> Result<(), Failure> {
    if n == 0 {
        return Err(Failure::msg("--max-iterations must be at least 1"));
    }
    Ok(())
}

/// Runs `apprentice irl`.
pub fn run(args: IrlArgs, global: Global) -> Result<(), Failure> {
    match args.method {
        IrlCommand::Maxent(a) => super::irl_entropy::run(EntropyMethod::MaxEnt, &a, global),
        IrlCommand::Mce(a) => super::irl_entropy::run(EntropyMethod::Mce, &a, global),
        IrlCommand::NgRussell(a) => {
            check_max_iterations(a.max_iterations)?;
            run_learned(&a.common, IrlMethod::NgRussell, global, |mdp, e, w| {
                learn_ng_russell(mdp, &a, e, global, w)
            })
        }
        IrlCommand::Projection(a) => run_apprenticeship(IrlMethod::Projection, &a, global),
        IrlCommand::MaxMargin(a) => run_apprenticeship(IrlMethod::MaxMargin, &a, global),
        IrlCommand::Mwal(a) => run_apprenticeship(IrlMethod::Mwal, &a, global),
        IrlCommand::Mlirl(a) => run_bayes(IrlMethod::Mlirl, a, global),
        IrlCommand::Birl(a) => run_bayes(IrlMethod::Birl, a, global),
    }
}

fn run_apprenticeship(
    method: IrlMethod,
    args: &ApprenticeshipArgs,
    global: Global,
) -> Result<(), Failure> {
    check_epsilon(args.epsilon)?;
    check_max_iterations(args.max_iterations)?;
    run_learned(&args.common, method, global, |mdp, e, w| {
        learn_apprenticeship(mdp, method, args, e, global, w)
    })
}

fn run_bayes(method: IrlMethod, mut args: BayesCommand, global: Global) -> Result<(), Failure> {
    args.method = method;
    check_max_iterations(args.iterations)?;
    if method == IrlMethod::Birl && output::flag_given(&["--max-iterations", "--iterations"]) {
        return Err(Failure::msg(
            "--max-iterations does not apply to birl: its chains run exactly --burn-in + \
             --samples PolicyWalk steps each",
        ));
    }
    run_learned(&args.common, method, global, |mdp, e, w| {
        learn_bayes(mdp, &args, e, global, w)
    })
}

/// Reads the model and the expert, runs `learn`, evaluates what it learned against the
/// model's own reward and writes the reward document.
fn run_learned(
    common: &IrlCommon,
    method: IrlMethod,
    global: Global,
    learn: impl FnOnce(&Mdp, &Expert, &mut Warnings) -> apprentice::Result<Learned>,
) -> Result<(), Failure> {
    let (file, rewards_given) =
        io::read_mdp_rewards_optional(&common.mdp).map_err(|e| Failure::reading(&common.mdp, e))?;
    let mdp = &file.mdp;
    let expert = match (&common.policy, &common.demos) {
        (Some(p), _) => {
            let sol = io::read_solution(p).map_err(|e| Failure::reading(p, e))?;
            Expert::Policy(sol.to_policy(mdp).map_err(|e| Failure::reading(p, e))?)
        }
        (None, Some(d)) => {
            let mut demos = io::read_demos(d).map_err(|e| Failure::reading(d, e))?;
            if common.allow_impossible {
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
    } = learn(mdp, &expert, &mut warnings).map_err(|e| Failure::reading(&common.mdp, e))?;
    doc.method = method.name().into();
    let seconds = start.elapsed().as_secs_f64();
    doc.policy_probs = Some(per_state(mdp, &learned));
    // Against the model's own (true) reward.
    let truth =
        TrueReward::new(mdp, rewards_given).map_err(|e| Failure::reading(&common.mdp, e))?;
    let expert_return = match &expert {
        Expert::Policy(p) => Some(return_of(mdp, p).map_err(|e| Failure::reading(&common.mdp, e))?),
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
                .map_err(|e| Failure::reading(&common.mdp, e))?;
            let diff: Vec<f64> = mu.iter().zip(&mix.expert_mu).map(|(a, b)| a - b).collect();
            if method == IrlMethod::Mwal {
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
    output::write_result(common.out.as_deref(), |w| {
        io::write_reward(w, &doc).map_err(|e| Error::Io {
            context: "writing the reward".into(),
            source: e,
        })
    })
}

//! The probabilistic methods of `apprentice irl`: `mlirl` (maximum-likelihood IRL, with EM over
//! `--intentions K`) and `birl` (Bayesian IRL by PolicyWalk). Both learn from `--demos`.
//!
//! - `mlirl`: `R = θ·φ` (the model's features, lifted to rows; one-hot states without features),
//!   Boltzmann policy with `--beta`; finite horizon by default (`--horizon T`, else the model's
//!   horizon, else the longest demonstration), `--discounted` for the discounted fixed point;
//!   `--restarts` seeded starting points (K = 1) or EM restarts (K > 1); `--max-iterations`
//!   bounds each L-BFGS run (K = 1) or the EM iterations (K > 1), and a fit that ends there is a
//!   warning. The written reward is `θ·φ` of the intention with the largest prior; every
//!   intention is in the diagnostics. `log_likelihood` is the unpenalised `L(θ)` and
//!   `penalised_objective` the maximised `L(θ) − (λ/2)‖θ‖²` (`--l2`), at the top level and for
//!   every restart.
//! - `birl`: reward per state on the grid `(δℤ)^n ∩ [−R_max, R_max]^n` (`--step`, `--rmax`),
//!   `--prior`, confidence α = `--beta`, `--samples` after `--burn-in` on each of `--chains K`
//!   chains (default 4, run in parallel); the written reward is the posterior mean over every
//!   chain. Per state the file records the effective sample size (`ess`, Geyer's initial
//!   monotone sequence over all chains), split-R̂ (`split_rhat`) and the Monte-Carlo standard
//!   error of the mean (`mcse`); a warning (an error under `--strict`) is given when some R̂
//!   exceeds 1.01 or some ESS is below 400 (MCSE above 5 % of the posterior standard
//!   deviation). `--chain-out FILE` writes the draws (JSON Lines).
//!
//! The written policy is the optimal policy of the learned reward, so the reported EVD is that of
//! docs/theory.md §4.8.

use std::io::Write;
use std::path::PathBuf;

use apprentice::demos::Demonstrations;
use apprentice::io::RewardFile;
use apprentice::irl::birl::{PolicyWalk, PolicyWalkOutcome, Prior};
use apprentice::irl::mcmc_diagnostics::{MCSE_FRACTION, MIN_ESS, RHAT_THRESHOLD};
use apprentice::irl::mlirl::{Horizon, Mlirl};
use apprentice::irl::mlirl_em::MlirlEm;
use apprentice::irl::{trajectory_visits, ExpertData};
use apprentice::optim::OptimTermination;
use apprentice::plan::PolicyIteration;
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};
use serde::Serialize;
use serde_json::{json, Map, Value};

use super::irl_common::{IrlCommon, IrlMethod};
use super::output::Warnings;
use super::Global;

/// Priors of `birl`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PriorKind {
    /// Uniform on the box.
    Uniform,
    /// Gaussian N(0, σ²), σ = --prior-scale.
    Gaussian,
    /// Laplace with scale b = --prior-scale.
    Laplace,
    /// Beta(a, a) rescaled to the box, a = --prior-shape.
    Beta,
}

/// Arguments of `irl mlirl` and `irl birl`: the shared ones (read through `Deref`, as
/// `args.mdp`), the family's own, and [`BayesArgs`].
#[derive(Debug, Args)]
pub struct BayesCommand {
    /// The arguments of every `irl` method.
    #[command(flatten)]
    pub common: IrlCommon,
    /// Which of the two runs (set by the `irl` dispatch; not a flag).
    #[arg(skip = IrlMethod::Mlirl)]
    pub method: IrlMethod,
    /// mlirl: finite horizon T (default: the model's, else the longest demonstration).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// mlirl: L2 regularisation λ ≥ 0 (maximise L(θ) − (λ/2)‖θ‖²).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub l2: f64,
    /// birl: reward bound R_max of the grid.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub rmax: f64,
    /// mlirl: most L-BFGS iterations per restart (K = 1) or EM iterations (K > 1). Not birl,
    /// whose chains run exactly --burn-in + --samples steps (giving it is an error).
    #[arg(long = "max-iterations", alias = "iterations", default_value_t = 100)]
    pub iterations: usize,
    /// Options of mlirl and birl.
    #[command(flatten)]
    pub bayes: BayesArgs,
}

impl std::ops::Deref for BayesCommand {
    type Target = IrlCommon;
    fn deref(&self) -> &IrlCommon {
        &self.common
    }
}

/// Options of `irl mlirl` and `irl birl`.
#[derive(Debug, Args)]
pub struct BayesArgs {
    /// mlirl: fit the discounted Boltzmann fixed point instead of a finite horizon.
    #[arg(long)]
    pub discounted: bool,
    /// mlirl: number of intentions K (EM when K > 1, at most --max-iterations EM iterations;
    /// K = 1: at most --max-iterations L-BFGS iterations per restart).
    #[arg(long, default_value_t = 1)]
    pub intentions: usize,
    /// Inverse temperature β of the Boltzmann expert model π(a|s) ∝ exp(β·Q(s, a)) — what Ramachandran & Amir call the confidence α (with Q = Q* of the reward for birl, the soft Q for mlirl).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub beta: f64,
    /// mlirl: seeded starting points (K = 1) or EM restarts (K > 1).
    #[arg(long, default_value_t = 4)]
    pub restarts: usize,
    /// birl: steps after burn-in.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// birl: steps discarded first.
    #[arg(long, default_value_t = 1_000)]
    pub burn_in: usize,
    /// birl: grid step δ.
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub step: f64,
    /// birl: prior.
    #[arg(long, value_enum, default_value = "uniform")]
    pub prior: PriorKind,
    /// birl: σ of the Gaussian prior or b of the Laplace prior.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub prior_scale: f64,
    /// birl: a = b of the Beta prior (≥ 1).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub prior_shape: f64,
    /// Seed (birl chains: chain c uses stream c of the seeded generator; mlirl starting points).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// birl: independent chains K ≥ 1 (run in parallel), for split-R̂ and a pooled ESS; chain 0
    /// starts at R = 0, the others at uniformly drawn interior grid points.
    #[arg(long, default_value_t = 4)]
    pub chains: usize,
    /// birl: write every post-burn-in draw of every chain to FILE (JSON Lines,
    /// `apprentice.chain/1`, docs/formats.md).
    #[arg(long, value_name = "FILE")]
    pub chain_out: Option<PathBuf>,
}

fn positive(name: &'static str, x: f64) -> apprentice::Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(Error::setting(
            name,
            format!("must be a positive finite number, got {x}"),
        ))
    }
}

/// The optimal policy of a per-row reward (on the discounted version of the model), or the
/// given fallback when it cannot be planned (γ = 1).
fn greedy(mdp: &Mdp, rewards: Vec<f64>, fallback: Policy) -> apprentice::Result<Policy> {
    let m = mdp.with_rewards(rewards)?;
    match m.with_horizon(None) {
        Ok(d) => Ok(Policy::Deterministic(
            PolicyIteration::default().solve(&d)?.policy,
        )),
        Err(_) => Ok(fallback),
    }
}

/// A number that may be infinite, written as `null` then.
fn finite_or_null(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Adds the fields of a typed diagnostics struct to the reward file's diagnostics.
fn merge(into: &mut Map<String, Value>, diagnostics: &impl Serialize) {
    if let Ok(Value::Object(m)) = serde_json::to_value(diagnostics) {
        into.extend(m);
    }
}

/// The diagnostics of `birl`, written as top-level fields of the reward file.
#[derive(Serialize)]
struct BirlDiagnostics {
    steps: usize,
    chains: usize,
    acceptance_rate: f64,
    boundary_rejections: usize,
    policy_iterations: usize,
    posterior_std: Vec<f64>,
    prior: apprentice::irl::birl::Prior,
    grid_step: f64,
    r_max: f64,
    confidence: f64,
    rhat_threshold: f64,
    min_ess: f64,
    /// Present when each chain stored at least 4 draws.
    #[serde(flatten)]
    convergence: Option<ChainConvergence>,
    termination: &'static str,
}

/// Per-state convergence diagnostics of the chains (`null` for an infinite value).
#[derive(Serialize)]
struct ChainConvergence {
    ess: Vec<Option<f64>>,
    split_rhat: Vec<Option<f64>>,
    mcse: Vec<Option<f64>>,
    split_rhat_max: Option<f64>,
    ess_min: f64,
}

/// The diagnostics of `mlirl` with one intention.
#[derive(Serialize)]
struct MlirlDiagnostics {
    horizon: Option<usize>,
    beta: f64,
    iterations: usize,
    max_iterations: usize,
    evaluations: usize,
    gradient_norm: f64,
    log_likelihood: f64,
    penalised_objective: f64,
    termination: &'static str,
    restarts: Vec<MlirlRestart>,
}

/// One restart of `mlirl`.
#[derive(Serialize)]
struct MlirlRestart {
    start: Vec<f64>,
    log_likelihood: f64,
    penalised_objective: f64,
    gradient_norm: f64,
    iterations: usize,
    termination: &'static str,
}

/// The diagnostics of `mlirl` with EM over several intentions.
#[derive(Serialize)]
struct MlirlEmDiagnostics {
    horizon: Option<usize>,
    beta: f64,
    iterations: usize,
    max_iterations: usize,
    converged: bool,
    termination: &'static str,
    gradient_norm: f64,
    log_likelihood: Vec<f64>,
    restart_log_likelihoods: Vec<f64>,
    responsibilities: Vec<Vec<f64>>,
    main_intention: usize,
    intentions: Vec<Intention>,
}

/// One intention of EM.
#[derive(Serialize)]
struct Intention {
    prior: f64,
    weights: Vec<f64>,
    rewards: Vec<f64>,
}

/// Writes the chains as JSON Lines (`apprentice.chain/1`, docs/formats.md): a header line, then
/// one line per stored draw.
fn write_chains(
    w: &mut dyn Write,
    out: &PolicyWalkOutcome,
    walk: &PolicyWalk,
) -> std::io::Result<()> {
    let header = json!({
        "format": "apprentice.chain/1",
        "method": "birl",
        "chains": out.chains.len(),
        "states": out.reward.n_states(),
        "burn_in": walk.burn_in,
        "thin": walk.thin,
        "draws_per_chain": out.chains.first().map_or(0, |c| c.samples.len()),
        "grid_step": walk.step,
        "r_max": walk.r_max,
        "seed": walk.seed,
    });
    writeln!(w, "{header}")?;
    for (c, chain) in out.chains.iter().enumerate() {
        for (i, r) in chain.samples.iter().enumerate() {
            writeln!(w, "{}", json!({"chain": c, "draw": i, "reward": r}))?;
        }
    }
    Ok(())
}

/// Runs `birl`: the chains, their diagnostics and warnings, `--chain-out`.
fn birl(
    mdp: &Mdp,
    args: &BayesCommand,
    demos: &Demonstrations,
    diag: &mut Map<String, Value>,
    file: &mut RewardFile,
    global: Global,
    w: &mut Warnings,
) -> apprentice::Result<Policy> {
    let b = &args.bayes;
    if b.chains == 0 {
        return Err(Error::setting("--chains", "must be at least 1"));
    }
    let prior = match b.prior {
        PriorKind::Uniform => Prior::Uniform,
        PriorKind::Gaussian => Prior::Gaussian {
            std_dev: b.prior_scale,
        },
        PriorKind::Laplace => Prior::Laplace {
            scale: b.prior_scale,
        },
        PriorKind::Beta => Prior::Beta {
            a: b.prior_shape,
            b: b.prior_shape,
        },
    };
    let walk = PolicyWalk::default()
        .with_chains(b.chains)
        .with_confidence(b.beta)
        .with_r_max(args.rmax)
        .with_step(b.step)
        .with_prior(prior)
        .with_samples(b.samples)
        .with_burn_in(b.burn_in)
        .with_seed(b.seed);
    let n = mdp.n_states();
    if global.progress {
        eprintln!(
            "birl: {} chain(s) of {} burn-in + {} sampled PolicyWalk steps on {n} states",
            b.chains, b.burn_in, b.samples
        );
    }
    // Progress of all chains together, drawn by whichever chain gets the line (the others
    // skip their turn rather than wait).
    let total = (b.chains as u64).saturating_mul((b.burn_in + b.samples) as u64);
    let line = std::sync::Mutex::new(super::output::ProgressLine::new(global));
    let out = walk.fit_observed(&mdp.with_horizon(None)?, demos, &|d| {
        if let Ok(mut l) = line.try_lock() {
            l.message(&format!("birl: {d} of {total} PolicyWalk steps"));
        }
    })?;
    if let Ok(mut l) = line.lock() {
        l.finish();
    }
    let mean = out.reward.state_rewards().expect("a state reward");
    let draws: usize = out.chains.iter().map(|c| c.samples.len()).sum();
    let std: Vec<f64> = (0..n)
        .map(|s| {
            let var = out
                .chains
                .iter()
                .flat_map(|c| c.samples.iter())
                .map(|r| (r[s] - mean[s]).powi(2))
                .sum::<f64>()
                / draws as f64;
            var.sqrt()
        })
        .collect();
    let sum = |f: &dyn Fn(&apprentice::irl::birl::PolicyWalkChain) -> usize| -> usize {
        out.chains.iter().map(f).sum()
    };
    let steps = sum(&|c| c.steps);
    let mut d = BirlDiagnostics {
        steps,
        chains: b.chains,
        acceptance_rate: sum(&|c| c.accepted) as f64 / steps as f64,
        boundary_rejections: sum(&|c| c.boundary_rejections),
        policy_iterations: sum(&|c| c.policy_iterations),
        posterior_std: std,
        prior,
        grid_step: b.step,
        r_max: args.rmax,
        confidence: b.beta,
        rhat_threshold: RHAT_THRESHOLD,
        min_ess: MIN_ESS,
        convergence: None,
        termination: "not-converged",
    };
    match &out.diagnostics {
        Some(c) => {
            // The worst state of each diagnostic (first on ties).
            let worst_rhat = (0..n)
                .max_by(|&x, &y| c[x].rhat.total_cmp(&c[y].rhat).then(y.cmp(&x)))
                .expect("n ≥ 1");
            let worst_ess = (0..n)
                .min_by(|&x, &y| c[x].ess.total_cmp(&c[y].ess).then(x.cmp(&y)))
                .expect("n ≥ 1");
            let (rhat, ess) = (c[worst_rhat].rhat, c[worst_ess].ess);
            d.convergence = Some(ChainConvergence {
                ess: c.iter().map(|x| finite_or_null(x.ess)).collect(),
                split_rhat: c.iter().map(|x| finite_or_null(x.rhat)).collect(),
                mcse: c.iter().map(|x| finite_or_null(x.mcse)).collect(),
                split_rhat_max: finite_or_null(rhat),
                ess_min: ess,
            });
            if rhat <= RHAT_THRESHOLD && ess >= MIN_ESS {
                d.termination = "converged";
            }
            if rhat > RHAT_THRESHOLD {
                w.push(format!(
                    "birl: split-R̂ = {} at state {worst_rhat} exceeds {RHAT_THRESHOLD}: the chains (or the halves of a chain) disagree; run longer (--samples, --burn-in)",
                    if rhat.is_finite() { format!("{rhat:.4}") } else { "∞".into() }
                ));
            }
            if ess < MIN_ESS {
                w.push(format!(
                    "birl: effective sample size {ess:.1} at state {worst_ess} is below {MIN_ESS}, so the Monte-Carlo standard error of its posterior mean ({:.3e}) exceeds {MCSE_FRACTION} of its posterior standard deviation ({:.3e}); increase --samples or --chains",
                    c[worst_ess].mcse, c[worst_ess].sd
                ));
            }
        }
        None => {
            w.push(format!(
                "birl: {} draws per chain are too few for convergence diagnostics (at least 4); increase --samples",
                out.chains[0].samples.len()
            ));
        }
    }
    merge(diag, &d);
    if let Some(path) = &b.chain_out {
        // Under --strict a warning is the command's error: write nothing.
        if w.check().is_ok() {
            apprentice::io::write_output(path, |wr| {
                write_chains(wr, &out, &walk).map_err(|e| Error::Io {
                    context: format!("cannot write the chain to {}", path.display()),
                    source: e,
                })
            })?;
        }
    }
    let rows = mdp.expand_state_values(&mean);
    file.state_rewards = Some(mean);
    greedy(
        mdp,
        rows,
        Policy::Deterministic(out.chains[0].final_policy.clone()),
    )
}

/// Runs `mlirl` or `birl`; fills the reward document and returns the policy to evaluate.
/// Non-convergence (an MLIRL fit or restart at its iteration limit, EM without convergence, a
/// BIRL chain whose diagnostics fail) is pushed to `w`.
pub fn learn(
    mdp: &Mdp,
    args: &BayesCommand,
    demos: Option<&Demonstrations>,
    diag: &mut Map<String, Value>,
    file: &mut RewardFile,
    global: Global,
    w: &mut Warnings,
) -> apprentice::Result<Policy> {
    let b = &args.bayes;
    let demos = demos.ok_or_else(|| {
        Error::Unsupported("mlirl and birl learn from demonstrations: give --demos".into())
    })?;
    positive("--beta", b.beta)?;
    if b.intentions == 0 {
        return Err(Error::setting("--intentions", "must be at least 1"));
    }
    if b.restarts == 0 {
        return Err(Error::setting("--restarts", "must be at least 1"));
    }
    if b.samples == 0 {
        return Err(Error::setting("--samples", "must be at least 1"));
    }
    positive("--step", b.step)?;
    positive("--rmax", args.rmax)?;
    if args.method == IrlMethod::Birl {
        return birl(mdp, args, demos, diag, file, global, w);
    }
    let horizon = if b.discounted {
        if args.horizon.is_some() {
            return Err(Error::setting(
                "--discounted",
                "conflicts with --horizon (choose one model)",
            ));
        }
        Horizon::Discounted
    } else {
        match args.horizon {
            Some(0) => return Err(Error::setting("--horizon", "must be at least 1")),
            Some(t) => Horizon::Finite(t),
            None => Horizon::Auto,
        }
    };
    let settings = Mlirl::default()
        .with_beta(b.beta)
        .with_horizon(horizon)
        .with_restarts(b.restarts)
        .with_seed(b.seed)
        .with_l2(args.l2);
    demos.validate(mdp)?;
    let trajectories = trajectory_visits(demos);
    let all: Vec<_> = trajectories.iter().flatten().copied().collect();
    let problem = settings.problem(mdp, &all)?;
    if b.intentions > 1 && args.l2 != 0.0 {
        return Err(Error::setting(
            "--l2",
            "applies to --intentions 1 only (the EM M-step is unpenalised)",
        ));
    }
    let (theta, rewards, fallback) = if b.intentions == 1 {
        // --max-iterations bounds each L-BFGS run (as for maxent and mce).
        let limit = args.iterations;
        let settings = settings
            .clone()
            .with_optimiser(settings.optimiser.with_max_iterations(limit));
        settings.check_restarts_memory(problem.features().1)?;
        if global.progress {
            eprintln!(
                "mlirl: {} L-BFGS run(s) of at most {limit} iterations each, horizon {}",
                b.restarts,
                problem
                    .horizon()
                    .map_or("discounted".to_string(), |t| t.to_string())
            );
        }
        let fit = settings.fit(mdp, demos)?;
        let best = &fit.runs[fit.best_run].maximum;
        merge(
            diag,
            &MlirlDiagnostics {
                horizon: problem.horizon(),
                beta: b.beta,
                iterations: best.iterations,
                max_iterations: limit,
                evaluations: best.evaluations,
                gradient_norm: fit.gradient_norm,
                log_likelihood: fit.log_likelihood,
                penalised_objective: fit.penalised_objective,
                termination: best.termination.as_str(),
                restarts: fit
                    .runs
                    .iter()
                    .map(|r| MlirlRestart {
                        start: r.start.clone(),
                        log_likelihood: r.log_likelihood,
                        penalised_objective: r.maximum.value,
                        gradient_norm: r.maximum.gradient_norm,
                        iterations: r.maximum.iterations,
                        termination: r.maximum.termination.as_str(),
                    })
                    .collect(),
            },
        );
        let limited = |t: OptimTermination| {
            matches!(
                t,
                OptimTermination::MaxIterations | OptimTermination::MaxEvaluations
            )
        };
        if limited(best.termination) {
            w.push(format!(
                "mlirl: the best fit stopped at its {} limit ({} iterations) with gradient norm {:.3e}, not at the gradient tolerance",
                if best.termination == OptimTermination::MaxIterations { "iteration" } else { "evaluation" },
                best.iterations,
                fit.gradient_norm
            ));
        }
        let others = fit
            .runs
            .iter()
            .enumerate()
            .filter(|(i, r)| *i != fit.best_run && limited(r.maximum.termination))
            .count();
        if others > 0 {
            w.push(format!(
                "mlirl: {others} of the other {} restart(s) stopped at an iteration or evaluation limit",
                fit.runs.len() - 1
            ));
        }
        (
            fit.theta().to_vec(),
            fit.reward.row_rewards().to_vec(),
            fit.policy,
        )
    } else {
        let em = MlirlEm::new(b.intentions)
            .with_mlirl(settings)
            .with_seed(b.seed)
            .with_restarts(b.restarts)
            .with_max_iterations(args.iterations);
        if global.progress {
            eprintln!(
                "mlirl: EM over {} intentions, {} restart(s) of at most {} EM iterations",
                b.intentions, b.restarts, args.iterations
            );
        }
        let out = em.fit(mdp, ExpertData::Visits(&trajectories))?;
        let main = out.main_intention;
        let converged = out.termination == apprentice::irl::Termination::Converged;
        if !converged {
            w.push(format!(
                "mlirl: EM stopped at its limit of {} iterations (--max-iterations) before the log-likelihood stopped improving",
                args.iterations
            ));
        }
        let intentions = (0..b.intentions)
            .map(|k| Intention {
                prior: out.priors[k],
                weights: out.theta(k).to_vec(),
                rewards: out.intention_rewards[k].row_rewards().to_vec(),
            })
            .collect();
        merge(
            diag,
            &MlirlEmDiagnostics {
                horizon: problem.horizon(),
                beta: b.beta,
                iterations: out.iterations,
                max_iterations: args.iterations,
                converged,
                termination: out.termination.as_str(),
                gradient_norm: out.gradient_norm,
                log_likelihood: out.log_likelihood.clone(),
                restart_log_likelihoods: out.restart_log_likelihoods.clone(),
                responsibilities: out.responsibilities.clone(),
                main_intention: main,
                intentions,
            },
        );
        (
            out.theta(main).to_vec(),
            out.reward.row_rewards().to_vec(),
            out.policy,
        )
    };
    file.weights = Some(theta);
    file.rewards = Some(rewards.clone());
    greedy(mdp, rewards, fallback)
}

//! The probabilistic methods of `apprentice irl`: `mlirl` (maximum-likelihood IRL, with EM over
//! `--intentions K`) and `birl` (Bayesian IRL by PolicyWalk). Both learn from `--demos`.
//!
//! - `mlirl`: `R = θ·φ` (the model's features, lifted to rows; one-hot states without features),
//!   Boltzmann policy with `--beta`; finite horizon by default (`--horizon T`, else the model's
//!   horizon, else the longest demonstration), `--discounted` for the discounted fixed point;
//!   `--restarts` seeded starting points (K = 1) or EM restarts (K > 1). The written reward is
//!   `θ·φ` of the intention with the largest prior; every intention is in the diagnostics.
//! - `birl`: reward per state on the grid `(δℤ)^n ∩ [−R_max, R_max]^n` (`--step`, `--rmax`),
//!   `--prior`, confidence α = `--beta`, `--samples` after `--burn-in`; the written reward is the
//!   posterior mean.
//!
//! The written policy is the optimal policy of the learned reward, so the reported EVD is that of
//! THEORY §4.8.

use apprentice::demos::Demonstrations;
use apprentice::io::RewardFile;
use apprentice::irl::birl::{PolicyWalk, Prior};
use apprentice::irl::mlirl::{trajectory_visits, Horizon, Mlirl};
use apprentice::irl::mlirl_em::MlirlEm;
use apprentice::plan::PolicyIteration;
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};
use serde_json::{json, Map, Value};

use super::irl::{IrlArgs, IrlMethod};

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

/// Options of `irl mlirl` and `irl birl`.
#[derive(Debug, Args)]
pub struct BayesArgs {
    /// mlirl: fit the discounted Boltzmann fixed point instead of a finite horizon.
    #[arg(long)]
    pub discounted: bool,
    /// mlirl: number of intentions K (EM when K > 1, at most --iterations EM iterations).
    #[arg(long, default_value_t = 1)]
    pub intentions: usize,
    /// mlirl: Boltzmann β; birl: confidence α.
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
    /// Seed (birl chain; mlirl starting points).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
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

/// Runs `mlirl` or `birl`; fills the reward document and returns the policy to evaluate.
pub fn learn(
    mdp: &Mdp,
    args: &IrlArgs,
    demos: Option<&Demonstrations>,
    diag: &mut Map<String, Value>,
    file: &mut RewardFile,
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
        let walk = PolicyWalk::new()
            .with_confidence(b.beta)
            .with_r_max(args.rmax)
            .with_step(b.step)
            .with_prior(prior)
            .with_samples(b.samples)
            .with_burn_in(b.burn_in)
            .with_seed(b.seed);
        let out = walk.run_demos(&mdp.with_horizon(None)?, demos)?;
        let n = mdp.n_states();
        let std: Vec<f64> = (0..n)
            .map(|s| {
                let var = out
                    .samples
                    .iter()
                    .map(|r| (r[s] - out.mean[s]).powi(2))
                    .sum::<f64>()
                    / out.samples.len() as f64;
                var.sqrt()
            })
            .collect();
        diag.insert("steps".into(), json!(out.steps));
        diag.insert("acceptance_rate".into(), json!(out.acceptance_rate));
        diag.insert("boundary_rejections".into(), json!(out.boundary_rejections));
        diag.insert("policy_iterations".into(), json!(out.policy_iterations));
        diag.insert("posterior_std".into(), json!(std));
        diag.insert("prior".into(), json!(format!("{prior:?}")));
        diag.insert("grid_step".into(), json!(b.step));
        diag.insert("r_max".into(), json!(args.rmax));
        diag.insert("confidence".into(), json!(b.beta));
        file.state_rewards = Some(out.mean.clone());
        let rows = mdp.expand_state_values(&out.mean);
        return greedy(mdp, rows, Policy::Deterministic(out.final_policy));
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
    let settings = Mlirl::new()
        .with_beta(b.beta)
        .with_horizon(horizon)
        .with_restarts(b.restarts)
        .with_seed(b.seed)
        .with_l2(args.l2);
    demos.validate(mdp)?;
    let trajectories = trajectory_visits(demos);
    let all: Vec<_> = trajectories.iter().flatten().copied().collect();
    let problem = settings.problem(mdp, &all)?;
    diag.insert("horizon".into(), json!(problem.horizon()));
    diag.insert("beta".into(), json!(b.beta));
    if b.intentions > 1 && args.l2 != 0.0 {
        return Err(Error::setting(
            "--l2",
            "applies to --intentions 1 only (the EM M-step is unpenalised)",
        ));
    }
    let (theta, rewards, fallback) = if b.intentions == 1 {
        let fit = settings.fit(mdp, &all)?;
        let best = &fit.runs[fit.best_run].maximum;
        diag.insert("iterations".into(), json!(best.iterations));
        diag.insert("evaluations".into(), json!(best.evaluations));
        diag.insert("gradient_norm".into(), json!(fit.gradient_norm));
        diag.insert("log_likelihood".into(), json!(fit.log_likelihood));
        diag.insert("termination".into(), json!(best.termination.as_str()));
        diag.insert(
            "restarts".into(),
            json!(fit
                .runs
                .iter()
                .map(|r| json!({
                    "start": r.start,
                    "log_likelihood": r.maximum.value,
                    "gradient_norm": r.maximum.gradient_norm,
                    "iterations": r.maximum.iterations,
                    "termination": r.maximum.termination.as_str(),
                }))
                .collect::<Vec<_>>()),
        );
        let model = problem.model(&fit.theta)?;
        (fit.theta, fit.rewards, model.first_policy(mdp)?)
    } else {
        let em = MlirlEm::new(b.intentions)
            .with_mlirl(settings)
            .with_seed(b.seed)
            .with_restarts(b.restarts)
            .with_max_iterations(args.iterations);
        let out = em.fit(mdp, &trajectories)?;
        let main = (0..b.intentions)
            .max_by(|&x, &y| out.priors[x].total_cmp(&out.priors[y]).then(y.cmp(&x)))
            .expect("K ≥ 1");
        diag.insert("iterations".into(), json!(out.iterations));
        diag.insert("converged".into(), json!(out.converged));
        diag.insert("gradient_norm".into(), json!(out.gradient_norm));
        diag.insert("log_likelihood".into(), json!(out.log_likelihood));
        diag.insert(
            "restart_log_likelihoods".into(),
            json!(out.restart_log_likelihoods),
        );
        diag.insert("responsibilities".into(), json!(out.responsibilities));
        diag.insert("main_intention".into(), json!(main));
        diag.insert(
            "intentions".into(),
            json!((0..b.intentions)
                .map(|k| json!({
                    "prior": out.priors[k],
                    "weights": out.thetas[k],
                    "rewards": out.rewards[k],
                }))
                .collect::<Vec<_>>()),
        );
        let model = problem.model(&out.thetas[main])?;
        (
            out.thetas[main].clone(),
            out.rewards[main].clone(),
            model.first_policy(mdp)?,
        )
    };
    file.weights = Some(theta);
    file.rewards = Some(rewards.clone());
    greedy(mdp, rewards, fallback)
}

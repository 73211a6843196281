//! Levine et al.'s objectworld (docs/environments.md §2): expected value difference against the
//! number of demonstrations for every IRL method of [`METHODS`], mean ± standard error over
//! seeds. EVD is the mean over a uniform start of `V*_true(s) − V^π̂_true(s)`, `π̂` optimal for
//! the learned reward (hard learner); for behaviour cloning `π̂` is the empirical policy itself.
//!
//! Protocol: per seed an objectworld, its exactly optimal expert, `N` demonstrations of 8 steps
//! from uniform starts; the expert's 8-step feature expectations (γ = 0.9) are estimated from
//! them and the IRL methods learn on the 8-step model started from the demonstrations' start
//! states. A method that fails on an instance is recorded as missing with its error.

use serde_json::json;

use super::apprenticeship::LIKELIHOOD_L2;
use super::plot::{line_chart, Axes};
use super::{mean_json, mean_series, mean_table, Event, EventObserver, Figure, Section, Settings};
use crate::demos::{empirical_initial, empirical_policy, FeatureEstimator, Sampling, Unvisited};
use crate::envs::levine::Objectworld;
use crate::irl::abbeel_ng::AbbeelNg;
use crate::irl::mce::MaxCausalEntropy;
use crate::irl::mlirl::Mlirl;
use crate::irl::mwal::Mwal;
use crate::irl::ng_russell_trajectories::NgRussellTrajectories;
use crate::irl::reward_model::RewardModel;
use crate::mdp::{Mdp, Policy};
use crate::measure::metrics::{evd_of_policy, linear_rewards, ExpectedValueDifference};
use crate::plan::PolicyIteration;
use crate::Result;

/// An IRL method of the section (Bayesian IRL is not run here: PolicyWalk on 1024 per-state
/// rewards needs a policy-iteration run per accepted policy change, minutes per instance).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Ng–Russell from trajectories (LP over policies found so far).
    NgRussell,
    /// Abbeel–Ng projection.
    Projection,
    /// Abbeel–Ng max-margin.
    MaxMargin,
    /// MWAL.
    Mwal,
    /// MLIRL (β = 1, 8-step horizon, reward `θ·φ`, L2 penalty as in the apprenticeship section).
    Mlirl,
    /// MCE IRL (8-step horizon, reward `θ·φ`, same L2 penalty).
    Mce,
    /// Behaviour cloning (empirical policy; no reward): the reference.
    BehaviourCloning,
}

/// The methods, in legend order.
pub const METHODS: &[Method] = &[
    Method::NgRussell,
    Method::Projection,
    Method::MaxMargin,
    Method::Mwal,
    Method::Mlirl,
    Method::Mce,
    Method::BehaviourCloning,
];

impl Method {
    /// Name in tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            Method::NgRussell => "Ng–Russell (trajectories)",
            Method::Projection => "projection",
            Method::MaxMargin => "max-margin",
            Method::Mwal => "MWAL",
            Method::Mlirl => "MLIRL",
            Method::Mce => "MCE IRL",
            Method::BehaviourCloning => "behaviour cloning",
        }
    }

    /// The EVD of the method on one instance: `mdp` the true (discounted) world, `learn` the
    /// 8-step model from the demonstrations' starts, `mu` the estimated feature expectations.
    pub fn evd(
        self,
        mdp: &Mdp,
        learn: &Mdp,
        mu: &[f64],
        demos: &crate::demos::Demonstrations,
        rounds: usize,
    ) -> Result<f64> {
        let weights = match self {
            Method::NgRussell => NgRussellTrajectories::default()
                .with_max_iterations(rounds.min(20))
                .fit(learn, mu)?
                .reward
                .weights()
                .map(<[f64]>::to_vec),
            Method::Projection => AbbeelNg::projection()
                .with_max_iterations(rounds)
                .fit(learn, mu)?
                .reward
                .weights()
                .map(<[f64]>::to_vec),
            Method::MaxMargin => AbbeelNg::max_margin()
                .with_max_iterations(rounds)
                .fit(learn, mu)?
                .reward
                .weights()
                .map(<[f64]>::to_vec),
            Method::Mwal => Mwal::default()
                .with_max_iterations(rounds)
                .fit(learn, mu)?
                .reward
                .weights()
                .map(<[f64]>::to_vec),
            Method::Mlirl => Some(
                Mlirl::default()
                    .with_restarts(1)
                    .with_l2(LIKELIHOOD_L2)
                    .fit(learn, demos)?
                    .theta()
                    .to_vec(),
            ),
            Method::Mce => Some(
                MaxCausalEntropy::default()
                    .with_reward(RewardModel::Features)
                    .with_l2(LIKELIHOOD_L2)
                    .fit(learn, demos)?
                    .theta()
                    .to_vec(),
            ),
            Method::BehaviourCloning => {
                let p = empirical_policy(mdp, demos, &Unvisited::Uniform)?;
                return Ok(evd_of_policy(mdp, &p)?.uniform_start_value());
            }
        };
        let weights = weights.expect("these methods learn a linear reward");
        Ok(ExpectedValueDifference::hard()
            .compute(mdp, &linear_rewards(mdp, &weights)?)?
            .uniform_start_value())
    }
}

/// Settings of the experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// Grid side (default 32).
    pub size: usize,
    /// Seeds `0..seeds` (default 8).
    pub seeds: u64,
    /// Numbers of demonstrations (default 4, 8, …, 128).
    pub sizes: Vec<usize>,
    /// Demonstration length (default 8).
    pub length: usize,
    /// IRL rounds (default 30).
    pub rounds: usize,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            size: 32,
            seeds: 8,
            sizes: vec![4, 8, 16, 32, 64, 128],
            length: 8,
            rounds: 30,
        }
    }
}

/// `evd[method][size][seed]` (NaN where the method failed) and the failures' messages.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Outcome {
    /// EVD per method, size and seed.
    pub evd: Vec<Vec<Vec<f64>>>,
    /// `(method, N, seed, error)` of failed runs.
    pub failures: Vec<(String, usize, u64, String)>,
}

/// Runs the experiment; `step` is told each finished seed.
pub fn run(exp: &Experiment, step: &mut dyn FnMut(&str)) -> Result<Outcome> {
    let mut out = Outcome {
        evd: vec![vec![Vec::new(); exp.sizes.len()]; METHODS.len()],
        failures: Vec::new(),
    };
    for seed in 0..exp.seeds {
        let world = Objectworld::new().size(exp.size).seed(seed).build()?;
        let mdp = world.mdp;
        let features = mdp
            .features()
            .ok_or_else(|| crate::Error::Unsupported("the objectworld has no features".into()))?
            .clone();
        let expert = Policy::Deterministic(PolicyIteration::default().solve(&mdp)?.policy);
        for (j, &n) in exp.sizes.iter().enumerate() {
            let demos = Sampling::new(n, exp.length)
                .with_seed(7919 * seed + n as u64)
                .sample(&mdp, &expert)?;
            let mu = FeatureEstimator::new(mdp.discount())
                .with_horizon(exp.length)
                .estimate(&mdp, &demos, &features)?
                .mean;
            let learn = mdp
                .with_horizon(Some(exp.length))?
                .with_initial(empirical_initial(&mdp, &demos)?)?;
            for (i, m) in METHODS.iter().enumerate() {
                match m.evd(&mdp, &learn, &mu, &demos, exp.rounds) {
                    Ok(v) => out.evd[i][j].push(v),
                    Err(e) => {
                        out.evd[i][j].push(f64::NAN);
                        out.failures.push((m.name().into(), n, seed, e.to_string()));
                    }
                }
            }
        }
        step(&format!("objectworld: seed {} of {}", seed + 1, exp.seeds));
    }
    Ok(out)
}

/// The report section.
pub fn section(settings: &Settings, observer: &mut EventObserver<'_>) -> Result<Section> {
    let exp = if settings.quick {
        Experiment {
            size: 16,
            seeds: 2,
            sizes: vec![8, 32, 128],
            rounds: 20,
            ..Default::default()
        }
    } else {
        Experiment::default()
    };
    let out = run(&exp, &mut |s| observer(Event::Step(s)))?;
    let names: Vec<&str> = METHODS.iter().map(|m| m.name()).collect();
    let series = mean_series(&names, &exp.sizes, &out.evd);
    let svg = line_chart(
        &Axes {
            title: format!("Objectworld {0}×{0}: expected value difference", exp.size),
            x_label: "demonstrations N (8 steps each)".into(),
            y_label: "EVD (uniform start)".into(),
            log_x: true,
            log_y: false,
            legend_top: true,
        },
        &series,
    )?;
    let failures = if out.failures.is_empty() {
        "Every method ran on every instance.".to_string()
    } else {
        let mut s = format!(
            "{} runs failed and are left out of the means:\n\n",
            out.failures.len()
        );
        for (m, n, seed, e) in out.failures.iter().take(10) {
            s.push_str(&format!("- {m}, N = {n}, seed {seed}: {e}\n"));
        }
        s
    };
    let markdown = format!(
        "**Setup.** docs/environments.md §2: {n}×{n} objectworld (q = 0.05, 2 outer and 2 inner \
         colours, determinism 0.7, γ = 0.9, discrete distance features), optimal expert, N \
         demonstrations of {len} steps from uniform starts, {seeds} seeds, at most {rounds} IRL \
         rounds. EVD = mean over a uniform start of V*(s) − V^π̂(s) under the true reward, π̂ optimal \
         for the learned linear reward; behaviour cloning's π̂ is its empirical policy (uniform where \
         no data). Methods: {methods}. MLIRL and MCE IRL use a small L2 penalty (as in the \
         apprenticeship section); Bayesian IRL is not run here (PolicyWalk over one reward per \
         state needs a policy-iteration run per accepted policy change: minutes per \
         instance).\n\n{t}\n![objectworld EVD](objectworld.svg)\n\n{failures}\n\n\
         **Reading.** These methods learn a linear reward that makes the expert's (estimated, \
         8-step) feature expectations attainable; nothing forces it to be the true reward, so \
         the EVD of its optimal policy need not fall with N, and curves are not smoothed. MWAL \
         keeps its weights on the simplex (w ≥ 0): a non-negative combination of the distance \
         indicators cannot express the objectworld's −10 region, which is why its EVD stays \
         flat. Behaviour cloning improves steadily with coverage of the {states} states.\n",
        n = exp.size,
        states = exp.size * exp.size,
        len = exp.length,
        seeds = exp.seeds,
        rounds = exp.rounds,
        methods = names.join(", "),
        t = mean_table("N demonstrations", &names, &exp.sizes, &out.evd),
    );
    let methods = mean_json(&names, &out.evd);
    Ok(Section {
        key: "objectworld",
        title: "Levine objectworld: EVD against the number of demonstrations".into(),
        markdown,
        json: json!({
            "setup": {"size": exp.size, "seeds": exp.seeds, "sizes": exp.sizes,
                      "length": exp.length, "rounds": exp.rounds},
            "evd": methods,
            "failures": out.failures.iter().map(|f| json!({"method": f.0, "n": f.1, "seed": f.2, "error": f.3})).collect::<Vec<_>>(),
        }),
        figures: vec![Figure {
            file: "objectworld.svg".into(),
            svg,
        }],
    })
}

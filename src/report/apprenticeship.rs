//! Apprenticeship learning on the 16×16 macro-cell gridworld (docs/environments.md §1; Abbeel & Ng
//! 2004, the seed report's Fig. 4.2): normalised performance (expert = 1, uniform random = 0)
//! against the number of expert trajectories, mean ± standard error over seeds, for every
//! method of [`METHODS`]; the true reward beside the learned rewards as heat maps.
//!
//! Protocol (shared with `benches/irl_gridworld.rs` through [`run`]): per seed the world, its
//! exactly optimal expert and `N` demonstrations of 20 steps from uniform starts; the expert's
//! 20-step feature expectations are estimated from the demonstrations; IRL methods learn
//! against the demonstrations' own start states; every learned policy (or per-episode mixture)
//! is evaluated exactly on the discounted return (γ = 0.99) from the uniform start and on the
//! 20-step return of the demonstrations' episodes.

use serde_json::json;

use super::plot::{heat_maps, line_chart, Axes, HeatPanel};
use super::{
    mean_json, mean_series, mean_table, nums, Event, EventObserver, Figure, Section, Settings,
};
use crate::demos::{
    empirical_initial, empirical_policy, Demonstrations, FeatureEstimator, Sampling, Unvisited,
};
use crate::envs::macro_gridworld::{MacroGridworld, MacroWorld};
use crate::irl::abbeel_ng::AbbeelNg;
use crate::irl::mce::MaxCausalEntropy;
use crate::irl::mlirl::Mlirl;
use crate::irl::mwal::Mwal;
use crate::irl::reward_model::RewardModel;
use crate::mdp::{FeatureMap, Mdp, Policy};
use crate::measure::metrics::policy_values;
use crate::plan::PolicyIteration;
use crate::Result;

/// A learning method of the section. A new method (MLIRL, MCE IRL, ...) is one more variant,
/// one arm of [`Method::learn`] and one entry of [`METHODS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Abbeel–Ng feature matching, projection variant.
    Projection,
    /// Abbeel–Ng feature matching, max-margin (SOCP) variant.
    MaxMargin,
    /// Syed & Schapire's MWAL.
    Mwal,
    /// Maximum-likelihood IRL (Babeş-Vroman et al. 2011): Boltzmann likelihood (β = 1) of the
    /// 20-step demonstrations, reward `θ·φ`, L2 penalty [`LIKELIHOOD_L2`], one L-BFGS run.
    Mlirl,
    /// Maximum-causal-entropy IRL (Ziebart et al. 2010), finite horizon 20, reward `θ·φ`, L2
    /// penalty [`LIKELIHOOD_L2`].
    Mce,
    /// Behaviour cloning: the count-based empirical policy of the demonstrations (uniform in
    /// unvisited states).
    BehaviourCloning,
}

/// L2 penalty of MLIRL and MCE IRL in the report. With a deterministic expert and sampled
/// counts neither likelihood has a finite maximiser (θ grows until the optimiser's limits);
/// a small penalty makes the fit well posed without visibly biasing it.
pub const LIKELIHOOD_L2: f64 = 1e-3;

/// The methods of the curve, in legend order.
pub const METHODS: &[Method] = &[
    Method::Projection,
    Method::MaxMargin,
    Method::Mwal,
    Method::Mlirl,
    Method::Mce,
    Method::BehaviourCloning,
];

/// What one learning run hands back: a per-episode mixture of policies (one component with
/// weight 1 for a single policy) and, for reward-learning methods, the learned state reward.
#[derive(Debug, Clone, PartialEq)]
pub struct Learned {
    /// `(weight, policy)` components; weights sum to 1.
    pub components: Vec<(f64, Policy)>,
    /// Learned reward per state (`w·φ(s)`), if the method learns one.
    pub state_reward: Option<Vec<f64>>,
}

/// The data of one (seed, N) cell of the experiment.
#[derive(Debug, Clone)]
pub struct Task {
    /// The world (horizon 20), with its true reward.
    pub mdp: Mdp,
    /// The same world with the demonstrations' empirical start distribution.
    pub learn: Mdp,
    /// The world's state features.
    pub features: FeatureMap,
    /// The demonstrations.
    pub demos: Demonstrations,
    /// Estimated 20-step feature expectations of the expert.
    pub expert_features: Vec<f64>,
}

impl Method {
    /// Name in tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            Method::Projection => "projection",
            Method::MaxMargin => "max-margin",
            Method::Mwal => "MWAL",
            Method::Mlirl => "MLIRL",
            Method::Mce => "MCE IRL",
            Method::BehaviourCloning => "behaviour cloning",
        }
    }

    /// Learns from the task with at most `rounds` IRL rounds.
    pub fn learn(self, task: &Task, rounds: usize) -> Result<Learned> {
        let mixture = |m: &crate::irl::apprenticeship::Mixture| -> Vec<(f64, Policy)> {
            m.weights
                .iter()
                .copied()
                .zip(m.policies.iter().cloned())
                .collect()
        };
        Ok(match self {
            Method::Projection | Method::MaxMargin => {
                let an = if self == Method::Projection {
                    AbbeelNg::projection()
                } else {
                    AbbeelNg::max_margin()
                };
                let out = an
                    .with_max_iterations(rounds)
                    .fit(&task.learn, &task.expert_features)?;
                Learned {
                    components: mixture(&out.mixture),
                    state_reward: Some(task.features.linear(linear_weights(&out.reward))),
                }
            }
            Method::Mwal => {
                let out = Mwal::default()
                    .with_max_iterations(rounds)
                    .fit(&task.learn, &task.expert_features)?;
                Learned {
                    components: mixture(&out.mixture),
                    state_reward: Some(task.features.linear(linear_weights(&out.reward))),
                }
            }
            Method::Mlirl | Method::Mce => {
                let theta = if self == Method::Mce {
                    MaxCausalEntropy::default()
                        .with_reward(RewardModel::Features)
                        .with_l2(LIKELIHOOD_L2)
                        .fit(&task.mdp, &task.demos)?
                        .theta()
                        .to_vec()
                } else {
                    Mlirl::default()
                        .with_restarts(1)
                        .with_l2(LIKELIHOOD_L2)
                        .fit(&task.learn, &task.demos)?
                        .theta()
                        .to_vec()
                };
                // The learned reward's optimal stationary policy on the discounted world (the
                // EVD convention of docs/theory.md §4.8).
                let reward = task.features.linear(&theta);
                let planning = task.mdp.with_horizon(None)?.with_state_rewards(&reward)?;
                let policy = PolicyIteration::default().solve(&planning)?.policy;
                Learned {
                    components: vec![(1.0, Policy::Deterministic(policy))],
                    state_reward: Some(reward),
                }
            }
            Method::BehaviourCloning => Learned {
                components: vec![(
                    1.0,
                    empirical_policy(&task.mdp, &task.demos, &Unvisited::Uniform)?,
                )],
                state_reward: None,
            },
        })
    }
}

/// The weights of a reward the apprenticeship methods learn (always linear).
fn linear_weights(r: &crate::irl::LearnedReward) -> &[f64] {
    r.weights()
        .expect("the apprenticeship methods learn a linear reward")
}

/// Settings of the experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// World seeds `0..seeds` (default 10).
    pub seeds: u64,
    /// Numbers of expert trajectories (default 1, 2, 4, …, 64).
    pub sizes: Vec<usize>,
    /// IRL rounds per run (default 100).
    pub rounds: usize,
    /// The methods (default [`METHODS`]).
    pub methods: Vec<Method>,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            seeds: 10,
            sizes: vec![1, 2, 4, 8, 16, 32, 64],
            rounds: 100,
            methods: METHODS.to_vec(),
        }
    }
}

/// Per-seed normalised performances: `perf[method][size][seed]`, on the discounted objective
/// and on the 20-step objective; and the learned rewards of seed 0 at the largest size.
#[derive(Debug, Clone)]
pub struct Curves {
    /// Discounted return (γ = 0.99, uniform start), normalised.
    pub discounted: Vec<Vec<Vec<f64>>>,
    /// 20-step discounted return, normalised.
    pub episode: Vec<Vec<Vec<f64>>>,
    /// Seed 0's world.
    pub world: Option<MacroWorld>,
    /// Seed 0's learned state rewards at the largest size, per method (`None` for BC).
    pub rewards: Vec<Option<Vec<f64>>>,
}

fn value(mdp: &Mdp, components: &[(f64, Policy)]) -> Result<f64> {
    // A per-episode mixture's value is the convex combination of its components' values.
    components
        .iter()
        .map(|(w, p)| Ok(w * policy_values(mdp, p)?.objective(mdp)))
        .sum()
}

/// Runs the experiment; `step` is told each finished seed.
pub fn run(exp: &Experiment, step: &mut dyn FnMut(&str)) -> Result<Curves> {
    let (m, k) = (exp.methods.len(), exp.sizes.len());
    let mut curves = Curves {
        discounted: vec![vec![Vec::new(); k]; m],
        episode: vec![vec![Vec::new(); k]; m],
        world: None,
        rewards: vec![None; m],
    };
    for seed in 0..exp.seeds {
        let world = MacroGridworld::new().seed(seed).build()?;
        let mdp = world.mdp.clone();
        let features = mdp
            .features()
            .ok_or_else(|| crate::Error::Unsupported("the macro gridworld has no features".into()))?
            .clone();
        let expert = Policy::Deterministic(PolicyIteration::default().solve(&mdp)?.policy);
        // Evaluation model: the same world without the episode cut, the discounted return the
        // expert is optimal for.
        let eval = mdp.with_horizon(None)?;
        let uniform = Policy::uniform(&mdp);
        let ends = |model: &Mdp| -> Result<(f64, f64)> {
            Ok((
                policy_values(model, &expert)?.objective(model),
                policy_values(model, &uniform)?.objective(model),
            ))
        };
        let (je, ju) = ends(&eval)?;
        let (je20, ju20) = ends(&mdp)?;
        for (j, &n) in exp.sizes.iter().enumerate() {
            let demos = Sampling::new(n, 20)
                .with_seed(1000 * seed + n as u64)
                .sample(&mdp, &expert)?;
            let expert_features = FeatureEstimator::new(mdp.discount())
                .with_horizon(20)
                .estimate(&mdp, &demos, &features)?
                .mean;
            let learn = mdp.with_initial(empirical_initial(&mdp, &demos)?)?;
            let task = Task {
                mdp: mdp.clone(),
                learn,
                features: features.clone(),
                demos,
                expert_features,
            };
            for (i, method) in exp.methods.iter().enumerate() {
                let learned = method.learn(&task, exp.rounds)?;
                let v = value(&eval, &learned.components)?;
                curves.discounted[i][j].push((v - ju) / (je - ju));
                let v20 = value(&mdp, &learned.components)?;
                curves.episode[i][j].push((v20 - ju20) / (je20 - ju20));
                if seed == 0 && j + 1 == k {
                    curves.rewards[i] = learned.state_reward;
                }
            }
        }
        if seed == 0 {
            curves.world = Some(world);
        }
        step(&format!(
            "apprenticeship: seed {} of {}",
            seed + 1,
            exp.seeds
        ));
    }
    Ok(curves)
}

/// The curve as a Markdown table (`mean ± s.e.` per method and size).
pub fn markdown_table(exp: &Experiment, perf: &[Vec<Vec<f64>>]) -> String {
    let names: Vec<&str> = exp.methods.iter().map(|m| m.name()).collect();
    mean_table("N trajectories", &names, &exp.sizes, perf)
}

/// The report section.
pub fn section(settings: &Settings, observer: &mut EventObserver<'_>) -> Result<Section> {
    let exp = if settings.quick {
        Experiment {
            seeds: 2,
            sizes: vec![1, 4, 16, 64],
            rounds: 40,
            ..Default::default()
        }
    } else {
        Experiment::default()
    };
    let curves = run(&exp, &mut |s| observer(Event::Step(s)))?;
    let names: Vec<&str> = exp.methods.iter().map(|m| m.name()).collect();
    let summary = |perf: &[Vec<Vec<f64>>]| mean_json(&names, perf);
    let series = |perf: &[Vec<Vec<f64>>]| mean_series(&names, &exp.sizes, perf);
    let axes = Axes {
        title: "Macro gridworld 16×16: normalised performance (discounted return)".into(),
        x_label: "expert trajectories N (20 steps each)".into(),
        y_label: "normalised performance (expert 1, random 0)".into(),
        log_x: true,
        log_y: false,
        legend_top: false,
    };
    let mut figures = vec![Figure {
        file: "apprenticeship.svg".into(),
        svg: line_chart(&axes, &series(&curves.discounted))?,
    }];
    let axes20 = Axes {
        title: "Macro gridworld 16×16: normalised 20-step return".into(),
        ..axes.clone()
    };
    figures.push(Figure {
        file: "apprenticeship-20-step.svg".into(),
        svg: line_chart(&axes20, &series(&curves.episode))?,
    });
    let mut heat = Vec::new();
    let mut heat_json = serde_json::Map::new();
    if let Some(world) = &curves.world {
        heat.push(HeatPanel {
            label: "true R*".into(),
            side: world.grid.width,
            values: world.state_rewards.clone(),
        });
        heat_json.insert("true".into(), nums(&world.state_rewards));
        for (m, r) in exp.methods.iter().zip(&curves.rewards) {
            if let Some(r) = r {
                heat.push(HeatPanel {
                    label: format!("{} w·φ", m.name()),
                    side: world.grid.width,
                    values: r.clone(),
                });
                heat_json.insert(m.name().into(), nums(r));
            }
        }
        figures.push(Figure {
            file: "apprenticeship-rewards.svg".into(),
            svg: heat_maps(
                &format!(
                    "True reward and learned rewards (seed 0, N = {})",
                    exp.sizes.last().copied().unwrap_or(0)
                ),
                &heat,
            )?,
        });
    }
    let markdown = format!(
        "**Setup.** docs/environments.md §1: 16×16 grid, 64 macro-cells of 2×2, one-hot macro-cell \
         features, sparse true reward `w_i = u_i^8` (‖w*‖₁ = 1), moves fail with probability 0.3, \
         γ = 0.99. The expert is exactly optimal; N demonstrations of 20 steps from uniform starts; \
         IRL learns against the demonstrations' start states with at most {rounds} rounds. Methods: \
         {methods}. Behaviour cloning is the count-based empirical policy (uniform where no data). \
         Mean ± standard error over {seeds} seeds; learned policies (per-episode mixtures for \
         the IRL methods) evaluated exactly.\n\n\
         Normalised performance on the discounted return (γ = 0.99, uniform start):\n\n{t1}\n\
         ![normalised performance](apprenticeship.svg)\n\n\
         On the 20-step return of the demonstrations' episodes:\n\n{t2}\n\
         ![20-step return](apprenticeship-20-step.svg)\n\n\
         **Rewards.** The true reward beside the rewards `w·φ` learned by the reward-learning \
         methods (seed 0, largest N; each panel on its own colour scale, range in its caption). \
         Feature matching recovers *a* reward whose optimal policies match the expert's feature \
         expectations, not R* itself. MWAL's weights live on the simplex and stay close to \
         uniform over its rounds (see the range in its caption): its panel shows small relative \
         differences. MLIRL and MCE IRL fit `θ` with a small L2 penalty ({l2}); their panels \
         are the rewards whose optimal policies were evaluated.\n\n![rewards](apprenticeship-rewards.svg)\n\n\
         **Reading.** The seed's claim is that IRL methods reach expert level from far fewer \
         trajectories than behaviour cloning: compare the columns at small N. Curves are not \
         smoothed; non-monotone steps at small N are seeds whose demonstrations miss the best \
         macro-cell.\n",
        rounds = exp.rounds,
        l2 = LIKELIHOOD_L2,
        methods = names.join(", "),
        seeds = exp.seeds,
        t1 = markdown_table(&exp, &curves.discounted),
        t2 = markdown_table(&exp, &curves.episode),
    );
    Ok(Section {
        key: "apprenticeship",
        title: "Apprenticeship learning on the macro-cell gridworld".into(),
        markdown,
        json: json!({
            "setup": {"world": "macro-gridworld 16x16, b = 2, fail 0.3, gamma 0.99",
                      "trajectory_length": 20, "seeds": exp.seeds, "rounds": exp.rounds,
                      "sizes": exp.sizes},
            "discounted": summary(&curves.discounted),
            "episode_20_step": summary(&curves.episode),
            "rewards": serde_json::Value::Object(heat_json),
        }),
        figures,
    })
}

//! One exact DAgger iteration on the 32×32 navigation maze (T = 200): prints the time per
//! iteration (`cargo bench --bench imitation`). Timings are reported, never asserted.
//!
//! `cargo bench --bench imitation -- navigation` prints instead the navigation tables of
//! `docs/navigation.md`: shortest path, behaviour cloning and DAgger on the mazes of
//! docs/environments.md §5 at equal numbers of expert queries (`label_budget`: one query per visited
//! state, episodes ending at the goal, a provable cycle or 1000 steps), mean ± standard error
//! over data seeds (exact `J` and exact success probabilities; only the training data are
//! sampled); `-- navigation sensitivity` adds the other DAgger rules of the doc, and
//! `-- navigation memo` uses memoised queries (`LabelCost::PerDistinctState`: a query at a state
//! already labelled in the run is free, for BC and DAgger alike) instead of per-visit charging.
//! The learner (the same for BC and DAgger) is the tabular majority vote, uniform where a state
//! has no label, unless `-- navigation nearest` (the nearest labelled state along the maze's
//! corridors, same heading: `NavigationTask::corridor_metric`), `-- navigation position` (the
//! nearest labelled state in the plane, same heading: `NavigationTask::position_metric`) or
//! `-- navigation fixed` (action 0, forward, where a state has no label), or
//! `-- navigation smoothed` (label smoothing ε = 0.1 for both, as in the THOR report).
//! `small` restricts any of these to the 8 × 8 maze.
//!
//! Both wall-clock time and the thread's own CPU time (Linux `/proc/thread-self/schedstat`,
//! when available) are printed: on a machine shared with other jobs the wall clock includes
//! waiting for a core, the CPU time does not (it still includes cache and memory contention).

use std::time::Instant;

use apprentice::envs::navigation::{Navigation, NavigationTask};
use apprentice::imitate::common::LabelCost;
use apprentice::imitate::problem::ObservationMap;
use apprentice::imitate::{
    BehaviourCloning, BetaSchedule, Dagger, Data, DataAggregation, DeterministicExpert,
    ImitationProblem, LinearLoss, ObservationPolicy, PolicyLearner, TabularClassifier, Unlabelled,
};
use apprentice::{Mdp, Policy};

/// Seconds this thread has run on a CPU, if the kernel tells.
fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn main() {
    if std::env::args().any(|a| a == "navigation") {
        let main = [Protocol {
            rounds: 4,
            beta: BetaSchedule::FirstOnly,
            name: "N = 4, β₁ = 1 then 0",
        }];
        let sensitivity = [
            Protocol {
                rounds: 2,
                beta: BetaSchedule::FirstOnly,
                name: "N = 2, β₁ = 1 then 0",
            },
            Protocol {
                rounds: 8,
                beta: BetaSchedule::FirstOnly,
                name: "N = 8, β₁ = 1 then 0",
            },
            Protocol {
                rounds: 16,
                beta: BetaSchedule::FirstOnly,
                name: "N = 16, β₁ = 1 then 0",
            },
            Protocol {
                rounds: 4,
                beta: BetaSchedule::Exponential { p: 0.5 },
                name: "N = 4, β_i = 0.5^(i−1)",
            },
        ];
        let all: Vec<&Protocol> = main.iter().chain(&sensitivity).collect();
        let which: &[&Protocol] = if std::env::args().any(|a| a == "sensitivity") {
            &all
        } else {
            &all[..1]
        };
        let cost = if std::env::args().any(|a| a == "memo") {
            LabelCost::PerDistinctState
        } else {
            LabelCost::PerVisit
        };
        let arg = |name: &str| std::env::args().any(|a| a == name);
        let learner = if arg("nearest") {
            Learner::Corridor
        } else if arg("position") {
            Learner::Position
        } else if arg("fixed") {
            Learner::Fixed
        } else if arg("smoothed") {
            Learner::Smoothed
        } else {
            Learner::Uniform
        };
        let small_only = arg("small");
        navigation_table(
            8,
            &[100, 200, 400, 800, 1600, 3200],
            10,
            which,
            cost,
            learner,
        );
        if !small_only {
            navigation_table(32, &[1000, 4000, 16000, 64000], 5, which, cost, learner);
        }
        return;
    }
    let task = Navigation::new().size(32).horizon(200).build().unwrap();
    let problem = ImitationProblem::new(&task.mdp, Some(200)).unwrap();
    let expert = DeterministicExpert(task.expert.clone());
    println!(
        "navigation 32×32: {} states, T = {}",
        task.mdp.n_states(),
        problem.horizon()
    );
    // Best of 7 runs of N iterations (after a warm-up); the per-run setup (expert table, the
    // expert's J and u by one backward DP) is amortised in `time(N)/N` and removed in the
    // marginal `(time(20) − time(10))/10`.
    let time = |iterations: usize| {
        let dagger = Dagger::default().with_max_iterations(iterations);
        let _ = dagger
            .run(&problem, &expert, &mut DataAggregation::default())
            .unwrap();
        let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..7 {
            let c0 = cpu_seconds();
            let start = Instant::now();
            let out = dagger
                .run(&problem, &expert, &mut DataAggregation::default())
                .unwrap();
            wall = wall.min(start.elapsed().as_secs_f64());
            if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
                cpu = cpu.min(b - a);
            }
            std::hint::black_box(out);
        }
        (wall, cpu)
    };
    let (ten, twenty) = (time(10), time(20));
    println!(
        "dagger exact, wall clock: {:.2} ms per iteration over 10 iterations (setup included), \
         {:.2} ms marginal per iteration",
        ten.0 * 1e2,
        (twenty.0 - ten.0) * 1e2
    );
    if ten.1.is_finite() {
        println!(
            "dagger exact, thread CPU time: {:.2} ms per iteration over 10 iterations (setup \
             included), {:.2} ms marginal per iteration",
            ten.1 * 1e2,
            (twenty.1 - ten.1) * 1e2
        );
    }
}

/// `Pr(the goal is reached in fewer than 500 steps) = Σ_{goal states} d^{499}(s)` under a
/// stationary policy (forward recursion with the model's successor lists).
fn success(mdp: &Mdp, policy: &Policy, goal: &[usize]) -> f64 {
    let mut d = mdp.initial().to_vec();
    for _ in 0..499 {
        let mut next = vec![0.0; d.len()];
        for (s, &ds) in d.iter().enumerate() {
            if ds > 0.0 {
                policy.for_each_action(mdp, s, |row, p| {
                    let (ns, ps) = mdp.successors(row);
                    for (&j, &q) in ns.iter().zip(ps) {
                        next[j as usize] += ds * p * q;
                    }
                });
            }
        }
        d = next;
    }
    goal.iter().map(|&s| d[s]).sum()
}

/// `mean ± standard error` of a sample.
fn mean_se(x: &[f64]) -> String {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    format!("{m:.1} ± {:.1}", (var / n).sqrt())
}

/// The DAgger protocol of the tables, the same rule for every budget: `N = 4` rounds of
/// `B/4` expert queries, `β₁ = 1` then 0 (`schedule`, `rounds` overridable for the
/// sensitivity lines), Follow-the-Leader.
struct Protocol {
    rounds: usize,
    beta: BetaSchedule,
    name: &'static str,
}

/// The learner of both BC and DAgger.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Learner {
    /// Majority vote, uniform where a state has no label (the crate's default).
    Uniform,
    /// Majority vote, the nearest labelled state along the corridors (same heading) elsewhere.
    Corridor,
    /// Majority vote, the nearest labelled state in the plane (same heading) elsewhere.
    Position,
    /// Majority vote, action 0 (forward) where a state has no label.
    Fixed,
    /// Label smoothing as in the THOR report, ε = 0.1 (the conventional value, fixed before
    /// measuring): BC's log-loss classifier on labels smoothed to `(1 − ε)·y + ε/K`, DAgger's
    /// leader played as `(1 − ε)·leader + ε·uniform` (the same policy on the same data, since
    /// the expert is deterministic); uniform where a state has no label.
    Smoothed,
}

/// Label smoothing `ε` of [`Learner::Smoothed`].
const SMOOTHING: f64 = 0.1;

/// Follow-the-Leader played with label smoothing: `(1 − ε)·π_FTL + ε·uniform` (plain FTL at
/// `ε = 0`), the online counterpart of BC's smoothed classifier.
#[derive(Debug, Clone)]
struct SmoothedLeader {
    leader: DataAggregation,
    smoothing: f64,
}

impl PolicyLearner for SmoothedLeader {
    fn name(&self) -> &'static str {
        "smoothed ftl"
    }
    fn reset(&mut self, map: &ObservationMap) -> apprentice::Result<()> {
        self.leader.reset(map)
    }
    fn current(&self) -> apprentice::Result<ObservationPolicy> {
        let p = self.leader.current()?;
        if self.smoothing == 0.0 {
            return Ok(p);
        }
        let u = ObservationPolicy::uniform(p.map());
        ObservationPolicy::mixture(&[p, u], &[1.0 - self.smoothing, self.smoothing])
    }
    fn update(&mut self, loss: &LinearLoss) -> apprentice::Result<()> {
        self.leader.update(loss)
    }
}

impl Learner {
    /// BC's classifier and DAgger's Follow-the-Leader, the same learner.
    fn build(
        self,
        task: &NavigationTask,
        problem: &ImitationProblem,
    ) -> (TabularClassifier, SmoothedLeader) {
        let majority = TabularClassifier::majority();
        let plain = |leader| SmoothedLeader {
            leader,
            smoothing: 0.0,
        };
        let (classifier, leader) = match self {
            Learner::Uniform => (majority, DataAggregation::default()),
            Learner::Corridor | Learner::Position => {
                let nn = if self == Learner::Corridor {
                    task.corridor_metric().unwrap()
                } else {
                    task.position_metric().unwrap()
                };
                (
                    majority.with_nearest(nn.clone()),
                    DataAggregation::default().with_nearest(nn),
                )
            }
            Learner::Fixed => {
                let map = problem.observations();
                let forward = vec![0u32; map.n_observations()];
                (
                    majority.with_unlabelled(Unlabelled::Action(0)),
                    DataAggregation::default()
                        .with_initial(ObservationPolicy::deterministic(map, &forward).unwrap()),
                )
            }
            Learner::Smoothed => {
                return (
                    TabularClassifier::log_loss(SMOOTHING),
                    SmoothedLeader {
                        leader: DataAggregation::default(),
                        smoothing: SMOOTHING,
                    },
                )
            }
        };
        (classifier, plain(leader))
    }
}

/// One table: maze `size` × `size` (seed 3, horizon 1000); for each label budget `B` (expert
/// queries), BC and DAgger with `label_budget = B` (episodes end at the goal, at a provable
/// cycle or at 1000 steps; the last one truncated), over data seeds `0..seeds`.
fn navigation_table(
    size: usize,
    budgets: &[usize],
    seeds: u64,
    protocols: &[&Protocol],
    cost: LabelCost,
    learner: Learner,
) {
    let start = Instant::now();
    let task = Navigation::new()
        .size(size)
        .seed(3)
        .horizon(1000)
        .build()
        .unwrap();
    let problem = ImitationProblem::new(&task.mdp, None).unwrap();
    let expert = DeterministicExpert(task.expert.clone());
    let goal: Vec<usize> = (0..4).map(|h| task.state(task.goal, h)).collect();
    let shortest = Policy::Deterministic(task.expert.clone());
    let (classifier, ftl) = learner.build(&task, &problem);
    println!(
        "\nmaze {size}×{size} (seed 3), {} states, {cost:?}, learner {learner:?}; shortest path: \
         length {:.2}, success {:.1} %",
        task.mdp.n_states(),
        problem.stationary_cost(&shortest).unwrap(),
        100.0 * success(&task.mdp, &shortest, &goal)
    );
    println!(
        "| DAgger protocol | labels B | BC: length | BC: success % | DAgger: length | \
         DAgger: success % | output is π̂_N+1 | labelled states: BC | labelled states: DAgger | \
         charged: BC | charged: DAgger | answers: BC | answers: DAgger | expert action at \
         unlabelled states %: BC | same: DAgger |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for protocol in protocols {
        for &b in budgets {
            let (mut bc_len, mut bc_ok, mut dg_len, mut dg_ok) = (vec![], vec![], vec![], vec![]);
            let (mut bc_states, mut dg_states) = (vec![], vec![]);
            let (mut bc_right, mut dg_right) = (vec![], vec![]);
            let mut picks_last = 0;
            let (mut charged, mut answers) = ((vec![], vec![]), (vec![], vec![]));
            for seed in 0..seeds {
                let data = Data::Sampled { episodes: 1, seed };
                let bc_with = |classifier: TabularClassifier| {
                    BehaviourCloning::default()
                        .with_classifier(classifier)
                        .with_data(data)
                        .with_label_budget(b)
                        .with_label_cost(cost)
                        .fit(&problem, &expert)
                        .unwrap()
                };
                let bc = bc_with(classifier.clone());
                let dg = Dagger::default()
                    .with_max_iterations(protocol.rounds)
                    .with_beta(protocol.beta.clone())
                    .with_data(data)
                    .with_label_budget(b)
                    .with_label_cost(cost)
                    .run(&problem, &expert, &mut ftl.clone())
                    .unwrap();
                match cost {
                    LabelCost::PerVisit => {
                        assert_eq!((bc.labels, dg.labels), (b, b), "equal label budgets")
                    }
                    // Memoised: at most B (fewer only when no unlabelled state is reachable).
                    LabelCost::PerDistinctState => assert!(bc.labels <= b && dg.labels <= b),
                }
                charged.0.push(bc.labels as f64);
                charged.1.push(dg.labels as f64);
                answers.0.push(bc.visits as f64);
                answers.1.push(dg.visits as f64);
                let (policy, cost) = dg.output();
                picks_last += usize::from(std::ptr::eq(policy, &dg.last.policy));
                bc_len.push(bc.cost);
                bc_ok.push(100.0 * success(&task.mdp, &bc.policy.lift(), &goal));
                dg_len.push(cost);
                dg_ok.push(100.0 * success(&task.mdp, &policy.lift(), &goal));
                // Distinct states that received a label: BC's plain majority classifier is
                // one-hot exactly where it has data (uniform elsewhere; BC's episodes are the
                // expert's, the same whatever the learner); DAgger's rounds put weight there.
                let map = problem.observations();
                let plain = if learner == Learner::Uniform {
                    bc.policy.clone()
                } else {
                    bc_with(TabularClassifier::majority()).policy
                };
                let one_hot = (0..map.n_observations())
                    .filter(|&o| plain.action_probs(o).contains(&1.0))
                    .count();
                let visited = (0..map.n_observations())
                    .filter(|&o| dg.iterates.iter().any(|it| it.loss.weights[o] > 0.0))
                    .count();
                bc_states.push(one_hot as f64);
                dg_states.push(visited as f64);
                // How well the learner generalises: the mean probability of the expert's action
                // at the non-goal states without a label (25 % for the uniform fallback).
                let right = |p: &ObservationPolicy, labelled: &dyn Fn(usize) -> bool| {
                    let free: Vec<usize> = (0..map.n_observations())
                        .filter(|&s| task.cell_of(s) != task.goal && !labelled(s))
                        .collect();
                    let sum: f64 = free
                        .iter()
                        .map(|&s| p.prob(s, task.expert[s] as usize))
                        .sum();
                    100.0 * sum / free.len().max(1) as f64
                };
                bc_right.push(right(&bc.policy, &|s| plain.action_probs(s).contains(&1.0)));
                dg_right.push(right(policy, &|s| {
                    dg.iterates.iter().any(|it| it.loss.weights[s] > 0.0)
                }));
            }
            println!(
                "| {} | {b} | {} | {} | {} | {} | {picks_last}/{seeds} | {} | {} | {} | {} | {} | {} | {} | {} |",
                protocol.name,
                mean_se(&bc_len),
                mean_se(&bc_ok),
                mean_se(&dg_len),
                mean_se(&dg_ok),
                mean_se(&bc_states),
                mean_se(&dg_states),
                mean_se(&charged.0),
                mean_se(&charged.1),
                mean_se(&answers.0),
                mean_se(&answers.1),
                mean_se(&bc_right),
                mean_se(&dg_right)
            );
        }
    }
    println!(
        "({seeds} data seeds, {:.1} s)",
        start.elapsed().as_secs_f64()
    );
}

//! Maximum-causal-entropy IRL on the slippery gridworld (docs/environments.md §3): `n × n`,
//! `w = 0.3`, `γ = 0.9`, finite horizon `3n`, one-hot state rewards, 64 demonstrations of `3n`
//! steps from state 0. Times one MCE gradient (the minimum of several runs at `θ = 0` on one
//! [`MceProblem`](apprentice::irl::mce::MceProblem), whose buffers persist as they do across the
//! iterations of a fit; the first, cold call is reported on stderr) and the
//! L-BFGS fit to convergence, and reports the hard EVD of the fitted reward under the true one.
//!
//! Run: `cargo bench --bench mce_gradient [-- --sizes 16,32,64,128] [--repeats K]
//! [--instances DIR] [--l2 λ] [--gradient-only]`.
//!
//! The fit maximises `g(θ) − (λ/2)‖θ‖²` with `λ = 1e-3` by default (`--l2`), stopping at
//! `‖∇‖₂ ≤ 1e-6`: empirical counts under slippery dynamics are not exactly achievable by any
//! policy, and then the unregularised dual is unbounded above (`proofs/mce_irl.md`), so "fit to
//! convergence" needs the regulariser.
//!
//! Without `--instances` the instances are generated: the expert is the optimal finite-horizon
//! policy of the true reward (backward induction, ties to the lowest action), sampled with seed
//! `n`. With `--instances DIR` the model is read from `DIR/slippery-{n}.npz` and the
//! demonstrations from `DIR/slippery-{n}.demos.jsonl` (the files the Python peers read); the
//! horizon is the model's (or `3n` if it has none), and the recursion, the counts and the EVD
//! are undiscounted (γ = 1 over the horizon, the convention of `benches/peers/mce_numpy.py`, so
//! both sides compute the same gradient and the same EVD). One JSON line per size is printed:
//! `{"impl":"apprentice","n":..,"states":..,"horizon":..,"gradient_seconds":..,"fit_seconds":..,
//! "iterations":..,"gradient_norm":..,"evd":..,"l2":..}` (`l2` the λ used: given, or chosen by
//! `--l2 cv`, 4-fold cross-validation of the held-out likelihood over 1e-4 … 1,
//! `irl::mce_selection`; the fit time then includes the selection's 20 fits).

use std::path::PathBuf;
use std::time::Instant;

use apprentice::demos::{empirical_initial, Demonstrations, Sampling};
use apprentice::envs::{SlipperyFeatures, SlipperyGridworld};
use apprentice::io;
use apprentice::irl::mce::MaxCausalEntropy;
use apprentice::irl::mce_selection::{select_l2, L2_GRID};
use apprentice::irl::reward_model::RewardModel;
use apprentice::mdp::Mdp;
use apprentice::measure::expected_value_difference;
use apprentice::plan::BackwardInduction;

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn instance(n: usize, dir: Option<&PathBuf>) -> (Mdp, Demonstrations) {
    match dir {
        Some(d) => {
            let mdp = io::read_mdp(d.join(format!("slippery-{n}.npz")))
                .expect("reading the model")
                .mdp;
            // The peers' convention (benches/peers/mce_numpy.py): horizon 3n, undiscounted
            // recursion, counts and EVD, from the file's start state. The file's γ = 0.9 is the
            // expert's planning discount only.
            let mdp = mdp
                .with_horizon(Some(mdp.horizon().unwrap_or(3 * n)))
                .and_then(|m| m.with_discount(1.0))
                .expect("horizon 3n, γ = 1");
            let demos = io::read_demos(d.join(format!("slippery-{n}.demos.jsonl")))
                .expect("reading the demonstrations");
            (mdp, demos)
        }
        None => {
            let mdp = SlipperyGridworld::new(n)
                .finite_horizon()
                .features(SlipperyFeatures::None)
                .build()
                .expect("slippery gridworld");
            let expert = BackwardInduction::default()
                .solve(&mdp)
                .expect("backward induction")
                .policy();
            let demos = Sampling::new(64, 3 * n)
                .with_seed(n as u64)
                .sample_non_stationary(&mdp, &expert)
                .expect("sampling");
            (mdp, demos)
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = arg(&args, "--instances").map(PathBuf::from);
    let repeats: usize = arg(&args, "--repeats")
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    let sizes: Vec<usize> = arg(&args, "--sizes")
        .map(|v| v.split(',').map(|x| x.parse().expect("a size")).collect())
        .unwrap_or_else(|| vec![16, 32, 64, 128]);
    let fit = !args.iter().any(|a| a == "--gradient-only");
    // `--l2 cv` chooses λ per instance by 4-fold cross-validation of the held-out likelihood
    // (irl::mce_selection) among mce_selection::L2_GRID; a number fixes it.
    let cross_validate = arg(&args, "--l2") == Some("cv");
    let l2: f64 = arg(&args, "--l2")
        .and_then(|v| v.parse().ok())
        .unwrap_or(1e-3);
    for n in sizes {
        let (mdp, demos) = instance(n, dir.as_ref());
        let horizon = mdp.horizon().expect("finite horizon");
        let settings = MaxCausalEntropy::default()
            .with_reward(RewardModel::States)
            .with_horizon(horizon)
            .with_l2(l2);
        let target = RewardModel::States
            .empirical(&mdp, &demos, Some(horizon), mdp.discount())
            .expect("empirical counts");
        let learn = mdp
            .with_initial(empirical_initial(&mdp, &demos).expect("start distribution"))
            .expect("initial");
        let theta = vec![0.0; mdp.n_states()];
        let mut problem = settings.problem(&learn, &target).expect("problem");
        let mut best = f64::INFINITY;
        for i in 0..repeats {
            let start = Instant::now();
            let g = problem.gradient(&theta).expect("gradient");
            let secs = start.elapsed().as_secs_f64();
            if i == 0 {
                eprintln!("n = {n}: cold gradient {secs:.4} s");
            }
            best = best.min(secs);
            assert!(g.objective.is_finite());
        }
        let (mut fit_seconds, mut iterations, mut gradient_norm, mut evd) =
            (f64::NAN, 0usize, f64::NAN, f64::NAN);
        let mut chosen = l2;
        if fit {
            let start = Instant::now();
            let out = if cross_validate {
                let sel = select_l2(&settings, &mdp, &demos, &L2_GRID, 4).expect("selection");
                eprintln!(
                    "n = {n}: held-out log-likelihood per λ {:?}: {:?} → λ = {}",
                    sel.candidates, sel.held_out, sel.l2
                );
                chosen = sel.l2;
                sel.fit
            } else {
                settings.fit(&mdp, &demos).expect("fit")
            };
            fit_seconds = start.elapsed().as_secs_f64();
            iterations = out.iterations;
            gradient_norm = out.gradient_norm;
            evd = expected_value_difference(&mdp, out.reward.row_rewards()).expect("EVD");
        }
        // Keys in the documented order (serde_json's map would sort them); NaN prints as null.
        let num = |x: f64| serde_json::Value::from(x).to_string();
        println!(
            "{{\"impl\":\"apprentice\",\"n\":{n},\"states\":{},\"horizon\":{horizon},\
             \"gradient_seconds\":{},\"fit_seconds\":{},\"iterations\":{iterations},\
             \"gradient_norm\":{},\"evd\":{},\"l2\":{}}}",
            mdp.n_states(),
            num(best),
            num(fit_seconds),
            num(gradient_norm),
            num(evd),
            num(chosen),
        );
    }
}

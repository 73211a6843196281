//! `apprentice sample MDP --policy SOLUTION --episodes N --length T [--seed S] --out DEMOS`:
//! seeded demonstrations (`apprentice.demos/1`, JSON Lines) from a stored policy — the
//! solution's `policy_probs` when present (stationary, or one table per step for a
//! non-stationary policy, which then needs at least T steps), else its deterministic `policy`.
//! Episodes start from the model's initial distribution; each records T actions and T + 1
//! states. The header line carries the sampler's settings and the input paths.
//!
//! The file is written as a stream, one episode at a time, so memory does not grow with the
//! number of episodes; one episode's memory (8·T bytes) must fit the memory budget
//! (`APPRENTICE_MEMORY_BUDGET`). Where progress is shown (a terminal, or `--progress`) the
//! command says first what it will write, with the approximate size of the output.

use std::path::PathBuf;

use apprentice::demos::sampling::policy_kind;
use apprentice::demos::{jsonl, Sampling};
use apprentice::io::{self, PolicyProbs, SolutionFile};
use apprentice::{Mdp, NonStationaryPolicy, Policy};
use clap::Args;

use super::irl_common::{check_budget, human_bytes};
use super::output::{Failure, ProgressLine};
use super::Global;

/// Arguments of `apprentice sample`.
#[derive(Debug, Args)]
pub struct SampleArgs {
    /// Model file: .json, .npz, or - (JSON on standard input).
    pub mdp: PathBuf,
    /// Solution file holding the policy (apprentice.solution/1; - for standard input).
    #[arg(long)]
    pub policy: PathBuf,
    /// Number of episodes N (at least 1).
    #[arg(long)]
    pub episodes: usize,
    /// Actions per episode T (at least 1); each trajectory records T + 1 states.
    #[arg(long)]
    pub length: usize,
    /// Seed of the sampler (ChaCha8).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output file (JSON Lines), written atomically; - for standard output.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// The policy stored in a solution, as a stationary or non-stationary policy.
enum Stored {
    Stationary(Policy),
    NonStationary(NonStationaryPolicy),
}

fn stored_policy(mdp: &Mdp, file: &SolutionFile) -> apprentice::Result<Stored> {
    match &file.policy_probs {
        Some(PolicyProbs::NonStationary(tables)) => {
            let steps = tables
                .iter()
                .map(|rows| Policy::from_state_distributions(mdp, rows))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Stored::NonStationary(NonStationaryPolicy { steps }))
        }
        _ => Ok(Stored::Stationary(file.to_policy(mdp)?)),
    }
}

/// Runs `apprentice sample`.
pub fn run(args: SampleArgs, global: Global) -> Result<(), Failure> {
    if io::is_stdio(&args.mdp) && io::is_stdio(&args.policy) {
        return Err(Failure::msg(
            "the model and the policy cannot both come from standard input",
        ));
    }
    if args.episodes == 0 {
        return Err(Failure::msg("--episodes must be at least 1"));
    }
    if args.length == 0 {
        return Err(Failure::msg("--length must be at least 1"));
    }
    // One episode holds T + 1 states and T actions (4 bytes each) while it is drawn and written.
    let episode_bytes = (args.length as u64).saturating_mul(8).saturating_add(4);
    check_budget(&format!("--length {}", args.length), episode_bytes).map_err(Failure::from)?;
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = &file.mdp;
    let solution =
        io::read_solution(&args.policy).map_err(|e| Failure::reading(&args.policy, e))?;
    let policy = stored_policy(mdp, &solution).map_err(|e| Failure::reading(&args.policy, e))?;
    let sampling = Sampling::new(args.episodes, args.length).with_seed(args.seed);
    let mut meta = sampling.metadata(match &policy {
        Stored::Stationary(p) => policy_kind(p),
        Stored::NonStationary(_) => "non-stationary",
    });
    meta.insert("mdp".into(), args.mdp.display().to_string().into());
    meta.insert(
        "policy_file".into(),
        args.policy.display().to_string().into(),
    );
    if global.progress {
        // Each index is at most the number of digits of S, plus ", " between entries.
        let digits = (mdp.n_states().max(mdp.max_actions()) as f64)
            .log10()
            .floor() as u64
            + 3;
        let line = (2 * args.length as u64 + 1)
            .saturating_mul(digits)
            .saturating_add(32);
        eprintln!(
            "sample: {} episodes of {} steps (about {} of output)",
            args.episodes,
            args.length,
            human_bytes(line.saturating_mul(args.episodes as u64))
        );
    }
    let mut progress = ProgressLine::new(global);
    let total = args.episodes;
    io::write_output(&args.out, |w| {
        jsonl::write_header(&mut *w, &meta)?;
        let mut done = 0usize;
        let mut sink = |t: apprentice::demos::Trajectory| {
            jsonl::write_trajectory(&mut *w, &t)?;
            done += 1;
            progress.message(&format!("sample: episode {done} of {total}"));
            Ok(())
        };
        match &policy {
            Stored::Stationary(p) => sampling.sample_each(mdp, p, &mut sink),
            Stored::NonStationary(p) => sampling.sample_non_stationary_each(mdp, p, &mut sink),
        }?;
        w.flush().map_err(|source| apprentice::Error::Io {
            context: "cannot write the demonstrations".into(),
            source,
        })
    })
    .map_err(|e| Failure::writing(&args.out, e))
}

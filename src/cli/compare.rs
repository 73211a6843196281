//! `apprentice compare`: generate one Garnet model and solve it with every available method,
//! printing iterations, solve time (generation timed separately), the certified bound
//! `‖V − V*‖∞`, the policy-loss bound, the largest disagreement with policy iteration's values,
//! and why each method stopped. Methods are run through [`solve_with`]; a new method is one
//! more entry of [`COMPARE_METHODS`].

use std::fmt::Write as _;
use std::io::Write;
use std::time::Instant;

use apprentice::io::SolutionFile;
use clap::Args;

use super::env::garnet;
use super::output::{describe, Failure, ProgressLine};
use super::solve::{check_tolerance, solve_with, Method, SolveRequest};
use super::Global;

/// The methods compared, in table order. Policy iteration comes first: its values are the
/// reference of the disagreement column.
pub const COMPARE_METHODS: &[Method] =
    &[Method::Pi, Method::Vi, Method::Gs, Method::Mpi, Method::Lp];

/// Largest model given to the LP: on random successors the interior point's KKT factor fills
/// in (≈1.5 s at S = 1000, ≈20 s at S = 2000), so larger models skip the LP row.
pub const LP_MAX_STATES: usize = 1000;

/// Arguments of `apprentice compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Number of states S.
    #[arg(long, default_value_t = 10_000)]
    pub states: usize,
    /// Actions per state A.
    #[arg(long, default_value_t = 4)]
    pub actions: usize,
    /// Successors per state-action pair b.
    #[arg(long, default_value_t = 5)]
    pub branching: usize,
    /// Discount γ.
    #[arg(long, default_value_t = 0.99, allow_negative_numbers = true)]
    pub discount: f64,
    /// Seed of the generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Draw successors within ±W of each state (local Garnet).
    #[arg(long, value_name = "W")]
    pub local: Option<usize>,
    /// Certified tolerance for the iterative methods.
    #[arg(long, allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Iteration limit of each iterative method [default: none]; a method that hits it shows
    /// "max-iterations" in the termination column with its (valid, larger) bound.
    #[arg(long = "max-iterations", alias = "iterations", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_iterations: Option<u64>,
}

fn sci(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| format!("{v:.2e}"))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Runs `apprentice compare`.
pub fn run(args: CompareArgs, global: Global) -> Result<(), Failure> {
    let tolerance = check_tolerance(args.tolerance)?;
    let start = Instant::now();
    let mdp = garnet(
        args.states,
        args.actions,
        args.branching,
        args.discount,
        args.seed,
        args.local,
    )?
    .build()?;
    let generated = start.elapsed().as_secs_f64();
    let mut text = String::new();
    let kind = match args.local {
        Some(w) => format!("local ±{w}"),
        None => "random successors".into(),
    };
    let _ = writeln!(
        text,
        "Garnet(S={}, A={}, b={}), {kind}, discount {}, seed {}: {} transition entries, generated in {generated:.3} s",
        args.states,
        args.actions,
        args.branching,
        args.discount,
        args.seed,
        mdp.nnz()
    );
    let _ = writeln!(
        text,
        "{:<7}{:>11}{:>12}{:>16}{:>19}{:>16}  termination",
        "method", "iterations", "solve (s)", "bound |V-V*|", "policy-loss bound", "max |V-V_pi|"
    );
    let mut reference: Option<Vec<f64>> = None;
    let mut failures = Vec::new();
    for &method in COMPARE_METHODS {
        if method == Method::Lp && mdp.n_states() > LP_MAX_STATES {
            let _ = writeln!(
                text,
                "{:<7}skipped: S > {LP_MAX_STATES} (interior-point fill-in on random successors)",
                method.name()
            );
            continue;
        }
        let mut req = SolveRequest::new(method, tolerance);
        req.max_iterations = args.max_iterations.map(|m| m as usize);
        if matches!(method, Method::Vi | Method::Gs | Method::Mpi) {
            super::output::announce(global, &format!("compare: {}", req.describe(&mdp)));
        }
        let mut progress = ProgressLine::new(global);
        match solve_with(&mdp, &req, &mut progress) {
            Ok(s) => {
                let values = s.values.clone().unwrap_or_default();
                let diff = match &reference {
                    Some(r) => Some(max_diff(&values, r)),
                    None if method == Method::Pi => Some(0.0),
                    None => None,
                };
                if method == Method::Pi {
                    reference = Some(values);
                }
                let _ = writeln!(text, "{}", row(method, &s, diff));
            }
            Err(e) => {
                let _ = writeln!(
                    text,
                    "{:<7}{:>11}{:>12}{:>16}{:>19}{:>16}  failed: {}",
                    method.name(),
                    "-",
                    "-",
                    "-",
                    "-",
                    "-",
                    describe(&e)
                );
                failures.push(format!("{}: {}", method.name(), describe(&e)));
            }
        }
    }
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| Failure::msg(format!("cannot write to standard output: {e}")))?;
    match failures.first() {
        None => Ok(()),
        Some(f) => Err(Failure::msg(format!(
            "compare: {} method(s) failed; first: {f}",
            failures.len()
        ))),
    }
}

fn row(method: Method, s: &SolutionFile, diff: Option<f64>) -> String {
    let termination = s
        .termination
        .map_or_else(|| "-".into(), |t| t.as_str().to_owned());
    format!(
        "{:<7}{:>11}{:>12}{:>16}{:>19}{:>16}  {termination}",
        method.name(),
        s.iterations.map_or_else(|| "-".into(), |k| k.to_string()),
        s.solve_seconds
            .map_or_else(|| "-".into(), |t| format!("{t:.3}")),
        sci(s.bound),
        sci(s.policy_loss_bound),
        sci(diff),
    )
}

//! `apprentice solve MDP [--method vi|gs|pi|mpi|lp|soft] [--tolerance EPS] [--certify] [--out FILE]`
//!
//! [`solve_with`] is the one place that maps a method name to a solver; `compare` uses it too.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use apprentice::io::{self, Certificate, PolicyProbs, SolutionFile};
use apprentice::mdp::policy::argmax;
use apprentice::plan::exact::ExactCertificate;
use apprentice::plan::finite_horizon::BackwardInduction;
use apprentice::plan::lp::{LinearProgramming, LpBackend};
use apprentice::plan::soft::{SoftFiniteHorizon, SoftSolution, SoftValueIteration};
use apprentice::plan::{ModifiedPolicyIteration, PolicyIteration, ValueIteration};
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};

use super::output::{self, Failure, ProgressLine};
use super::Global;

/// Largest model solved by policy iteration when no method is given.
pub const DEFAULT_PI_MAX_STATES: usize = 10_000;

/// Default certified tolerance on `‖values − V*‖∞` for the iterative methods.
pub const DEFAULT_TOLERANCE: f64 = 1e-8;

/// Planning methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Value iteration (Jacobi), MacQueen/span stopping rule.
    Vi,
    /// Gauss–Seidel value iteration.
    Gs,
    /// Howard's policy iteration with exact evaluation.
    Pi,
    /// Modified policy iteration (5 partial-evaluation sweeps per step).
    Mpi,
    /// Linear programming (primal on V, duals = occupancies), backend per --lp-backend.
    Lp,
    /// Entropy-regularised (soft) value iteration at --temperature; values are V_α (soft
    /// backward induction on models with discount 1 and a horizon).
    Soft,
    /// Finite-horizon backward induction (non-stationary optimal policy); needs a horizon.
    Backward,
}

impl Method {
    /// The short name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::Vi => "vi",
            Method::Gs => "gs",
            Method::Pi => "pi",
            Method::Mpi => "mpi",
            Method::Lp => "lp",
            Method::Soft => "soft",
            Method::Backward => "backward",
        }
    }

    /// The method used when none is given: backward induction for finite-horizon models with
    /// discount 1, exact policy iteration for models with at most [`DEFAULT_PI_MAX_STATES`]
    /// states, modified policy iteration (fewest sweeps per certified digit on large models)
    /// otherwise.
    pub fn default_for(mdp: &Mdp) -> Method {
        if mdp.discount() >= 1.0 {
            Method::Backward
        } else if mdp.n_states() <= DEFAULT_PI_MAX_STATES {
            Method::Pi
        } else {
            Method::Mpi
        }
    }
}

/// What to solve for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveRequest {
    /// The method.
    pub method: Method,
    /// Certified tolerance for the iterative methods (positive, finite).
    pub tolerance: f64,
    /// Also verify optimality exactly in rational arithmetic.
    pub certify: bool,
    /// Temperature α of `soft`.
    pub temperature: f64,
    /// LP backend of `lp`.
    pub lp_backend: LpBackend,
}

impl SolveRequest {
    /// A request with the default temperature (1) and LP backend (clarabel).
    pub fn new(method: Method, tolerance: f64) -> Self {
        SolveRequest {
            method,
            tolerance,
            certify: false,
            temperature: DEFAULT_TEMPERATURE,
            lp_backend: LpBackend::Clarabel,
        }
    }
}

/// Default temperature of `--method soft`.
pub const DEFAULT_TEMPERATURE: f64 = 1.0;

/// The solution document of a soft (entropy-regularised) solve: `values`/`bound` refer to
/// the soft optimum `V_α`; `policy` is the most probable action of the soft-greedy policy.
fn soft_document(mdp: &Mdp, s: &SoftSolution) -> SolutionFile {
    let probs: Vec<Vec<f64>> = (0..mdp.n_states())
        .map(|st| s.policy.action_probs(mdp, st))
        .collect();
    let policy = probs.iter().map(|p| argmax(p) as u32).collect();
    let mut file = SolutionFile::from_solution(&apprentice::plan::Solution {
        method: "soft",
        values: s.values.clone(),
        policy,
        iterations: s.iterations,
        bound: s.bound,
        policy_loss_bound: f64::INFINITY,
        lower: s.values.iter().map(|v| v - s.bound).collect(),
        upper: s.values.iter().map(|v| v + s.bound).collect(),
        residual: s.residual,
        termination: s.termination,
    });
    file.policy_loss_bound = None;
    file.policy_probs = Some(PolicyProbs::Stationary(probs));
    file.temperature = Some(s.temperature);
    file
}

/// Per-state action distributions of a stationary policy.
fn per_state(mdp: &Mdp, p: &Policy) -> Vec<Vec<f64>> {
    (0..mdp.n_states())
        .map(|s| p.action_probs(mdp, s))
        .collect()
}

/// The solution document of a finite-horizon solve: `values` are `V_0`, `policy` the most
/// probable first-step action, `policy_probs` one table per step, `iterations` the horizon.
fn finite_horizon_document(
    mdp: &Mdp,
    method: &'static str,
    v0: &[f64],
    bound: f64,
    steps: Vec<Vec<Vec<f64>>>,
) -> SolutionFile {
    let policy = steps[0].iter().map(|p| argmax(p) as u32).collect();
    let mut file = SolutionFile::from_solution(&apprentice::plan::Solution {
        method,
        values: v0.to_vec(),
        policy,
        iterations: mdp.horizon().unwrap_or(steps.len()),
        bound,
        policy_loss_bound: 0.0,
        lower: v0.iter().map(|v| v - bound).collect(),
        upper: v0.iter().map(|v| v + bound).collect(),
        residual: 0.0,
        termination: apprentice::plan::Termination::Direct,
    });
    file.residual = None;
    file.policy_loss_bound = None;
    file.policy_probs = Some(PolicyProbs::NonStationary(steps));
    file
}

/// Replaces the float answer by the exactly certified one: values are `V^π` computed in
/// rational arithmetic and rounded to the nearest `f64`, so the bound is one ulp of each value.
fn certify_exactly(mdp: &Mdp, file: &mut SolutionFile) -> apprentice::Result<()> {
    let policy = file.policy.clone().unwrap_or_default();
    let out = ExactCertificate::default().certify(mdp, &Policy::Deterministic(policy))?;
    if let Some(v) = &out.worst_violation {
        return Err(Error::Solver {
            method: "exact certificate",
            reason: format!(
                "the policy is not optimal: in state {} action {} is better by {} (≈ {:e}; {} violated inequalities)",
                v.state, v.action, v.gap, v.gap_f64, out.violations
            ),
        });
    }
    let ulp = out
        .values
        .iter()
        .map(|x| (x.abs() * f64::EPSILON).max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max);
    file.values = Some(out.values);
    file.bound = Some(ulp);
    file.policy_loss_bound = Some(0.0);
    file.certificate = Some(Certificate::Exact);
    Ok(())
}

/// Solves `mdp` as requested, timing the solve alone, and returns the solution document.
///
/// This is the single dispatch point: a new method is one more arm here (and a variant of
/// [`Method`]); the exact certificate (`--certify`) is checked before any work is done.
pub fn solve_with(
    mdp: &Mdp,
    req: &SolveRequest,
    progress: &mut ProgressLine,
) -> apprentice::Result<SolutionFile> {
    if req.certify && req.method == Method::Soft {
        return Err(Error::Unsupported(
            "--certify proves (hard) optimality; it does not apply to --method soft".into(),
        ));
    }
    let name = req.method.name();
    let mut report = |p: &apprentice::plan::Progress| {
        progress.update(name, p);
        ControlFlow::Continue(())
    };
    let start = Instant::now();
    let solution = match req.method {
        Method::Vi => ValueIteration::default()
            .with_tolerance(req.tolerance)
            .solve_observed(mdp, &mut report)?,
        Method::Gs => ValueIteration::gauss_seidel()
            .with_tolerance(req.tolerance)
            .solve_observed(mdp, &mut report)?,
        // Exact up to rounding: the tolerance does not apply.
        Method::Pi => PolicyIteration::default().solve(mdp)?,
        Method::Mpi => ModifiedPolicyIteration {
            tolerance: req.tolerance,
            ..Default::default()
        }
        .solve(mdp)?,
        Method::Lp => LinearProgramming::new(req.lp_backend).solve(mdp)?.solution,
        Method::Soft if mdp.discount() >= 1.0 => {
            let soft = SoftFiniteHorizon::new(req.temperature).solve(mdp)?;
            let seconds = start.elapsed().as_secs_f64();
            let steps = &soft.policy.steps;
            let mut file = finite_horizon_document(
                mdp,
                "soft",
                &soft.values[0],
                soft.bound,
                steps.iter().map(|p| per_state(mdp, p)).collect(),
            );
            file.temperature = Some(soft.temperature);
            file.solve_seconds = Some(seconds);
            return Ok(file);
        }
        Method::Backward => {
            let fh = BackwardInduction::new().solve(mdp)?;
            let seconds = start.elapsed().as_secs_f64();
            let steps = fh.policy().steps;
            let mut file = finite_horizon_document(
                mdp,
                "backward",
                &fh.values[0],
                fh.bound,
                steps.iter().map(|p| per_state(mdp, p)).collect(),
            );
            if req.certify {
                return Err(Error::Unsupported(
                    "--certify checks discounted optimality; backward induction is already exact up to its rounding bound".into(),
                ));
            }
            file.solve_seconds = Some(seconds);
            return Ok(file);
        }
        Method::Soft => {
            let soft = SoftValueIteration::new(req.temperature)
                .with_tolerance(req.tolerance)
                .solve_observed(mdp, &mut report)?;
            let seconds = start.elapsed().as_secs_f64();
            progress.finish();
            let mut file = soft_document(mdp, &soft);
            file.solve_seconds = Some(seconds);
            return Ok(file);
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    progress.finish();
    let mut file = SolutionFile::from_solution(&solution);
    if req.certify {
        certify_exactly(mdp, &mut file)?;
    }
    file.solve_seconds = Some(seconds);
    Ok(file)
}

/// Checks a `--tolerance` value.
pub fn check_tolerance(t: Option<f64>) -> Result<f64, Failure> {
    match t {
        None => Ok(DEFAULT_TOLERANCE),
        Some(t) if t.is_finite() && t > 0.0 => Ok(t),
        Some(t) => Err(Failure::msg(format!(
            "--tolerance must be a positive finite number, got {t}"
        ))),
    }
}

/// Arguments of `apprentice solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Model file: .json, .npz, or - (JSON on standard input).
    pub mdp: PathBuf,
    /// Method [default: backward for finite-horizon models with discount 1; pi for models
    /// with at most 10000 states; mpi otherwise].
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Certified tolerance on ‖values − V*‖∞ for vi, gs and mpi [default: 1e-8]; pi is exact
    /// up to rounding and ignores it.
    #[arg(long, allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Verify optimality exactly in rational arithmetic (models up to 200 states whose
    /// probabilities, read as decimals, sum to exactly 1); exit 1 if the policy is not optimal.
    #[arg(long)]
    pub certify: bool,
    /// Temperature α > 0 of --method soft [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub temperature: Option<f64>,
    /// LP backend of --method lp.
    #[arg(long, value_enum, default_value = "clarabel")]
    pub lp_backend: Backend,
    /// Output file for the solution (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// Runs `apprentice solve`.
pub fn run(args: SolveArgs, global: Global) -> Result<(), Failure> {
    let tolerance = check_tolerance(args.tolerance)?;
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = &file.mdp;
    let temperature = args.temperature.unwrap_or(DEFAULT_TEMPERATURE);
    if !(temperature.is_finite() && temperature > 0.0) {
        return Err(Failure::msg(format!(
            "--temperature must be a positive finite number, got {temperature}"
        )));
    }
    let req = SolveRequest {
        method: args.method.unwrap_or_else(|| Method::default_for(mdp)),
        tolerance,
        certify: args.certify,
        temperature,
        lp_backend: match args.lp_backend {
            Backend::Clarabel => LpBackend::Clarabel,
            Backend::Microlp => LpBackend::Microlp,
        },
    };
    let mut progress = ProgressLine::new(global);
    let solution =
        solve_with(mdp, &req, &mut progress).map_err(|e| Failure::reading(&args.mdp, e))?;
    output::write_result(args.out.as_deref(), |w| io::write_solution(w, &solution))
}

/// LP backends selectable on the command line (both pure Rust).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// Clarabel interior point (fast; ≈1e-9 relative accuracy, certified afterwards).
    Clarabel,
    /// microlp simplex (slow beyond a few thousand rows; ≈1e-12).
    Microlp,
}

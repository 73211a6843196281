//! `apprentice solve MDP [--method vi|gs|pi|mpi|lp|soft|backward] [--problem finite-horizon|discounted]
//! [--tolerance EPS] [--max-iterations N] [--certify] [--reward LEARNED] [--out FILE]`
//!
//! With `--reward LEARNED` (an `apprentice.reward/1` file, any `reward_form`) the model's rewards
//! are replaced by the learned ones (`RewardFile::learned_reward`, then `LearnedReward::apply_to`;
//! a length that does not fit the model is an error naming the field) and the solution records
//! `"reward_source"`.
//!
//! [`solve_with`] is the one place that maps a method name to a solver; `compare` uses it too.
//!
//! **Which problem** (docs/planning.md, "Finite horizons"): a model that declares a horizon is
//! solved as the `T`-step problem by backward induction unless `--problem discounted` asks for
//! the stationary infinite-horizon discounted problem; a model without a horizon is solved as
//! the discounted problem. A stationary method (`vi`, `gs`, `pi`, `mpi`, `lp`) on a horizon
//! model without `--problem discounted` is refused with an error naming the flag; `soft` follows
//! the problem (soft backward induction or soft value iteration). The solution file records
//! `"problem"` (and `"horizon"` for finite-horizon solutions).
//!
//! What will run (method, problem, tolerance, iteration limit) is said on stderr at the start
//! of the iterative methods (vi, gs, mpi, discounted soft) unless `--quiet`; progress goes through the shared [`ProgressLine`]; a run that stops at its
//! `--max-iterations` or stalls at the floating-point floor writes its (valid, larger) bound with
//! `"termination"` saying so and a warning (an error under `--strict`).

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Instant;

use apprentice::io::solution::Problem;
use apprentice::io::{self, Certificate, PolicyProbs, SolutionFile};
use apprentice::mdp::policy::argmax;
use apprentice::plan::exact::ExactCertificate;
use apprentice::plan::finite_horizon::BackwardInduction;
use apprentice::plan::lp::{LinearProgramming, LpBackend};
use apprentice::plan::soft::{SoftFiniteHorizon, SoftSolution, SoftValueIteration};
use apprentice::plan::{ModifiedPolicyIteration, PolicyIteration, Termination, ValueIteration};
use apprentice::{Error, Mdp, Policy};
use clap::{Args, ValueEnum};

use super::output::{self, Failure, ProgressLine, Warnings};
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

    /// The default method for `problem`: backward induction for the finite-horizon problem,
    /// policy iteration up to [`DEFAULT_PI_MAX_STATES`] states and modified policy iteration
    /// beyond for the discounted one.
    pub fn default_for_problem(mdp: &Mdp, problem: Problem) -> Method {
        if problem == Problem::FiniteHorizon || mdp.discount() >= 1.0 {
            Method::Backward
        } else if mdp.n_states() <= DEFAULT_PI_MAX_STATES {
            Method::Pi
        } else {
            Method::Mpi
        }
    }
}

/// The problem solved when none is asked for: finite-horizon when the model declares a horizon,
/// discounted otherwise.
pub fn default_problem(mdp: &Mdp) -> Problem {
    if mdp.horizon().is_some() {
        Problem::FiniteHorizon
    } else {
        Problem::Discounted
    }
}

/// Checks that `method` solves `problem` on `mdp`; the error names the flag that would fix it.
pub fn check_problem(mdp: &Mdp, method: Method, problem: Problem) -> Result<(), String> {
    let stationary = !matches!(method, Method::Soft | Method::Backward);
    match problem {
        Problem::FiniteHorizon => {
            let Some(t) = mdp.horizon() else {
                return Err(
                    "--problem finite-horizon needs a horizon, and the model declares none".into(),
                );
            };
            if stationary {
                return Err(if mdp.discount() >= 1.0 {
                    format!(
                        "--method {} solves the discounted infinite-horizon problem, which needs a discount below 1; this model has discount {} and horizon {t} (use --method backward, the default for it)",
                        method.name(),
                        mdp.discount()
                    )
                } else {
                    format!(
                        "--method {} solves the discounted infinite-horizon problem, but this model declares horizon {t}: pass --problem discounted to solve that problem, or use --method backward (the default) for the {t}-step problem",
                        method.name()
                    )
                });
            }
        }
        Problem::Discounted => {
            if method == Method::Backward {
                return Err(if mdp.horizon().is_none() {
                    "--method backward solves the finite-horizon problem and needs a horizon; the model declares none".into()
                } else {
                    "--method backward solves the finite-horizon problem; it does not apply with --problem discounted".into()
                });
            }
            if mdp.discount() >= 1.0 {
                return Err(format!(
                    "--problem discounted needs a discount below 1; this model has discount {}",
                    mdp.discount()
                ));
            }
        }
    }
    Ok(())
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
    /// The problem to solve (see the module docs).
    pub problem: Problem,
    /// Iteration limit of the iterative methods (`None`: until the tolerance is certified or
    /// the bound stalls at the floating-point floor).
    pub max_iterations: Option<usize>,
}

impl SolveRequest {
    /// A request for the discounted problem with the default temperature (1), LP backend
    /// (clarabel) and no iteration limit.
    pub fn new(method: Method, tolerance: f64) -> Self {
        SolveRequest {
            method,
            tolerance,
            certify: false,
            temperature: DEFAULT_TEMPERATURE,
            lp_backend: LpBackend::Clarabel,
            problem: Problem::Discounted,
            max_iterations: None,
        }
    }

    /// One line saying what will run, e.g.
    /// `gs, discounted problem (discount 0.999), tolerance 1e-8, no iteration limit, 30 states`.
    pub fn describe(&self, mdp: &Mdp) -> String {
        let problem = match self.problem {
            Problem::FiniteHorizon => format!(
                "finite-horizon problem (horizon {})",
                mdp.horizon().unwrap_or(0)
            ),
            Problem::Discounted => format!("discounted problem (discount {})", mdp.discount()),
        };
        let iterative = matches!(
            (self.method, self.problem),
            (Method::Vi | Method::Gs | Method::Mpi | Method::Pi, _)
                | (Method::Soft, Problem::Discounted)
        );
        let mut text = format!("{}, {problem}", self.method.name());
        if iterative && self.method != Method::Pi {
            text.push_str(&format!(", tolerance {:e}", self.tolerance));
        }
        if iterative {
            match self.max_iterations {
                Some(m) => text.push_str(&format!(", at most {m} iterations")),
                None => text.push_str(", no iteration limit"),
            }
        }
        if self.method == Method::Lp {
            text.push_str(&format!(", backend {}", self.lp_backend.name()));
        }
        format!("{text}, {} states", mdp.n_states())
    }
}

/// Refuses a finite-horizon request whose per-step policy tables (written to the solution
/// file: horizon × rows × 8 bytes, plus their per-state lists) exceed the memory budget, before
/// any work is done. The solvers check their own arrays (values, actions) themselves.
fn check_tables_budget(mdp: &Mdp, horizon: usize) -> apprentice::Result<()> {
    apprentice::budget::check_budget(
        &format!(
            "a solution with per-step policy tables for horizon {horizon} × {} state-action pairs",
            mdp.n_rows()
        ),
        (horizon as u64)
            .saturating_mul(mdp.n_rows() as u64)
            .saturating_mul(8)
            .saturating_add((horizon as u64).saturating_mul(mdp.n_states() as u64 * 24)),
    )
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
    let mut solution = apprentice::plan::Solution::from_values(
        "soft",
        s.values.clone(),
        policy,
        s.bound,
        s.termination,
    );
    solution.iterations = s.iterations;
    solution.residual = s.residual;
    let mut file = SolutionFile::from_solution(&solution);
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
    let mut solution = apprentice::plan::Solution::from_values(
        method,
        v0.to_vec(),
        policy,
        bound,
        apprentice::plan::Termination::Direct,
    );
    solution.iterations = mdp.horizon().unwrap_or(steps.len());
    solution.policy_loss_bound = 0.0;
    solution.residual = 0.0;
    let mut file = SolutionFile::from_solution(&solution);
    file.residual = None;
    file.policy_loss_bound = None;
    file.policy_probs = Some(PolicyProbs::NonStationary(steps));
    file.problem = Some(Problem::FiniteHorizon);
    file.horizon = file.iterations;
    file
}

/// Replaces the float answer by the exactly certified one: values are `V^π` computed in
/// rational arithmetic and rounded to the nearest `f64`, so the bound is one ulp of each value.
fn certify_exactly(mdp: &Mdp, file: &mut SolutionFile) -> apprentice::Result<()> {
    let policy = file.policy.clone().unwrap_or_default();
    let out = ExactCertificate::default().solve(mdp, &Policy::Deterministic(policy))?;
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

/// Checks a request against the model before any work is done (so that what is refused is
/// refused with one line before the start line is printed).
pub fn validate(mdp: &Mdp, req: &SolveRequest) -> apprentice::Result<()> {
    check_problem(mdp, req.method, req.problem).map_err(Error::Unsupported)?;
    if req.certify && req.method == Method::Soft {
        return Err(Error::Unsupported(
            "--certify proves (hard) optimality; it does not apply to --method soft".into(),
        ));
    }
    if req.certify && req.method == Method::Backward {
        return Err(Error::Unsupported(
            "--certify checks discounted optimality; backward induction is already exact up to its rounding bound".into(),
        ));
    }
    if req.max_iterations == Some(0) {
        return Err(Error::setting("max_iterations", "must be at least 1"));
    }
    let direct = req.method == Method::Lp
        || req.method == Method::Backward
        || (req.method == Method::Soft && req.problem == Problem::FiniteHorizon);
    if direct && req.max_iterations.is_some() {
        return Err(Error::Unsupported(format!(
            "--max-iterations does not apply to --method {} on the {} problem (it is not iterative)",
            req.method.name(),
            req.problem.as_str()
        )));
    }
    if req.problem == Problem::FiniteHorizon {
        check_tables_budget(mdp, mdp.horizon().unwrap_or(0))?;
    }
    Ok(())
}

/// Solves `mdp` as requested, timing the solve alone, and returns the solution document.
///
/// This is the single dispatch point: a new method is one more arm here (and a variant of
/// [`Method`]); the request is checked by [`validate`] before any work is done.
pub fn solve_with(
    mdp: &Mdp,
    req: &SolveRequest,
    progress: &mut ProgressLine,
) -> apprentice::Result<SolutionFile> {
    validate(mdp, req)?;
    let name = req.method.name();
    let mut report = |p: &apprentice::plan::Progress| {
        progress.update(name, p);
        ControlFlow::Continue(())
    };
    let start = Instant::now();
    let limit = |vi: ValueIteration| match req.max_iterations {
        Some(m) => vi.with_max_iterations(m),
        None => vi,
    };
    let solution = match req.method {
        Method::Vi => limit(ValueIteration::default().with_tolerance(req.tolerance))
            .solve_observed(mdp, &mut report)?,
        Method::Gs => limit(ValueIteration::gauss_seidel().with_tolerance(req.tolerance))
            .solve_observed(mdp, &mut report)?,
        // Exact up to rounding: the tolerance does not apply.
        Method::Pi => {
            let mut pi = PolicyIteration::default();
            pi.max_iterations = req.max_iterations;
            pi.solve_observed(mdp, &mut report)?
        }
        Method::Mpi => {
            let mut mpi = ModifiedPolicyIteration::default().with_tolerance(req.tolerance);
            mpi.max_iterations = req.max_iterations;
            mpi.solve_observed(mdp, &mut report)?
        }
        Method::Lp => {
            LinearProgramming::default()
                .with_backend(req.lp_backend)
                .solve(mdp)?
                .solution
        }
        Method::Soft if req.problem == Problem::FiniteHorizon => {
            let soft = SoftFiniteHorizon::default()
                .with_temperature(req.temperature)
                .solve(mdp)?;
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
            let fh = BackwardInduction::default().solve(mdp)?;
            let seconds = start.elapsed().as_secs_f64();
            let steps = fh.policy().steps;
            let mut file = finite_horizon_document(
                mdp,
                "backward",
                &fh.values[0],
                fh.bound,
                steps.iter().map(|p| per_state(mdp, p)).collect(),
            );
            file.solve_seconds = Some(seconds);
            return Ok(file);
        }
        Method::Soft => {
            let mut sv = SoftValueIteration::default()
                .with_temperature(req.temperature)
                .with_tolerance(req.tolerance);
            if let Some(m) = req.max_iterations {
                sv = sv.with_max_iterations(m);
            }
            let soft = sv.solve_observed(mdp, &mut report)?;
            let seconds = start.elapsed().as_secs_f64();
            progress.finish();
            let mut file = soft_document(mdp, &soft);
            file.solve_seconds = Some(seconds);
            file.problem = Some(Problem::Discounted);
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
    file.problem = Some(Problem::Discounted);
    Ok(file)
}

/// The warning for a solution that stopped short of the tolerance, if it did.
pub fn termination_warning(req: &SolveRequest, file: &SolutionFile) -> Option<String> {
    let bound = file.bound.unwrap_or(f64::INFINITY);
    match file.termination? {
        Termination::MaxIterations => Some(format!(
            "{} stopped at its iteration limit ({} iterations) with the bound {bound:e}{}; the values and bound written are valid (raise --max-iterations for a smaller bound)",
            req.method.name(),
            file.iterations.unwrap_or(0),
            if req.method == Method::Pi {
                String::new()
            } else {
                format!(" above the tolerance {:e}", req.tolerance)
            }
        )),
        Termination::Stalled => Some(format!(
            "{}: the bound stalled at {bound:e} above the tolerance {:e}: the residual is at the level floating-point rounding alone can sustain, so more iterations cannot be proven to help; the values and bound written are valid (ask for a tolerance of at least {bound:.1e})",
            req.method.name(),
            req.tolerance
        )),
        _ => None,
    }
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
    /// The problem to solve [default: finite-horizon for a model that declares a horizon,
    /// discounted otherwise]. `discounted` on a horizon model asks for the stationary
    /// infinite-horizon problem (the horizon is then ignored).
    #[arg(long, value_enum)]
    pub problem: Option<ProblemArg>,
    /// Iteration limit of vi, gs, mpi, pi and soft [default: none — run until the tolerance is
    /// certified or the bound stalls at the floating-point floor]. A run that hits it writes its
    /// valid, larger bound with "termination": "max-iterations" and warns.
    #[arg(long = "max-iterations", alias = "iterations", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_iterations: Option<u64>,
    /// Learned reward file (apprentice.reward/1, any reward_form): solve the model under this
    /// reward instead of its own (the model then needs no rewards). Its lengths must fit the
    /// model (states, state-action rows, features); the solution records "reward_source".
    #[arg(long)]
    pub reward: Option<PathBuf>,
    /// Output file for the solution (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// The model under the learned reward of `path` and the `reward_source` to record.
fn under_learned_reward(mdp: &Mdp, path: &std::path::Path) -> Result<(Mdp, String), Failure> {
    let reward = io::read_reward(path).map_err(|e| Failure::reading(path, e))?;
    let learned = reward
        .learned_reward(mdp)
        .map_err(|e| Failure::reading(path, e))?;
    let model = learned
        .apply_to(mdp)
        .map_err(|e| Failure::reading(path, e))?;
    let source = format!(
        "{} ({}, {})",
        path.display(),
        reward.method,
        learned.form_name()
    );
    Ok((model, source))
}

/// Runs `apprentice solve`.
pub fn run(args: SolveArgs, global: Global) -> Result<(), Failure> {
    let tolerance = check_tolerance(args.tolerance)?;
    if let Some(r) = &args.reward {
        if io::is_stdio(&args.mdp) && io::is_stdio(r) {
            return Err(Failure::msg(
                "the model and the reward cannot both come from standard input",
            ));
        }
    }
    // Under a learned reward the model's own rewards are not used, so it need not have any.
    let (file, _) = match &args.reward {
        Some(_) => io::read_mdp_rewards_optional(&args.mdp),
        None => io::read_mdp(&args.mdp).map(|f| (f, true)),
    }
    .map_err(|e| Failure::reading(&args.mdp, e))?;
    let (learned_model, reward_source) = match &args.reward {
        Some(r) => {
            let (m, s) = under_learned_reward(&file.mdp, r)?;
            (Some(m), Some(s))
        }
        None => (None, None),
    };
    let mdp = learned_model.as_ref().unwrap_or(&file.mdp);
    let temperature = args.temperature.unwrap_or(DEFAULT_TEMPERATURE);
    if !(temperature.is_finite() && temperature > 0.0) {
        return Err(Failure::msg(format!(
            "--temperature must be a positive finite number, got {temperature}"
        )));
    }
    let problem = args
        .problem
        .map(ProblemArg::problem)
        .unwrap_or_else(|| default_problem(mdp));
    let req = SolveRequest {
        method: args
            .method
            .unwrap_or_else(|| Method::default_for_problem(mdp, problem)),
        tolerance,
        certify: args.certify,
        temperature,
        lp_backend: args.lp_backend.into(),
        problem,
        max_iterations: args.max_iterations.map(|m| m as usize),
    };
    validate(mdp, &req).map_err(|e| Failure::reading(&args.mdp, e))?;
    // Said for the methods whose run time depends on the tolerance and the discount (the
    // others are direct or finish in a few improvement steps).
    let iterative = matches!(req.method, Method::Vi | Method::Gs | Method::Mpi)
        || (req.method == Method::Soft && req.problem == Problem::Discounted);
    if iterative {
        output::announce(global, &format!("solve: {}", req.describe(mdp)));
    }
    let mut warnings = Warnings::new(global);
    let mut progress = ProgressLine::new(global);
    let mut solution =
        solve_with(mdp, &req, &mut progress).map_err(|e| Failure::reading(&args.mdp, e))?;
    if let Some(w) = termination_warning(&req, &solution) {
        warnings.push(w);
    }
    warnings.check()?;
    solution.warnings = Some(warnings.as_slice().to_vec());
    solution.reward_source = reward_source;
    output::write_result(args.out.as_deref(), |w| io::write_solution(w, &solution))
}

/// `--problem` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProblemArg {
    /// The T-step problem of the model's horizon (backward induction, non-stationary policy).
    FiniteHorizon,
    /// The stationary infinite-horizon discounted problem (needs a discount below 1).
    Discounted,
}

impl ProblemArg {
    /// The problem it names.
    pub fn problem(self) -> Problem {
        match self {
            ProblemArg::FiniteHorizon => Problem::FiniteHorizon,
            ProblemArg::Discounted => Problem::Discounted,
        }
    }
}

/// LP backends selectable on the command line (both pure Rust).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// Clarabel interior point (fast; ≈1e-9 relative accuracy, certified afterwards).
    Clarabel,
    /// microlp simplex (slow beyond a few thousand rows; ≈1e-12).
    Microlp,
}

/// The one conversion of the command line's backend to the library's.
impl From<Backend> for LpBackend {
    fn from(b: Backend) -> LpBackend {
        match b {
            Backend::Clarabel => LpBackend::Clarabel,
            Backend::Microlp => LpBackend::Microlp,
        }
    }
}

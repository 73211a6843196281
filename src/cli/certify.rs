//! `apprentice certify MDP --values V [--policy P] [--tolerance EPS] [--out FILE]`: proves how
//! far any solver's values are from the optimum, with the certificate our own solvers end with
//! (one Bellman sweep with MacQueen bounds and a rounding allowance, `proofs/macqueen_bounds.md`).
//!
//! `V` may come from any program: a `.npy` vector (`numpy.save` of QuantEcon's `res.v`,
//! pymdptoolbox's `vi.V`, mdpsolver's values), a JSON list, or a JSON document with `values`
//! (our solution files). `P`, optional, is a deterministic policy as a `.npy` integer vector or
//! JSON list, or any `apprentice` file that holds a policy (solutions, imitation outputs, reward
//! files' `policy_probs`). Written as `apprentice.certificate/1` (docs/formats.md): the proven
//! `‖V − V*‖∞ ≤ bound`, the greedy policy's loss bound, the given policy's loss bound, and the
//! verdict. Exit status 0 when `bound` (and, with `--policy`, the policy's loss bound) is at most
//! `--tolerance` — or always, without a tolerance — and 1 otherwise, after writing the file, with
//! the numbers on one line. Discounted models only (a horizon model's values are per step).

use std::path::{Path, PathBuf};

use apprentice::io::{self, vector};
use apprentice::plan::{certify, certify_policy};
use apprentice::{Error, Mdp, Policy};
use clap::Args;
use serde::Serialize;

use super::evaluate::{format_of, policy_from_bytes, Held, Stored};
use super::output::{self, Failure};
use super::Global;

/// The format tag of a certificate file.
pub const CERTIFICATE_FORMAT: &str = "apprentice.certificate/1";

/// Arguments of `apprentice certify`.
#[derive(Debug, Args)]
pub struct CertifyArgs {
    /// Model file: .json, .npz, or - (JSON on standard input). Discounted (no horizon).
    pub mdp: PathBuf,
    /// The values to certify: .npy (float64, shape (S,)), a JSON list, a JSON document with
    /// `values` (e.g. an apprentice.solution/1 file), or a PETSc binary Vec.
    #[arg(long)]
    pub values: PathBuf,
    /// A policy to certify too: .npy integer actions, a JSON list of actions, or any apprentice
    /// file that holds a policy.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Succeed (exit 0) only if ‖V − V*‖∞ (and the policy's loss, with --policy) is certified
    /// to be at most this.
    #[arg(long, allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Output file (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// `apprentice.certificate/1`.
#[derive(Debug, Serialize)]
struct CertificateFile {
    format: &'static str,
    /// `‖T V − V‖∞`.
    residual: f64,
    /// Proven `‖V − V*‖∞ ≤ bound`.
    bound: f64,
    /// Proven `‖V* − V^greedy‖∞ ≤ greedy_loss_bound` for the greedy policy of `V` (ties →
    /// lowest action).
    greedy_loss_bound: f64,
    /// The greedy policy.
    greedy_policy: Vec<u32>,
    /// With `--policy`: proven `‖V* − V^π‖∞ ≤ policy_loss_bound`.
    #[serde(skip_serializing_if = "Option::is_none")]
    policy_loss_bound: Option<f64>,
    /// With `--policy`: proven `‖V − V^π‖∞ ≤ policy_value_bound`.
    #[serde(skip_serializing_if = "Option::is_none")]
    policy_value_bound: Option<f64>,
    /// The tolerance asked for (`null` without `--tolerance`).
    tolerance: Option<f64>,
    /// Whether every certified quantity is within the tolerance (`null` without one).
    certified: Option<bool>,
}

/// The policy in `path` (see the module docs).
fn read_policy(mdp: &Mdp, path: &Path) -> apprentice::Result<Policy> {
    // One read: an apprentice file (it has a `format` tag) or a bare action vector.
    let bytes = io::read_bytes(path)?;
    let npy = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    if !npy && format_of(&bytes).is_some() {
        return match policy_from_bytes(mdp, &bytes, false)? {
            Stored::One(Held::Stationary(p)) => Ok(p),
            Stored::One(Held::NonStationary(_)) => Err(Error::Unsupported(
                "the file holds a non-stationary policy; certify checks stationary policies on a discounted model".into(),
            )),
            Stored::Mixture(_) => Err(Error::Unsupported(
                "the file holds a per-episode mixture of policies; certify checks one stationary policy".into(),
            )),
        };
    }
    let actions = vector::parse_actions(&bytes, path)?;
    if actions.len() != mdp.n_states() {
        return Err(Error::Shape {
            what: "policy",
            expected: mdp.n_states(),
            found: actions.len(),
        });
    }
    let actions = actions
        .into_iter()
        .enumerate()
        .map(|(s, a)| {
            u32::try_from(a)
                .ok()
                .filter(|&a| (a as usize) < mdp.n_actions(s))
                .ok_or_else(|| {
                    Error::Format(format!(
                        "action {a} at state {s} is out of range ({} actions)",
                        mdp.n_actions(s)
                    ))
                })
        })
        .collect::<apprentice::Result<Vec<u32>>>()?;
    Ok(Policy::deterministic(mdp, actions)?)
}

/// Runs `apprentice certify`.
pub fn run(args: CertifyArgs, _global: Global) -> Result<(), Failure> {
    if let Some(t) = args.tolerance {
        if !(t.is_finite() && t > 0.0) {
            return Err(Failure::msg(format!(
                "--tolerance must be a finite number > 0, got {t}"
            )));
        }
    }
    let file = io::read_mdp(&args.mdp).map_err(|e| Failure::reading(&args.mdp, e))?;
    let mdp = &file.mdp;
    if mdp.horizon().is_some() {
        return Err(Failure::msg(format!(
            "{}: the model declares a horizon; certify checks discounted values (a finite-horizon answer is per step, and backward induction is already exact)",
            args.mdp.display()
        )));
    }
    let values =
        vector::read_values(&args.values).map_err(|e| Failure::reading(&args.values, e))?;
    if values.len() != mdp.n_states() {
        return Err(Failure::reading(
            &args.values,
            Error::Shape {
                what: "values",
                expected: mdp.n_states(),
                found: values.len(),
            },
        ));
    }
    let bounds = certify(mdp, &values).map_err(|e| Failure::reading(&args.values, e))?;
    let policy = match &args.policy {
        Some(p) => {
            let pol = read_policy(mdp, p).map_err(|e| Failure::reading(p, e))?;
            Some(certify_policy(mdp, &values, &pol, &bounds).map_err(|e| Failure::reading(p, e))?)
        }
        None => None,
    };
    let worst = policy
        .as_ref()
        .map_or(bounds.bound, |p| bounds.bound.max(p.loss_bound));
    let certified = args.tolerance.map(|t| worst <= t);
    let doc = CertificateFile {
        format: CERTIFICATE_FORMAT,
        residual: bounds.residual,
        bound: bounds.bound,
        greedy_loss_bound: bounds.policy_loss_bound,
        greedy_policy: bounds.policy.clone(),
        policy_loss_bound: policy.as_ref().map(|p| p.loss_bound),
        policy_value_bound: policy.as_ref().map(|p| p.value_bound),
        tolerance: args.tolerance,
        certified,
    };
    output::write_result(args.out.as_deref(), |w| {
        serde_json::to_writer_pretty(&mut *w, &doc)
            .map_err(|e| Error::Format(format!("cannot write the certificate: {e}")))?;
        writeln!(w).map_err(|source| Error::Io {
            context: "cannot write the certificate".into(),
            source,
        })
    })?;
    let policy_part = policy
        .as_ref()
        .map(|p| format!(", the given policy's loss ≤ {:e}", p.loss_bound))
        .unwrap_or_default();
    match (certified, args.tolerance) {
        (Some(false), Some(t)) => Err(Failure::msg(format!(
            "not certified: ‖V − V*‖∞ ≤ {:e}{policy_part} (tolerance {t:e}; residual ‖TV − V‖∞ = {:e})",
            bounds.bound, bounds.residual
        ))),
        _ => Ok(()),
    }
}

//! File formats (docs/formats.md): MDPs as JSON (`apprentice.mdp/1`) or NumPy `.npz` archives,
//! solutions (`apprentice.solution/1`), policy evaluations (`apprentice.evaluation/1`), and
//! atomic output.
//!
//! - [`read_mdp`] / [`write_mdp`] choose the format by extension (`.json`, `.npz`; `-` is
//!   standard input / output, as JSON). The io layer only maps the file's structure to the
//!   [`MdpBuilder`](crate::mdp::MdpBuilder): every model check (row sums, probability ranges,
//!   index ranges, discount, initial distribution, lengths) is the builder's, reported as a
//!   [`ModelError`] naming the row, state and action. Structural problems
//!   (missing or wrong `format` tag, malformed or truncated text or archive, unknown or
//!   duplicate fields, wrong types or dtypes, negative indices) are [`Error::Format`] with one
//!   message naming the field and, where it applies, the index.
//! - Unknown fields are **rejected**, in JSON documents and in `.npz` archives: a field this
//!   version does not know could change the meaning of the model, and silently ignoring it
//!   would give wrong answers. Optional fields may be `null` in JSON, meaning absent.
//! - Ambiguous input is refused: a duplicate JSON field, `.npz` member or `.npy` header key.
//! - Sizes declared by a file are checked against the model and the shared memory budget
//!   ([`budget`]) before anything of that size is allocated or inflated.
//! - A regular file written with a path (not `-`) is replaced atomically; symbolic links are
//!   written through, devices and FIFOs directly ([`atomic`]).
//!
//! ```
//! use apprentice::io::{mdp_json, MdpFile};
//! // The example model of docs/formats.md, without its optional fields.
//! let text = r#"{
//!   "format": "apprentice.mdp/1", "states": 3, "actions": 2, "discount": 0.9,
//!   "transitions": [[[1, 0.5], [2, 0.5]], [[0, 1.0]], [[1, 1.0]], [[2, 1.0]],
//!                   [[2, 1.0]], [[0, 0.25], [2, 0.75]]],
//!   "rewards": [0.0, 1.0, 0.5, 0.0, 1.0, 0.0]
//! }"#;
//! let file = mdp_json::from_slice(text.as_bytes())?;
//! assert_eq!((file.mdp.n_states(), file.mdp.n_rows(), file.mdp.nnz()), (3, 6, 8));
//! assert_eq!(file.mdp.successors(5), (&[0u32, 2][..], &[0.25, 0.75][..]));
//!
//! // Writing and reading again gives the same model.
//! let mut out = Vec::new();
//! mdp_json::to_writer(&mut out, &file)?;
//! let again = mdp_json::from_slice(&out)?;
//! assert_eq!(again.mdp.csr(), file.mdp.csr());
//!
//! // A row that does not sum to 1 is reported by the builder, naming row, state and action.
//! let bad = text.replace("[[0, 1.0]]", "[[0, 0.9]]");
//! let err = mdp_json::from_slice(bad.as_bytes()).unwrap_err();
//! assert!(err.to_string().contains("row 1 (state 0, action 1): probabilities sum to 0.9"));
//! # Ok::<(), apprentice::Error>(())
//! ```

pub mod atomic;
pub use crate::budget;
pub mod demos;
pub mod evaluation;
pub(crate) mod json;
pub mod mdp_json;
pub mod mdp_npz;
pub(crate) mod npy;
pub mod petsc;
pub mod reward;
pub mod solution;
pub mod vector;

pub use crate::budget::{check_budget, memory_budget, BudgetError};
pub use atomic::{write_atomic, write_output};
pub use demos::{read_demos, write_demos};
pub use evaluation::{write_evaluation, EvaluationFile, EVALUATION_FORMAT};
pub use reward::{
    read_reward, write_reward, MixtureComponent, RewardFile, RewardFormName, REWARD_FORMAT,
};
pub use solution::{
    read_solution, write_solution, Certificate, PolicyProbs, SolutionFile, SOLUTION_FORMAT,
};

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use crate::error::{Error, ModelError, Result};
use crate::mdp::Mdp;

/// The `format` tag of MDP JSON documents (and the optional `format` array of `.npz` files).
pub const MDP_FORMAT: &str = "apprentice.mdp/1";

/// Names of actions: one list shared by every state, or one list per state.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ActionNames {
    /// `action_names[a]` names action `a` in every state (length: the largest action count).
    Shared(Vec<String>),
    /// `action_names[s][a]` names action `a` of state `s` (one list per state, of length `A(s)`).
    PerState(Vec<Vec<String>>),
}

/// A model as stored in a file: the validated [`Mdp`] plus what the model itself does not
/// carry: the optional names, per-transition rewards when the file gave them, and the
/// optional observation map of an imitation learner.
#[derive(Debug, Clone)]
pub struct MdpFile {
    /// The model.
    pub mdp: Mdp,
    /// One name per state.
    pub state_names: Option<Vec<String>>,
    /// Action names.
    pub action_names: Option<ActionNames>,
    /// Per-transition rewards `r(s, a, s')`, one per stored transition entry, aligned with the
    /// model's CSR arrays ([`Mdp::csr`]: entry `k` is the transition to `next[k]` in the row
    /// holding `k`). The model's rewards are their expectations,
    /// `r(s, a) = Σ_{s'} P(s'|s, a) r(s, a, s')` ([`MdpFile::check_transition_rewards`]); when
    /// present, the writers store them instead of `rewards`.
    pub transition_rewards: Option<Vec<f64>>,
    /// The observation map `o(s)` of the learner class (docs/formats.md, "Models"): one
    /// observation index per state, numbered `0..K` without gaps (every observation is that of
    /// some state, so `K ≤ S`), states that share an observation having the same number of
    /// actions ([`MdpFile::check_observations`]). The imitation commands give the learner
    /// `o(s)` instead of `s` when present (`apprentice imitate`; the library's
    /// `ImitationProblem::with_observation_map`); absent means fully observed.
    pub observations: Option<Vec<u32>>,
}

impl From<Mdp> for MdpFile {
    fn from(mdp: Mdp) -> Self {
        MdpFile {
            mdp,
            state_names: None,
            action_names: None,
            transition_rewards: None,
            observations: None,
        }
    }
}

impl MdpFile {
    /// The same file with the observation map `observations` (checked when the file is
    /// written or by [`MdpFile::check_observations`]).
    pub fn with_observations(mut self, observations: Vec<u32>) -> MdpFile {
        self.observations = Some(observations);
        self
    }

    /// Checks the observation map (if any) against the model: one observation per state,
    /// observations numbered `0..K` without gaps (each below the number of states and each
    /// the observation of some state), and states sharing an observation having the same
    /// number of actions. Errors name the field `observations` (and the state).
    pub fn check_observations(&self) -> Result<()> {
        let Some(obs) = &self.observations else {
            return Ok(());
        };
        let mdp = &self.mdp;
        let n = mdp.n_states();
        if obs.len() != n {
            return Err(ModelError::Length {
                field: "observations",
                expected: n,
                found: obs.len(),
            }
            .into());
        }
        check_observation_range(obs.iter().map(|&o| u64::from(o)), n)?;
        let k = obs.iter().map(|&o| o as usize + 1).max().unwrap_or(0);
        let mut first: Vec<Option<usize>> = vec![None; k];
        for (s, &o) in obs.iter().enumerate() {
            match first[o as usize] {
                None => first[o as usize] = Some(s),
                Some(s0) if mdp.n_actions(s0) != mdp.n_actions(s) => {
                    return Err(Error::Format(format!(
                        "`observations`: states {s0} and {s} share observation {o} but have {} \
                         and {} actions",
                        mdp.n_actions(s0),
                        mdp.n_actions(s)
                    )))
                }
                Some(_) => {}
            }
        }
        if let Some(o) = first.iter().position(Option::is_none) {
            return Err(Error::Format(format!(
                "`observations`: observation {o} is the observation of no state (number the \
                 observations 0..K−1 without gaps; the largest is {})",
                k - 1
            )));
        }
        Ok(())
    }

    /// Checks that the per-transition rewards (if any) fit the model: one finite value per
    /// stored transition, and their expectation in each row equal to the model's reward of
    /// that row (to 1e-12 of the row's `Σ |P r|`, so a model whose rewards were replaced
    /// without updating them is refused rather than written inconsistently).
    pub fn check_transition_rewards(&self) -> Result<()> {
        let Some(tr) = &self.transition_rewards else {
            return Ok(());
        };
        let mdp = &self.mdp;
        if tr.len() != mdp.nnz() {
            return Err(ModelError::Length {
                field: "transition_rewards",
                expected: mdp.nnz(),
                found: tr.len(),
            }
            .into());
        }
        let (row_ptr, _, prob) = mdp.csr();
        for row in 0..mdp.n_rows() {
            let (lo, hi) = (row_ptr[row] as usize, row_ptr[row + 1] as usize);
            let (mut sum, mut scale) = (0.0, 0.0);
            for k in lo..hi {
                let r = tr[k];
                let s = mdp.state_of_row(row);
                if !r.is_finite() {
                    return Err(ModelError::BadReward {
                        row,
                        state: s,
                        action: row - mdp.offsets()[s],
                        value: r,
                    }
                    .into());
                }
                sum += prob[k] * r;
                scale += (prob[k] * r).abs();
            }
            let want = mdp.rewards()[row];
            if (sum - want).abs() > 1e-12 * (scale + want.abs()) {
                let s = mdp.state_of_row(row);
                return Err(Error::Format(format!(
                    "`transition_rewards` of row {row} (state {s}, action {}) average to {}, \
                     but the model's reward is {}",
                    row - mdp.offsets()[s],
                    crate::error::Num(sum),
                    crate::error::Num(want)
                )));
            }
        }
        Ok(())
    }

    /// Checks that the names fit the model (one per state; one per action of each state, or a
    /// shared list as long as the largest action count).
    pub fn check_names(&self) -> Result<()> {
        let mdp = &self.mdp;
        if let Some(names) = &self.state_names {
            if names.len() != mdp.n_states() {
                return Err(ModelError::Length {
                    field: "state_names",
                    expected: mdp.n_states(),
                    found: names.len(),
                }
                .into());
            }
        }
        match &self.action_names {
            None => {}
            Some(ActionNames::Shared(names)) if names.len() != mdp.max_actions() => {
                return Err(ModelError::Length {
                    field: "action_names",
                    expected: mdp.max_actions(),
                    found: names.len(),
                }
                .into());
            }
            Some(ActionNames::Shared(_)) => {}
            Some(ActionNames::PerState(lists)) => {
                if lists.len() != mdp.n_states() {
                    return Err(ModelError::Length {
                        field: "action_names (one list per state)",
                        expected: mdp.n_states(),
                        found: lists.len(),
                    }
                    .into());
                }
                for (s, l) in lists.iter().enumerate() {
                    if l.len() != mdp.n_actions(s) {
                        return Err(Error::Format(format!(
                            "`action_names`[{s}] has {} names, state {s} has {} actions",
                            l.len(),
                            mdp.n_actions(s)
                        )));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Checks that every observation index is below the number of states `n` (a map numbered
/// without gaps has at most `n` observations), naming the first offending state; run by the
/// readers before the values are narrowed to `u32`.
pub(crate) fn check_observation_range(obs: impl Iterator<Item = u64>, n: usize) -> Result<()> {
    for (s, o) in obs.enumerate() {
        if o >= n as u64 {
            return Err(Error::Format(format!(
                "`observations`[{s}] is {o}: observations are numbered 0..K−1 without gaps, so \
                 each is below the number of states ({n})"
            )));
        }
    }
    Ok(())
}

/// How the rows of a file's model are laid out: the same action count in every state, or one
/// count per state (used to name the state and action of a row in messages).
pub(crate) enum Actions {
    Uniform(usize),
    PerState(Vec<usize>),
}

impl Actions {
    /// The state and action of `row` (`None` when the row is out of range).
    pub(crate) fn state_action(&self, row: usize) -> Option<(usize, usize)> {
        match self {
            Actions::Uniform(0) => None,
            Actions::Uniform(a) => Some((row / a, row % a)),
            Actions::PerState(counts) => {
                let mut start = 0usize;
                for (s, &c) in counts.iter().enumerate() {
                    if row < start.checked_add(c)? {
                        return Some((s, row - start));
                    }
                    start += c;
                }
                None
            }
        }
    }
}

/// Reduces a file's per-transition rewards to the model's per-row rewards, row by row:
/// `r(s, a) = Σ_k p_k r_k` over the row's entries, and keeps the rewards of the entries the
/// model stores (probability ≠ 0), sorted by next state like the model's CSR rows, so that
/// they can be written again. A next state listed twice in a row is an error (its two rewards
/// would be ambiguous once the builder merges the entries).
#[derive(Default)]
pub(crate) struct TransitionRewardReducer {
    pub expected: Vec<f64>,
    pub aligned: Vec<f64>,
    scratch: Vec<(u64, f64, f64)>,
}

impl TransitionRewardReducer {
    /// Adds row `row` with its entries `(next state, probability, reward)`.
    pub(crate) fn row(
        &mut self,
        row: usize,
        place: Option<(usize, usize)>,
        entries: impl Iterator<Item = (u64, f64, f64)>,
    ) -> Result<()> {
        let (state, action) = place.unwrap_or((0, 0));
        self.scratch.clear();
        self.scratch.extend(entries);
        for &(_, _, r) in &self.scratch {
            if !r.is_finite() {
                return Err(ModelError::BadReward {
                    row,
                    state,
                    action,
                    value: r,
                }
                .into());
            }
        }
        self.scratch.sort_by_key(|e| e.0);
        if let Some(w) = self.scratch.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(Error::Format(format!(
                "`transition_rewards`: row {row} (state {state}, action {action}) lists next \
                 state {} twice; with per-transition rewards give each next state once",
                w[0].0
            )));
        }
        let mut sum = 0.0;
        for &(_, p, r) in &self.scratch {
            if p != 0.0 {
                sum += p * r;
                self.aligned.push(r);
            }
        }
        self.expected.push(sum);
        Ok(())
    }
}

/// How a path is read or written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// JSON text (`.json`, or `-` for standard input / output).
    Json,
    /// NumPy `.npz` archive.
    Npz,
}

impl FileKind {
    /// The kind of `path` by its extension (case-insensitive); `-` is JSON.
    pub fn of(path: &Path) -> Result<FileKind> {
        if is_stdio(path) {
            return Ok(FileKind::Json);
        }
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Ok(FileKind::Json),
            Some(e) if e.eq_ignore_ascii_case("npz") => Ok(FileKind::Npz),
            _ => Err(Error::Format(format!(
                "cannot tell the file format of `{}`: use a .json or .npz extension (or - for JSON on standard input/output)",
                path.display()
            ))),
        }
    }
}

/// True for the path `-` (standard input or output).
pub fn is_stdio(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Reads the whole of `path` (or standard input for `-`).
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    if is_stdio(path) {
        let mut buf = Vec::new();
        std::io::stdin()
            .lock()
            .read_to_end(&mut buf)
            .map_err(|source| Error::Io {
                context: "cannot read standard input".into(),
                source,
            })?;
        Ok(buf)
    } else {
        std::fs::read(path).map_err(|source| Error::Io {
            context: format!("cannot read {}", path.display()),
            source,
        })
    }
}

/// Reads a model from `path`: `.json`, `.npz`, or `-` (JSON on standard input).
pub fn read_mdp(path: impl AsRef<Path>) -> Result<MdpFile> {
    let path = path.as_ref();
    match FileKind::of(path)? {
        FileKind::Json => mdp_json::from_slice(&read_bytes(path)?),
        FileKind::Npz => {
            let f = File::open(path).map_err(|source| Error::Io {
                context: format!("cannot read {}", path.display()),
                source,
            })?;
            mdp_npz::read(BufReader::new(f))
        }
    }
}

/// [`read_mdp`] for a model that may lack rewards (inverse RL, where the true reward only serves
/// the evaluation): without `rewards` / `state_rewards` the model gets rewards 0 and the flag is
/// `false`; with them, the model is read exactly as by [`read_mdp`] and the flag is `true`.
pub fn read_mdp_rewards_optional(path: impl AsRef<Path>) -> Result<(MdpFile, bool)> {
    let path = path.as_ref();
    match FileKind::of(path)? {
        FileKind::Json => mdp_json::from_slice_rewards_optional(&read_bytes(path)?),
        FileKind::Npz => {
            let f = File::open(path).map_err(|source| Error::Io {
                context: format!("cannot read {}", path.display()),
                source,
            })?;
            mdp_npz::read_rewards_optional(BufReader::new(f))
        }
    }
}

/// Writes a model to `path` (`.json`, `.npz`, or `-` for JSON on standard output); files are
/// written atomically.
pub fn write_mdp(path: impl AsRef<Path>, file: &MdpFile) -> Result<()> {
    let path = path.as_ref();
    file.check_names()?;
    file.check_transition_rewards()?;
    file.check_observations()?;
    match FileKind::of(path)? {
        FileKind::Json => write_output(path, |w| mdp_json::to_writer(w, file)),
        // `-` is always JSON, so an archive always goes to a real file.
        FileKind::Npz => write_atomic(path, |w| mdp_npz::write(w, file)),
    }
}

//! EPIC: the Equivalent-Policy Invariant Comparison pseudometric between rewards (Gleave, Dennis,
//! Legg, Russell & Leike, ICLR 2021, arXiv:2006.13900; docs/theory.md §4.8; `proofs/epic.md`).
//!
//! **Definition.** With `S, S' ∼ D_S` and `A ∼ D_A` independent, the canonical shaping of a reward
//! on transitions is
//! `C(R)(s,a,s') = R(s,a,s') + E[γR(s',A,S') − R(s,A,S') − γR(S,A,S')]`, and
//! `D_EPIC(R_A, R_B) = √((1 − ρ(C(R_A), C(R_B)))/2)` with `ρ` the Pearson correlation under the
//! coverage distribution `D_S × D_A × D_S` over `(s, a, s')`. Here `D_S` is a distribution over
//! states (default uniform) and `D_A(·|s)` one over each state's actions (default uniform; a
//! [`Policy`] in general, since states may have different action sets) — the same
//! distributions canonicalise and cover, as in the paper's experiments.
//!
//! **Representation.** Rewards are [`TransitionReward`]s `R(s,a,s') = u(s,a) + w(s')`. That class
//! contains every state, state-action and next-state reward and every potential shaping of
//! them (`u − Φ(s)`, `w + γΦ(s')`), and it is closed under `C`:
//! `C(R) = U(s,a) + W(s') + c` with `U = u − ū`, `ū(s) = Σ_a D_A(a|s) u(s,a)`, `W = w + γū` and
//! the constant `c = −E_{D_S}[w] − γE_{D_S}[ū]` (`proofs/epic.md`). Since `(s,a)` and `s'` are
//! independent under the coverage and `U` has conditional mean 0, the moments are exact sums:
//! `Cov(C_A, C_B) = E[U_A U_B] + Cov_{D_S}(W_A, W_B)`, so EPIC costs O(S·A) with no sampling and
//! no `S²A` tensor.
//!
//! **Properties** (`proofs/epic.md`): a pseudometric with values in [0, 1] (it is half the
//! `L²(D)` distance between the standardised canonical rewards, so the triangle inequality
//! holds); `D(R, R + γΦ(s') − Φ(s)) = 0` for every potential `Φ`; `D(R, cR) = 0` for `c > 0`;
//! `D(R, −R) = 1`. Shaping must be applied *on transitions*: the *expected* shaped reward
//! `r(s,a) + γ(PΦ)(s,a) − Φ(s)` of [`shaped_rewards`](super::shaping::shaped_rewards), lifted as a
//! function of `(s,a)` only, differs from `R` by the action-dependent `γ(PΦ)(s,a)`, which `C`
//! does not remove; its EPIC distance to `R` is in general positive.
//!
//! **Degenerate rewards.** If a canonical reward has zero variance under the coverage (its
//! standard deviation is at most `1e-12·(‖u‖∞ + ‖w‖∞)`, i.e. zero up to rounding: `R` is a
//! shaping of a constant), `ρ` is undefined: the distance is 0 when both are, and an error
//! otherwise.
//!
//! ```
//! use apprentice::envs::Garnet;
//! use apprentice::measure::epic::{epic_distance, TransitionReward};
//! let mdp = Garnet::new(10, 3, 3).discount(0.9).seed(2).build()?;
//! let r = TransitionReward::from_rows(&mdp, mdp.rewards())?;
//! let phi: Vec<f64> = (0..10).map(|s| (s * s) as f64 / 7.0).collect();
//! let shaped = r.shaped(&mdp, &phi)?.scaled(3.0)?;
//! assert!(epic_distance(&mdp, &r, &shaped)? < 1e-6);
//! assert!((epic_distance(&mdp, &r, &r.scaled(-1.0)?)? - 1.0).abs() < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{Mdp, Policy};

/// A reward on transitions of the form `R(s,a,s') = u(s,a) + w(s')`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionReward {
    /// `u(s,a)` per state-action row.
    pub state_action: Vec<f64>,
    /// `w(s')` per next state.
    pub next_state: Vec<f64>,
}

impl TransitionReward {
    /// `R(s,a,s') = r(s,a)` from per-row rewards.
    pub fn from_rows(mdp: &Mdp, rewards: &[f64]) -> Result<Self> {
        let r = TransitionReward {
            state_action: rewards.to_vec(),
            next_state: vec![0.0; mdp.n_states()],
        };
        r.check(mdp)?;
        Ok(r)
    }

    /// `R(s,a,s') = r(s)` from per-state rewards.
    pub fn from_states(mdp: &Mdp, rewards: &[f64]) -> Result<Self> {
        if rewards.len() != mdp.n_states() {
            return Err(Error::Shape {
                what: "state rewards (one per state)",
                expected: mdp.n_states(),
                found: rewards.len(),
            });
        }
        Self::from_rows(mdp, &mdp.expand_state_values(rewards))
    }

    /// `R(s,a,s') = u(s,a) + w(s')` from both parts.
    pub fn new(mdp: &Mdp, state_action: Vec<f64>, next_state: Vec<f64>) -> Result<Self> {
        let r = TransitionReward {
            state_action,
            next_state,
        };
        r.check(mdp)?;
        Ok(r)
    }

    /// Checks the lengths (one entry per row, one per state) and finiteness.
    pub fn check(&self, mdp: &Mdp) -> Result<()> {
        if self.state_action.len() != mdp.n_rows() {
            return Err(Error::Shape {
                what: "transition reward u(s,a) (one per state-action row)",
                expected: mdp.n_rows(),
                found: self.state_action.len(),
            });
        }
        if self.next_state.len() != mdp.n_states() {
            return Err(Error::Shape {
                what: "transition reward w(s') (one per state)",
                expected: mdp.n_states(),
                found: self.next_state.len(),
            });
        }
        ensure_finite(&self.state_action, "transition reward u(s,a)")?;
        ensure_finite(&self.next_state, "transition reward w(s')")
    }

    /// The potential shaping `R + γΦ(s') − Φ(s)` with the model's discount, exactly on
    /// transitions: `u − Φ(s)` and `w + γΦ`.
    pub fn shaped(&self, mdp: &Mdp, potential: &[f64]) -> Result<Self> {
        self.check(mdp)?;
        super::shaping::check_potential(mdp, potential)?;
        let g = mdp.discount();
        let mut u = self.state_action.clone();
        for (s, p) in potential.iter().enumerate() {
            for row in mdp.rows_of(s) {
                u[row] -= p;
            }
        }
        let w = self
            .next_state
            .iter()
            .zip(potential)
            .map(|(w, p)| w + g * p)
            .collect();
        TransitionReward::new(mdp, u, w)
    }

    /// `c·R` (any finite `c`).
    pub fn scaled(&self, c: f64) -> Result<Self> {
        if !c.is_finite() {
            return Err(Error::setting("scale", format!("must be finite, got {c}")));
        }
        Ok(TransitionReward {
            state_action: self.state_action.iter().map(|x| c * x).collect(),
            next_state: self.next_state.iter().map(|x| c * x).collect(),
        })
    }

    /// `R(s, a, s')`.
    pub fn value(&self, mdp: &Mdp, s: usize, a: usize, next: usize) -> f64 {
        self.state_action[mdp.row(s, a)] + self.next_state[next]
    }

    /// The expected reward per row under the model's dynamics, `u(s,a) + Σ_{s'} P(s'|s,a) w(s')`
    /// (what planning sees).
    pub fn expected(&self, mdp: &Mdp) -> Vec<f64> {
        (0..mdp.n_rows())
            .map(|row| self.state_action[row] + mdp.expect(row, &self.next_state))
            .collect()
    }
}

/// Settings of EPIC: the distributions `D_S` and `D_A` (default uniform).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Epic {
    /// `D_S` over states (sums to 1); `None`: uniform.
    pub state_distribution: Option<Vec<f64>>,
    /// `D_A(·|s)` per state; `None`: uniform over each state's actions.
    pub action_distribution: Option<Policy>,
}

/// A canonicalised reward `C(R)(s,a,s') = U(s,a) + W(s') + c`.
#[derive(Debug, Clone, PartialEq)]
pub struct CanonicalReward {
    /// `U = u − ū`, with `Σ_a D_A(a|s) U(s,a) = 0` for every `s`.
    pub state_action: Vec<f64>,
    /// `W = w + γū`.
    pub next_state: Vec<f64>,
    /// `c = −E_{D_S}[w] − γE_{D_S}[ū]`.
    pub constant: f64,
}

impl CanonicalReward {
    /// `C(R)(s, a, s')`.
    pub fn value(&self, mdp: &Mdp, s: usize, a: usize, next: usize) -> f64 {
        self.state_action[mdp.row(s, a)] + self.next_state[next] + self.constant
    }
}

/// An EPIC distance with the correlation it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpicDistance {
    /// `√((1 − ρ)/2)` ∈ [0, 1].
    pub distance: f64,
    /// The Pearson correlation `ρ` ∈ [−1, 1] of the canonical rewards (1 when both are
    /// constant).
    pub correlation: f64,
}

impl Epic {
    /// EPIC with the given state distribution (and uniform actions).
    pub fn with_state_distribution(mut self, d: Vec<f64>) -> Self {
        self.state_distribution = Some(d);
        self
    }
    /// EPIC with the given action distribution.
    pub fn with_action_distribution(mut self, p: Policy) -> Self {
        self.action_distribution = Some(p);
        self
    }

    /// The distributions `(D_S, D_A per row)`, checked against the model.
    fn distributions(&self, mdp: &Mdp) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = mdp.n_states();
        let ds = match &self.state_distribution {
            None => vec![1.0 / n as f64; n],
            Some(d) => {
                if d.len() != n {
                    return Err(Error::Shape {
                        what: "EPIC state distribution (one per state)",
                        expected: n,
                        found: d.len(),
                    });
                }
                mdp.with_initial(d.clone())
                    .map_err(|e| Error::setting("state_distribution", e.to_string()))?;
                d.clone()
            }
        };
        let da = match &self.action_distribution {
            None => Policy::uniform(mdp).row_probs(mdp),
            Some(p) => {
                p.check(mdp)?;
                p.row_probs(mdp)
            }
        };
        Ok((ds, da))
    }

    /// The canonical shaping `C(R)` (closed form, O(S·A)).
    pub fn canonicalise(&self, mdp: &Mdp, r: &TransitionReward) -> Result<CanonicalReward> {
        r.check(mdp)?;
        let (ds, da) = self.distributions(mdp)?;
        Ok(canonical(mdp, r, &ds, &da))
    }

    /// `D_EPIC(a, b)` with its correlation. Cost O(S·A).
    pub fn distance(
        &self,
        mdp: &Mdp,
        a: &TransitionReward,
        b: &TransitionReward,
    ) -> Result<EpicDistance> {
        a.check(mdp)?;
        b.check(mdp)?;
        let (ds, da) = self.distributions(mdp)?;
        let (ca, cb) = (canonical(mdp, a, &ds, &da), canonical(mdp, b, &ds, &da));
        let (va, vb) = (
            covariance(mdp, &ca, &ca, &ds, &da),
            covariance(mdp, &cb, &cb, &ds, &da),
        );
        let (ta, tb) = (threshold(a), threshold(b));
        let (const_a, const_b) = (va.sqrt() <= ta, vb.sqrt() <= tb);
        if const_a && const_b {
            return Ok(EpicDistance {
                distance: 0.0,
                correlation: 1.0,
            });
        }
        if const_a || const_b {
            return Err(Error::Unsupported(format!(
                "EPIC is undefined: the canonicalised {} reward is constant under the coverage distribution (it is a potential shaping of a constant), the other is not",
                if const_a { "first" } else { "second" }
            )));
        }
        let cov = covariance(mdp, &ca, &cb, &ds, &da);
        let rho = (cov / (va.sqrt() * vb.sqrt())).clamp(-1.0, 1.0);
        if !rho.is_finite() {
            return Err(Error::NonFinite {
                context: "EPIC correlation".into(),
            });
        }
        Ok(EpicDistance {
            distance: ((1.0 - rho) / 2.0).max(0.0).sqrt(),
            correlation: rho,
        })
    }
}

/// `D_EPIC(a, b)` with uniform `D_S` and `D_A`.
pub fn epic_distance(mdp: &Mdp, a: &TransitionReward, b: &TransitionReward) -> Result<f64> {
    Ok(Epic::default().distance(mdp, a, b)?.distance)
}

/// Standard deviations at or below this are zero up to rounding.
fn threshold(r: &TransitionReward) -> f64 {
    let sup = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    1e-12 * (sup(&r.state_action) + sup(&r.next_state))
}

fn canonical(mdp: &Mdp, r: &TransitionReward, ds: &[f64], da: &[f64]) -> CanonicalReward {
    let g = mdp.discount();
    let n = mdp.n_states();
    let mut ubar = vec![0.0; n];
    let mut u = r.state_action.clone();
    for (s, ub) in ubar.iter_mut().enumerate() {
        let rows = mdp.rows_of(s);
        *ub = rows.clone().map(|row| da[row] * r.state_action[row]).sum();
        for row in rows {
            u[row] -= *ub;
        }
    }
    let w: Vec<f64> = r
        .next_state
        .iter()
        .zip(&ubar)
        .map(|(w, ub)| w + g * ub)
        .collect();
    let ew: f64 = ds.iter().zip(&r.next_state).map(|(p, x)| p * x).sum();
    let eu: f64 = ds.iter().zip(&ubar).map(|(p, x)| p * x).sum();
    CanonicalReward {
        state_action: u,
        next_state: w,
        constant: -ew - g * eu,
    }
}

/// `Cov(C_a, C_b)` under `D_S × D_A × D_S` for canonical rewards: `(s,a)` and `s'` are
/// independent, so it is `Cov(U_a, U_b) + Cov(W_a, W_b)` (both centred explicitly).
fn covariance(mdp: &Mdp, a: &CanonicalReward, b: &CanonicalReward, ds: &[f64], da: &[f64]) -> f64 {
    let n = mdp.n_states();
    let weight = |row: usize, s: usize| ds[s] * da[row];
    let (mut mua, mut mub) = (0.0, 0.0);
    for s in 0..n {
        for row in mdp.rows_of(s) {
            mua += weight(row, s) * a.state_action[row];
            mub += weight(row, s) * b.state_action[row];
        }
    }
    let mut cu = 0.0;
    for s in 0..n {
        for row in mdp.rows_of(s) {
            // Parenthesised so that Cov(a, b) and Cov(b, a) round identically.
            cu += weight(row, s) * ((a.state_action[row] - mua) * (b.state_action[row] - mub));
        }
    }
    let wa: f64 = ds.iter().zip(&a.next_state).map(|(p, x)| p * x).sum();
    let wb: f64 = ds.iter().zip(&b.next_state).map(|(p, x)| p * x).sum();
    let cw: f64 = (0..n)
        .map(|s| ds[s] * ((a.next_state[s] - wa) * (b.next_state[s] - wb)))
        .sum();
    cu + cw
}

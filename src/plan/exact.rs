//! Exact rational optimality certificate for small discounted models
//! (`proofs/exact_certificate.md`; docs/theory.md §1.7, docs/design.md "Numerics").
//!
//! Every probability, reward, policy probability and the discount is read as **the exact
//! decimal its `f64` prints as**: Rust's `{:?}` formatting gives the shortest decimal that
//! round-trips to the same `f64`, and that string is parsed into a `BigRational` exactly, so the
//! `f64` nearest to 0.1 is read as 1/10 (not as the dyadic 3602879701896397/2⁵⁵). Under this
//! reading:
//! 1. every transition row must sum to exactly 1 (else [`ExactError::RowSum`] naming the row;
//!    note that 0.1 + 0.2 + 0.7 is exactly 1 here although it is not in binary), and a
//!    stochastic policy's probabilities must sum to exactly 1 per state;
//! 2. `(I − γP_π)V = r_π` is solved exactly by fraction-free Gaussian elimination (Bareiss 1968)
//!    on the row-scaled integer matrix; `I − γP_π` is strictly diagonally dominant, so every
//!    leading minor is non-zero and no pivoting is needed;
//! 3. every Bellman inequality `r(s,a) + γ Σ_{s'} P(s'|s,a) V(s') ≤ V(s)` is checked exactly.
//!    All hold iff `V = V^π` is a fixed point of `T`, i.e. `V^π = V*` and `π` is optimal
//!    (Puterman 1994 Thm 6.2.2, the LP primal feasibility of docs/theory.md §1.7).
//!
//! The outcome says whether `π` is optimal, names the worst violation (state, action, exact gap
//! as a fraction string and as `f64`) and gives `V^π` exactly and as `f64`.
//!
//! Cost: O(S³) big-integer operations on numbers whose size grows to that of `det(I − γP_π)`
//! scaled to integers (≈ S × the digits of the inputs), plus O(nnz) rational operations for the
//! inequalities. Models with more than [`ExactCertificate::max_states`] states
//! ([`DEFAULT_MAX_STATES`] = 200 by default) are refused with [`ExactError::TooLarge`].
//! Measured (release, one core): S = 200, A = 3 with probabilities in twentieths and two-digit
//! rewards, 0.3 s (values of ≈ 490 digits); a renormalised Garnet(200, 4, 5), whose
//! probabilities have 17 significant digits, 52 s (≈ 7 000 digits); Garnet(100, 4, 5), 3.8 s.
//!
//! Floating-point models such as Garnet rarely have rows whose shortest decimals sum to
//! exactly 1: certify them with [`ExactCertificate::renormalise`] (the verdict is then about the
//! renormalised model). Certify deterministic policies (e.g. the greedy policy of a solver);
//! a stochastic policy must sum to exactly 1 per state as decimals.
//!
//! ```
//! use apprentice::mdp::{Mdp, Policy, Rewards};
//! use apprentice::plan::exact::ExactCertificate;
//! // One state, two self-loops with rewards 0.1 and 0.3, γ = 0.5.
//! let mdp = Mdp::builder(1, 2).transition(0, 0, 0, 1.0).transition(0, 1, 0, 1.0)
//!     .rewards(Rewards::PerRow(vec![0.1, 0.3])).discount(0.5).build()?;
//! let good = ExactCertificate::default().solve(&mdp, &Policy::Deterministic(vec![1]))?;
//! assert!(good.optimal);
//! assert_eq!(good.values_exact[0], "3/5");                // 0.3/(1 − 0.5)
//! let bad = ExactCertificate::default().solve(&mdp, &Policy::Deterministic(vec![0]))?;
//! assert!(!bad.optimal);
//! let v = bad.worst_violation.unwrap();                   // 0.3 + 0.5·(1/5) − 1/5
//! assert_eq!((v.state, v.action, v.gap.as_str()), (0, 1, "1/5"));
//! # Ok::<(), apprentice::Error>(())
//! ```

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};

use crate::error::{Error, Result};
use crate::mdp::{Mdp, Policy};

/// Default size limit of the exact certificate.
pub const DEFAULT_MAX_STATES: usize = 200;

pub use crate::error::ExactError;

/// Settings of the exact certificate: `ExactCertificate::default().with_renormalise(true)`,
/// checked by [`ExactCertificate::check`] at the start of [`ExactCertificate::solve`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct ExactCertificate {
    /// Refuse models with more states than this.
    pub max_states: usize,
    /// Divide each transition row by its exact decimal sum instead of refusing rows that do not
    /// sum to exactly 1 (the certificate is then about the renormalised model). Off by default.
    pub renormalise: bool,
}

impl Default for ExactCertificate {
    fn default() -> Self {
        ExactCertificate {
            max_states: DEFAULT_MAX_STATES,
            renormalise: false,
        }
    }
}

/// A Bellman inequality that fails: `Q^π(s,a) − V^π(s) = gap > 0`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Violation {
    /// The state `s`.
    pub state: usize,
    /// The action `a`.
    pub action: usize,
    /// The exact gap as a reduced fraction (`"p/q"`, or `"p"` when an integer).
    pub gap: String,
    /// The gap rounded to `f64`.
    pub gap_f64: f64,
}

/// The certificate's verdict with its evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ExactOutcome {
    /// True iff every Bellman inequality holds exactly (the policy is optimal).
    pub optimal: bool,
    /// The largest positive gap `r(s,a) + γP(·|s,a)V − V(s)` (first in row order on ties);
    /// `None` when the policy is optimal.
    pub worst_violation: Option<Violation>,
    /// Number of violated inequalities.
    pub violations: usize,
    /// `V^π` rounded to `f64`.
    pub values: Vec<f64>,
    /// `V^π` as exact reduced fractions.
    pub values_exact: Vec<String>,
    /// The discount as read (e.g. `"9/10"`).
    pub discount_exact: String,
}

/// The exact decimal an `f64` prints as (shortest round-trip form), or `None` if not finite.
///
/// ```
/// use apprentice::plan::exact::exact_decimal;
/// assert_eq!(exact_decimal(0.1).unwrap().to_string(), "1/10");
/// assert_eq!(exact_decimal(-2.5e-7).unwrap().to_string(), "-1/4000000");
/// ```
pub fn exact_decimal(x: f64) -> Option<BigRational> {
    if !x.is_finite() {
        return None;
    }
    parse_decimal(&format!("{x:?}"))
}

/// Parses `[-]digits[.digits][e[-]digits]` exactly.
fn parse_decimal(s: &str) -> Option<BigRational> {
    let (neg, body) = match s.strip_prefix('-') {
        Some(b) => (true, b),
        None => (false, s),
    };
    let (mant, exp) = match body.find(['e', 'E']) {
        Some(i) => (&body[..i], body[i + 1..].parse::<i64>().ok()?),
        None => (body, 0),
    };
    let (int, frac) = match mant.find('.') {
        Some(i) => (&mant[..i], &mant[i + 1..]),
        None => (mant, ""),
    };
    let digits: String = int.chars().chain(frac.chars()).collect();
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let mut num = BigInt::parse_bytes(digits.as_bytes(), 10)?;
    if neg {
        num = -num;
    }
    let e10 = exp - frac.len() as i64;
    let ten = BigInt::from(10u32);
    let e_abs = u32::try_from(e10.unsigned_abs()).ok()?;
    Some(if e10 >= 0 {
        BigRational::from_integer(num * ten.pow(e_abs))
    } else {
        BigRational::new(num, ten.pow(e_abs))
    })
}

fn read(x: f64, what: impl FnOnce() -> String) -> Result<BigRational> {
    exact_decimal(x).ok_or_else(|| {
        Error::from(ExactError::NotFinite {
            what: what(),
            value: x,
        })
    })
}

fn lcm(a: &BigInt, b: &BigInt) -> BigInt {
    // The reduced form of a/b has denominator b/gcd(a, b), so lcm(a, b) = a · that.
    let reduced = BigRational::new(a.clone(), b.clone());
    a * reduced.denom()
}

impl ExactCertificate {
    /// Sets the size limit (states).
    pub fn with_max_states(mut self, max_states: usize) -> Self {
        self.max_states = max_states;
        self
    }
    /// Renormalises each transition row by its exact decimal sum (or not).
    pub fn with_renormalise(mut self, renormalise: bool) -> Self {
        self.renormalise = renormalise;
        self
    }

    /// Checks the settings: `max_states` at least 1 (every model has a state). The error names
    /// the field.
    pub fn check(&self) -> Result<()> {
        crate::error::check_limit("max_states", Some(self.max_states))
    }

    /// Checks the model against the settings (size limit, discount below 1).
    fn check_model(&self, mdp: &Mdp) -> Result<()> {
        super::require_discounted(mdp, "the exact certificate")?;
        if mdp.n_states() > self.max_states {
            return Err(ExactError::TooLarge {
                n_states: mdp.n_states(),
                max_states: self.max_states,
            }
            .into());
        }
        Ok(())
    }

    /// Certifies (or refutes) the optimality of `policy` exactly: solves
    /// `(I − γP_π)V = r_π` in rationals and checks every Bellman inequality.
    pub fn solve(&self, mdp: &Mdp, policy: &Policy) -> Result<ExactOutcome> {
        self.check()?;
        self.check_model(mdp)?;
        policy.check(mdp)?;
        let n = mdp.n_states();
        let gamma = read(mdp.discount(), || "the discount".into())?;

        // Transition rows as exact decimals (checked or renormalised) and rewards.
        let mut rows: Vec<Vec<(usize, BigRational)>> = Vec::with_capacity(mdp.n_rows());
        let mut rewards: Vec<BigRational> = Vec::with_capacity(mdp.n_rows());
        for s in 0..n {
            for (a, row) in mdp.rows_of(s).enumerate() {
                let (ns, ps) = mdp.successors(row);
                let mut entries = Vec::with_capacity(ns.len());
                let mut sum = BigRational::zero();
                for (&j, &p) in ns.iter().zip(ps) {
                    let q = read(p, || format!("P({j}|{s},{a})"))?;
                    sum += &q;
                    entries.push((j as usize, q));
                }
                if !sum.is_one() {
                    if self.renormalise && sum.is_positive() {
                        for e in &mut entries {
                            e.1 = &e.1 / &sum;
                        }
                    } else {
                        return Err(ExactError::RowSum {
                            row,
                            state: s,
                            action: a,
                            sum: sum.to_string(),
                        }
                        .into());
                    }
                }
                rows.push(entries);
                rewards.push(read(mdp.rewards()[row], || format!("r({s},{a})"))?);
            }
        }

        // Policy probabilities per row (exact).
        let mut pi: Vec<Vec<(usize, BigRational)>> = Vec::with_capacity(n);
        for s in 0..n {
            let mut acts = Vec::new();
            match policy {
                Policy::Deterministic(d) => {
                    acts.push((mdp.row(s, d[s] as usize), BigRational::one()));
                }
                Policy::Stochastic(p) => {
                    let mut sum = BigRational::zero();
                    for row in mdp.rows_of(s) {
                        if p[row] != 0.0 {
                            let q = read(p[row], || format!("π at row {row}"))?;
                            sum += &q;
                            acts.push((row, q));
                        }
                    }
                    if !sum.is_one() {
                        return Err(ExactError::PolicySum {
                            state: s,
                            sum: sum.to_string(),
                        }
                        .into());
                    }
                }
            }
            pi.push(acts);
        }

        // Augmented rational system [I − γP_π | r_π], then each row scaled to integers.
        let mut m: Vec<Vec<BigInt>> = Vec::with_capacity(n);
        for (s, acts) in pi.iter().enumerate() {
            let mut rat = vec![BigRational::zero(); n + 1];
            rat[s] = BigRational::one();
            for (row, w) in acts {
                rat[n] += w * &rewards[*row];
                let gw = &gamma * w;
                for (j, p) in &rows[*row] {
                    rat[*j] -= &gw * p;
                }
            }
            let mut l = BigInt::one();
            for q in rat.iter().filter(|q| !q.is_zero()) {
                l = lcm(&l, q.denom());
            }
            let lr = BigRational::from_integer(l);
            m.push(rat.iter().map(|q| (q * &lr).to_integer()).collect());
        }
        let (y, det) = bareiss_solve(m)?;
        let values_q: Vec<BigRational> = y
            .into_iter()
            .map(|yi| BigRational::new(yi, det.clone()))
            .collect();

        // Every Bellman inequality, exactly.
        let mut worst: Option<(usize, usize, BigRational)> = None;
        let mut violations = 0;
        for s in 0..n {
            for (a, row) in mdp.rows_of(s).enumerate() {
                let mut q = BigRational::zero();
                for (j, p) in &rows[row] {
                    q += p * &values_q[*j];
                }
                let gap = &rewards[row] + &gamma * q - &values_q[s];
                if gap.is_positive() {
                    violations += 1;
                    if worst.as_ref().is_none_or(|w| gap > w.2) {
                        worst = Some((s, a, gap));
                    }
                }
            }
        }
        let worst_violation = worst.map(|(state, action, gap)| Violation {
            state,
            action,
            gap_f64: gap.to_f64().unwrap_or(f64::NAN),
            gap: gap.to_string(),
        });
        Ok(ExactOutcome {
            optimal: violations == 0,
            worst_violation,
            violations,
            values: values_q
                .iter()
                .map(|v| v.to_f64().unwrap_or(f64::NAN))
                .collect(),
            values_exact: values_q.iter().map(|v| v.to_string()).collect(),
            discount_exact: gamma.to_string(),
        })
    }
}

/// Solves the integer system `[A | b]` (n × (n+1)) by Bareiss elimination without pivoting
/// (valid when every leading minor is non-zero). Returns `y` and `D = det A` with `x = y / D`.
fn bareiss_solve(mut m: Vec<Vec<BigInt>>) -> Result<(Vec<BigInt>, BigInt)> {
    let n = m.len();
    let mut prev = BigInt::one();
    for k in 0..n {
        if m[k][k].is_zero() {
            return Err(ExactError::Singular { index: k }.into());
        }
        let (top, bottom) = m.split_at_mut(k + 1);
        let pivot_row = &top[k];
        let pivot = &pivot_row[k];
        for row in bottom.iter_mut() {
            let factor = std::mem::take(&mut row[k]);
            for j in k + 1..=n {
                let t = &row[j] * pivot - &factor * &pivot_row[j];
                row[j] = t / &prev; // exact (Sylvester's identity)
            }
        }
        prev = m[k][k].clone();
    }
    let det = prev;
    // Back substitution in integers: y_i = x_i · D is an integer (Cramer's rule).
    let mut y = vec![BigInt::zero(); n];
    for i in (0..n).rev() {
        let mut acc = &m[i][n] * &det;
        for j in i + 1..n {
            acc -= &m[i][j] * &y[j];
        }
        y[i] = acc / &m[i][i]; // exact
    }
    Ok((y, det))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Rewards;

    #[test]
    fn decimals_are_read_exactly() {
        let r = |x: f64| exact_decimal(x).unwrap().to_string();
        assert_eq!(r(0.1), "1/10");
        assert_eq!(r(0.7), "7/10");
        assert_eq!(r(1.0), "1");
        assert_eq!(r(-3.25), "-13/4");
        assert_eq!(r(1e21), "1000000000000000000000");
        assert_eq!(r(1e-7), "1/10000000");
        assert_eq!(r(123.456e5), "12345600");
        assert!(exact_decimal(f64::NAN).is_none());
        assert!(exact_decimal(f64::INFINITY).is_none());
        // 0.1 + 0.2 + 0.7 is exactly 1 as decimals.
        let s =
            exact_decimal(0.1).unwrap() + exact_decimal(0.2).unwrap() + exact_decimal(0.7).unwrap();
        assert!(s.is_one());
        // The smallest subnormal still parses.
        assert!(exact_decimal(5e-324).unwrap().is_positive());
    }

    #[test]
    fn bareiss_solves_a_small_system() {
        // [[2, 1], [1, 3]] x = [3, 5] → x = (4/5, 7/5), det 5.
        let m = vec![
            vec![BigInt::from(2), BigInt::from(1), BigInt::from(3)],
            vec![BigInt::from(1), BigInt::from(3), BigInt::from(5)],
        ];
        let (y, d) = bareiss_solve(m).unwrap();
        assert_eq!(d, BigInt::from(5));
        assert_eq!(y, vec![BigInt::from(4), BigInt::from(7)]);
    }

    #[test]
    fn rows_must_sum_exactly() {
        let third = 1.0 / 3.0;
        let m = Mdp::builder(3, 1)
            .transitions_rows(vec![
                vec![(0, 1.0)],
                vec![(0, third), (1, third), (2, third)],
                vec![(2, 1.0)],
            ])
            .rewards(Rewards::PerRow(vec![1.0, 0.0, 0.0]))
            .discount(0.5)
            .build()
            .unwrap();
        let e = ExactCertificate::default()
            .solve(&m, &Policy::Deterministic(vec![0, 0, 0]))
            .unwrap_err();
        match e {
            Error::Exact(ExactError::RowSum {
                row, state, action, ..
            }) => assert_eq!((row, state, action), (1, 1, 0)),
            other => panic!("unexpected {other:?}"),
        }
        // Renormalising certifies the renormalised model instead.
        let ok = ExactCertificate {
            renormalise: true,
            ..Default::default()
        }
        .solve(&m, &Policy::Deterministic(vec![0, 0, 0]))
        .unwrap();
        assert!(ok.optimal);
        assert_eq!(ok.values_exact[0], "2");
    }

    #[test]
    fn policy_sums_and_size_limit() {
        let m = Mdp::builder(2, 2)
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 1, 1.0)
            .transition(1, 0, 1, 1.0)
            .transition(1, 1, 0, 1.0)
            .rewards(Rewards::PerState(vec![0.0, 1.0]))
            .discount(0.9)
            .build()
            .unwrap();
        let third = 1.0 / 3.0;
        let p = Policy::Stochastic(vec![third, 1.0 - third, 0.5, 0.5]);
        // 0.3333333333333333 + 0.6666666666666667 = 1 exactly as decimals: accepted.
        assert!(ExactCertificate::default().solve(&m, &p).is_ok());
        let p = Policy::Stochastic(vec![0.5, 0.5, third, 2.0 * third - 1e-16]);
        p.check(&m).unwrap(); // within the f64 tolerance 1e-9 …
        let e = ExactCertificate::default().solve(&m, &p).unwrap_err();
        // … but 0.3333333333333333 + 0.6666666666666665 ≠ 1 exactly.
        assert!(matches!(
            e,
            Error::Exact(ExactError::PolicySum { state: 1, .. })
        ));
        let small = ExactCertificate {
            max_states: 1,
            ..Default::default()
        };
        assert!(matches!(
            small.solve(&m, &Policy::Deterministic(vec![1, 0])),
            Err(Error::Exact(ExactError::TooLarge {
                n_states: 2,
                max_states: 1
            }))
        ));
        assert!(matches!(
            ExactCertificate::default().solve(&m, &Policy::Deterministic(vec![1])),
            Err(Error::Policy(_))
        ));
        let out = ExactCertificate::default()
            .solve(&m, &Policy::Deterministic(vec![1, 0]))
            .unwrap();
        assert!(out.optimal && out.worst_violation.is_none());
        assert_eq!(out.values_exact, vec!["9", "10"]);
        assert_eq!(out.discount_exact, "9/10");
    }
}

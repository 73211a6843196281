//! Planning: a solver comparison on Garnet(S, 4, 5) models (γ = 0.99): iterations, solve time
//! and the certified bounds of value iteration (Jacobi and Gauss–Seidel), policy iteration,
//! modified policy iteration and (small S) the LP; and one value-iteration sweep's effective
//! bandwidth as a fraction of a STREAM-like triad on the same machine.

use std::time::Instant;

use serde_json::json;

use super::bandwidth::{sweep_bytes, sweep_seconds, triad};
use super::plot::{line_chart, Axes, Series};
use super::{num, table, Event, EventObserver, Figure, Section, Settings};
use crate::envs::Garnet;
use crate::mdp::Mdp;
use crate::plan::{
    LinearProgramming, ModifiedPolicyIteration, PolicyIteration, Solution, ValueIteration,
};
use crate::Result;

/// A solver of the comparison: its name and how it is run.
pub type Solver = (&'static str, fn(&Mdp) -> Result<Solution>);

/// The solvers, in table order (certified tolerance 1e-8 for the iterative ones).
pub const SOLVERS: &[Solver] = &[
    ("vi", |m| {
        ValueIteration::default().with_tolerance(1e-8).solve(m)
    }),
    ("gs", |m| {
        ValueIteration::gauss_seidel().with_tolerance(1e-8).solve(m)
    }),
    ("pi", |m| PolicyIteration::default().solve(m)),
    ("mpi", |m| {
        ModifiedPolicyIteration::default()
            .with_tolerance(1e-8)
            .solve(m)
    }),
    ("lp", |m| {
        Ok(LinearProgramming::default().solve(m)?.solution)
    }),
];

/// Largest S given to the LP (its interior-point factor fills in on random successors).
pub const LP_MAX_STATES: usize = 1000;

/// One row of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Number of states.
    pub states: usize,
    /// Solver name.
    pub method: &'static str,
    /// Iterations.
    pub iterations: usize,
    /// Solve time (generation excluded).
    pub seconds: f64,
    /// Certified `‖V − V*‖∞`.
    pub bound: f64,
    /// Certified loss of the greedy policy.
    pub policy_loss_bound: f64,
    /// `max_s |V(s) − V_pi(s)|` against policy iteration.
    pub disagreement: f64,
}

/// Solves Garnet(S, 4, 5), γ = 0.99, seed 42, with every solver.
pub fn compare(states: usize) -> Result<Vec<Row>> {
    let mdp = Garnet::new(states, 4, 5).discount(0.99).seed(42).build()?;
    let mut rows = Vec::new();
    let mut reference: Option<Vec<f64>> = None;
    let mut sols = Vec::new();
    for (name, solve) in SOLVERS {
        if *name == "lp" && states > LP_MAX_STATES {
            continue;
        }
        let t = Instant::now();
        let sol = solve(&mdp)?;
        let secs = t.elapsed().as_secs_f64();
        if *name == "pi" {
            reference = Some(sol.values.clone());
        }
        sols.push((*name, sol, secs));
    }
    let reference = reference.unwrap_or_default();
    for (name, sol, secs) in sols {
        let disagreement = sol
            .values
            .iter()
            .zip(&reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        rows.push(Row {
            states,
            method: name,
            iterations: sol.iterations,
            seconds: secs,
            bound: sol.bound,
            policy_loss_bound: sol.policy_loss_bound,
            disagreement,
        });
    }
    Ok(rows)
}

/// One bandwidth measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct Bandwidth {
    /// States of the Garnet model.
    pub states: usize,
    /// Random or local (±32) successors.
    pub local: bool,
    /// Best sweep time.
    pub seconds: f64,
    /// Streamed bytes per second, GB/s.
    pub streamed: f64,
    /// Counted bytes (streamed + gathers) per second, GB/s.
    pub effective: f64,
    /// `effective` as a fraction of the all-thread triad.
    pub fraction: f64,
}

/// The report section.
pub fn section(settings: &Settings, observer: &mut EventObserver<'_>) -> Result<Section> {
    let sizes: &[usize] = if settings.quick {
        &[500, 10_000]
    } else {
        &[1000, 10_000, 100_000]
    };
    let mut rows = Vec::new();
    for &s in sizes {
        observer(Event::Step(&format!("planning: solvers on S = {s}")));
        rows.extend(compare(s)?);
    }
    observer(Event::Step("planning: bandwidth"));
    let threads = rayon::current_num_threads();
    let n_triad = if settings.quick {
        4_000_000
    } else {
        20_000_000
    };
    let bw1 = triad(n_triad, 1, 5);
    let bw = triad(n_triad, threads, 5);
    // V must outgrow the caches for the gather count to mean misses: S = 10⁶ (8 MB of V).
    let sweep_states = 1_000_000;
    let mut bands = Vec::new();
    for local in [false, true] {
        let mut g = Garnet::new(sweep_states, 4, 5).discount(0.99).seed(42);
        if local {
            g = g.local(32);
        }
        let mdp = g.build()?;
        let secs = sweep_seconds(&mdp, if settings.quick { 5 } else { 20 });
        let (streamed, gathers) = sweep_bytes(&mdp, !local);
        let effective = (streamed + gathers) / secs / 1e9;
        bands.push(Bandwidth {
            states: sweep_states,
            local,
            seconds: secs,
            streamed: streamed / secs / 1e9,
            effective,
            fraction: effective / bw,
        });
    }
    let solver_rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.states.to_string(),
                r.method.to_string(),
                r.iterations.to_string(),
                format!("{:.3}", r.seconds),
                format!("{:.1e}", r.bound),
                format!("{:.1e}", r.policy_loss_bound),
                format!("{:.1e}", r.disagreement),
            ]
        })
        .collect();
    let band_rows: Vec<Vec<String>> = bands
        .iter()
        .map(|b| {
            vec![
                b.states.to_string(),
                if b.local { "local ±32" } else { "random" }.to_string(),
                format!("{:.2}", b.seconds * 1e3),
                format!("{:.1}", b.streamed),
                format!("{:.1}", b.effective),
                format!("{:.0} %", 100.0 * b.fraction),
            ]
        })
        .collect();
    let markdown = format!(
        "**Setup.** Garnet(S, 4, 5), γ = 0.99, seed 42, random successors; iterative methods to a \
         certified ‖V − V*‖∞ ≤ 1e-8; the LP (clarabel) only for S ≤ {lp}. Solve time excludes \
         generation; wall-clock times on this machine, noisy when other work runs (reported, \
         never asserted). Disagreement = max |V − V_pi|.\n\n{t}\n\
         **Bandwidth.** STREAM-like triad ({m} M doubles): {bw1:.1} GB/s on 1 thread, {bw:.1} \
         GB/s on {threads} threads. One Jacobi sweep on Garnet({s}, 4, 5) counts the streamed CSR \
         arrays, rewards and value vectors plus, for random successors, one 64-byte cache line per \
         read of V:\n\n{b}\n\
         ![solve time](planning.svg)\n\n\
         **Reading.** The bound column is proven (`‖V − V*‖∞ ≤ bound`); the disagreement with \
         policy iteration must stay below the sum of the two bounds. Jacobi VI stops on the span \
         (MacQueen) rule, which on these fast-mixing random models collapses within a few dozen \
         sweeps; Gauss–Seidel is certified through MacQueen bounds of a Jacobi sweep checked \
         every few sweeps plus its own contraction bound, and on these models it needs far more \
         sweeps than Jacobi to certify the same tolerance (measured, not tuned). A fraction of \
         the triad above 100 % means the counted gathers hit cache more often than assumed; \
         the triad itself varies with other load on the machine.\n",
        lp = LP_MAX_STATES,
        t = table(
            &[
                "S",
                "method",
                "iterations",
                "solve s",
                "bound",
                "policy-loss bound",
                "disagreement"
            ],
            &solver_rows
        ),
        m = n_triad / 1_000_000,
        s = sweep_states,
        b = table(
            &[
                "S",
                "successors",
                "sweep ms",
                "streamed GB/s",
                "effective GB/s (incl. gathers)",
                "fraction of triad"
            ],
            &band_rows
        ),
    );
    Ok(Section {
        key: "planning",
        title: "Planning: solvers on Garnet models and the sweep's bandwidth".into(),
        markdown,
        json: json!({
            "solvers": rows.iter().map(|r| json!({"states": r.states, "method": r.method,
                "iterations": r.iterations, "seconds": num(r.seconds), "bound": num(r.bound),
                "policy_loss_bound": num(r.policy_loss_bound), "disagreement": num(r.disagreement)})).collect::<Vec<_>>(),
            "triad_gbs": {"one_thread": num(bw1), "all_threads": num(bw), "threads": threads},
            "sweep": bands.iter().map(|b| json!({"states": b.states, "local": b.local,
                "seconds": num(b.seconds), "streamed_gbs": num(b.streamed), "effective_gbs": num(b.effective), "fraction_of_triad": num(b.fraction)})).collect::<Vec<_>>(),
        }),
        figures: vec![Figure {
            file: "planning.svg".into(),
            svg: line_chart(
                &Axes {
                    title: "Garnet(S, 4, 5), γ = 0.99: solve time to a certified 1e-8".into(),
                    x_label: "states S".into(),
                    y_label: "solve seconds".into(),
                    log_x: true,
                    log_y: true,
                    legend_top: false,
                },
                &SOLVERS
                    .iter()
                    .map(|(name, _)| {
                        Series::new(
                            *name,
                            rows.iter()
                                .filter(|r| r.method == *name)
                                .map(|r| (r.states as f64, r.seconds.max(1e-6)))
                                .collect(),
                        )
                    })
                    .collect::<Vec<_>>(),
            )?,
        }],
    })
}

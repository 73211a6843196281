//! Compounding errors: `J(π) − J(π*)` against the horizon `T` on log-log axes for behaviour
//! cloning, Forward Training, DAgger and AggreVaTe on the docs/theory.md §2 families (IL2
//! UniformCliff, IL3 RecoveryChain, IL3′ AbsorbingCliff), with the fitted slope of each curve
//! printed beside docs/theory.md's range for it. Everything is exact (dynamic programming, no sampling),
//! so the numbers are the same in the quick and the full report.
//!
//! Each curve is one entry of [`CURVES`]: a learner/family pair, the regime, and the range of
//! slopes docs/theory.md predicts. `docs/compounding-errors.md` explains the families.

use serde_json::json;

use super::plot::{line_chart, Axes, Series};
use super::stats::loglog_slope;
use super::{num, nums, table, Event, EventObserver, Figure, Section, Settings};
use crate::envs::imitation::{absorbing_cliff, recovery_chain, uniform_cliff, ImitationFamily};
use crate::imitate::{
    Aggrevate, BehaviourCloning, Dagger, DataAggregation, DeterministicExpert, ForwardTraining,
    ImitationProblem, TabularClassifier, Unlabelled,
};
use crate::Result;

/// One curve: `gap(T, ε) = J(π) − J(π*)`, and what docs/theory.md says about its slope.
#[derive(Debug, Clone, Copy)]
pub struct Curve {
    /// Legend: method and family.
    pub label: &'static str,
    /// Per-step error ε of the controlled learners (and of the regime).
    pub epsilon: f64,
    /// docs/theory.md's slope range `[lo, hi]` for this regime.
    pub expected: (f64, f64),
    /// Where the range comes from, and why.
    pub theory: &'static str,
    /// `J(π) − J(π*)` at horizon `T`.
    pub gap: fn(usize, f64) -> Result<f64>,
}

/// BC with docs/theory.md's controlled-error classifier on IL2: error ε at `g`, action 1 (wrong) at the
/// never-demonstrated `b`.
fn bc_il2(t: usize, eps: f64) -> Result<f64> {
    let f = uniform_cliff(t, eps)?;
    let p = ImitationProblem::new(&f.family.mdp, None)?;
    let out = BehaviourCloning::default()
        .with_classifier(
            TabularClassifier::controlled_error(vec![eps, 0.0])
                .with_unlabelled(Unlabelled::Action(1)),
        )
        .fit(&p, &DeterministicExpert(f.family.expert.clone()))?;
    Ok(out.cost - out.expert_cost)
}

/// Forward Training on IL3 with a learner of own-distribution error ε in both states.
fn forward_il3(t: usize, eps: f64) -> Result<f64> {
    let f = recovery_chain(t, eps)?;
    let p = ImitationProblem::new(&f.family.mdp, None)?;
    let out = ForwardTraining::default()
        .with_classifier(TabularClassifier::controlled_error(vec![eps, eps]))
        .run(&p, &DeterministicExpert(f.family.expert.clone()))?;
    Ok(out.cost - out.expert_cost)
}

/// Forward Training on IL3′ (absorbing errors, `u = T − 1`), error ε at `g`.
fn forward_il3b(t: usize, eps: f64) -> Result<f64> {
    let f = absorbing_cliff(t, eps)?;
    let p = ImitationProblem::new(&f.family.mdp, None)?;
    let out = ForwardTraining::default()
        .with_classifier(TabularClassifier::controlled_error(vec![eps, 0.0]))
        .run(&p, &DeterministicExpert(f.family.expert.clone()))?;
    Ok(out.cost - out.expert_cost)
}

/// The uniform per-episode mixture's `J − J*` of an interactive learner on a family: DAgger
/// (β₁ = 1 then 0) or AggreVaTe (β ≡ 0), both N = 10 exact rounds with Follow-the-Leader.
fn interactive_gap(f: &ImitationFamily, aggrevate: bool) -> Result<f64> {
    let p = ImitationProblem::new(&f.mdp, None)?;
    let e = DeterministicExpert(f.expert.clone());
    let mut ftl = DataAggregation::default();
    Ok(if aggrevate {
        let out = Aggrevate::default().run(&p, &e, &mut ftl)?;
        out.mixture_cost - out.expert_cost
    } else {
        let out = Dagger::default().run(&p, &e, &mut ftl)?;
        out.mixture_cost - out.expert_cost
    })
}

/// DAgger's mixture on IL2.
fn dagger_il2(t: usize, eps: f64) -> Result<f64> {
    interactive_gap(&uniform_cliff(t, eps)?.family, false)
}

/// AggreVaTe's mixture on IL2.
fn aggrevate_il2(t: usize, eps: f64) -> Result<f64> {
    interactive_gap(&uniform_cliff(t, eps)?.family, true)
}

/// AggreVaTe's mixture on IL3′.
fn aggrevate_il3b(t: usize, eps: f64) -> Result<f64> {
    interactive_gap(&absorbing_cliff(t, eps)?.family, true)
}

/// The curves of the section, in legend order.
pub const CURVES: &[Curve] = &[
    Curve {
        label: "BC on IL2",
        epsilon: 1e-4,
        expected: (1.9, 2.0),
        theory: "docs/theory.md §2.1: J_BC ≈ εT²/2 while Tε ≪ 1",
        gap: bc_il2,
    },
    Curve {
        label: "Forward on IL3",
        epsilon: 1e-4,
        expected: (1.0 - 1e-6, 1.0 + 1e-6),
        theory: "docs/theory.md §2.2: J − J* = uTε exactly, u = 1",
        gap: forward_il3,
    },
    Curve {
        label: "Forward on IL3′",
        epsilon: 1e-4,
        expected: (1.9, 2.1),
        theory: "docs/theory.md §2.2: u = T − 1, errors absorbing: slope 2",
        gap: forward_il3b,
    },
    Curve {
        label: "DAgger mixture on IL2",
        epsilon: 1e-4,
        expected: (0.9, 1.1),
        theory: "docs/theory.md §2.5: realisable class, learns the expert from round 2; the mixture pays (J(π̂₁) − J*)/N, linear in T",
        gap: dagger_il2,
    },
    Curve {
        label: "AggreVaTe mixture on IL2",
        epsilon: 1e-4,
        expected: (0.9, 1.1),
        theory: "docs/theory.md §2.6: T(ε_regret + ε_class) with ε_class = 0; the regret of the first (uniform) iterate is O(1/N) per step",
        gap: aggrevate_il2,
    },
    Curve {
        label: "AggreVaTe mixture on IL3′",
        epsilon: 1e-4,
        expected: (0.9, 1.1),
        theory: "docs/theory.md §2.6: T(ε_regret + ε_class) with ε_class = 0; the first (uniform) iterate is absorbed within O(1) steps and costs ≈ T, divided by N",
        gap: aggrevate_il3b,
    },
    Curve {
        label: "BC on IL2, ε = 0.05 (Tε ≫ 1)",
        epsilon: 0.05,
        expected: (1.9, 2.0),
        theory: "docs/theory.md §2.1 pitfall 1: outside the quadratic regime J_BC saturates near T − 1/ε (slope → 1)",
        gap: bc_il2,
    },
];

/// The horizons of the section.
pub const HORIZONS: [usize; 5] = [8, 16, 32, 64, 128];

/// One computed curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// `J − J*` per horizon of [`HORIZONS`].
    pub gaps: Vec<f64>,
    /// Least-squares log-log slope.
    pub slope: f64,
    /// Whether the slope lies in the expected range.
    pub within: bool,
}

/// Computes one curve.
pub fn measure(curve: &Curve) -> Result<Measured> {
    let gaps = HORIZONS
        .iter()
        .map(|&t| (curve.gap)(t, curve.epsilon))
        .collect::<Result<Vec<f64>>>()?;
    let x: Vec<f64> = HORIZONS.iter().map(|&t| t as f64).collect();
    let slope = loglog_slope(&x, &gaps);
    let within = slope >= curve.expected.0 && slope <= curve.expected.1;
    Ok(Measured {
        gaps,
        slope,
        within,
    })
}

/// The report section.
pub fn section(_settings: &Settings, observer: &mut EventObserver<'_>) -> Result<Section> {
    let mut measured = Vec::new();
    for c in CURVES {
        observer(Event::Step(&format!("compounding: {}", c.label)));
        measured.push(measure(c)?);
    }
    let x: Vec<f64> = HORIZONS.iter().map(|&t| t as f64).collect();
    let series: Vec<Series> = CURVES
        .iter()
        .zip(&measured)
        .map(|(c, m)| {
            Series::new(
                c.label,
                x.iter().copied().zip(m.gaps.iter().copied()).collect(),
            )
        })
        .collect();
    let svg = line_chart(
        &Axes {
            title: "J(π) − J(π*) against T (exact)".into(),
            x_label: "horizon T".into(),
            y_label: "J(π) − J(π*)".into(),
            log_x: true,
            log_y: true,
            legend_top: false,
        },
        &series,
    )?;
    let mut header = vec!["T"];
    header.extend(CURVES.iter().map(|c| c.label));
    let mut rows: Vec<Vec<String>> = HORIZONS
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let mut r = vec![t.to_string()];
            r.extend(measured.iter().map(|m| format!("{:.4e}", m.gaps[i])));
            r
        })
        .collect();
    let mut fitted = vec!["**fitted slope**".to_string()];
    fitted.extend(measured.iter().map(|m| format!("**{:.3}**", m.slope)));
    rows.push(fitted);
    let mut expected = vec!["docs/theory.md range".to_string()];
    expected.extend(
        CURVES
            .iter()
            .map(|c| format!("[{:.2}, {:.2}]", c.expected.0, c.expected.1)),
    );
    rows.push(expected);
    let slopes: Vec<Vec<String>> = CURVES
        .iter()
        .zip(&measured)
        .map(|(c, m)| {
            vec![
                c.label.to_string(),
                format!("{:.0e}", c.epsilon),
                format!("{:.4}", m.slope),
                format!("[{:.2}, {:.2}]", c.expected.0, c.expected.1),
                if m.within { "yes" } else { "**no**" }.to_string(),
                c.theory.to_string(),
            ]
        })
        .collect();
    let outside: Vec<&str> = CURVES
        .iter()
        .zip(&measured)
        .filter(|(_, m)| !m.within)
        .map(|(c, _)| c.label)
        .collect();
    let disagreement = if outside.is_empty() {
        "Every fitted slope lies in docs/theory.md's range.".to_string()
    } else {
        format!(
            "Outside docs/theory.md's range: {}. The last curve is there on purpose: docs/theory.md's quadratic \
             range for BC holds only while Tε ≪ 1; at ε = 0.05 and T ≥ 32 the learner is off the \
             expert's path almost surely and J_BC ≈ T − 1/ε grows linearly, so the fitted slope \
             falls towards 1 (docs/theory.md §2.1, pitfall 1). Any other entry of this list is a \
             disagreement to investigate.",
            outside.join(", ")
        )
    };
    let markdown = format!(
        "**Setup.** docs/theory.md §2 families, exact dynamic programming: IL2 UniformCliff (errors \
         recoverable, BC has no data off the expert's path), IL3 RecoveryChain (same dynamics, \
         learner errs ε everywhere), IL3′ AbsorbingCliff (errors absorbing). BC and Forward \
         Training use docs/theory.md's controlled-error classifiers; DAgger and AggreVaTe run N = 10 \
         exact rounds with Follow-the-Leader, and the uniform per-episode mixture of their \
         iterates is scored (their best iterate has J − J* = 0 here). T ∈ {{8, …, 128}}, ε = 10⁻⁴ \
         unless stated (Tε ≤ 0.013).\n\n{t}\n![compounding errors](compounding.svg)\n\n\
         Fitted log-log slopes against docs/theory.md:\n\n{s}\n{disagreement}\n",
        t = table(&header, &rows),
        s = table(
            &[
                "curve",
                "ε",
                "fitted slope",
                "docs/theory.md range",
                "within",
                "why"
            ],
            &slopes
        ),
    );
    let json_curves: Vec<serde_json::Value> = CURVES
        .iter()
        .zip(&measured)
        .map(|(c, m)| {
            json!({"curve": c.label, "epsilon": c.epsilon, "gaps": nums(&m.gaps),
                   "slope": num(m.slope), "expected": [c.expected.0, c.expected.1],
                   "within": m.within, "theory": c.theory})
        })
        .collect();
    Ok(Section {
        key: "compounding",
        title: "Compounding errors: J(π) − J(π*) against T".into(),
        markdown,
        json: json!({"horizons": HORIZONS, "curves": json_curves}),
        figures: vec![Figure {
            file: "compounding.svg".into(),
            svg,
        }],
    })
}

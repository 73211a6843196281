//! `apprentice env NAME [options] --out MDP`: benchmark worlds (docs/environments.md). Each world
//! is a variant of [`Generator`] with its own options plus the common ones ([`CommonEnvArgs`]);
//! adding a world is one variant and one arm of [`Generator::build`].

use std::path::PathBuf;

use apprentice::envs::diagnostic::{Branching, CliffWorld, EarlyTerm, InitShift, RiskyPath};
use apprentice::envs::imitation as il;
use apprentice::envs::levine::{LevineFeatures, LevineGridworld, ObjectFeatures, Objectworld};
use apprentice::envs::macro_gridworld::MacroGridworld;
use apprentice::envs::navigation::Navigation;
use apprentice::envs::navigation_targets::TargetNavigation;
use apprentice::envs::slippery::{SlipperyFeatures, SlipperyGridworld};
use apprentice::envs::Garnet;
use apprentice::io::{self, FileKind, MdpFile};
use apprentice::Error;
use clap::{Args, Subcommand, ValueEnum};

use super::output::Failure;
use super::Global;

/// Arguments of `apprentice env`.
#[derive(Debug, Args)]
pub struct EnvArgs {
    /// The world to generate.
    #[command(subcommand)]
    pub world: Generator,
}

/// Options every world takes.
#[derive(Debug, Args)]
pub struct CommonEnvArgs {
    /// Discount γ [default: the world's own (docs/environments.md); 0.9 for garnet].
    #[arg(long, allow_negative_numbers = true)]
    pub discount: Option<f64>,
    /// Finite horizon T (makes the model finite-horizon).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Seed of the generator (ChaCha8).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output file: .json, .npz, or - (JSON on standard output).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// The worlds.
#[derive(Debug, Subcommand)]
pub enum Generator {
    /// Garnet(S, A, b) random MDP (docs/environments.md §4).
    Garnet(GarnetArgs),
    /// Abbeel–Ng macro-cell gridworld (docs/environments.md §1): one-hot macro-cell features, sparse true weights.
    MacroGridworld(MacroArgs),
    /// Levine et al. gridworld (docs/environments.md §2): macro-cell rewards, threshold features.
    LevineGridworld(LevineArgs),
    /// Levine et al. objectworld (docs/environments.md §2): coloured objects, distance features.
    Objectworld(ObjectworldArgs),
    /// Slippery gridworld of the Python IRL codes (docs/environments.md §3): goal in the far corner.
    SlipperyGridworld(SlipperyArgs),
    /// Target-driven navigation maze (docs/environments.md §5): state = (cell, heading), cost 1 per step.
    Navigation(NavigationArgs),
    /// Navigation with many targets (docs/environments.md §5): state = (target, cell, heading), perceptual features.
    NavigationTargets(NavigationTargetsArgs),
    /// seals RiskyPath (docs/environments.md §7).
    RiskyPath(OnlyCommon),
    /// seals EarlyTerm± (docs/environments.md §7).
    EarlyTerm(EarlyTermArgs),
    /// seals InitShift (docs/environments.md §7).
    InitShift(InitShiftArgs),
    /// seals Branching(B, L) (docs/environments.md §7).
    Branching(BranchingArgs),
    /// seals CliffWorld (docs/environments.md §7).
    CliffWorld(CliffArgs),
    /// IL1 StartCliff (docs/theory.md §2.1; horizon default 10; --epsilon only checks Tε ≤ 1).
    StartCliff(IlArgs),
    /// IL2 UniformCliff (docs/theory.md §2.1; horizon default 10).
    UniformCliff(IlArgs),
    /// IL3 RecoveryChain (docs/theory.md §2.2; horizon default 10).
    RecoveryChain(IlArgs),
    /// IL3′ AbsorbingCliff (docs/theory.md §2.2; horizon default 10).
    AbsorbingCliff(IlArgs),
    /// IL4 Oscillator (docs/theory.md §2.5; horizon default 20; states A and B share one
    /// observation, written as `observations`).
    Oscillator(IlArgs),
    /// IL5 AliasedCliffEdge (docs/theory.md §2.6; defaults T = 20, p = 0.05, c_A = 0.1; states
    /// A and B share one observation, written as `observations`).
    AliasedCliffEdge(IlArgs),
    /// FlipChain (docs/theory.md §2.1; horizon default 10).
    FlipChain(IlArgs),
}

/// The default ε of the families that have one: docs/compounding-errors.md's regime (ε = 10⁻⁴).
pub const DEFAULT_EPSILON: f64 = 1e-4;

/// Options of the docs/theory.md §2 imitation families (costs = −rewards, γ = 1). Every family
/// writes its observation map `o(s)` as the model's `observations` (the identity unless the
/// family aliases states, as IL4 and IL5 do), which `apprentice imitate` gives the learner.
#[derive(Debug, Args)]
pub struct IlArgs {
    /// The family's ε (start-cliff, uniform-cliff, recovery-chain, absorbing-cliff,
    /// flip-chain): the error of the family's reference learner, which the written model does
    /// not depend on — it is only checked (start-cliff needs Tε ≤ 1, flip-chain ε ≤ ½). Give
    /// the learner's error to `imitate --learner controlled-error --epsilon`. [default: 1e-4
    /// (docs/compounding-errors.md), or 1/T for start-cliff when T > 10⁴, so that every horizon
    /// is valid]
    #[arg(long, allow_negative_numbers = true)]
    pub epsilon: Option<f64>,
    /// The family's p, the probability of drawing B (aliased-cliff-edge; docs/theory.md §2.6).
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub p: f64,
    /// The family's c_A = C(A, 1) (aliased-cliff-edge; docs/theory.md §2.6).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub c_a: f64,
    /// Common options (the horizon is the family's T; default 20 for oscillator and
    /// aliased-cliff-edge, the worked examples of docs/theory.md §2.5–2.6, 10 otherwise).
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

impl IlArgs {
    /// The horizon `T`: `--horizon`, or the family's default.
    fn horizon(&self, default: usize) -> usize {
        self.common.horizon.unwrap_or(default)
    }
    /// `--epsilon`, or [`DEFAULT_EPSILON`].
    fn epsilon(&self) -> f64 {
        self.epsilon.unwrap_or(DEFAULT_EPSILON)
    }
    /// StartCliff's `--epsilon`, or [`DEFAULT_EPSILON`] capped at `1/T` (it needs `Tε ≤ 1`).
    fn start_cliff_epsilon(&self, horizon: usize) -> f64 {
        self.epsilon
            .unwrap_or_else(|| DEFAULT_EPSILON.min(1.0 / horizon.max(1) as f64))
    }
}

/// Worlds with only the common options.
#[derive(Debug, Args)]
pub struct OnlyCommon {
    /// Common options.
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env macro-gridworld`.
#[derive(Debug, Args)]
pub struct MacroArgs {
    /// Grid side n.
    #[arg(long, default_value_t = 16)]
    pub size: usize,
    /// Macro-cell side b (must divide n).
    #[arg(long = "macro", default_value_t = 2)]
    pub block: usize,
    /// Probability that an action fails and a uniformly random direction is taken.
    #[arg(long, default_value_t = 0.3)]
    pub fail: f64,
    /// Common options (discount 0.99 and horizon 20 by default).
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Feature variant of the Levine gridworld.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LevineFeatureArg {
    /// 2(n−1) binary thresholds `[x ≤ j]`, `[y ≤ j]`.
    Thresholds,
    /// The "true" macro-cell indicators.
    Macro,
}

/// Options of `env levine-gridworld`.
#[derive(Debug, Args)]
pub struct LevineArgs {
    /// Grid side n.
    #[arg(long, default_value_t = 32)]
    pub size: usize,
    /// Probability p of the intended move ("determinism p" convention).
    #[arg(long, default_value_t = 0.7)]
    pub determinism: f64,
    /// Feature variant.
    #[arg(long, value_enum, default_value = "thresholds")]
    pub features: LevineFeatureArg,
    /// Common options (discount 0.9 by default).
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Feature variant of the objectworld.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectFeatureArg {
    /// `[d_c(s) < d]` for d = 1..n−1 and every colour.
    Discrete,
    /// The distances d_c(s) themselves.
    Continuous,
}

/// Options of `env objectworld`.
#[derive(Debug, Args)]
pub struct ObjectworldArgs {
    /// Grid side n.
    #[arg(long, default_value_t = 32)]
    pub size: usize,
    /// Probability p of the intended move.
    #[arg(long, default_value_t = 0.7)]
    pub determinism: f64,
    /// Probability q that an empty cell receives an object.
    #[arg(long, default_value_t = 0.05)]
    pub placement: f64,
    /// Feature variant.
    #[arg(long, value_enum, default_value = "discrete")]
    pub features: ObjectFeatureArg,
    /// Common options (discount 0.9 by default).
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Feature variant of the slippery gridworld.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SlipperyFeatureArg {
    /// One-hot state indicators (refused above 2²⁶ entries, e.g. n = 128).
    OneHot,
    /// (x, y) coordinates.
    Coordinates,
    /// No feature map.
    None,
}

/// Options of `env slippery-gridworld`.
#[derive(Debug, Args)]
pub struct SlipperyArgs {
    /// Grid side n.
    #[arg(long, default_value_t = 16)]
    pub size: usize,
    /// Slip w: the intended neighbour gets 1 − w + w/4, each other neighbour w/4.
    #[arg(long, default_value_t = 0.3)]
    pub slip: f64,
    /// Feature variant.
    #[arg(long, value_enum, default_value = "one-hot")]
    pub features: SlipperyFeatureArg,
    /// Common options (discount 0.9 by default).
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env navigation`.
#[derive(Debug, Args)]
pub struct NavigationArgs {
    /// Maze side n (cells).
    #[arg(long, default_value_t = 8)]
    pub size: usize,
    /// Probability of opening each remaining wall after the maze is carved (loops).
    #[arg(long, default_value_t = 0.0)]
    pub extra_openings: f64,
    /// Common options (horizon 1000, discount 1 by default).
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env navigation-targets`.
#[derive(Debug, Args)]
pub struct NavigationTargetsArgs {
    /// One of the four scenes (1–4: 13², 20², 26², 22² cells, seeded by the scene number);
    /// overrides --size and --seed.
    #[arg(long)]
    pub scene: Option<usize>,
    /// Maze side n (cells).
    #[arg(long, default_value_t = 8)]
    pub size: usize,
    /// Number of targets, distinct cells drawn by the seed.
    #[arg(long, default_value_t = 20)]
    pub targets: usize,
    /// Probability of opening each remaining wall after the maze is carved (loops).
    #[arg(long, default_value_t = 0.0)]
    pub extra_openings: f64,
    /// Common options (horizon 1000, discount 1 by default).
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env early-term`.
#[derive(Debug, Args)]
pub struct EarlyTermArgs {
    /// EarlyTerm− (reward −1) instead of EarlyTerm+ (reward +1).
    #[arg(long)]
    pub negative: bool,
    /// Common options.
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env init-shift`.
#[derive(Debug, Args)]
pub struct InitShiftArgs {
    /// Start at the learner's state (1) instead of the expert's (0).
    #[arg(long)]
    pub learner: bool,
    /// Common options.
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env branching`.
#[derive(Debug, Args)]
pub struct BranchingArgs {
    /// Actions per state B.
    #[arg(long, default_value_t = 2)]
    pub branching: usize,
    /// Chain length L.
    #[arg(long, default_value_t = 10)]
    pub length: usize,
    /// Common options.
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env cliff-world`.
#[derive(Debug, Args)]
pub struct CliffArgs {
    /// Width W.
    #[arg(long, default_value_t = 7)]
    pub width: usize,
    /// Height H.
    #[arg(long, default_value_t = 4)]
    pub height: usize,
    /// Probability that the wind pushes one row up.
    #[arg(long, default_value_t = 0.3)]
    pub fail: f64,
    /// Common options.
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// Options of `env garnet`.
#[derive(Debug, Args)]
pub struct GarnetArgs {
    /// Number of states S.
    #[arg(long)]
    pub states: usize,
    /// Actions per state A.
    #[arg(long)]
    pub actions: usize,
    /// Successors per state-action pair b.
    #[arg(long)]
    pub branching: usize,
    /// Draw successors within ±W of each state (local Garnet) instead of among all states.
    #[arg(long, value_name = "W")]
    pub local: Option<usize>,
    /// Common options.
    #[command(flatten)]
    pub common: CommonEnvArgs,
}

/// The Garnet generator for these sizes, after checking that the model fits its index range
/// (the generator allocates `S·A·b` entries up front).
pub fn garnet(
    states: usize,
    actions: usize,
    branching: usize,
    discount: f64,
    seed: u64,
    local: Option<usize>,
) -> apprentice::Result<Garnet> {
    let entries = states
        .checked_mul(actions)
        .and_then(|r| r.checked_mul(branching))
        .filter(|&e| e <= u32::MAX as usize);
    if entries.is_none() {
        return Err(Error::setting(
            "states × actions × branching",
            format!(
                "{states} × {actions} × {branching} transition entries exceed the model's u32 index range"
            ),
        ));
    }
    let mut g = Garnet::new(states, actions, branching)
        .discount(discount)
        .seed(seed);
    if let Some(w) = local {
        // A window wider than the model is the whole model; clamping keeps the arithmetic small.
        g = g.local(w.min(states));
    }
    Ok(g)
}

impl Generator {
    fn common(&self) -> &CommonEnvArgs {
        match self {
            Generator::Garnet(a) => &a.common,
            Generator::MacroGridworld(a) => &a.common,
            Generator::LevineGridworld(a) => &a.common,
            Generator::Objectworld(a) => &a.common,
            Generator::SlipperyGridworld(a) => &a.common,
            Generator::Navigation(a) => &a.common,
            Generator::NavigationTargets(a) => &a.common,
            Generator::RiskyPath(a) => &a.common,
            Generator::EarlyTerm(a) => &a.common,
            Generator::InitShift(a) => &a.common,
            Generator::Branching(a) => &a.common,
            Generator::CliffWorld(a) => &a.common,
            Generator::StartCliff(a)
            | Generator::UniformCliff(a)
            | Generator::RecoveryChain(a)
            | Generator::AbsorbingCliff(a)
            | Generator::Oscillator(a)
            | Generator::AliasedCliffEdge(a)
            | Generator::FlipChain(a) => &a.common,
        }
    }

    /// Generates the world's model with its own defaults (docs/environments.md), then applies
    /// `--horizon` and `--discount` when given (the random draws of a world do not depend on
    /// either, so γ = 1 is allowed for finite-horizon models). The imitation families' files
    /// also hold their observation map (`observations`).
    pub fn build(&self) -> apprentice::Result<MdpFile> {
        let common = self.common();
        let seed = common.seed;
        let mut observations = None;
        // An imitation family's model; its observation map goes to the file beside it.
        let mut family = |f: il::ImitationFamily| {
            observations = Some(f.observation);
            f.mdp
        };
        let mdp = match self {
            Generator::Garnet(a) => {
                // Generated with a placeholder discount; the real one is applied below.
                garnet(a.states, a.actions, a.branching, 0.0, seed, a.local)?.build()?
            }
            Generator::MacroGridworld(a) => {
                MacroGridworld::new()
                    .size(a.size)
                    .block(a.block)
                    .fail(a.fail)
                    .seed(seed)
                    .build()?
                    .mdp
            }
            Generator::LevineGridworld(a) => {
                LevineGridworld::new()
                    .size(a.size)
                    .determinism(a.determinism)
                    .features(match a.features {
                        LevineFeatureArg::Thresholds => LevineFeatures::Thresholds,
                        LevineFeatureArg::Macro => LevineFeatures::MacroCells,
                    })
                    .seed(seed)
                    .build()?
                    .mdp
            }
            Generator::Objectworld(a) => {
                Objectworld::new()
                    .size(a.size)
                    .determinism(a.determinism)
                    .placement(a.placement)
                    .features(match a.features {
                        ObjectFeatureArg::Discrete => ObjectFeatures::Discrete,
                        ObjectFeatureArg::Continuous => ObjectFeatures::Continuous,
                    })
                    .seed(seed)
                    .build()?
                    .mdp
            }
            Generator::SlipperyGridworld(a) => SlipperyGridworld::new(a.size)
                .slip(a.slip)
                .features(match a.features {
                    SlipperyFeatureArg::OneHot => SlipperyFeatures::OneHot,
                    SlipperyFeatureArg::Coordinates => SlipperyFeatures::Coordinates,
                    SlipperyFeatureArg::None => SlipperyFeatures::None,
                })
                .build()?,
            Generator::Navigation(a) => {
                Navigation::new()
                    .size(a.size)
                    .extra_openings(a.extra_openings)
                    .seed(seed)
                    .build()?
                    .mdp
            }
            Generator::NavigationTargets(a) => {
                let settings = match a.scene {
                    Some(k) => TargetNavigation::scene(k)?,
                    None => TargetNavigation::new(a.size).with_seed(seed),
                };
                settings
                    .with_n_targets(a.targets)
                    .with_extra_openings(a.extra_openings)
                    .build()?
                    .mdp
            }
            Generator::RiskyPath(_) => RiskyPath::new().build()?,
            Generator::EarlyTerm(a) => {
                if a.negative {
                    EarlyTerm::negative().build()?
                } else {
                    EarlyTerm::positive().build()?
                }
            }
            Generator::InitShift(a) => {
                if a.learner {
                    InitShift::learner().build()?
                } else {
                    InitShift::expert().build()?
                }
            }
            Generator::Branching(a) => Branching::new().shape(a.branching, a.length).build()?,
            Generator::CliffWorld(a) => CliffWorld::new()
                .size(a.width, a.height)
                .fail(a.fail)
                .build()?,
            Generator::StartCliff(a) => {
                let t = a.horizon(10);
                family(il::start_cliff(t, a.start_cliff_epsilon(t))?.family)
            }
            Generator::UniformCliff(a) => {
                let t = a.horizon(10);
                family(il::uniform_cliff(t, a.epsilon())?.family)
            }
            Generator::RecoveryChain(a) => {
                let t = a.horizon(10);
                family(il::recovery_chain(t, a.epsilon())?.family)
            }
            Generator::AbsorbingCliff(a) => {
                let t = a.horizon(10);
                family(il::absorbing_cliff(t, a.epsilon())?.family)
            }
            Generator::Oscillator(a) => family(il::oscillator(a.horizon(20))?.family),
            Generator::AliasedCliffEdge(a) => {
                family(il::aliased_cliff_edge(a.horizon(20), a.p, a.c_a)?.family)
            }
            Generator::FlipChain(a) => {
                let t = a.horizon(10);
                family(il::flip_chain(t, a.epsilon())?.family)
            }
        };
        let discount = match (self, common.discount) {
            (_, Some(g)) => g,
            (Generator::Garnet(_), None) => 0.9,
            (_, None) => mdp.discount(),
        };
        let mdp = match common.horizon {
            Some(h) => mdp.with_horizon(Some(h))?,
            None => mdp,
        };
        Ok(MdpFile {
            observations,
            ..MdpFile::from(mdp.with_discount(discount)?)
        })
    }
}

/// Runs `apprentice env`.
pub fn run(args: EnvArgs, _global: Global) -> Result<(), Failure> {
    let out = args.world.common().out.clone();
    // Check the output's format before generating anything.
    FileKind::of(&out).map_err(|e| Failure::writing(&out, e))?;
    let file = args.world.build()?;
    io::write_mdp(&out, &file).map_err(|e| Failure::writing(&out, e))
}

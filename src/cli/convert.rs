//! `apprentice convert`: models between our files (`.json`, `.npz`) and PETSc binary files in
//! madupite's layout (docs/formats.md, "PETSc binary files"), and value vectors to a PETSc
//! `Vec`.
//!
//! - `convert MODEL --to petsc --out DIR [--costs] [--petsc-indices 64]`: writes `DIR/P.bin`
//!   (the `(S·A) × S` transition `Mat`) and `DIR/g.bin` (the `S × A` stage `Mat`: rewards, or
//!   costs `-r` with `--costs` for madupite's `-mode MINCOST`). `DIR` is created if missing.
//! - `convert --from petsc (DIR | --transitions P --rewards G) --discount γ --out MODEL
//!   [--costs]`: reads them back (`DIR/P.bin` and `DIR/g.bin`, or the two files named) into a
//!   `.json`/`.npz` model (or `-`); PETSc files carry no discount, so it is required.
//! - `convert --values V --to petsc --out V.bin`: any values `certify` reads (`.npy`, JSON, a
//!   solution file, a PETSc `Vec`) as a PETSc `Vec`.
//! - `convert MODEL --out MODEL2`: between `.json` and `.npz`, everything kept.
//!
//! What PETSc files cannot hold (the discount, a non-uniform initial distribution, features,
//! names, per-transition rewards) is reported as a warning (an error under `--strict`).

use std::path::{Path, PathBuf};

use apprentice::io::petsc::{self, IndexWidth, Objective};
use apprentice::io::{self, vector, MdpFile};
use clap::{Args, ValueEnum};

use super::output::{Failure, Warnings};
use super::Global;

/// A file family other than our own model files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Family {
    /// PETSc binary Mat/Vec files (madupite's layout for models).
    Petsc,
}

/// Arguments of `apprentice convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// The input: a model (.json, .npz, - for JSON on standard input), or with --from petsc a
    /// directory holding P.bin and g.bin.
    pub input: Option<PathBuf>,
    /// Read PETSc files (a directory as INPUT, or --transitions and --rewards).
    #[arg(long, value_enum)]
    pub from: Option<Family>,
    /// Write PETSc files: OUT is a directory (created if missing) for P.bin and g.bin, or the
    /// Vec file with --values.
    #[arg(long, value_enum)]
    pub to: Option<Family>,
    /// With --from petsc: the transition Mat ((S·A) × S, row s·A + a is P(· | s, a)).
    #[arg(long, requires = "rewards")]
    pub transitions: Option<PathBuf>,
    /// With --from petsc: the stage Mat (S × A) or Vec (S·A) of rewards (costs with --costs).
    #[arg(long, requires = "transitions")]
    pub rewards: Option<PathBuf>,
    /// With --from petsc: the discount γ of the model (PETSc files carry none).
    #[arg(long)]
    pub discount: Option<f64>,
    /// The PETSc stage matrix holds costs to minimise (madupite's -mode MINCOST): rewards are
    /// their negation, on reading and writing.
    #[arg(long)]
    pub costs: bool,
    /// Width of the integers of written PETSc files: 32 (a default PETSc build) or 64 (PETSc
    /// configured --with-64-bit-indices). Reading detects the width.
    #[arg(long, default_value_t = 32)]
    pub petsc_indices: u32,
    /// With --to petsc: convert values (.npy, JSON, a solution file, a PETSc Vec) instead of a
    /// model.
    #[arg(long, conflicts_with_all = ["input", "from", "transitions", "rewards", "discount", "costs"])]
    pub values: Option<PathBuf>,
    /// Output: a model file (.json, .npz, -), or with --to petsc a directory (a Vec file with
    /// --values).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `apprentice convert`.
pub fn run(args: ConvertArgs, global: Global) -> Result<(), Failure> {
    let width = match args.petsc_indices {
        32 => IndexWidth::I32,
        64 => IndexWidth::I64,
        n => {
            return Err(Failure::msg(format!(
                "--petsc-indices must be 32 or 64, got {n}"
            )))
        }
    };
    let objective = if args.costs {
        Objective::MinimiseCosts
    } else {
        Objective::MaximiseRewards
    };
    let mut warnings = Warnings::new(global);
    if let Some(v) = &args.values {
        if args.to != Some(Family::Petsc) {
            return Err(Failure::msg(
                "--values converts values to a PETSc Vec: give --to petsc",
            ));
        }
        let values = vector::read_values(v).map_err(|e| Failure::reading(v, e))?;
        return petsc::write_vec_file(&args.out, &values, width)
            .map_err(|e| Failure::writing(&args.out, e));
    }
    if args.from == Some(Family::Petsc) && args.to == Some(Family::Petsc) {
        return Err(Failure::msg(
            "--from petsc and --to petsc together convert nothing; give one of them",
        ));
    }
    if args.from != Some(Family::Petsc) {
        for (given, flag) in [
            (args.transitions.is_some(), "--transitions"),
            (args.rewards.is_some(), "--rewards"),
            (args.discount.is_some(), "--discount"),
        ] {
            if given {
                return Err(Failure::msg(format!(
                    "{flag} is for --from petsc (a model file carries its own)"
                )));
            }
        }
    }
    if args.from == Some(Family::Petsc) {
        let (p, g) = match (&args.transitions, &args.rewards, &args.input) {
            (Some(p), Some(g), None) => (p.clone(), g.clone()),
            (None, None, Some(dir)) => (dir.join("P.bin"), dir.join("g.bin")),
            (Some(_), Some(_), Some(_)) => {
                return Err(Failure::msg(
                    "--from petsc takes a directory or --transitions and --rewards, not both",
                ))
            }
            _ => {
                return Err(Failure::msg(
                    "--from petsc needs a directory holding P.bin and g.bin, or --transitions and --rewards",
                ))
            }
        };
        let Some(discount) = args.discount else {
            return Err(Failure::msg(
                "--from petsc needs --discount: PETSc files do not store the discount",
            ));
        };
        let mdp = petsc::read_model(&p, &g, discount, objective).map_err(Failure::from)?;
        return io::write_mdp(&args.out, &MdpFile::from(mdp))
            .map_err(|e| Failure::writing(&args.out, e));
    }
    let Some(input) = &args.input else {
        return Err(Failure::msg(
            "give the model to convert (or --from petsc, or --values)",
        ));
    };
    let file = io::read_mdp(input).map_err(|e| Failure::reading(input, e))?;
    if args.to != Some(Family::Petsc) {
        if args.costs || args.petsc_indices != 32 {
            return Err(Failure::msg(
                "--costs and --petsc-indices are for PETSc files (--to petsc or --from petsc)",
            ));
        }
        return io::write_mdp(&args.out, &file).map_err(|e| Failure::writing(&args.out, e));
    }
    let mdp = &file.mdp;
    petsc::check_writable(mdp).map_err(|e| Failure::reading(input, e))?;
    lost(&file, &mut warnings);
    warnings.check()?;
    let dir: &Path = &args.out;
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::msg(format!(
            "cannot create the directory {}: {e}",
            dir.display()
        ))
    })?;
    let (p, g) = (dir.join("P.bin"), dir.join("g.bin"));
    petsc::write_model(mdp, &p, &g, objective, width).map_err(|e| Failure::writing(dir, e))?;
    if !global.quiet {
        eprintln!(
            "wrote {} ({} × {}, {} nonzeros) and {} ({} × {} {}); read back with --discount {}",
            p.display(),
            mdp.n_rows(),
            mdp.n_states(),
            mdp.nnz(),
            g.display(),
            mdp.n_states(),
            mdp.max_actions(),
            if args.costs { "costs" } else { "rewards" },
            mdp.discount()
        );
    }
    Ok(())
}

/// Warns about what the PETSc files do not store.
fn lost(file: &MdpFile, warnings: &mut Warnings) {
    let mdp = &file.mdp;
    let n = mdp.n_states() as f64;
    if mdp.initial().iter().any(|&p| p != 1.0 / n) {
        warnings.push(
            "the model's initial distribution is not uniform; PETSc files do not store it (read back, it is uniform)",
        );
    }
    let mut parts = Vec::new();
    if mdp.features().is_some() {
        parts.push("features");
    }
    if file.state_names.is_some() || file.action_names.is_some() {
        parts.push("names");
    }
    if file.transition_rewards.is_some() {
        parts.push("per-transition rewards (their expectation per row is written)");
    }
    if !parts.is_empty() {
        warnings.push(format!(
            "PETSc files do not store the model's {}",
            parts.join(", ")
        ));
    }
}

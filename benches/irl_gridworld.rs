//! The apprenticeship-learning experiment of docs/environments.md §1 (Abbeel & Ng 2004, the seed
//! report's Fig. 4.2) on the 16×16 macro-cell gridworld: expert demonstrations (N trajectories
//! of 20 steps from uniform starts) → projection, max-margin, MWAL and behaviour cloning →
//! normalised performance (expert = 1, uniform random = 0), mean ± standard error over seeds.
//! The protocol is the report's ([`apprentice::report::apprenticeship::run`]); this bench only
//! times it and prints the tables.
//!
//! Run: `cargo bench --bench irl_gridworld` (`-- --seeds K` to change the number of seeds,
//! default 10). Prints Markdown tables (used by `docs/irl-gridworld.md`).

use std::time::Instant;

use apprentice::report::apprenticeship::{markdown_table, run, Experiment};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args
        .iter()
        .position(|a| a == "--seeds")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    let exp = Experiment {
        seeds,
        ..Default::default()
    };
    let start = Instant::now();
    let curves = run(&exp, &mut |s| {
        eprintln!("{s} ({:.1} s)", start.elapsed().as_secs_f64())
    })
    .unwrap();
    for (title, table) in [
        (
            "discounted return (γ = 0.99, uniform start)",
            &curves.discounted,
        ),
        (
            "20-step discounted return (the demonstrations' episodes)",
            &curves.episode,
        ),
    ] {
        println!("Normalised performance on the {title} (expert = 1, uniform = 0), mean ± s.e. over {seeds} seeds, 16×16 macro-cell gridworld, demonstrations of 20 steps:\n");
        println!("{}", markdown_table(&exp, table));
    }
    println!("\n({:.0} s in all)", start.elapsed().as_secs_f64());
}

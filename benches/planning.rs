//! Planning benchmark: memory bandwidth (STREAM-like triad), one value-iteration sweep and full
//! solves on Garnet(S, 4, 5) for S = 10³ … 10⁶, random and local (±32) successors.
//!
//! Run: `cargo bench --bench planning` (add `-- --quick` to stop at S = 10⁵, `-- --max-states N`
//! to cap S, `-- --memory` for the peak-memory check of Garnet(10⁶, 4, 5) in a fresh process,
//! `-- --headline` for the headline figures only). Prints a Markdown table. Bytes per sweep count the streamed CSR arrays, rewards and
//! value vectors, plus — for random successors — one 64-byte cache line per read of V (those
//! gathers miss cache once V outgrows it); the local variant counts streamed bytes only.

use std::time::Instant;

use apprentice::envs::Garnet;
use apprentice::mdp::Mdp;
use apprentice::plan::{ModifiedPolicyIteration, PolicyIteration, Solution, ValueIteration};
use apprentice::report::bandwidth::{csr_bytes, peak_rss_mb, sweep_bytes, sweep_seconds, triad};

fn row(sol: &Solution, secs: f64) -> String {
    format!(
        "{} | {} | {:.3} | {:.1e} | {:.1e} | {:?}",
        sol.method, sol.iterations, secs, sol.bound, sol.policy_loss_bound, sol.termination
    )
}

/// Peak memory of generating Garnet(10⁶, 4, 5) and solving it (MPI), in a fresh process,
/// against the size of its CSR arrays.
fn memory_check() {
    let t = Instant::now();
    let mdp = Garnet::new(1_000_000, 4, 5)
        .discount(0.99)
        .seed(42)
        .build()
        .unwrap();
    let gen = t.elapsed().as_secs_f64();
    let after_build = peak_rss_mb();
    let t = Instant::now();
    let sol = ModifiedPolicyIteration::default().solve(&mdp).unwrap();
    let secs = t.elapsed().as_secs_f64();
    let csr = csr_bytes(&mdp) / 1e6;
    let peak = peak_rss_mb();
    println!("Garnet(10⁶, 4, 5): CSR arrays {csr:.0} MB; generated in {gen:.2} s, peak RSS after generation {after_build:.0} MB");
    println!(
        "MPI solve: {} iterations, {secs:.2} s, bound {:.1e}; peak RSS {peak:.0} MB = {:.2} × CSR",
        sol.iterations,
        sol.bound,
        peak / csr
    );
}

/// The headline figures only: triad, one sweep at S = 10⁶ (random and local), the
/// fastest certified solves at S = 10⁶ and exact PI at S = 10⁴.
fn headline() {
    let threads = rayon::current_num_threads();
    let bw1 = triad(20_000_000, 1, 8);
    let bw2 = triad(20_000_000, threads, 8);
    println!("triad: {bw1:.1} GB/s (1 thread), {bw2:.1} GB/s ({threads} threads)");
    for local in [false, true] {
        let mut g = Garnet::new(1_000_000, 4, 5).discount(0.99).seed(42);
        if local {
            g = g.local(32);
        }
        let mdp = g.build().unwrap();
        let secs = sweep_seconds(&mdp, 20);
        let (streamed, gathers) = sweep_bytes(&mdp, !local);
        let counted = streamed + gathers;
        println!(
            "S = 10⁶ {}: sweep {:.1} ms, counted {:.2} GB → {:.1} GB/s = {:.0} % of the {threads}-thread triad",
            if local { "local ±32" } else { "random" },
            secs * 1e3,
            counted / 1e9,
            counted / secs / 1e9,
            100.0 * counted / secs / 1e9 / bw2
        );
        if !local {
            for (name, f) in [
                (
                    "mpi",
                    (|m: &Mdp| ModifiedPolicyIteration::default().solve(m).unwrap())
                        as fn(&Mdp) -> Solution,
                ),
                ("vi", |m: &Mdp| ValueIteration::default().solve(m).unwrap()),
            ] {
                let t = Instant::now();
                let sol = f(&mdp);
                println!(
                    "S = 10⁶ random, γ = 0.99, {name}: {}",
                    row(&sol, t.elapsed().as_secs_f64())
                );
            }
        }
    }
    let mdp = Garnet::new(10_000, 4, 5)
        .discount(0.99)
        .seed(42)
        .build()
        .unwrap();
    let t = Instant::now();
    let sol = PolicyIteration::default().solve(&mdp).unwrap();
    println!(
        "S = 10⁴ random, γ = 0.99, pi: {}",
        row(&sol, t.elapsed().as_secs_f64())
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--memory") {
        memory_check();
        return;
    }
    if args.iter().any(|a| a == "--headline") {
        headline();
        return;
    }
    let quick = args.iter().any(|a| a == "--quick");
    let max_states = args
        .iter()
        .position(|a| a == "--max-states")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(if quick { 100_000 } else { 1_000_000 });
    let threads = rayon::current_num_threads();
    let n_triad = 20_000_000;
    let bw1 = triad(n_triad, 1, 8);
    let bw2 = triad(n_triad, threads, 8);
    println!("# Planning benchmark\n");
    println!("STREAM-like triad ({} M doubles): {bw1:.1} GB/s on 1 thread, {bw2:.1} GB/s on {threads} threads\n", n_triad / 1_000_000);
    println!("## One VI sweep (γ = 0.99)\n");
    println!("S | successors | CSR MB | gen s | sweep ms | streamed GB/s | effective GB/s (incl. gathers) | fraction of triad | peak RSS MB");
    println!("---|---|---|---|---|---|---|---|---");
    let mut solves = Vec::new();
    let mut s = 1000;
    while s <= max_states {
        for local in [false, true] {
            let t = Instant::now();
            let mut g = Garnet::new(s, 4, 5).discount(0.99).seed(42);
            if local {
                g = g.local(32);
            }
            let mdp = g.build().unwrap();
            let gen = t.elapsed().as_secs_f64();
            let reps = (2e8 / mdp.nnz() as f64).clamp(5.0, 200.0) as usize;
            let secs = sweep_seconds(&mdp, reps);
            let (streamed, gathers) = sweep_bytes(&mdp, !local);
            let eff = (streamed + gathers) / secs / 1e9;
            println!(
                "{s} | {} | {:.0} | {gen:.2} | {:.2} | {:.1} | {eff:.1} | {:.0} % | {:.0}",
                if local { "local ±32" } else { "random" },
                csr_bytes(&mdp) / 1e6,
                secs * 1e3,
                streamed / secs / 1e9,
                100.0 * eff / bw2,
                peak_rss_mb()
            );
            solves.push((s, local, mdp));
        }
        s *= 10;
    }
    println!("\n## Full solves to a certified ‖V − V*‖∞ ≤ 1e-8 (γ = 0.99; solve time only)\n");
    println!(
        "S | successors | method | iterations | solve s | bound | policy-loss bound | termination"
    );
    println!("---|---|---|---|---|---|---|---");
    for (s, local, mdp) in &solves {
        let kind = if *local { "local ±32" } else { "random" };
        let methods: [fn(&Mdp) -> Solution; 4] = [
            |m| ValueIteration::default().solve(m).unwrap(),
            |m| ValueIteration::gauss_seidel().solve(m).unwrap(),
            |m| PolicyIteration::default().solve(m).unwrap(),
            |m| ModifiedPolicyIteration::default().solve(m).unwrap(),
        ];
        for f in methods {
            let t = Instant::now();
            let sol = f(mdp);
            let secs = t.elapsed().as_secs_f64();
            println!("{s} | {kind} | {}", row(&sol, secs));
        }
    }
    println!("\npeak RSS {:.0} MB", peak_rss_mb());
}

//! One exact DAgger iteration on the 32×32 navigation maze (T = 200): prints the time per
//! iteration (`cargo bench --bench imitation`). Timings are reported, never asserted.
//!
//! Both wall-clock time and the thread's own CPU time (Linux `/proc/thread-self/schedstat`,
//! when available) are printed: on a machine shared with other jobs the wall clock includes
//! waiting for a core, the CPU time does not (it still includes cache and memory contention).

use std::time::Instant;

use apprentice::envs::navigation::Navigation;
use apprentice::imitate::{Dagger, DeterministicExpert, FollowTheLeader, ImitationProblem};

/// Seconds this thread has run on a CPU, if the kernel tells.
fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn main() {
    let task = Navigation::new().size(32).horizon(200).build().unwrap();
    let problem = ImitationProblem::new(&task.mdp, Some(200)).unwrap();
    let expert = DeterministicExpert(task.expert.clone());
    println!(
        "navigation 32×32: {} states, T = {}",
        task.mdp.n_states(),
        problem.horizon()
    );
    // Best of 7 runs of N iterations (after a warm-up); the per-run setup (expert table, the
    // expert's J and u by one backward DP) is amortised in `time(N)/N` and removed in the
    // marginal `(time(20) − time(10))/10`.
    let time = |iterations: usize| {
        let dagger = Dagger {
            iterations,
            ..Default::default()
        };
        let _ = dagger
            .run(&problem, &expert, &mut FollowTheLeader::new())
            .unwrap();
        let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..7 {
            let c0 = cpu_seconds();
            let start = Instant::now();
            let out = dagger
                .run(&problem, &expert, &mut FollowTheLeader::new())
                .unwrap();
            wall = wall.min(start.elapsed().as_secs_f64());
            if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
                cpu = cpu.min(b - a);
            }
            std::hint::black_box(out);
        }
        (wall, cpu)
    };
    let (ten, twenty) = (time(10), time(20));
    println!(
        "dagger exact, wall clock: {:.2} ms per iteration over 10 iterations (setup included), \
         {:.2} ms marginal per iteration",
        ten.0 * 1e2,
        (twenty.0 - ten.0) * 1e2
    );
    if ten.1.is_finite() {
        println!(
            "dagger exact, thread CPU time: {:.2} ms per iteration over 10 iterations (setup \
             included), {:.2} ms marginal per iteration",
            ten.1 * 1e2,
            (twenty.1 - ten.1) * 1e2
        );
    }
}

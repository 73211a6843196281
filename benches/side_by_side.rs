//! Apprentice's side of the peer benchmark (`benches/peers/run.sh`): solves the Garnet `.npz`
//! files that the Python peers also read, with value iteration, policy iteration and modified
//! policy iteration, and prints one JSON line per run.
//!
//! Run: `cargo bench --bench side_by_side -- --instances DIR [--repeats N] [--max-pi-states S]`.
//! Every `DIR/garnet-*.npz` is read with `apprentice::io::read_mdp` (reading is not timed);
//! each method runs `N` times (default 3) and the minimum wall time is reported, because the
//! machine is shared. The values and greedy policy of the run with the smallest certified bound
//! are written to `DIR/STEM.apprentice-values.f64` and `DIR/STEM.apprentice-policy.u32` (raw
//! little-endian arrays, `numpy.fromfile`) for the peers' agreement check.

use std::path::{Path, PathBuf};
use std::time::Instant;

use apprentice::io::read_mdp;
use apprentice::mdp::Mdp;
use apprentice::plan::{ModifiedPolicyIteration, PolicyIteration, Solution, ValueIteration};

fn arg<'a>(args: &'a [String], name: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn solve(method: &str, mdp: &Mdp) -> Solution {
    let result = match method {
        "vi" => ValueIteration::default().solve(mdp),
        "pi" => PolicyIteration::default().solve(mdp),
        _ => ModifiedPolicyIteration::default().solve(mdp),
    };
    result.unwrap_or_else(|e| panic!("{method} failed: {e}"))
}

/// The 1-minute load average (the machine is shared; reported beside each timing).
fn load() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(f64::NAN)
}

fn write_raw(path: &Path, bytes: impl Iterator<Item = [u8; 8]>) {
    let buf: Vec<u8> = bytes.flatten().collect();
    std::fs::write(path, buf).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = PathBuf::from(arg(&args, "--instances").expect("usage: --instances DIR"));
    let repeats: usize = arg(&args, "--repeats").map_or(3, |v| v.parse().expect("--repeats"));
    let max_pi: usize =
        arg(&args, "--max-pi-states").map_or(usize::MAX, |v| v.parse().expect("--max-pi-states"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("cannot list the instance directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.starts_with("garnet-") && name.ends_with(".npz")
        })
        .collect();
    files.sort_by_key(|p| {
        (
            std::fs::metadata(p).map(|m| m.len()).unwrap_or(0),
            p.clone(),
        )
    });
    for path in files {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mdp = read_mdp(&path).expect("cannot read the instance").mdp;
        let mut best: Option<Solution> = None;
        for method in ["vi", "pi", "mpi"] {
            if method == "pi" && mdp.n_states() > max_pi {
                continue;
            }
            let mut secs = f64::INFINITY;
            let mut sol = None;
            for _ in 0..repeats {
                let t = Instant::now();
                let s = solve(method, &mdp);
                secs = secs.min(t.elapsed().as_secs_f64());
                sol = Some(s);
            }
            let sol = sol.expect("at least one repeat");
            println!(
                "{{\"impl\":\"apprentice\",\"problem\":\"garnet\",\"instance\":\"{stem}\",\"states\":{},\"discount\":{},\"method\":\"{method}\",\"seconds\":{secs:.6},\"iterations\":{},\"bound\":{:e},\"policy_loss_bound\":{:e},\"repeats\":{repeats},\"load\":{:.1}}}",
                mdp.n_states(),
                mdp.discount(),
                sol.iterations,
                sol.bound,
                sol.policy_loss_bound,
                load()
            );
            if best.as_ref().is_none_or(|b| sol.bound < b.bound) {
                best = Some(sol);
            }
        }
        let best = best.expect("at least one method ran");
        write_raw(
            &dir.join(format!("{stem}.apprentice-values.f64")),
            best.values.iter().map(|v| v.to_le_bytes()),
        );
        let policy: Vec<u8> = best.policy.iter().flat_map(|a| a.to_le_bytes()).collect();
        let p = dir.join(format!("{stem}.apprentice-policy.u32"));
        std::fs::write(&p, policy).unwrap_or_else(|e| panic!("cannot write {}: {e}", p.display()));
        eprintln!(
            "{stem}: reference values from {} (bound {:e})",
            best.method, best.bound
        );
    }
}

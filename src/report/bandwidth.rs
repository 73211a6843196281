//! Memory-bandwidth measurements of a value-iteration sweep: a STREAM-like triad for the
//! machine's bandwidth, the bytes one sweep moves, and the timing helper. Shared by the
//! planning section of the report and `benches/planning.rs`. Timings are reported, never
//! asserted.

use std::hint::black_box;
use std::time::Instant;

use rayon::prelude::*;

use crate::mdp::Mdp;
use crate::plan::bellman::sweep;

/// The fastest of `reps` runs of `f`, in seconds.
pub fn best_of<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    best
}

/// STREAM triad `a = b + s·c` over `n` doubles on `threads` threads, best of `reps`: GB/s
/// counting 24 bytes per element (the write once, as STREAM does).
pub fn triad(n: usize, threads: usize, reps: usize) -> f64 {
    let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(p) => p,
        Err(_) => return f64::NAN,
    };
    let mut a = vec![0.0f64; n];
    let b = vec![1.0f64; n];
    let c = vec![2.0f64; n];
    let secs = pool.install(|| {
        best_of(reps, || {
            a.par_chunks_mut(1 << 16)
                .zip(b.par_chunks(1 << 16).zip(c.par_chunks(1 << 16)))
                .for_each(|(a, (b, c))| {
                    for i in 0..a.len() {
                        a[i] = b[i] + 3.0 * c[i];
                    }
                });
            black_box(&a);
        })
    });
    24.0 * n as f64 / secs / 1e9
}

/// Peak resident memory of this process in MB (`VmHWM`; NaN where `/proc` is unavailable).
pub fn peak_rss_mb() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|k| k.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Bytes of the CSR transition arrays (u32 row pointers, u32 columns and f64 values).
pub fn csr_bytes(mdp: &Mdp) -> f64 {
    (4 * (mdp.n_rows() + 1) + 12 * mdp.nnz()) as f64
}

/// Bytes one sweep moves: `(streamed, gathers)`. Streamed = the CSR arrays, the rewards, two
/// value vectors and the policy; gathers = one 64-byte cache line per read of `V` for random
/// successors (those reads miss cache once `V` outgrows it), none for local successors.
pub fn sweep_bytes(mdp: &Mdp, random: bool) -> (f64, f64) {
    let n = mdp.n_states() as f64;
    let rows = mdp.n_rows() as f64;
    let streamed = csr_bytes(mdp) + 8.0 * rows + 8.0 * n * 2.0 + 4.0 * n;
    let gathers = if random { 64.0 * mdp.nnz() as f64 } else { 0.0 };
    (streamed, gathers)
}

/// The fastest of `reps` Jacobi sweeps of `mdp`, in seconds.
pub fn sweep_seconds(mdp: &Mdp, reps: usize) -> f64 {
    let n = mdp.n_states();
    let v: Vec<f64> = (0..n).map(|i| (i % 97) as f64).collect();
    let (mut out, mut pol) = (vec![0.0; n], vec![0u32; n]);
    best_of(reps, || {
        black_box(sweep(mdp, &v, &mut out, &mut pol));
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Garnet;

    /// Garnet(10, 2, 3): 20 rows, 60 non-zeros, so CSR = 4·21 + 12·60 = 804 bytes, streamed =
    /// 804 + 8·20 + 16·10 + 4·10 = 1164, gathers = 64·60 = 3840 (counted by hand).
    #[test]
    fn byte_counts_by_hand() {
        let mdp = Garnet::new(10, 2, 3).seed(1).build().unwrap();
        assert_eq!(csr_bytes(&mdp), 804.0);
        assert_eq!(sweep_bytes(&mdp, true), (1164.0, 3840.0));
        assert_eq!(sweep_bytes(&mdp, false).1, 0.0);
        assert!(triad(1 << 12, 1, 2) > 0.0);
    }
}

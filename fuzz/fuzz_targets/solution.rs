//! The solution / policy reader on arbitrary bytes: a solution or an error, never a panic;
//! an accepted solution is then checked as a policy against a fixed 3-state model (sizes and
//! probabilities must be validated, not assumed).
#![no_main]

use apprentice::io::solution;
use apprentice::mdp::{Mdp, Rewards};
use libfuzzer_sys::fuzz_target;

fn model() -> Mdp {
    // The FORMATS.md example: 3 states, 2 actions.
    Mdp::builder(3, 2)
        .transitions_rows(vec![
            vec![(1, 0.5), (2, 0.5)],
            vec![(0, 1.0)],
            vec![(1, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
            vec![(0, 0.25), (2, 0.75)],
        ])
        .rewards(Rewards::PerRow(vec![0.0, 1.0, 0.5, 0.0, 1.0, 0.0]))
        .discount(0.9)
        .build()
        .expect("the example model is valid")
}

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = solution::from_slice(data) {
        let _ = s.check();
        let _ = s.to_policy(&model());
    }
});

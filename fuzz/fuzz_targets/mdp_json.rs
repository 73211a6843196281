//! The JSON model reader on arbitrary bytes: it must return a model or an error, never panic
//! or allocate beyond what the input backs; a model it accepts must survive a write and a
//! second read unchanged.
#![no_main]

use apprentice::io::mdp_json;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(file) = mdp_json::from_slice(data) {
        let mut out = Vec::new();
        mdp_json::to_writer(&mut out, &file).expect("an accepted model can be written");
        let again = mdp_json::from_slice(&out).expect("a written model reads back");
        assert_eq!(again.mdp.csr(), file.mdp.csr());
        assert_eq!(again.mdp.rewards(), file.mdp.rewards());
        assert_eq!(again.transition_rewards, file.transition_rewards);
    }
});

//! The `.npz` model reader on arbitrary bytes (zip archives of `.npy` arrays): a model or an
//! error, never a panic or an allocation of what a header merely declares; an accepted model
//! survives a write and a second read unchanged.
#![no_main]

use std::io::Cursor;

use apprentice::io::mdp_npz;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(file) = mdp_npz::read(Cursor::new(data)) {
        let mut out = Cursor::new(Vec::new());
        mdp_npz::write(&mut out, &file).expect("an accepted model can be written");
        let again = mdp_npz::read(Cursor::new(out.into_inner())).expect("a written model reads");
        assert_eq!(again.mdp.csr(), file.mdp.csr());
        assert_eq!(again.mdp.rewards(), file.mdp.rewards());
        assert_eq!(again.transition_rewards, file.transition_rewards);
    }
});

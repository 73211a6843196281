//! The demonstrations reader (JSON Lines) on arbitrary bytes: demonstrations or an error,
//! never a panic; accepted demonstrations survive a write and a second read unchanged.
#![no_main]

use apprentice::demos::jsonl;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(demos) = jsonl::from_slice(data) {
        let mut out = Vec::new();
        if jsonl::to_writer(&mut out, &demos).is_ok() {
            let again = jsonl::from_slice(&out).expect("written demonstrations read back");
            assert_eq!(again, demos);
        }
    }
});

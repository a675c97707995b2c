//! Hand TOML → validated `Hand`. Never a panic, whatever the text.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(hand) = goalgrasp::grasp_gen::Hand::from_toml_str(text) {
        let _ = hand.validate();
        let _ = hand.tip_z();
    }
});

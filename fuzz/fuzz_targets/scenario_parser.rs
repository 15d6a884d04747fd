//! Any bytes given to the scenario parser: no panic; what parses also resolves, serialises and
//! parses again to the same scenario.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rsmc_sim::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(sc) = Scenario::from_toml(text, "fuzz.toml") {
        let again = Scenario::from_toml(&sc.to_toml(), "resolved.toml")
            .expect("a resolved scenario parses again");
        assert_eq!(again, sc);
    }
});

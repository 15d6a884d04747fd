//! The scenario parser's fuzz properties (`fuzz/fuzz_targets/scenario_parser.rs`) as property
//! tests in the normal suite: any text — arbitrary, or a shipped scenario with random edits —
//! gives a scenario or an error, never a panic; what parses round-trips through its resolved
//! TOML.

use proptest::prelude::*;
use rsmc_sim::Scenario;

const PAPER_STEP: &str = include_str!("../../../scenarios/paper-step.toml");

fn check(text: &str) -> Result<(), TestCaseError> {
    if let Ok(sc) = Scenario::from_toml(text, "prop.toml") {
        let again = Scenario::from_toml(&sc.to_toml(), "resolved.toml");
        prop_assert!(
            again.is_ok(),
            "resolved form does not parse: {:?}",
            again.err()
        );
        prop_assert_eq!(again.unwrap(), sc);
    }
    Ok(())
}

/// One edit of the text: delete a span, insert a snippet, or replace a number.
fn edit() -> impl Strategy<Value = (usize, usize, String)> {
    let snippets = prop_oneof![
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("1e308".to_string()),
        Just("\"x\"".to_string()),
        Just("[".to_string()),
        Just("]]".to_string()),
        Just("=".to_string()),
        Just("\n[controller.rbf]\nnodes = 4\n".to_string()),
        Just("\nbogus = 1\n".to_string()),
        "[ -~]{0,12}",
    ];
    (0usize..PAPER_STEP.len(), 0usize..40, snippets)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        check(&text)?;
    }

    #[test]
    fn edited_scenarios_never_panic(edits in prop::collection::vec(edit(), 1..4)) {
        let mut text = PAPER_STEP.to_string();
        for (at, len, snippet) in edits {
            let mut start = at.min(text.len());
            while !text.is_char_boundary(start) { start -= 1; }
            let mut end = (start + len).min(text.len());
            while !text.is_char_boundary(end) { end -= 1; }
            text.replace_range(start..end, &snippet);
        }
        check(&text)?;
    }
}

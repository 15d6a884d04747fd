//! The checks a resolved scenario must pass: every parameter inside its range (the ranges
//! of [`crate::scenario::params::PARAMS`], in that order), plus the rules that involve several fields.
//! A file and a path set go through the same checks and give the same messages.

use crate::scenario::params::PARAMS;
use crate::scenario::spec::{PathError, Scenario};

/// Checks `sc`; the first broken rule is returned with its path.
pub fn validate(sc: &Scenario) -> Result<(), PathError> {
    if sc.name.trim().is_empty() {
        return Err(PathError::new("name", "must not be empty"));
    }
    // the accessors take `&mut`: one copy to read every parameter through, not one each
    let mut copy = sc.clone();
    for p in PARAMS {
        p.check(sc, &mut copy)
            .map_err(|m| PathError::new(p.path, m))?;
    }
    Ok(())
}

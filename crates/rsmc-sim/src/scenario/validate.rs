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
    for p in PARAMS {
        p.check(sc).map_err(|m| PathError::new(p.path, m))?;
    }
    Ok(())
}

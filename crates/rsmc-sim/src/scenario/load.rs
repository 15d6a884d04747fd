//! Scenarios from text and files, and back: the file schema ([`crate::scenario::schema`]) resolved
//! into the typed spec ([`crate::scenario::spec::Scenario`]) and checked ([`crate::scenario::validate`]), with
//! every message naming the file, the line, the field, the value and the allowed range.

use std::path::Path;

use crate::error::{Error, ScenarioError};
use crate::scenario::params::{find, unknown_path, Value};
use crate::scenario::schema::{self, Locations};
use crate::scenario::spec::PathError;
pub use crate::scenario::spec::Scenario;

fn located(e: PathError, file: &str, loc: &Locations) -> ScenarioError {
    ScenarioError {
        file: file.into(),
        line: loc.line(&e.path),
        field: e.path,
        message: e.message,
    }
}

impl Scenario {
    /// Parses, resolves and checks a scenario; `file` names it in errors.
    pub fn from_toml(src: &str, file: &str) -> Result<Scenario, ScenarioError> {
        let (f, loc) = schema::parse(src, file)?;
        let sc = Scenario::resolve(&f).map_err(|e| located(e, file, &loc))?;
        crate::scenario::validate::validate(&sc).map_err(|e| located(e, file, &loc))?;
        Ok(sc)
    }

    /// Reads a scenario file.
    pub fn from_file(path: &Path) -> Result<Scenario, Error> {
        let file = path.display().to_string();
        if path.is_dir() {
            return Err(
                ScenarioError::whole_file(&file, "is a directory, not a scenario file").into(),
            );
        }
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let src = String::from_utf8(bytes).map_err(|e| {
            ScenarioError::whole_file(
                &file,
                &format!(
                    "is not UTF-8 text (invalid byte at offset {}); a scenario is a TOML file",
                    e.utf8_error().valid_up_to()
                ),
            )
        })?;
        Ok(Scenario::from_toml(&src, &file)?)
    }

    /// The scenario as TOML text with every parameter written out.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_file()).unwrap_or_else(|e| format!("# not serialisable: {e}"))
    }
}

/// Parameters by dotted path ([`crate::scenario::params`]).
impl Scenario {
    /// The value at `path`.
    pub fn get(&self, path: &str) -> Result<Value, ScenarioError> {
        let p = find(path).ok_or_else(|| ScenarioError::at_path(path, unknown_path(path)))?;
        p.get(self).map_err(|why| ScenarioError::at_path(path, why))
    }

    /// Sets `path` to `value` with the same checks (and messages) as a scenario file. On an
    /// error the scenario is unchanged.
    pub fn set(&mut self, path: &str, value: impl Into<Value>) -> Result<(), ScenarioError> {
        let value = value.into();
        let p = find(path).ok_or_else(|| ScenarioError::at_path(path, unknown_path(path)))?;
        let mut next = self.clone();
        p.write(&mut next, &value)
            .map_err(|why| ScenarioError::at_path(path, why))?;
        crate::scenario::validate::validate(&next)
            .map_err(|e| ScenarioError::at_path(&e.path, e.message))?;
        *self = next;
        Ok(())
    }

    /// Sets every `(path, value)` of `values`, in order, then checks the scenario once, with
    /// the checks and messages of [`Self::set`]: the values are judged together (a study's
    /// drawn sample), not each against the others' old values. On an error the scenario is
    /// unchanged.
    pub fn set_all(&mut self, values: &[(&str, Value)]) -> Result<(), ScenarioError> {
        let mut next = self.clone();
        for (path, value) in values {
            let p = find(path).ok_or_else(|| ScenarioError::at_path(path, unknown_path(path)))?;
            p.write(&mut next, value)
                .map_err(|why| ScenarioError::at_path(path, why))?;
        }
        crate::scenario::validate::validate(&next)
            .map_err(|e| ScenarioError::at_path(&e.path, e.message))?;
        *self = next;
        Ok(())
    }

    /// As [`Self::set`], with the value given as text (`1e-3`, `inf`, `7`, `true`, `tanh`).
    pub fn set_text(&mut self, path: &str, text: &str) -> Result<(), ScenarioError> {
        let p = find(path).ok_or_else(|| ScenarioError::at_path(path, unknown_path(path)))?;
        let v = p
            .parse(text)
            .map_err(|why| ScenarioError::at_path(path, why))?;
        self.set(path, v)
    }
}

//! The `rsmc` command-line tool: commands, figures and report rendering over `rsmc-sim`.
#![warn(missing_docs)]

pub mod commands;
pub mod figures;
pub mod interrupt;
pub mod montecarlo;
pub mod plot;
pub mod render;
pub mod reproduce;
pub mod serve;
pub mod streamed;
pub mod studies;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn progress(len: u64, prefix: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(prefix.to_string());
    bar
}

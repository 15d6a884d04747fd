//! The `rsmc` command-line tool: commands, figures and report rendering over `rsmc-sim`.
#![warn(missing_docs)]

/// `println!` that survives a closed stdout (`rsmc params | head -1`, a test harness that
/// stopped reading): the line is dropped instead of a panic on the broken pipe.
#[macro_export]
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `print!` that survives a closed stdout (see [`say!`]).
#[macro_export]
macro_rules! say_raw {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout();
        let _ = write!(out, $($t)*);
        let _ = out.flush();
    }};
}

/// `eprintln!` that survives a closed stderr (see [`say!`]).
#[macro_export]
macro_rules! warn {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

pub mod arm;
pub mod check;
pub mod commands;
pub mod falsify;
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

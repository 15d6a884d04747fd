//! Ctrl-C and SIGTERM: every command stops within a second, in every phase.
//!
//! The first signal asks the running command to stop at its next clean point (between runs,
//! within a few thousand steps of a long run, between the curves of a plot) and starts a
//! deadline. Whatever does not reach a clean point by then — a long file write, a plot in the
//! middle of a curve — is cut short: the temporary files of writes in flight are removed and
//! the process exits with 130. Every file is written by rename, so what is left is complete
//! files or none. A second signal exits at once, the same way.

use std::sync::OnceLock;
use std::time::Duration;

use rsmc_sim::Cancel;

static TOKEN: OnceLock<Cancel> = OnceLock::new();

/// The process's cancel token: the signal handler triggers it, and every command hands it to
/// the library calls it makes (the library itself holds no global flag).
pub fn token() -> &'static Cancel {
    TOKEN.get_or_init(Cancel::new)
}

/// `true` once Ctrl-C or SIGTERM arrived.
pub fn stopped() -> bool {
    token().is_cancelled()
}

/// How long a command may take to reach a clean point after the first signal.
pub const GRACE: Duration = Duration::from_millis(600);

fn exit_now() -> ! {
    rsmc_sim::io::output::remove_temporaries();
    std::process::exit(130)
}

/// Installs the handler for SIGINT and SIGTERM.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if stopped() {
            exit_now();
        }
        crate::warn!(
            "\nrsmc: interrupted; stopping at the next clean point (Ctrl-C again to quit now)"
        );
        token().cancel();
        std::thread::spawn(|| {
            std::thread::sleep(GRACE);
            exit_now();
        });
    });
}

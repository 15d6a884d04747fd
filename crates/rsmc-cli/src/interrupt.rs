//! Ctrl-C and SIGTERM: every command stops within a second, in every phase.
//!
//! The first signal asks the running command to stop at its next clean point (between runs,
//! within a few thousand steps of a long run, between the curves of a plot) and starts a
//! deadline. Whatever does not reach a clean point by then — a long file write, a plot in the
//! middle of a curve — is cut short: the temporary files of writes in flight are removed and
//! the process exits with 130. Every file is written by rename, so what is left is complete
//! files or none. A second signal exits at once, the same way.

use std::sync::OnceLock;
use std::time::{Duration, Instant};

use rsmc_sim::Cancel;

static TOKEN: OnceLock<Cancel> = OnceLock::new();

/// When the first signal arrived: the deadline counts from here.
static SIGNALLED: OnceLock<Instant> = OnceLock::new();

/// The process's cancel token: the signal handler triggers it, and every command hands it to
/// the library calls it makes (the library itself holds no global flag).
pub fn token() -> &'static Cancel {
    TOKEN.get_or_init(Cancel::new)
}

/// `true` once Ctrl-C or SIGTERM arrived.
pub fn stopped() -> bool {
    token().is_cancelled()
}

/// How long a command may take to reach a clean point after the first signal: half of the
/// one-second promise, the other half left for the exit itself (removing the temporaries of
/// writes in flight, the kernel's teardown of the process).
pub const GRACE: Duration = Duration::from_millis(500);

fn exit_now() -> ! {
    rsmc_sim::io::output::remove_temporaries();
    std::process::exit(130)
}

/// Sleeps until the first signal, then until its deadline, then ends the process. Started
/// before any signal, so that the handler spawns nothing: the deadline cannot be lost to a
/// failed thread creation or delayed by one, whatever state the process is in by then.
fn deadline_watch() -> ! {
    loop {
        match SIGNALLED.get() {
            None => std::thread::park(),
            Some(t0) => {
                let left = GRACE.saturating_sub(t0.elapsed());
                if left.is_zero() {
                    break;
                }
                std::thread::park_timeout(left);
            }
        }
    }
    // nothing written first: a stderr that blocks (a paused pipe) must not hold the deadline
    exit_now()
}

/// Installs the handler for SIGINT and SIGTERM.
pub fn install() {
    let watch = std::thread::Builder::new()
        .name("rsmc-deadline".into())
        .spawn(deadline_watch)
        .ok()
        .map(|h| h.thread().clone());
    let _ = ctrlc::set_handler(move || {
        if stopped() {
            exit_now();
        }
        let _ = SIGNALLED.set(Instant::now());
        token().cancel();
        match &watch {
            Some(w) => w.unpark(),
            // no watcher thread could be started: this handler keeps the deadline itself (a
            // second signal then waits for it)
            None => {
                std::thread::sleep(GRACE);
                exit_now();
            }
        }
        crate::warn!(
            "\nrsmc: interrupted; stopping at the next clean point (Ctrl-C again to quit now)"
        );
    });
}

//! Cancellation as a value: a [`Cancel`] token is handed to a run or a study, and whoever
//! holds a clone may ask it to stop — the CLI's signal handler, the Python call's waiting
//! thread, a test. The loops poll it at their clean points (the engine every
//! [`crate::sim::engine::POLL_EVERY`] steps, the reference solver at every step, studies
//! between chunks) and end as interrupted. No flag is global: two Python calls, or a server
//! and its runs, never see each other's requests, and nothing has to be withdrawn afterwards.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A request to stop, shared by its clones. [`Cancel::never`] (the default) is a token no one
/// can trigger, polled for free.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Option<Arc<AtomicBool>>);

impl Cancel {
    /// A token that [`Cancel::cancel`] on any clone triggers.
    pub fn new() -> Self {
        Cancel(Some(Arc::new(AtomicBool::new(false))))
    }

    /// A token that is never triggered (runs that no one will interrupt).
    pub fn never() -> Self {
        Cancel(None)
    }

    /// Asks every loop polling this token (or a clone) to stop at its next clean point. Safe
    /// from a signal handler: one atomic store.
    pub fn cancel(&self) {
        if let Some(f) = &self.0 {
            f.store(true, Ordering::SeqCst);
        }
    }

    /// `true` once [`Cancel::cancel`] was called on this token or a clone.
    #[inline]
    pub fn is_cancelled(&self) -> bool {
        match &self.0 {
            Some(f) => f.load(Ordering::Relaxed),
            None => false,
        }
    }
}

impl PartialEq for Cancel {
    /// Tokens compare equal when they are the same request (or both never trigger).
    fn eq(&self, other: &Self) -> bool {
        match (&self.0, &other.0) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_one_request_and_tokens_are_independent() {
        let a = Cancel::new();
        let a2 = a.clone();
        let b = Cancel::new();
        assert!(!a.is_cancelled() && !b.is_cancelled());
        a2.cancel();
        assert!(a.is_cancelled() && a2.is_cancelled());
        assert!(!b.is_cancelled(), "another token is not touched");
        let never = Cancel::never();
        never.cancel();
        assert!(!never.is_cancelled());
        assert_eq!(a, a2);
        assert_ne!(a, b);
    }
}

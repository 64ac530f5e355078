//! A cancellation flag for long evaluations. Whoever owns the work sets it
//! (the service does when a client goes away or its deadline passes) and
//! backends poll it between pieces of work, returning
//! [`super::FieldError::Cancelled`] soon after.
//!
//! It is not a timeout: nothing here reads a clock.

use super::FieldError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A shared flag: clones see the same state.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A flag not yet set.
    pub fn new() -> Cancel {
        Cancel::default()
    }

    /// Asks the work to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// `Err(FieldError::Cancelled)` once cancelled.
    pub fn check(&self) -> Result<(), FieldError> {
        if self.is_cancelled() {
            Err(FieldError::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// Cancels its flag when dropped: tie it to the future whose loss means
/// nobody wants the result any more.
#[derive(Debug)]
pub struct CancelOnDrop(pub Cancel);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

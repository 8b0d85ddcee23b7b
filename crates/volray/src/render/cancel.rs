//! Stopping a render in flight: a shared flag the render loops read between bands of rows, so
//! an interactive front end can drop a frame the user has already moved past.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A cancellation flag shared between the caller and a render: clones share the flag. After
/// [`Cancel::cancel`], a render that takes it stops after the bands of rows its threads are on
/// and returns [`Error::Cancelled`](crate::Error::Cancelled), leaving its image unfinished.
///
/// ```
/// use volray::render::Cancel;
///
/// let cancel = Cancel::new();
/// let seen_by_the_render = cancel.clone();
/// assert!(!seen_by_the_render.is_cancelled());
/// cancel.cancel();
/// assert!(seen_by_the_render.is_cancelled());
/// ```
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A flag not yet raised.
    #[must_use]
    pub fn new() -> Self {
        Cancel::default()
    }

    /// Raises the flag: renders that take it stop as soon as they can.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// True once [`Cancel::cancel`] was called on this flag or a clone of it.
    #[must_use]
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

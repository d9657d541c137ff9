//! A compiled block's built block: shared with the sweep's runs that build it alike (an
//! `Arc`), and reached through a pointer found once, as a `Box` would be (an `Arc<dyn _>`
//! finds its value from the vtable's alignment at every use: about one percent of an
//! interpreted run, which calls a block per task).

use std::fmt;
use std::ops::Deref;
use std::ptr::NonNull;
use std::sync::Arc;

use crate::blocks::Block;

/// A shared built block (see the module docs).
pub(crate) struct SharedBlock {
    owner: Arc<dyn Block>,
    value: NonNull<dyn Block>,
}

// SAFETY: `value` points into `owner`'s allocation, which lives as long as the `SharedBlock`
// does and is never written through it; the block itself is `Send + Sync` (every `Block` is).
unsafe impl Send for SharedBlock {}
// SAFETY: as for `Send`: only shared references to the block are ever made.
unsafe impl Sync for SharedBlock {}

impl SharedBlock {
    /// The block `owner` holds.
    pub(crate) fn new(owner: Arc<dyn Block>) -> Self {
        let value = NonNull::from(&*owner);
        Self { owner, value }
    }

    /// The `Arc` that owns it (what a sweep's cases compare).
    pub(crate) fn arc(&self) -> &Arc<dyn Block> {
        &self.owner
    }
}

impl Deref for SharedBlock {
    type Target = dyn Block;

    fn deref(&self) -> &(dyn Block + 'static) {
        // SAFETY: `value` points to `owner`'s block, alive while `self` is (see `Send`).
        unsafe { self.value.as_ref() }
    }
}

impl fmt::Debug for SharedBlock {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.owner.fmt(f)
    }
}

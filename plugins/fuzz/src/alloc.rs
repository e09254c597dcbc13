//! The fuzz binary's allocator: the system's, with a cap on a single allocation.
//!
//! This is the project's one `unsafe` code: `GlobalAlloc` is an unsafe trait. It only forwards
//! to `System` after comparing the size with the cap, so it cannot break an invariant the
//! system allocator keeps.

use std::alloc::{GlobalAlloc, Layout, System};

/// Forwards to the system allocator; an allocation over [`crate::ALLOC_CAP`] saves the input
/// being run as a finding and ends the run (exit code 4).
#[derive(Debug)]
pub struct Capped;

impl Capped {
    fn check(size: usize) {
        if size <= crate::ALLOC_CAP {
            return;
        }
        // The lock is never held while a loader runs, so this cannot wait on ourselves.
        let current = crate::CURRENT
            .try_lock()
            .ok()
            .and_then(|c| c.as_ref().map(|(t, input, _)| (*t, input.clone())));
        if let Some((target, input)) = current {
            let path = crate::save_finding(target, "alloc", &input);
            eprintln!(
                "FINDING {target}: one allocation of {size} bytes (the cap is {}); saved as {}",
                crate::ALLOC_CAP,
                path.display()
            );
        } else {
            eprintln!("FINDING: one allocation of {size} bytes outside any input");
        }
        std::process::exit(4);
    }
}

#[allow(unsafe_code, reason = "a global allocator is an unsafe trait")]
// SAFETY: every method forwards to `System` with the caller's own arguments.
unsafe impl GlobalAlloc for Capped {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        Self::check(layout.size());
        // SAFETY: forwarded as given.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        Self::check(layout.size());
        // SAFETY: forwarded as given.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded as given.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        Self::check(new_size);
        // SAFETY: forwarded as given.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

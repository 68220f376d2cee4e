//! The trainer's allocator: mimalloc, told to keep the memory it frees.
//!
//! An update allocates and frees many tensor buffers of up to a few MB.
//! mimalloc v2 hands freed memory back to the kernel after its default
//! purge delay of 10 ms, far shorter than one update (60-100 ms), so the
//! next update faults the pages in again and the kernel zeroes them:
//! about 2 400 page faults per update at the paper's shapes, 10-15% of
//! its time (`perf stat -e page-faults trainer bench update`). With
//! purging off the process keeps its peak footprint (about 115 MB for
//! `bench update`) and faults only while it grows.

use libmimalloc_sys::{mi_option_set, mi_option_t};

#[global_allocator]
static ALLOC: Counted = Counted(mimalloc::MiMalloc);

/// mimalloc, telling [`fmaac_learn::profile`] of each allocation (a
/// relaxed load and nothing more while no profile runs).
struct Counted(mimalloc::MiMalloc);

// SAFETY: every call is passed to mimalloc unchanged; counting touches
// only atomics.
#[allow(unsafe_code)]
unsafe impl std::alloc::GlobalAlloc for Counted {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        fmaac_learn::profile::note_allocation(layout.size());
        // SAFETY: the caller's contract, passed on.
        unsafe { self.0.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: std::alloc::Layout) -> *mut u8 {
        fmaac_learn::profile::note_allocation(layout.size());
        // SAFETY: as `alloc`.
        unsafe { self.0.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        // SAFETY: as `alloc`.
        unsafe { self.0.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        fmaac_learn::profile::note_allocation(new_size);
        // SAFETY: as `alloc`.
        unsafe { self.0.realloc(ptr, layout, new_size) }
    }
}

/// `mi_option_purge_delay` in mimalloc v2's `mi_option_e` (include/mimalloc.h:
/// 0 show_errors, ..., 14 eager_commit_delay, 15 purge_delay, 16
/// use_numa_nodes); the Rust bindings name its neighbours but not it.
/// The test below checks that it reads the option's documented default.
const PURGE_DELAY: mi_option_t = 15;

/// Never give freed memory back to the kernel (`MIMALLOC_PURGE_DELAY=-1`).
/// Call first thing in `main`; later purges honour it.
pub fn keep_freed_memory() {
    // SAFETY: `mi_option_set` writes one option slot inside mimalloc (an
    // index within its table, a plain integer value); it touches no Rust
    // memory and mimalloc reads the slot on each purge decision.
    #[allow(unsafe_code)]
    unsafe {
        mi_option_set(PURGE_DELAY, -1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use libmimalloc_sys::mi_option_get;

    #[test]
    fn the_purge_delay_option_is_the_one_we_set() {
        #[allow(unsafe_code)]
        // SAFETY: reads of one option slot, as in `keep_freed_memory`.
        let get = || unsafe { mi_option_get(PURGE_DELAY) };
        if std::env::var_os("MIMALLOC_PURGE_DELAY").is_none() {
            assert_eq!(get(), 10, "mimalloc v2's default purge delay is 10 ms");
        }
        keep_freed_memory();
        assert_eq!(get(), -1);
    }
}

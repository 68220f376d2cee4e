//! Flushing denormal floats to zero while training.
//!
//! Long runs drive some values into the denormal range (below 1.2e-38),
//! and x86 cores take a slow path for every multiply that touches one: a
//! paper-settings F-MAAC run slowed from about 2 s to 9.5 s per episode
//! by episode 200, nearly all of it in the matrix products, and the same
//! checkpoint resumed with denormals flushed ran at 2.2 s. This is what
//! PyTorch's `set_flush_denormal(True)` does: set the FTZ and DAZ bits of
//! MXCSR, on every thread that computes.

/// Sets flush-to-zero and denormals-are-zero on the current thread (x86-64;
/// a no-op elsewhere).
#[allow(unsafe_code, deprecated)]
pub fn flush_denormals_on_this_thread() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: writing MXCSR changes only how this thread rounds results
    // smaller than f32::MIN_POSITIVE (to zero); it touches no memory. The
    // intrinsic is deprecated because compilers assume the default
    // floating-point environment; the only effect here is that denormal
    // results become 0, which is the intent.
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        _mm_setcsr(_mm_getcsr() | 0x8040);
    }
}

/// Runs `f` in a rayon pool whose threads (the calling one included, as `f`
/// runs on one of them) flush denormals; burn's parallel kernels and the
/// rollouts use the pool they are called from. Without the `rayon`
/// feature, on the calling thread.
pub fn with_flushed_denormals<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    #[cfg(feature = "rayon")]
    if let Ok(pool) = rayon::ThreadPoolBuilder::new().start_handler(|_| flush_denormals_on_this_thread()).build() {
        return pool.install(f);
    }
    flush_denormals_on_this_thread();
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn denormal_results_become_zero_inside_and_not_outside() {
        let tiny = std::hint::black_box(f32::MIN_POSITIVE);
        let half = std::hint::black_box(0.5f32);
        assert!(tiny * half > 0.0, "denormals exist by default");
        let inside = with_flushed_denormals(|| std::hint::black_box(tiny) * std::hint::black_box(half));
        if cfg!(target_arch = "x86_64") {
            assert_eq!(inside, 0.0);
        }
        assert!(tiny * half > 0.0, "the calling thread is left as it was");
    }
}

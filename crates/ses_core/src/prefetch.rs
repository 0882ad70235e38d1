//! A hint to the processor to start loading a cache line the SES will soon use, so that the
//! wait for memory overlaps with other work instead of stalling it.

/// Starts loading the cache line that holds `value` into the caches, without waiting for it
/// and without reading it into the program: nothing is observed, nothing can fault. A no-op
/// on processors other than x86-64.
#[inline(always)]
pub(crate) fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    // SAFETY: `prefetcht0` is only a hint: it has no effect the program can observe and never
    // faults, whatever the address; SSE, which it needs, is part of the x86-64 baseline.
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(std::ptr::from_ref(value).cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

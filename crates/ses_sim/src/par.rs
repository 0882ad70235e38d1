//! Runs independent jobs (seeds, trials) on a few threads, results in index order, so what a
//! batch reports does not depend on how many threads ran it.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// `f(i)` for every `i` in `0..n` on `jobs` threads (0: one per core), in index order.
///
/// # Panics
/// When `f` panics (the scope re-raises it); callers that must survive a panicking job catch
/// it inside `f`.
pub fn par_map<T: Send>(n: usize, jobs: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let jobs = if jobs == 0 { std::thread::available_parallelism().map_or(1, usize::from) } else { jobs };
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<T>>> = (0..n).map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let r = f(i);
                    if let Ok(mut slot) = slots[i].lock() {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    slots.into_iter().filter_map(|slot| slot.into_inner().ok().flatten()).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_come_in_index_order_whatever_the_threads() {
        for jobs in [1, 2, 7] {
            assert_eq!(super::par_map(20, jobs, |i| i * i), (0..20).map(|i| i * i).collect::<Vec<_>>());
        }
        assert!(super::par_map(0, 3, |i| i).is_empty());
    }
}

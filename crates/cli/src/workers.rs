//! A fixed set of worker threads for independent jobs (the runs of a sweep, the movies' runs and
//! renders), each job on one thread from start to finish.
//!
//! Not a rayon pool, on purpose: a job that waits inside rayon (a run installs its own one-thread
//! pool; the membrane evaluator uses parallel iterators) on a worker of an outer rayon pool lets
//! that worker steal the next job and start it on top of the waiting one's stack. A 360-run sweep
//! did exactly that: every run of `fig5_grid` was opened at once on two threads and the process
//! died of a stack overflow. Plain threads that take the next job only when the last one has
//! finished keep exactly `jobs` runs in flight and the stack depth of one run.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Stack of each worker thread: the main thread's usual 8 MiB (spawned threads get 2 MiB).
const WORKER_STACK_BYTES: usize = 8 << 20;

/// The number of workers for `jobs` (`None` or 0: one per available core), at least 1, at most
/// `items`.
pub fn worker_count(jobs: Option<usize>, items: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    jobs.filter(|&j| j > 0).unwrap_or(cores).min(items).max(1)
}

/// `f(item)` for every item on at most [`worker_count`] threads, in item order as they free up;
/// the results in item order. A panic in `f` is re-raised here once all workers have stopped.
pub fn map_bounded<T: Sync, R: Send>(
    items: &[T],
    jobs: Option<usize>,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    let work = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some(item) = items.get(i) else { break };
        let r = f(item);
        *results[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
    };
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..worker_count(jobs, items.len()))
            .map(|w| {
                std::thread::Builder::new()
                    .name(format!("axonjam-worker-{w}"))
                    .stack_size(WORKER_STACK_BYTES)
                    .spawn_scoped(s, work)
                    .expect("cannot start a worker thread")
            })
            .collect();
        for h in handles {
            if let Err(panic) = h.join() {
                std::panic::resume_unwind(panic);
            }
        }
    });
    results
        .into_iter()
        .map(|r| {
            r.into_inner()
                .unwrap_or_else(|p| p.into_inner())
                .expect("every item was run")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn results_come_back_in_item_order_with_at_most_jobs_in_flight() {
        let items: Vec<usize> = (0..40).collect();
        let (in_flight, peak) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let out = map_bounded(&items, Some(3), |&i| {
            let now = in_flight.fetch_add(1, Ordering::SeqCst) + 1;
            peak.fetch_max(now, Ordering::SeqCst);
            // A job that itself waits inside rayon, as a run does.
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap();
            let r = pool.install(|| {
                use rayon::prelude::*;
                (0..1000u64)
                    .into_par_iter()
                    .map(|x| x * i as u64)
                    .sum::<u64>()
            });
            in_flight.fetch_sub(1, Ordering::SeqCst);
            r
        });
        let expect: Vec<u64> = items.iter().map(|&i| 499_500 * i as u64).collect();
        assert_eq!(out, expect);
        assert!(
            peak.load(Ordering::SeqCst) <= 3,
            "{} in flight",
            peak.load(Ordering::SeqCst)
        );
    }

    #[test]
    fn worker_count_is_bounded_by_items_and_at_least_one() {
        assert_eq!(worker_count(Some(8), 3), 3);
        assert_eq!(worker_count(Some(2), 10), 2);
        assert_eq!(worker_count(Some(4), 0), 1);
        assert!(worker_count(None, 100) >= 1);
    }
}

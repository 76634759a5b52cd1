//! Work sharing on scoped threads.

use crate::error::TrainError;
use uam_core::error::{Error, Problem};

// ---------------------------------------------------------------- work sharing

/// `f` of every item, in order, computed on up to `threads` scoped threads (the calling
/// thread is one): each thread takes the next item from a shared counter, since the items
/// differ in cost. The results do not depend on `threads`.
pub(crate) fn parallel_map<I, R, F>(items: &[I], threads: usize, f: F) -> Vec<Result<R, TrainError>>
where
    I: Sync,
    R: Send + Clone,
    F: Fn(&I) -> Result<R, TrainError> + Sync,
{
    let threads = threads.clamp(1, items.len().max(1));
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(item) = items.get(i) else {
                break done;
            };
            done.push((i, f(item)));
        }
    };
    let mut slots: Vec<Option<Result<R, TrainError>>> = vec![None; items.len()];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (1..threads).map(|_| scope.spawn(work)).collect();
        let mut finished = vec![work()];
        for h in handles {
            // A worker can only fail by panicking, which `f` does not do; its items then
            // stay empty and are reported as not evaluated below.
            finished.extend(h.join());
        }
        for (i, r) in finished.into_iter().flatten() {
            slots[i] = Some(r);
        }
    });
    slots
        .into_iter()
        .map(|s| {
            s.unwrap_or(Err(TrainError::Invalid(Error::invalid(
                "threads",
                Problem::Inconsistent,
            ))))
        })
        .collect()
}

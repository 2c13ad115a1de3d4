//! Work in parallel, results in order: what lets a conversion decode and encode later
//! recordings on rayon's threads while the calling thread appends earlier ones to the
//! shards, with a bounded number in flight (memory follows the window, not the input).

use std::collections::BTreeMap;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::mpsc;

/// Runs `work` on every item on rayon's threads and hands each result to `sink` on the
/// calling thread in item order while later items are worked on; at most `window` items
/// are alive at a time (being worked on, waiting for an earlier one, or in `sink`), so
/// memory follows the window. The first error of `sink` ends the run (items already started finish and
/// their results are dropped); a panic in `work` is resumed on the calling thread. Called
/// from one of rayon's own threads, it runs the items one after the other there instead
/// (waiting on its own pool could deadlock).
pub(crate) fn for_each_ordered<T, R, E>(
    items: &[T],
    window: usize,
    work: impl Fn(&T) -> R + Sync,
    mut sink: impl FnMut(R) -> Result<(), E>,
) -> Result<(), E>
where
    T: Sync,
    R: Send,
{
    if rayon::current_thread_index().is_some() || items.len() < 2 {
        return items.iter().try_for_each(|item| sink(work(item)));
    }
    let window = window.max(1);
    let work = &work;
    let (tx, rx) = mpsc::channel::<(usize, std::thread::Result<R>)>();
    rayon::in_place_scope(|scope| {
        let start = |i: usize| {
            let tx = tx.clone();
            scope.spawn(move |_| {
                let result = catch_unwind(AssertUnwindSafe(|| work(&items[i])));
                // The receiver is gone only when the sink failed: the result is not needed.
                let _ = tx.send((i, result));
            });
        };
        let mut started = items.len().min(window);
        (0..started).for_each(start);
        let mut held = BTreeMap::new();
        for next in 0..items.len() {
            let result = loop {
                if let Some(r) = held.remove(&next) {
                    break r;
                }
                let (i, r) = rx.recv().expect("every started item sends its result");
                held.insert(i, r);
            };
            match result {
                Ok(r) => sink(r)?,
                Err(panic) => resume_unwind(panic),
            }
            if started < items.len() {
                start(started);
                started += 1;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::for_each_ordered;

    #[test]
    fn results_come_in_order_and_the_first_sink_error_stops() {
        let items: Vec<u64> = (0..200).collect();
        let mut seen = Vec::new();
        let r: Result<(), ()> = for_each_ordered(
            &items,
            3,
            |&i| {
                // Later items finish first now and then.
                std::thread::sleep(std::time::Duration::from_micros((200 - i) % 7 * 50));
                i * i
            },
            |sq| {
                seen.push(sq);
                Ok(())
            },
        );
        assert!(r.is_ok());
        assert_eq!(seen, items.iter().map(|i| i * i).collect::<Vec<_>>());
        let mut count = 0;
        let r = for_each_ordered(
            &items,
            4,
            |&i| i,
            |i| {
                count += 1;
                if i == 10 {
                    Err(i)
                } else {
                    Ok(())
                }
            },
        );
        assert_eq!((r, count), (Err(10), 11));
    }
}

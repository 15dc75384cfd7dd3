//! The work queue of `reproduce-paper`: tasks with a priority, run on a fixed number of threads,
//! the most urgent ready task first; a task may queue further tasks (a simulation queues the
//! figures it completes, a figure its files). The first error stops the queue.

use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

type Task<'s> = Box<dyn FnOnce(&Queue<'s>) -> anyhow::Result<()> + Send + 's>;

/// When one task ran: its name, the thread, and its start and end after the queue's start.
#[derive(Debug)]
pub struct Span {
    /// What the task did.
    pub name: String,
    /// The thread that ran it, from 0.
    pub thread: usize,
    /// When it started.
    pub start: Duration,
    /// When it ended.
    pub end: Duration,
}

struct Entry<'s> {
    priority: u64,
    name: String,
    task: Task<'s>,
}

#[derive(Default)]
struct State<'s> {
    /// Ready tasks in the order queued (few: a linear search finds the most urgent).
    ready: Vec<Entry<'s>>,
    running: usize,
    error: Option<anyhow::Error>,
    panicked: bool,
    spans: Vec<Span>,
}

/// The queue, handed to every task so that it can queue more.
pub struct Queue<'s> {
    state: Mutex<State<'s>>,
    wake: Condvar,
    start: Instant,
}

impl<'s> Queue<'s> {
    /// Queues `task`: of the ready tasks, the one of highest `priority` runs first, and of
    /// equal priorities the one queued first.
    pub fn push(
        &self,
        priority: u64,
        name: impl Into<String>,
        task: impl FnOnce(&Queue<'s>) -> anyhow::Result<()> + Send + 's,
    ) {
        let entry = Entry { priority, name: name.into(), task: Box::new(task) };
        self.lock().ready.push(entry);
        self.wake.notify_one();
    }

    fn lock(&self) -> MutexGuard<'_, State<'s>> {
        // A task that panicked never holds the lock; the state stays consistent.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The next task to run, or `None` when there is nothing left (or an error stopped us).
    fn next(&self) -> Option<Entry<'s>> {
        let mut state = self.lock();
        loop {
            if state.error.is_some() || state.panicked {
                return None;
            }
            let best = (state.ready.iter().enumerate())
                .max_by_key(|(i, e)| (e.priority, std::cmp::Reverse(*i)))
                .map(|(i, _)| i);
            if let Some(i) = best {
                state.running += 1;
                return Some(state.ready.remove(i));
            }
            if state.running == 0 {
                return None;
            }
            state = self.wake.wait(state).unwrap_or_else(PoisonError::into_inner);
        }
    }

    fn work(&self, thread: usize) {
        while let Some(Entry { name, task, .. }) = self.next() {
            let mut done =
                Done { queue: self, thread, name, start: self.start.elapsed(), error: None };
            done.error = task(self).err();
        }
        self.wake.notify_all();
    }

    /// Runs the tasks that `seed` queues, and all that they queue, on `threads` threads;
    /// returns when every task has run, with when each ran, or with the first error.
    pub fn run(threads: usize, seed: impl FnOnce(&Queue<'s>)) -> anyhow::Result<Vec<Span>> {
        let queue = Queue { state: Mutex::default(), wake: Condvar::new(), start: Instant::now() };
        seed(&queue);
        std::thread::scope(|scope| {
            for thread in 0..threads.max(1) {
                let queue = &queue;
                scope.spawn(move || queue.work(thread));
            }
        });
        let state = queue.state.into_inner().unwrap_or_else(PoisonError::into_inner);
        match state.error {
            Some(e) => Err(e),
            None => Ok(state.spans),
        }
    }
}

/// A running task: when dropped (also by a panic, which then stops the queue), it is no longer
/// running, its error (if any) is kept and its span logged.
struct Done<'q, 's> {
    queue: &'q Queue<'s>,
    thread: usize,
    name: String,
    start: Duration,
    error: Option<anyhow::Error>,
}

impl Drop for Done<'_, '_> {
    fn drop(&mut self) {
        let end = self.queue.start.elapsed();
        let mut state = self.queue.lock();
        state.running -= 1;
        state.panicked |= std::thread::panicking();
        if let Some(e) = self.error.take() {
            state.error.get_or_insert(e);
        }
        let name = std::mem::take(&mut self.name);
        state.spans.push(Span { name, thread: self.thread, start: self.start, end });
        drop(state);
        self.queue.wake.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn queued_tasks_all_run_most_urgent_first() {
        let order = Mutex::new(Vec::new());
        let spans = Queue::run(1, |q| {
            for (p, name) in [(1, "low"), (3, "high"), (2, "mid"), (3, "high, later")] {
                let order = &order;
                q.push(p, name, move |q| {
                    order.lock().unwrap().push(name);
                    if p == 2 {
                        q.push(0, "queued by mid", move |_| {
                            order.lock().unwrap().push("queued by mid");
                            Ok(())
                        });
                    }
                    Ok(())
                });
            }
        })
        .unwrap();
        let order = order.into_inner().unwrap();
        assert_eq!(order, ["high", "high, later", "mid", "low", "queued by mid"]);
        assert_eq!(spans.len(), 5);
    }

    #[test]
    fn the_first_error_stops_the_queue_and_comes_back() {
        let ran = AtomicUsize::new(0);
        let err = Queue::run(1, |q| {
            q.push(2, "fails", |_| anyhow::bail!("no such scene"));
            for _ in 0..4 {
                q.push(1, "later", |_| {
                    ran.fetch_add(1, Ordering::Relaxed);
                    Ok(())
                });
            }
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "no such scene");
        assert_eq!(ran.load(Ordering::Relaxed), 0);
    }

    #[test]
    fn a_panicking_task_panics_the_run_instead_of_hanging_it() {
        let result = std::panic::catch_unwind(|| {
            Queue::run(2, |q| {
                q.push(1, "panics", |_| panic!("a figure bug"));
                q.push(0, "waits", |_| Ok(()));
            })
        });
        assert!(result.is_err());
    }
}

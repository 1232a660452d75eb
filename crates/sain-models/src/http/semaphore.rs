//! A counting semaphore over `Mutex` + `Condvar`, shared by clones.
//!
//! Bounds how many requests one client (and all its clones) has in flight at once.
//! A poisoned lock is recovered, never a panic: the count is a plain integer that a
//! panicking holder cannot leave half-written.

use std::sync::{Arc, Condvar, Mutex, MutexGuard};

#[derive(Debug)]
struct State {
    available: Mutex<usize>,
    freed: Condvar,
}

/// A counting semaphore; clones share the same permits.
#[derive(Debug, Clone)]
pub struct Semaphore {
    state: Arc<State>,
    permits: usize,
}

/// A held permit; dropping it gives the permit back.
#[derive(Debug)]
pub struct Permit {
    state: Arc<State>,
}

fn lock(state: &State) -> MutexGuard<'_, usize> {
    state
        .available
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Semaphore {
    /// A semaphore with `permits` permits (at least one).
    pub fn new(permits: usize) -> Self {
        let permits = permits.max(1);
        Self {
            state: Arc::new(State {
                available: Mutex::new(permits),
                freed: Condvar::new(),
            }),
            permits,
        }
    }

    /// Total permits.
    pub fn permits(&self) -> usize {
        self.permits
    }

    /// Permits not held right now.
    pub fn available(&self) -> usize {
        *lock(&self.state)
    }

    /// Waits for a permit and takes it.
    pub fn acquire(&self) -> Permit {
        let mut available = lock(&self.state);
        while *available == 0 {
            available = self
                .state
                .freed
                .wait(available)
                .unwrap_or_else(|poisoned| poisoned.into_inner());
        }
        *available -= 1;
        Permit {
            state: Arc::clone(&self.state),
        }
    }
}

impl Drop for Permit {
    fn drop(&mut self) {
        let mut available = lock(&self.state);
        *available += 1;
        drop(available);
        self.state.freed.notify_one();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    #[test]
    fn never_more_holders_than_permits() {
        let semaphore = Semaphore::new(2);
        let inside = Arc::new(AtomicUsize::new(0));
        let peak = Arc::new(AtomicUsize::new(0));
        let handles: Vec<_> = (0..6)
            .map(|_| {
                let semaphore = semaphore.clone();
                let inside = Arc::clone(&inside);
                let peak = Arc::clone(&peak);
                std::thread::spawn(move || {
                    let _permit = semaphore.acquire();
                    let now = inside.fetch_add(1, Ordering::SeqCst) + 1;
                    peak.fetch_max(now, Ordering::SeqCst);
                    std::thread::sleep(Duration::from_millis(20));
                    inside.fetch_sub(1, Ordering::SeqCst);
                })
            })
            .collect();
        for handle in handles {
            handle.join().unwrap();
        }
        assert_eq!(peak.load(Ordering::SeqCst), 2);
        assert_eq!(semaphore.available(), 2);
    }

    #[test]
    fn zero_permits_is_raised_to_one() {
        let semaphore = Semaphore::new(0);
        assert_eq!(semaphore.permits(), 1);
        let permit = semaphore.acquire();
        assert_eq!(semaphore.available(), 0);
        drop(permit);
        assert_eq!(semaphore.available(), 1);
    }
}

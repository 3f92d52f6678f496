//! A team of threads that stays awake between the solver's parallel passes.
//!
//! An explicit step is short (a few hundred microseconds on the mill), and between two
//! parallel passes the contact pass runs on one thread. A pool whose workers go to sleep in
//! such a gap, as rayon's do, spends a futex wake-up on every pass: on this project's 2-core
//! machine that cost more than a third of the second core (1.2x on two threads). The team's
//! workers spin for [`SPIN`] after a pass before they park, so that a step's passes find
//! them awake; an idle solver parks them, and dropping the team joins them.
//!
//! A pass is a function of the chunk index, called once for every index by whichever
//! thread takes it; the calling thread takes chunks from the front, the first worker from
//! the back, so each tends to get the same chunks every pass (their data stay in its cache)
//! and the pass still ends together. The call returns when every chunk is done. A panic in
//! a chunk is caught on the worker and resumed on the caller.

use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{JoinHandle, Thread};
use std::time::{Duration, Instant};

/// How long a worker spins for the next pass before it parks.
pub const SPIN: Duration = Duration::from_millis(2);

type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    /// Bumped for every pass; a worker takes part in each (the caller waits for all).
    epoch: AtomicU64,
    /// The pass's function; written before `epoch` is bumped, read after it is seen.
    job: UnsafeCell<Option<Job>>,
    /// The chunks not yet taken, `lo..hi`, as `hi << 32 | lo`: the caller takes from the
    /// front, the first worker from the back, so that each thread tends to get the same
    /// chunks pass after pass (their data stay in its cache) while the pass stays balanced.
    range: AtomicU64,
    /// Workers done with the current pass.
    done: AtomicUsize,
    shutdown: AtomicBool,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

// SAFETY: `job` is written only by the caller of `Team::run` while no worker reads it (all
// have finished the previous pass), and read by workers only between the epoch bump that
// publishes it (Release/Acquire) and their `done` increment, before the caller returns.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// Threads for the solver's parallel passes; see the module documentation.
pub struct Team {
    shared: Arc<Shared>,
    workers: Vec<(Thread, JoinHandle<()>)>,
}

impl Team {
    /// A team of `threads` threads in all, the caller included (at least one).
    pub fn new(threads: usize) -> Team {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(None),
            range: AtomicU64::new(0),
            done: AtomicUsize::new(0),
            shutdown: AtomicBool::new(false),
            panic: Mutex::new(None),
        });
        let workers = (1..threads.max(1))
            .map(|k| {
                let sh = Arc::clone(&shared);
                let h = std::thread::Builder::new()
                    .name(format!("explicit-fe-{k}"))
                    .spawn(move || worker(&sh, k == 1))
                    .expect("spawning a solver thread");
                (h.thread().clone(), h)
            })
            .collect();
        Team { shared, workers }
    }

    /// Threads in the team, the caller included.
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Calls `f(i)` for every `i` in `0..chunks`, spread over the team, and returns when all
    /// are done. A panic in `f` is resumed here (after every chunk has been taken). It takes
    /// the team mutably: one pass at a time (the pass's job and range are the team's own).
    pub fn run(&mut self, chunks: usize, f: &(dyn Fn(usize) + Sync)) {
        if self.workers.is_empty() || chunks <= 1 {
            (0..chunks).for_each(f);
            return;
        }
        let sh = &*self.shared;
        // SAFETY: the lifetime is erased only for the duration of this call: every worker
        // increments `done` after its last use of the job, and this call waits for all.
        let job: Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(f) };
        // SAFETY: no worker reads `job` now (all finished the previous pass).
        unsafe { *sh.job.get() = Some(job) };
        assert!(chunks < u32::MAX as usize, "at most 2^32 - 1 chunks");
        sh.range.store((chunks as u64) << 32, Ordering::Relaxed);
        sh.done.store(0, Ordering::Relaxed);
        sh.epoch.fetch_add(1, Ordering::Release);
        for (t, _) in &self.workers {
            t.unpark();
        }
        let mine = catch_unwind(AssertUnwindSafe(|| take_chunks(sh, f, false)));
        if mine.is_err() {
            sh.range.store(0, Ordering::Relaxed);
        }
        while sh.done.load(Ordering::Acquire) < self.workers.len() {
            std::hint::spin_loop();
        }
        let theirs = sh.panic.lock().map(|mut p| p.take()).unwrap_or(None);
        if let Err(p) = mine {
            resume_unwind(p);
        }
        if let Some(p) = theirs {
            resume_unwind(p);
        }
    }
}

impl Team {
    /// Calls `f(first, chunk, scratch, out)` for each chunk of `block` consecutive items
    /// (the last may be shorter), with the chunk's own `scratch` and `out` entry, spread
    /// over the team. `scratch` and `out` need an entry per chunk.
    pub fn for_chunks<T: Send, S: Send, R: Send>(
        &mut self,
        items: &mut [T],
        block: usize,
        scratch: &mut [S],
        out: &mut [R],
        f: impl Fn(usize, &mut [T], &mut S, &mut R) + Sync,
    ) {
        let block = block.max(1);
        let n = items.len().div_ceil(block);
        assert!(scratch.len() >= n && out.len() >= n, "an entry per chunk");
        let parts = Parts {
            items: items.as_mut_ptr(),
            len: items.len(),
            scratch: scratch.as_mut_ptr(),
            out: out.as_mut_ptr(),
        };
        let parts = &parts;
        self.run(n, &|i| {
            let first = i * block;
            let len = block.min(parts.len - first);
            // SAFETY: `run` calls every index in 0..n exactly once, so chunk i, scratch[i] and
            // out[i] are borrowed by one thread at a time, within the slices' bounds, for
            // the duration of this call, while the slices themselves stay borrowed mutably.
            let (chunk, s, r) = unsafe {
                (
                    std::slice::from_raw_parts_mut(parts.items.add(first), len),
                    &mut *parts.scratch.add(i),
                    &mut *parts.out.add(i),
                )
            };
            f(first, chunk, s, r);
        });
    }
}

impl Team {
    /// Calls `f(first, a, b, c, out)` for each chunk of `block` consecutive indices of three
    /// slices of one length (the matching chunks of each, the last may be shorter), with
    /// the chunk's own `out` entry, spread over the team. `out` needs an entry per chunk.
    #[allow(clippy::too_many_arguments)]
    pub fn for_zip3<A: Send, B: Send, C: Send, R: Send>(
        &mut self,
        a: &mut [A],
        b: &mut [B],
        c: &mut [C],
        block: usize,
        out: &mut [R],
        f: impl Fn(usize, &mut [A], &mut [B], &mut [C], &mut R) + Sync,
    ) {
        let block = block.max(1);
        let len = a.len();
        assert!(b.len() == len && c.len() == len, "slices of one length");
        let n = len.div_ceil(block);
        assert!(out.len() >= n, "an entry per chunk");
        let parts = Zip3 {
            a: a.as_mut_ptr(),
            b: b.as_mut_ptr(),
            c: c.as_mut_ptr(),
            out: out.as_mut_ptr(),
        };
        let parts = &parts;
        self.run(n, &|i| {
            let first = i * block;
            let m = block.min(len - first);
            // SAFETY: `run` calls every i in 0..n exactly once, so the chunks [first, first +
            // m) of the three slices and out[i] are borrowed by one thread at a time, within
            // bounds, while the slices themselves stay borrowed mutably.
            let (ca, cb, cc, r) = unsafe {
                (
                    std::slice::from_raw_parts_mut(parts.a.add(first), m),
                    std::slice::from_raw_parts_mut(parts.b.add(first), m),
                    std::slice::from_raw_parts_mut(parts.c.add(first), m),
                    &mut *parts.out.add(i),
                )
            };
            f(first, ca, cb, cc, r);
        });
    }
}

/// The raw parts of [`Team::for_zip3`]'s slices.
struct Zip3<A, B, C, R> {
    a: *mut A,
    b: *mut B,
    c: *mut C,
    out: *mut R,
}

// SAFETY: as for `Parts`: Send items, each chunk handed to one thread at a time.
unsafe impl<A: Send, B: Send, C: Send, R: Send> Sync for Zip3<A, B, C, R> {}

/// The raw parts of [`Team::for_chunks`]'s slices.
struct Parts<T, S, R> {
    items: *mut T,
    len: usize,
    scratch: *mut S,
    out: *mut R,
}

// SAFETY: the pointers come from slices of Send items, and each chunk is handed to one
// thread at a time (see `Team::for_chunks`).
unsafe impl<T: Send, S: Send, R: Send> Sync for Parts<T, S, R> {}

/// Takes chunks from the front (or the back) of the range until none is left.
fn take_chunks(sh: &Shared, f: &(dyn Fn(usize) + Sync), from_back: bool) {
    let mut r = sh.range.load(Ordering::Relaxed);
    loop {
        let (lo, hi) = (r & 0xffff_ffff, r >> 32);
        if lo >= hi {
            break;
        }
        let (next, i) = if from_back {
            ((hi - 1) << 32 | lo, hi - 1)
        } else {
            (hi << 32 | (lo + 1), lo)
        };
        match sh
            .range
            .compare_exchange_weak(r, next, Ordering::Relaxed, Ordering::Relaxed)
        {
            Ok(_) => {
                f(i as usize);
                r = sh.range.load(Ordering::Relaxed);
            }
            Err(now) => r = now,
        }
    }
}

fn worker(sh: &Shared, from_back: bool) {
    let mut seen = 0u64;
    loop {
        let since = Instant::now();
        let mut spins = 0u32;
        loop {
            if sh.shutdown.load(Ordering::Acquire) {
                return;
            }
            let e = sh.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) && since.elapsed() > SPIN {
                std::thread::park_timeout(Duration::from_millis(10));
            } else {
                std::hint::spin_loop();
            }
        }
        // SAFETY: published before the epoch this worker has just seen (Acquire).
        if let Some(job) = unsafe { *sh.job.get() } {
            // SAFETY: the caller of `run` keeps the function alive until `done` counts us.
            let f = unsafe { &*job };
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| take_chunks(sh, f, from_back))) {
                if let Ok(mut slot) = sh.panic.lock() {
                    slot.get_or_insert(p);
                }
                // Take the remaining chunks away so that the pass ends.
                sh.range.store(0, Ordering::Relaxed);
            }
        }
        sh.done.fetch_add(1, Ordering::Release);
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.shutdown.store(true, Ordering::Release);
        for (t, h) in self.workers.drain(..) {
            t.unpark();
            let _ = h.join();
        }
    }
}

impl Default for Team {
    /// As many threads as rayon's global pool has (`RAYON_NUM_THREADS` sets it).
    fn default() -> Team {
        Team::new(rayon::current_num_threads())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn every_chunk_runs_once_per_pass() {
        let mut team = Team::new(3);
        let hits: Vec<AtomicUsize> = (0..100).map(|_| AtomicUsize::new(0)).collect();
        for pass in 1..=500 {
            team.run(hits.len(), &|i| {
                hits[i].fetch_add(1, Ordering::Relaxed);
            });
            assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == pass));
        }
    }

    #[test]
    fn chunks_cover_the_items_once_with_their_own_scratch() {
        let mut team = Team::new(2);
        let mut items: Vec<usize> = vec![0; 1001];
        let mut scratch = vec![0usize; 16];
        let mut out = vec![(0usize, 0usize); 16];
        for _ in 0..3 {
            team.for_chunks(&mut items, 64, &mut scratch, &mut out, |first, c, s, o| {
                c.iter_mut().for_each(|v| *v += 1);
                *s += 1;
                *o = (first, c.len());
            });
        }
        assert!(items.iter().all(|&v| v == 3));
        assert!(scratch.iter().all(|&v| v == 3));
        assert_eq!(out[15], (960, 41));
        assert_eq!(out[3], (192, 64));
    }

    #[test]
    fn zipped_chunks_match_across_the_slices() {
        let mut team = Team::new(2);
        let (mut a, mut b, mut c) = (vec![0usize; 300], vec![0.0f64; 300], vec![0u8; 300]);
        let mut out = vec![0usize; 10];
        team.for_zip3(&mut a, &mut b, &mut c, 32, &mut out, |first, a, b, c, o| {
            for k in 0..a.len() {
                a[k] = first + k;
                b[k] = (first + k) as f64;
                c[k] = 1;
            }
            *o = a.iter().sum();
        });
        assert!(a.iter().enumerate().all(|(i, &v)| v == i));
        assert!(b.iter().enumerate().all(|(i, &v)| v == i as f64));
        assert!(c.iter().all(|&v| v == 1));
        assert_eq!(out.iter().sum::<usize>(), 299 * 300 / 2);
        assert_eq!(out[9], (288..300).sum());
    }

    #[test]
    fn a_pass_after_the_workers_parked_still_runs() {
        let mut team = Team::new(2);
        let sum = AtomicUsize::new(0);
        team.run(10, &|i| {
            sum.fetch_add(i, Ordering::Relaxed);
        });
        std::thread::sleep(SPIN * 3);
        team.run(10, &|i| {
            sum.fetch_add(i, Ordering::Relaxed);
        });
        assert_eq!(sum.load(Ordering::Relaxed), 90);
    }

    #[test]
    fn a_panic_in_a_chunk_reaches_the_caller_and_the_team_goes_on() {
        let mut team = Team::new(2);
        let r = catch_unwind(AssertUnwindSafe(|| {
            team.run(64, &|i| {
                if i == 37 {
                    panic!("chunk 37");
                }
            })
        }));
        let msg = r.expect_err("the panic comes back");
        assert_eq!(msg.downcast_ref::<&str>(), Some(&"chunk 37"));
        let n = AtomicUsize::new(0);
        team.run(8, &|_| {
            n.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(n.load(Ordering::Relaxed), 8);
    }
}

//! The rayon pool the batch runs on, safe across `fork`.
//!
//! A forked child inherits the parent's memory but none of its threads, so a rayon pool built
//! before `fork` would wait forever for workers that do not exist. We therefore never use the
//! global pool: the module owns one, tagged with the id of the process that built it, and a
//! process that finds a pool built by another process (its parent) builds a fresh one and leaks
//! the inherited one (dropping it would try to talk to the missing threads). The lookup runs
//! while the GIL is held and the lock is held only for the lookup, so a Python `os.fork` (which
//! needs the GIL) can never happen while the lock is taken.
//!
//! Built on Python's main thread, the pool makes that thread its worker 0, so a batch call from
//! the main thread starts working at once instead of waking a sleeping worker and sleeping until
//! it is done (a hand-off that costs ~15 µs, more than stepping a few worlds).

use std::sync::{Arc, Mutex, PoisonError};

use pyo3::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};

use crate::errors::{Kind, error};

struct Pool {
    pid: u32,
    threads: Option<usize>,
    pool: Arc<ThreadPool>,
}

static POOL: Mutex<Option<Pool>> = Mutex::new(None);
/// Thread count asked for by `set_num_threads`, `None` for rayon's default
/// (`RAYON_NUM_THREADS`, else one per CPU).
static THREADS: Mutex<Option<usize>> = Mutex::new(None);

fn build(py: Python<'_>, threads: Option<usize>) -> PyResult<Arc<ThreadPool>> {
    let builder = || {
        let builder = ThreadPoolBuilder::new().thread_name(|i| format!("scaffolding-{i}"));
        match threads {
            Some(n) => builder.num_threads(n),
            None => builder,
        }
    };
    // On Python's main thread, that thread becomes worker 0 of the pool: a batch call made
    // from it then runs its share inline instead of handing the work to a sleeping worker
    // and waiting to be woken (which costs more than stepping a few worlds). rayon refuses
    // when the thread already belongs to a pool (after `set_num_threads`, or in a forked
    // child, whose main thread belongs to the inherited pool); then the pool is a plain one.
    if on_main_thread(py)?
        && let Ok(pool) = builder().use_current_thread().build()
    {
        return Ok(Arc::new(pool));
    }
    builder()
        .build()
        .map(Arc::new)
        .map_err(|e| error(Kind::Base, format!("cannot start the thread pool: {e}")))
}

fn on_main_thread(py: Python<'_>) -> PyResult<bool> {
    let threading = py.import("threading")?;
    let main = threading.call_method0("main_thread")?.getattr("ident")?;
    let current = threading.call_method0("get_ident")?;
    main.eq(current)
}

/// The pool of this process (call with the GIL held).
pub(crate) fn get(py: Python<'_>) -> PyResult<Arc<ThreadPool>> {
    let threads = *THREADS.lock().unwrap_or_else(PoisonError::into_inner);
    let mut slot = POOL.lock().unwrap_or_else(PoisonError::into_inner);
    let pid = std::process::id();
    if let Some(p) = slot.as_ref()
        && p.pid == pid
        && p.threads == threads
    {
        return Ok(Arc::clone(&p.pool));
    }
    let pool = build(py, threads)?;
    if let Some(old) = slot.replace(Pool {
        pid,
        threads,
        pool: Arc::clone(&pool),
    }) && old.pid != pid
    {
        // Inherited through fork: its threads do not exist here.
        std::mem::forget(old);
    }
    Ok(pool)
}

/// Sets the number of threads the native vector environments use (`None`: rayon's default,
/// `RAYON_NUM_THREADS` or one per CPU). Takes effect at the next batch call; call it before
/// the first one, since a pool rebuilt later cannot run work inline on the main thread.
#[pyfunction]
#[pyo3(signature = (n=None))]
pub(crate) fn set_num_threads(n: Option<usize>) -> PyResult<()> {
    if n == Some(0) {
        return Err(error(
            Kind::InvalidConfig,
            "the thread count must be at least 1",
        ));
    }
    *THREADS.lock().unwrap_or_else(PoisonError::into_inner) = n;
    Ok(())
}

/// The number of threads of the pool the native vector environments use.
#[pyfunction]
pub(crate) fn num_threads(py: Python<'_>) -> PyResult<usize> {
    Ok(get(py)?.current_num_threads())
}

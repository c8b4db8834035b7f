//! Thread pools: every parallel call builds its own pool of the size it is
//! asked for, never rayon's global one (a process that forks, as Python's
//! multiprocessing does, could not use that one in the child).
//!
//! A request is bounded: `None` or `0` means one thread per core, and more
//! than [`MAX_THREADS_PER_CORE`] threads per core are not started (a pool of
//! thousands of threads only costs their start-up: `--jobs 5000` once made
//! a 7-case sweep take 23.7 s instead of 0.2 s). A pool never has more
//! threads than it has work items.

/// The most threads a pool starts per core.
pub const MAX_THREADS_PER_CORE: usize = 4;

fn cores() -> usize {
    std::thread::available_parallelism()
        .map(Into::into)
        .unwrap_or(1)
}

/// The threads a call that asked for `threads` uses: that many (at least
/// one, at most [`MAX_THREADS_PER_CORE`] per core), or one per core when
/// `None` or 0.
pub fn thread_count(threads: Option<usize>) -> usize {
    match threads {
        None | Some(0) => cores(),
        Some(n) => n.min(MAX_THREADS_PER_CORE * cores()),
    }
}

/// The note for a request above the bound, naming what is used instead.
pub fn clamp_note(threads: Option<usize>) -> Option<String> {
    let n = threads?;
    let used = thread_count(Some(n));
    (n > used).then(|| {
        format!(
            "{n} threads asked for on {} cores: using {used} ({MAX_THREADS_PER_CORE} per core at most)",
            cores()
        )
    })
}

/// A pool for `work` items: `threads` threads as [`thread_count`] bounds
/// them, and no more than `work` (at least one); rayon's default size
/// (`RAYON_NUM_THREADS`, else one per core) when `None` or 0 and the work
/// is larger.
pub fn build(
    threads: Option<usize>,
    work: usize,
) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    let n = thread_count(threads);
    match threads {
        Some(t) if t > 0 => builder = builder.num_threads(n.min(work).max(1)),
        _ if work < n => builder = builder.num_threads(work.max(1)),
        _ => {}
    }
    builder.build()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_bounded_by_the_cores_and_the_work() {
        let c = cores();
        assert_eq!(thread_count(None), c);
        assert_eq!(thread_count(Some(0)), c);
        assert_eq!(thread_count(Some(1)), 1);
        assert_eq!(thread_count(Some(usize::MAX)), MAX_THREADS_PER_CORE * c);
        assert!(clamp_note(Some(usize::MAX)).is_some());
        assert_eq!(clamp_note(Some(1)), None);
        assert_eq!(clamp_note(None), None);
        assert_eq!(
            build(Some(usize::MAX), 3).unwrap().current_num_threads(),
            3.min(MAX_THREADS_PER_CORE * c)
        );
        assert_eq!(build(Some(2), 1).unwrap().current_num_threads(), 1);
        assert_eq!(build(None, 1).unwrap().current_num_threads(), 1);
        assert_eq!(build(Some(0), 0).unwrap().current_num_threads(), 1);
    }
}

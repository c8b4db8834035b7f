//! Thread pools: every parallel call builds its own pool of the size it is
//! asked for, never rayon's global one (a process that forks, as Python's
//! multiprocessing does, could not use that one in the child).

/// The threads a call asked for `threads` uses: that many (at least one),
/// or one per core when `None`.
pub fn thread_count(threads: Option<usize>) -> usize {
    threads
        .or_else(|| std::thread::available_parallelism().ok().map(Into::into))
        .unwrap_or(1)
        .max(1)
}

/// A pool of `threads` threads (at least one), or rayon's default size
/// (`RAYON_NUM_THREADS`, else one per core) when `None`.
pub fn build(threads: Option<usize>) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    builder.build()
}

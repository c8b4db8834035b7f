"""Sweeps and Monte Carlo studies on a Dask cluster.

    from dask.distributed import Client
    import heligear, heligear.distributed

    client = Client("tcp://scheduler:8786")          # or LocalCluster(...)
    config = heligear.load_config("configs/monte-carlo.toml")
    study = heligear.distributed.monte_carlo(config, samples=10_000, client=client)
    study.statistics(), study.exceedance("torsional_rms_g", 0.5)

The cases of the study are split into chunks of consecutive case indices,
one Dask task each (not one task per case: see ``default_chunk_cases``).
A task runs its cases on a worker with the GIL released, exactly as they
run in the whole study, and returns their summary rows as a pyarrow Table
(or, with ``out=``, writes them as a Parquet part to a folder that the
workers and the client share). The tables are taken as they arrive and
assembled by the core into one ``heligear.Sweep``: its ``to_csv()`` is that
of ``heligear.sweep`` of the same config, byte for byte, whatever the chunk
size and the number of workers.

Each task has a key of its own, made from the config and its case range,
so a task lost with its worker (a killed process, a lost machine) is run
again by the scheduler on another worker, with the same result (Dask's
``distributed.scheduler.allowed-failures`` bounds how often). The tasks
show on the Dask dashboard as ``heligear-chunk``; ``progress=True`` shows
``dask.distributed.progress`` while they run.

Needs ``dask[distributed]`` and pyarrow on the client and on every worker
(``pip install heligear[dask]``), and the same heligear version on both.
Configs that name data files (per-tooth deviations in CSV files) need them
at the same path on the workers, inside the config's folder (``base_dir``):
a worker runs its chunk with ``config.confined()``, which reads no file
outside that folder and quotes none of a file's content in its errors.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import importlib
import math
import os
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

from heligear._heligear import (
    Config,
    ConfigError,
    Sweep,
    _Assembly,
    _plan,
    _run_cases,
    __version__,
)
from heligear._heligear import sweep as _local_sweep

if TYPE_CHECKING:
    from distributed import Client, Future

# pyarrow has no type hints: its tables are Any here.
Table = Any

__all__ = [
    "MIN_TASK_STEPS",
    "TASKS_PER_THREAD",
    "chunk_ranges",
    "default_chunk_cases",
    "default_chunk_ranges",
    "monte_carlo",
    "sweep",
]

TASKS_PER_THREAD = 8
"""Tasks per worker thread that the default chunk size aims at: enough to
balance the load (at the end a worker waits for the others for about half a
task) and to lose little when a worker dies, few enough that the
scheduler's work per task (about a millisecond) does not count."""

MIN_TASK_STEPS = 25_000_000
"""RK4 steps (summed over its cases) below which a task is not made
smaller: about 0.3 s of one thread of a current x86 core, so that tasks stay
above Dask's advice of 100 ms on faster ones."""

_INSTALL = "pip install heligear[dask]"

PathLike = Union[str, "os.PathLike[str]"]


def _need_dask() -> Any:
    """The ``distributed`` module, or an ImportError that says how to get it."""
    try:
        distributed = importlib.import_module("distributed")
        importlib.import_module("pyarrow")
    except ImportError as e:
        raise ImportError(
            f"heligear.distributed needs dask.distributed and pyarrow ({_INSTALL}): {e}"
        ) from e
    return distributed


def default_chunk_cases(cases: int, threads: int, *, steps: int = 0, lanes: int = 8) -> int:
    """The number of cases per task when ``chunk_cases`` is not given.

    ``cases`` cases over ``threads`` worker threads (summed over the
    workers), ``steps`` the RK4 steps of all the cases together:

    - ``ceil(cases / (TASKS_PER_THREAD * threads))``, so that every thread
      gets a few tasks;
    - at least enough cases for ``MIN_TASK_STEPS`` steps, so that no task
      is so short that the scheduler's overhead counts;
    - rounded up to a multiple of ``lanes`` (8: whole batches of the
      kernel, which integrates 8 cases at once with AVX-512, 4 with AVX2);
    - at most ``cases`` (and at least 1).
    """
    if cases <= 0:
        return 1
    threads = max(1, threads)
    by_count = math.ceil(cases / (TASKS_PER_THREAD * threads))
    per_case = steps / cases if steps > 0 else 0.0
    by_work = math.ceil(MIN_TASK_STEPS / per_case) if per_case > 0 else 1
    lanes = max(1, lanes)
    chunk = math.ceil(max(by_count, by_work, 1) / lanes) * lanes
    return min(chunk, cases)


TAIL_DIVISOR = 4
"""The last tasks of a default plan (``default_chunk_ranges``) are this many
times smaller than the others."""


def default_chunk_ranges(cases: int, threads: int, *, steps: int = 0, lanes: int = 8) -> list[range]:
    """The tasks' case ranges when ``chunk_cases`` is not given.

    Chunks of ``default_chunk_cases`` cases, except at the end: the last
    ``threads`` to ``threads + 1`` chunks' worth of cases are cut into chunks
    ``TAIL_DIVISOR`` times smaller (at least ``MIN_TASK_STEPS / 2`` steps,
    still above Dask's 100 ms, and whole batches of ``lanes``). Dask runs
    tasks in the order they were submitted, so the small ones come last,
    and a worker that finishes early waits for the others for about half a
    small task instead of half a whole one. Results do not depend on the
    ranges.
    """
    size = default_chunk_cases(cases, threads, steps=steps, lanes=lanes)
    if cases <= 0:
        return []
    threads = max(1, threads)
    lanes = max(1, lanes)
    per_case = steps / cases if steps > 0 else 0.0
    least = math.ceil(MIN_TASK_STEPS / 2 / per_case) if per_case > 0 else 1
    small = math.ceil(max(math.ceil(size / TAIL_DIVISOR), least, 1) / lanes) * lanes
    small = min(small, size)
    head = max(0, (cases - threads * size) // size * size)
    return chunk_ranges(head, size) + [
        range(a, min(a + small, cases)) for a in range(head, cases, small)
    ]


def chunk_ranges(cases: int, chunk_cases: int) -> list[range]:
    """The case ranges of the tasks: ``chunk_cases`` consecutive cases each
    (the last one the rest)."""
    if chunk_cases < 1:
        raise ValueError(f"chunk_cases must be 1 or more cases per task, got {chunk_cases}")
    return [range(a, min(a + chunk_cases, cases)) for a in range(0, cases, chunk_cases)]


def sweep(
    config: Config,
    sweep: Mapping[str, Any] | None = None,
    *,
    client: Client | None = None,
    chunk_cases: int | None = None,
    jobs: int = 1,
    progress: bool = False,
    out: PathLike | None = None,
) -> Sweep:
    """``heligear.sweep(config, sweep)`` run on a Dask cluster: the same Sweep.

    ``client``: the ``dask.distributed.Client`` to run on (the current one,
    ``distributed.get_client()``, when None). ``chunk_cases``: cases per
    task (``default_chunk_cases`` of the case count and the cluster's
    threads when None). ``jobs``: threads per task (1: a Dask worker runs
    one task per thread). ``progress``: show ``dask.distributed.progress``
    of the tasks (a text bar in a terminal, a widget in a notebook) while
    the chunks are assembled; the chunks' tables then stay on the workers
    until the end (without it, each leaves once its rows are in).
    ``out``: a folder shared by the workers and the client; each task writes
    its rows there as ``part-NNNNN.parquet`` (atomically) and returns only
    the path, and the Sweep is read back from the parts. The folder must
    hold no parts already.

    The study is expanded and validated on the client (ConfigError as
    ``heligear.sweep`` raises it; the tasks are cancelled): before any task
    is submitted, or, for a ``[monte_carlo]`` plan, while its first tasks
    already run. A ``[continuation]`` study runs its chains whole, as one
    task. Rows of cases that diverge carry their message, as locally.
    """
    distributed = _need_dask()
    if client is None:
        try:
            client = distributed.get_client()
        except ValueError as e:
            raise ValueError(
                "heligear.distributed needs a Dask client: pass client=, or create one "
                "first (dask.distributed.Client(...))"
            ) from e
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be a number of threads per task, 1 or more; got {jobs!r}")
    if chunk_cases is not None and (isinstance(chunk_cases, bool) or not isinstance(chunk_cases, int)):
        raise TypeError(
            f"chunk_cases must be a number of cases per task, not {type(chunk_cases).__name__}"
        )
    folder = _part_folder(out) if out is not None else None
    threads = sum(client.nthreads().values())

    def ranges_of(cases: int, steps: int) -> list[range | None]:
        if chunk_cases is not None:
            return list(chunk_ranges(cases, chunk_cases))
        return list(default_chunk_ranges(cases, threads, steps=steps))

    futures: list[Future[Any]] = []
    quick = _quick_plan(config, sweep)
    if quick is not None:
        # A Monte Carlo plan's size is read from the config: its chunks are
        # submitted before the client expands and validates the study
        # (which the assembly needs), so that the two overlap.
        futures = _submit(distributed, client, config, ranges_of(*quick), jobs, folder)
    try:
        planned, cases, continuation, _, steps = _plan(config, sweep)
    except BaseException:
        client.cancel(futures)
        raise
    if quick is None or continuation or quick[0] != cases:
        client.cancel(futures)
        ranges = [None] if continuation else ranges_of(cases, steps)
        futures = _submit(distributed, client, planned, ranges, jobs, folder)
    # Each chunk's rows are checked and formatted by the core as the chunk
    # arrives, while the others still run, so that after the last chunk
    # only its own rows and the ordering of all of them remain. A chunk's
    # future is let go once its rows are in, so that its table leaves the
    # worker's memory.
    pending = set(futures)
    bar = None
    try:
        assembly = _Assembly(planned)
        pq = importlib.import_module("pyarrow.parquet") if folder is not None else None
        bar = _show_progress(distributed, client, futures) if progress else None
        arrivals = distributed.as_completed(futures, loop=client.loop)
        # Dask's bar follows the tasks' keys, which the scheduler forgets
        # with their futures: with a bar, the futures are kept to the end.
        held = futures if progress else None
        del futures
        for future in arrivals:
            # Raises the chunk's error (KilledWorker, a failed case's
            # exception) or CancelledError.
            result = future.result()
            table = result if pq is None else pq.read_table(result)
            assembly.add(table.to_pydict())
            pending.discard(future)
            del table, result, future
        if bar is not None:
            # The text bar's last line: the scheduler reports the end
            # within its interval (0.1 s).
            try:
                bar.result(timeout=5)
            except concurrent.futures.TimeoutError:
                bar.cancel()
        del held
    except BaseException:
        # A failed chunk, or Ctrl-C: the other chunks stop too.
        client.cancel(list(pending))
        if bar is not None:
            bar.cancel()
        raise
    if folder is not None:
        _remove_leftovers(folder)
    return assembly.finish()


def _show_progress(distributed: Any, client: Client, futures: list[Future[Any]]) -> Any:
    """Dask's progress of the tasks on ``client``, beside the loop that takes
    their results (``distributed.progress`` would block in a terminal until
    the tasks end). In a notebook its widget, shown at once (None is
    returned); in a terminal its text bar, drawn on the client's event loop
    (the concurrent future of the drawing is returned). Either keeps the
    tasks' keys, not their futures."""
    scheduler = getattr(client.scheduler, "address", None)
    if distributed.utils.is_kernel():
        widget = distributed.progress(futures, notebook=True, scheduler=scheduler)
        try:
            importlib.import_module("IPython.display").display(widget)
        except ImportError:
            pass
        return None
    progressbar = importlib.import_module("distributed.diagnostics.progressbar")
    bar = progressbar.TextProgressBar(futures, scheduler=scheduler, start=False)
    loop: Any = client.loop
    return asyncio.run_coroutine_threadsafe(bar.listen(), loop.asyncio_loop)


def monte_carlo(
    config: Config,
    samples: int | None = None,
    *,
    seed: int | None = None,
    client: Client | None = None,
    chunk_cases: int | None = None,
    jobs: int = 1,
    progress: bool = False,
    out: PathLike | None = None,
) -> Sweep:
    """The Monte Carlo study of ``config`` (its ``[monte_carlo]`` plan) on a
    Dask cluster, ``samples`` and ``seed`` replacing the plan's when given:
    the Sweep that ``heligear.sweep`` of the same config gives, with
    ``statistics()`` and ``exceedance()`` of the samples. The other
    arguments are those of ``sweep``.

    Raises ConfigError when the config has no ``[monte_carlo]`` table.
    """
    _need_dask()
    if "monte_carlo" not in config.to_dict():
        raise ConfigError(
            f"{config.source_name}: monte_carlo: the config has no [monte_carlo] plan to draw "
            "samples from (see docs/guide/monte-carlo.md); "
            "heligear.distributed.sweep runs a [sweep]"
        )
    config = config.copy()
    if samples is not None:
        config.set("monte_carlo.samples", samples)
    if seed is not None:
        config.set("monte_carlo.seed", seed)
    return sweep(
        config,
        client=client,
        chunk_cases=chunk_cases,
        jobs=jobs,
        progress=progress,
        out=out,
    )


def _quick_plan(config: Config, sweep: Mapping[str, Any] | None) -> tuple[int, int] | None:
    """The cases and RK4 steps of a ``[monte_carlo]`` plan read from the config
    without drawing its samples; None for other studies, and for plans whose
    samples or solver settings are not plain in the config."""
    if sweep is not None:
        return None
    table = config.to_dict()
    plan = table.get("monte_carlo")
    solver = table.get("solver")
    if not isinstance(plan, dict) or not isinstance(solver, dict) or "solver" in repr(plan):
        return None
    samples = plan.get("samples")
    keys = ("steps_per_mesh_period", "transient_mesh_periods", "recorded_mesh_periods")
    settings = [solver.get(k) for k in keys]
    if not isinstance(samples, int) or samples < 1:
        return None
    spp, transient, recorded = (v if isinstance(v, int) and v > 0 else 0 for v in settings)
    if not (spp and transient and recorded):
        return None
    return samples, samples * spp * (transient + recorded)


def _submit(
    distributed: Any,
    client: Client,
    config: Config,
    ranges: Sequence[range | None],
    jobs: int,
    folder: Path | None,
) -> list[Future[Any]]:
    """One task per range (the whole study for None), keyed by the config,
    the range and where it writes, so that a task run again (its worker
    lost) or asked for twice is the same task."""
    from dask.base import tokenize

    token = tokenize(config.__reduce__()[1], jobs, None if folder is None else str(folder))
    futures = []
    for i, r in enumerate(ranges):
        bounds = None if r is None else (r.start, r.stop)
        span = "all" if r is None else f"{r.start}-{r.stop}"
        part = None if folder is None else str(folder / f"part-{i:05d}.parquet")
        futures.append(
            client.submit(
                _run_chunk,
                config,
                bounds,
                jobs,
                part,
                __version__,
                key=f"heligear-chunk-{token}-{span}",
            )
        )
    return futures


def _run_chunk(
    config: Config, bounds: tuple[int, int] | None, jobs: int, part: str | None, version: str
) -> Table | str:
    """A task: the cases ``bounds`` of the study (all of it when None) as a
    pyarrow Table of summary rows, or written to ``part`` (its path is
    returned). ``version``: the client's heligear, which the worker's must be."""
    if version != __version__:
        raise RuntimeError(
            f"this Dask worker has heligear {__version__} and the client heligear {version}: "
            "install the same version on the workers as on the client"
        )
    # A worker runs what clients send it: data files from the config's
    # folder only, and no file's content in an error.
    config = config.confined()
    if bounds is None:
        table = _local_sweep(config, jobs=jobs).to_arrow()
    else:
        table = _run_cases(config, bounds[0], bounds[1], jobs=jobs).to_arrow()
    if part is None:
        return table
    pq = importlib.import_module("pyarrow.parquet")
    target = Path(part)
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
    return part


def _part_folder(out: PathLike) -> Path:
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    old = sorted(folder.glob("part-*.parquet"))
    if old:
        raise FileExistsError(
            f"{folder}: holds Parquet parts already ({old[0].name}, ...); "
            "remove them or write to another folder"
        )
    return folder.resolve()


def _remove_leftovers(folder: Path) -> None:
    """Removes the temporary files of tasks whose worker died while writing."""
    for p in folder.glob(".part-*.tmp"):
        p.unlink(missing_ok=True)

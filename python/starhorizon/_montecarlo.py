"""The Monte Carlo, on local threads or on a Dask cluster (README, "Monte Carlo on Dask")."""

from __future__ import annotations

import collections
import json
import os
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np

from . import _core
from ._errors import whole_number
from . import _frames
from ._records import Record

if TYPE_CHECKING:  # pragma: no cover
    from . import Scenario

# The CLI's bounds (the library's, starhorizon/frontend/numbers.hpp): runs 2 to 100,000,000,
# threads at most 64, a chunk 1 to 4096 runs.
_MIN_RUNS, _MAX_RUNS = _core.MIN_RUNS, _core.MAX_RUNS
_MAX_THREADS = _core.MAX_THREADS
_MAX_CHUNK_RUNS = _core.MAX_CHUNK_RUNS


class MonteCarloResult(Record):
    """A Monte Carlo's statistics: the CLI's ``montecarlo --json`` (docs/json-schema.md) as
    attributes, plus

    ``run_errors``
        a list with one float64 array a solution (``solutions[i]``), of shape (runs that
        succeeded, d): each run's error, estimate - truth, over the solution's ``parameters``
        in their order ("h" km, "bias" mrad, "x", "y", "z" km, "vx", "vy", "vz" km/s), in run
        order. What the statistics were made of, for plots (:func:`starhorizon.plot.monte_carlo_errors`).
    ``report``
        the text ``starhorizon montecarlo`` prints.
    ``failed_runs``
        a list with one int64 array a solution: the numbers (from 0) of the runs whose estimate
        failed (the JSON's ``failed`` counts them), which ``run_errors`` leaves out.

    :meth:`to_pandas` gives the runs as a DataFrame.
    """

    __slots__ = ("run_errors", "failed_runs", "report")

    def __init__(self, data: dict, report: str, run_errors: list[np.ndarray],
                 failed_runs: list[np.ndarray]) -> None:
        super().__init__(data)
        self.report = report
        self.run_errors = run_errors
        self.failed_runs = failed_runs

    def to_pandas(self):
        """The runs as a pandas DataFrame (needs the extra ``starhorizon[pandas]``): one row a
        run that succeeded and solution, the solutions in the JSON's order and each one's runs in
        run order; columns ``batch``, ``method`` (int64), ``run`` (int64, the run's number from
        0: run r drew from the stream (seed, r)), and the run's error, estimate - truth, a
        column a solved parameter: ``error_h_km``, ``error_bias_mrad``, ``error_x_km``,
        ``error_y_km``, ``error_z_km``, ``error_vx_km_s``, ``error_vy_km_s``, ``error_vz_km_s``
        (those some solution solves for; NaN in the rows of one that does not).

        Raises
        ------
        ValueError
            The runs' errors were not kept (``monte_carlo(..., keep_run_errors=False)``).
        """
        if not self.run_errors and self._data["solutions"]:
            raise ValueError("this Monte Carlo kept no run's error (keep_run_errors=False): run it "
                             "with keep_run_errors=True for to_pandas()")
        return _frames.monte_carlo_frame(self._data["solutions"], self.run_errors,
                                         self.failed_runs, self._data["runs"])


def _check(runs: Any, seed: Any, threads: Any) -> tuple[int, int, Optional[int]]:
    """The arguments as Python ints (NumPy integers accepted), each checked."""
    return (
        whole_number("runs", runs, _MIN_RUNS, _MAX_RUNS),
        whole_number("seed", seed, 0, 2**64 - 1),
        None if threads is None else whole_number("threads", threads, 1, _MAX_THREADS),
    )


def _run_chunk(text: str, source: str, runs: int, seed: int, threads: int, begin: int, end: int):
    """One chunk of runs, on a Dask worker: the scenario travels as its JSON text, the outcomes
    come back as NumPy arrays (the doubles exactly as computed)."""
    scenario = _core.read_scenario_text(text, source)
    return _core.MonteCarlo(scenario, runs, seed, threads).run(begin, end)


def _in_order(client, sc, runs, seed, task_threads, bounds, window):
    """The chunks' results in run order, each as soon as it and those before it are done, with
    at most `window` tasks submitted and not yet folded."""
    pending = collections.deque()
    todo = iter(bounds)
    while True:
        while len(pending) < window:
            b = next(todo, None)
            if b is None:
                break
            pending.append(client.submit(
                _run_chunk, sc.text, sc.source, runs, seed, task_threads, b[0], b[1], pure=False))
        if not pending:
            return
        future = pending.popleft()
        yield future.result()
        future.release()


def monte_carlo(
    scenario: Union[str, "os.PathLike[str]", "Scenario", dict],
    runs: int = 1000,
    seed: int = 1,
    threads: Optional[int] = None,
    client: Any = None,
    chunk_runs: Optional[int] = None,
    keep_run_errors: bool = True,
) -> MonteCarloResult:
    """N simulated decks of a scenario, each estimated (``starhorizon montecarlo``).

    Run r draws its noise and truth from the stream (seed, r) only, so the statistics are the
    CLI's, bit for bit, for the same scenario, runs and seed, whatever the threads and wherever
    the runs ran.

    Parameters
    ----------
    scenario
        A :class:`starhorizon.Scenario`, the path of a scenario file, or its JSON as a dict
        (:meth:`starhorizon.Scenario.from_dict`: ISO-8601 times and datetimes too).
    runs
        Number of runs, 2 to 100,000,000.
    seed
        0 to 2**64 - 1.
    threads
        Threads a process (1 to 64): without a client, this process's (default: all the
        machine's); with a client, each task's (default 1: a Dask worker runs as many tasks at
        once as it has threads).
    client
        A ``dask.distributed.Client``: the runs are split into chunks run on its workers as
        tasks, and folded here in run order as they are gathered.
    chunk_runs
        Runs a task (with a client): default ``runs`` over four times the cluster's threads,
        from 1 to 4096. Without a client: runs folded at a time (default 4096). With at most two
        tasks a cluster thread in flight, this bounds the memory of the outcomes not yet folded.
    keep_run_errors
        Keep each run's error for ``run_errors`` (8 bytes a solved parameter, run and solution:
        16 MB for a million runs of an (h, bT) batch). False: ``run_errors`` is empty, and memory
        does not grow with the runs.

    Returns
    -------
    MonteCarloResult
        ``to_dict()`` equals the CLI's JSON (``threads``: the most threads one chunk ran on).

    Raises
    ------
    StarhorizonValueError
        ``bad_input`` for a scenario that cannot be simulated or an argument out of range
        (also a ``ValueError``).
    StarhorizonFileNotFoundError
        No scenario file of that name (also a ``FileNotFoundError``).
    KeyboardInterrupt
        Ctrl-C stops the runs within a tenth of a second (between runs, on local threads).
    """
    from . import _scenario

    runs, seed, threads = _check(runs, seed, threads)
    sc = _scenario(scenario)
    if chunk_runs is not None:
        chunk_runs = whole_number("chunk_runs", chunk_runs, 1, _MAX_CHUNK_RUNS)

    if client is None:
        mc = _core.MonteCarlo(sc._core, runs, seed, threads or 0)
        step = chunk_runs or _MAX_CHUNK_RUNS
        chunks = (mc.run(b, min(runs, b + step)) for b in range(0, runs, step))
    else:
        task_threads = threads or 1
        mc = _core.MonteCarlo(sc._core, runs, seed, task_threads)
        cluster_threads = max(1, sum(client.nthreads().values()))
        if chunk_runs is None:
            chunk_runs = min(_MAX_CHUNK_RUNS, max(1, -(-runs // (4 * cluster_threads))))
        # A generator: with chunk_runs=1 and 1e8 runs a list of the bounds alone is gigabytes.
        bounds = ((b, min(runs, b + chunk_runs)) for b in range(0, runs, chunk_runs))
        # At most two tasks a cluster thread in flight, each released once folded: the memory
        # of the outcomes held (here and on the workers) stays bounded whatever the runs.
        chunks = _in_order(client, sc, runs, seed, task_threads, bounds, 2 * cluster_threads)

    ok_rows: list[list[np.ndarray]] = [[] for _ in mc.parameters]
    failed: list[list[np.ndarray]] = [[] for _ in mc.parameters]
    for begin, chunk_threads, slots in chunks:
        mc.add(begin, chunk_threads, slots)
        if keep_run_errors:
            for k, (ok, errors, _covariances, _edited) in enumerate(slots):
                ok = np.asarray(ok)
                ok_rows[k].append(np.asarray(errors)[ok])
                failed[k].append(begin + np.flatnonzero(~ok))
    text, report = mc.result()
    run_errors = (
        [np.concatenate(rows) if rows else np.zeros((0, len(names)))
         for rows, names in zip(ok_rows, mc.parameters)]
        if keep_run_errors else []
    )
    failed_runs = [np.concatenate(f).astype(np.int64) if f else np.zeros(0, np.int64)
                   for f in failed] if keep_run_errors else []
    return MonteCarloResult(json.loads(text), report, run_errors, failed_runs)

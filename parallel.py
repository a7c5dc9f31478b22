"""Local worker processes: one function mapped over many tasks, results in the tasks' order.

Every parallel run of bobgym (BoB sweeps, evaluation trials, replays, the bLIPM experiments)
goes through :func:`map_tasks`. Workers are started with ``spawn`` (CasADi, MuJoCo and torch do
not survive a fork safely), and each may build a per-process state once (an env and an agent, a
set of compiled NLPs) with ``setup``. One worker runs everything in this process.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from functools import partial

_STATE: object = None  # the worker's state built by ``setup``


def check_workers(workers: int) -> None:
    """A ValueError unless ``workers`` (processes) is at least 1."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")


def _init(setup: Callable, args: tuple) -> None:
    global _STATE
    _STATE = setup(*args)


def _with_state(function: Callable, task):
    return function(_STATE, task)


def _cancel_on_error(pool: ProcessPoolExecutor, exc_type, exc, tb) -> None:
    if exc_type is not None:
        pool.shutdown(wait=False, cancel_futures=True)


def map_tasks(
    function: Callable,
    tasks: Iterable,
    workers: int = 1,
    setup: Callable | None = None,
    setup_args: tuple = (),
    progress: str | None = None,
    on_result: Callable | None = None,
) -> list:
    """``[function(task) for task in tasks]`` in ``workers`` processes; with ``setup``,
    ``function(state, task)`` where ``state = setup(*setup_args)`` is built once per process.

    ``function`` and ``setup`` must be module-level (picklable) for ``workers > 1``. ``progress``
    labels a tqdm bar (one tick per task); ``on_result`` is called with each result in order.
    """
    check_workers(workers)
    tasks = list(tasks)
    results: list = []
    with ExitStack() as stack:
        if workers == 1:
            call = function if setup is None else partial(function, setup(*setup_args))
            stream = map(call, tasks)
        else:
            initializer = None if setup is None else partial(_init, setup, setup_args)
            pool = ProcessPoolExecutor(workers, mp.get_context("spawn"), initializer)
            stack.enter_context(pool)
            stack.push(partial(_cancel_on_error, pool))  # a failed task stops the others early
            call = function if setup is None else partial(_with_state, function)
            stream = pool.map(call, tasks)
        bar = None
        if progress is not None:
            from tqdm import tqdm

            bar = stack.enter_context(tqdm(total=len(tasks), desc=progress, unit="run"))
        for result in stream:
            results.append(result)
            if on_result is not None:
                on_result(result)
            if bar is not None:
                bar.update()
    return results

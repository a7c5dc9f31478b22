"""Local worker processes: one function mapped over many tasks, results in the tasks' order.

Every parallel run of bobgym (BoB sweeps, evaluation trials, replays, the bLIPM experiments)
goes through :func:`map_tasks`. Workers are started with ``spawn`` (CasADi, MuJoCo and torch do
not survive a fork safely), and each may build a per-process state once (an env and an agent, a
set of compiled NLPs) with ``setup``. One worker runs everything in this process.

At cluster scale the same call runs on Ray (``backend="ray"``, the optional extra
``bobgym[ray]``): one actor per worker builds the state once and takes tasks from an
``ActorPool``. ``ray.init()`` joins the cluster named by ``RAY_ADDRESS`` if set (``ray start
--head`` on the head node, then ``RAY_ADDRESS=<head>:6379`` here), else starts a local instance
with ``workers`` CPUs. Results come back to this process, which writes every dataset (the
cluster needs no shared file system).
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from functools import partial

_STATE: object = None  # the worker's state built by ``setup``
BACKENDS = ("local", "ray")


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
    backend: str = "local",
) -> list:
    """``[function(task) for task in tasks]`` in ``workers`` processes; with ``setup``,
    ``function(state, task)`` where ``state = setup(*setup_args)`` is built once per process.

    ``function`` and ``setup`` must be module-level (picklable) for ``workers > 1``. ``progress``
    labels a tqdm bar (one tick per task); ``on_result`` is called with each result in order.
    ``backend``: ``local`` processes or ``ray`` (module docstring).
    """
    check_workers(workers)
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose {', '.join(BACKENDS)}")
    tasks = list(tasks)
    results: list = []
    with ExitStack() as stack:
        if backend == "ray":
            stream = _ray_stream(function, tasks, workers, setup, setup_args)
        elif workers == 1:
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


def _ray_stream(function: Callable, tasks: list, workers: int, setup, setup_args: tuple):
    """The results of ``function`` over ``tasks`` from a pool of ``workers`` Ray actors, in the
    tasks' order."""
    try:
        import ray
        from ray.util import ActorPool
    except ImportError:
        raise ValueError('the ray backend needs Ray: pip install "bobgym[ray]"') from None
    if not ray.is_initialized():
        ray.init(num_cpus=None if "RAY_ADDRESS" in os.environ else workers,
                 include_dashboard=False, log_to_driver=False)  # fmt: skip

    @ray.remote(num_cpus=1)
    class Worker:
        def __init__(self):
            self.state = None if setup is None else setup(*setup_args)

        def run(self, task):
            return function(task) if setup is None else function(self.state, task)

    pool = ActorPool([Worker.remote() for _ in range(min(workers, max(len(tasks), 1)))])
    return pool.map(lambda actor, task: actor.run.remote(task), tasks)

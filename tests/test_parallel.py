"""Worker processes: results in the tasks' order, per-process state, bad input."""

import operator

import pytest

from bobgym.parallel import map_tasks


@pytest.mark.parametrize("workers", [1, 2])
def test_results_in_order_with_a_state_per_process(workers):
    seen = []
    out = map_tasks(operator.add, range(20), workers, setup=int, setup_args=(100,),
                    on_result=seen.append)  # fmt: skip
    assert out == seen == [100 + k for k in range(20)]


def test_plain_function_and_progress_bar(capsys):
    assert map_tasks(abs, [-3, 2, -1], workers=2, progress="abs") == [3, 2, 1]
    assert "abs" in capsys.readouterr().err


def test_bad_worker_count():
    with pytest.raises(ValueError, match="workers must be >= 1, got 0"):
        map_tasks(abs, [1], workers=0)


def _fail_on_zero(x: int) -> int:
    if x == 0:
        raise ValueError("task 0 failed")
    return x


def test_a_failing_task_raises_in_the_caller():
    with pytest.raises(ValueError, match="task 0 failed"):
        map_tasks(_fail_on_zero, [1, 0, 2, 3], workers=2)


def test_ray_backend_gives_the_local_results():
    """The same call on a local Ray instance (2 actors, a state each): results in order."""
    pytest.importorskip("ray")
    import ray

    try:
        out = map_tasks(operator.add, range(12), 2, setup=int, setup_args=(100,), backend="ray")
        assert out == [100 + k for k in range(12)]
        assert map_tasks(abs, [-3, 2], 2, backend="ray") == [3, 2]
    finally:
        ray.shutdown()


def test_unknown_backend():
    with pytest.raises(ValueError, match="unknown backend 'dask'; choose local, ray"):
        map_tasks(abs, [1], backend="dask")

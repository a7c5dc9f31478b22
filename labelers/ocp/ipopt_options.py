"""IPOPT's option sets, all in one place: CasADi ``nlpsol`` options of the labeler's NLPs.

A BoB point is solved cold (:func:`base`), from a neighbouring BoB point's solution and
multipliers (:func:`warm` ``"neighbour"``), or, when that fails, again from them with the monotone
barrier update (:func:`warm` ``"restart"``, also the second stage of a two-stage cold start).
"""

from __future__ import annotations

#: no output: every solver of the labeler is silent
QUIET = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}
#: a warm start from a neighbouring solution and its multipliers
WARM_START = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-4,
    "ipopt.warm_start_bound_push": 1e-6,
    "ipopt.warm_start_bound_frac": 1e-6,
    "ipopt.warm_start_slack_bound_push": 1e-6,
    "ipopt.warm_start_slack_bound_frac": 1e-6,
    "ipopt.warm_start_mult_bound_push": 1e-6,
}
#: and from a neighbouring BoB point's solution: the adaptive barrier update takes 5-20x fewer
#: iterations there than the monotone one (but stalls after a cold start's restricted stage)
NEIGHBOUR = {"ipopt.mu_strategy": "adaptive"}
#: the warm starts by kind: from a neighbour, or a monotone restart
WARM = {"neighbour": {**WARM_START, **NEIGHBOUR}, "restart": WARM_START}


def base(max_iter: int, tol: float, expand: bool, extra: dict | None = None) -> dict:
    """Options of a cold start (IPOPT's default monotone barrier), ``extra`` merged last."""
    return {
        "expand": expand,
        **QUIET,
        "ipopt.max_iter": max_iter,
        "ipopt.tol": tol,
        **(extra or {}),
    }


def cpu_budget(max_solve_s: float | None) -> dict:
    """IPOPT's CPU-time budget per solve as options (none for None; a solve that spends it
    returns ``Maximum_CpuTime_Exceeded``), or a one-line ValueError unless it is > 0 s."""
    if max_solve_s is None:
        return {}
    if not max_solve_s > 0:
        raise ValueError(f"max_solve_s must be > 0 s, got {max_solve_s}")
    return {"ipopt.max_cpu_time": float(max_solve_s)}


def with_cpu_budget(options: dict, max_solve_s: float | None) -> dict:
    """Transcription ``options`` with the :func:`cpu_budget` added to their ``ipopt`` entry (a
    copy; the same options for None)."""
    budget = cpu_budget(max_solve_s)
    return {**options, "ipopt": {**options.get("ipopt", {}), **budget}} if budget else options


def warm(options: dict, kind: str) -> dict:
    """``options`` warm-started from a neighbour (``kind`` "neighbour") or restarted monotone
    ("restart")."""
    if kind not in WARM:
        raise ValueError(f"kind must be one of {', '.join(WARM)}, not {kind!r}")
    return {**options, **WARM[kind]}

"""Optimal recoveries of a whole-body BoB dataset as MuJoCo trajectories (for replay and plots).

A dataset row's decision vector holds the knot stance coordinates; :func:`recovery` re-integrates
its spline on a fine grid and maps it to MuJoCo's ``qpos, qvel, qacc``, actuator controls
(joint torque / gear), COM, ground reaction, COP and the contact-mode sequence.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from bobgym import catalogue
from bobgym.labelers import dataset as ds
from bobgym.labelers.bob import make_problem, row_options
from bobgym.labelers.ocp.transcription import knot_times, spline
from bobgym.labelers.ocp.wholebody import WholeBodyProblem
from bobgym.models import model_hash
from bobgym.models.contact_modes import contact_mode


@dataclass
class Recovery:
    """One optimal recovery on a fine time grid (MuJoCo conventions, SI units)."""

    model: str
    x: float
    direction: str
    value: float  # the BoB velocity of this point
    t: np.ndarray  # (T,)
    qpos: np.ndarray  # (T, nq)
    qvel: np.ndarray  # (T, nv)
    qacc: np.ndarray  # (T, nv)
    ctrl: np.ndarray  # (T, nu) actuator controls that produce the optimal joint torques
    com: np.ndarray  # (T, 2) COM x, z
    com_vel: np.ndarray  # (T, 2)
    grf: np.ndarray  # (T, 2) ground reaction Fx, Fz
    cop: np.ndarray  # (T,)
    modes: np.ndarray  # (T,) contact mode (paper numbering)

    def mode_sequence(self) -> list[int]:
        """Contact modes in the order visited (repeats collapsed)."""
        seq = [int(self.modes[0])]
        for m in self.modes[1:]:
            if int(m) != seq[-1]:
                seq.append(int(m))
        return seq


def recovery(problem: WholeBodyProblem, row: dict, w: np.ndarray, substeps: int = 8) -> Recovery:
    """The recovery of one ``ok`` dataset row with decision vector ``w``."""
    times = knot_times(row["horizon"], row["n_intervals"], row["mesh_power"])
    return motion(problem, row, *spline(times, w, problem.nv, substeps))


def motion(
    problem: WholeBodyProblem,
    row: dict,
    t: np.ndarray,
    r: np.ndarray,
    rd: np.ndarray,
    rdd: np.ndarray,
) -> Recovery:
    """The :class:`Recovery` of ``problem``'s coordinates ``r, rd, rdd`` (rows) at times ``t``;
    ``row`` names it (``model``, ``x``, ``direction``, ``value``)."""
    st, model = problem.stance, problem.model
    mapped = problem.quantities.map(len(t))(r=r.T, rd=rd.T, rdd=rdd.T)
    o = {k: np.array(v) for k, v in mapped.items()}
    full = st.to_mujoco.map(len(t))(r.T, rd.T, rdd.T)
    qpos, qvel, qacc = (np.array(v).T for v in full)
    tau = o["tau"].T
    ctrl = np.zeros((len(t), model.nu))
    for a in range(model.nu):
        dof = int(model.jnt_dofadr[model.actuator_trnid[a, 0]])
        ctrl[:, a] = tau[:, dof] / float(model.actuator_gear[a, 0])
    com = o["com"][[0, 2], :].T
    com_vel = o["comv"][[0, 2], :].T
    theta1 = r[:, problem.index("theta1")] if problem.segmented else np.zeros(len(t))
    theta2 = o["t2"].ravel()
    modes = np.array([contact_mode(a, b) for a, b in zip(theta1, theta2)])
    return Recovery(
        row["model"],
        row["x"],
        row["direction"],
        row["value"],
        t,
        qpos,
        qvel,
        qacc,
        ctrl,
        com,
        com_vel,
        np.column_stack([o["fx"].ravel(), o["fy"].ravel()]),
        o["px"].ravel(),
        modes,
    )


def load_points(path: Path, model: str) -> list[tuple[dict, np.ndarray]]:
    """Every ``ok`` row of a whole-body BoB dataset with its decision vector, sorted by
    (direction, x)."""
    if catalogue.model(model).family != catalogue.WHOLE_BODY:
        raise ValueError(f"recoveries exist for the whole-body models only, not {model!r}")
    rows = ds.load_dataset(Path(path), model, model_hash(model)).to_pylist()
    trajs = {ds.key(t): t["w"] for t in pq.read_table(ds.traj_path(Path(path))).to_pylist()}
    return [
        (r, np.asarray(trajs[ds.key(r)]))
        for r in sorted(rows, key=lambda r: (r["direction"], r["x"]))
        if r["status"] == "ok" and ds.key(r) in trajs
    ]


def load_recoveries(path: Path, model: str, substeps: int = 8) -> list[Recovery]:
    """Every ``ok`` point of a whole-body BoB dataset as a :class:`Recovery`, sorted by x."""
    points = load_points(path, model)
    if not points:
        return []
    problem = make_problem(model, **row_options(points[0][0]))
    return [recovery(problem, r, w, substeps) for r, w in points]

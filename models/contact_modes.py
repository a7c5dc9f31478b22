"""Contact modes of the segmented foot (paper numbering, Mummolo et al. 2021, Figs. 2-3).

The foot angle ``theta_foot`` and the toe angle ``theta_toe`` are the paper's global angles of the
foot body and of the toe link: counter-clockwise positive in the paper's (X forward, Y up) plane,
so a positive angle lifts the front ("nose up"). MuJoCo's pitch about +y has the opposite sign
(see ``models/mjcf/README.md``).

=====  ========================  ==============================  =====================
mode   contact                   angles                          COP limits [LL, UL]
=====  ========================  ==============================  =====================
1      flat (heel, ball, toe)    foot flat, toe flat             [-hl, fl - hl]
2      heel off, toe flat        foot nose-down, toe flat        [al, fl - hl]
4      heel only                 foot nose-up                    [-hl, -hl]
5      toe lifted, foot flat     foot flat, toe up               [-hl, al]
7      ball only                 foot nose-down, toe up          [al, al]
3, 8   toe tip only / heel+tip   toe below the ground line       excluded
=====  ========================  ==============================  =====================

"Flat" allows the paper's tolerances: the foot within [-0.012, 0.0628] rad (heel-pad deformation)
and the toe within +-0.01 rad. Mode 6 (no contact) is not a function of the angles: callers check
ground contact separately.
"""

from __future__ import annotations

FOOT_FLAT = (-0.012, 0.0628)  # rad, paper: "theta_1 in [-0.012, 0.0628] radians" (modes 1, 5)
TOE_FLAT = 0.01  # rad, paper: "tolerance of theta_2 = +-0.01 radians" (modes 1, 2)

FEASIBLE_MODES = (1, 2, 4, 5, 7)


def contact_mode(
    theta_foot: float,
    theta_toe: float,
    foot_flat: tuple[float, float] = FOOT_FLAT,
    toe_flat: float = TOE_FLAT,
) -> int:
    """Contact mode (1, 2, 4, 5, 7; 3 or 8 if excluded) of the foot and toe angles; the bands
    counted as flat default to the paper's (a contact profile gives its own,
    :mod:`bobgym.models.stance`)."""
    toe_up = theta_toe > toe_flat
    toe_down = theta_toe < -toe_flat
    if theta_foot < foot_flat[0]:  # heel lifted: pivot on the ball
        if toe_down:
            return 3
        return 7 if toe_up else 2
    if theta_foot > foot_flat[1]:  # front lifted: rocking on the heel
        # the toe may not bend below the foot (q5 >= 0); that is the excluded mode 8
        return 8 if theta_toe < theta_foot - toe_flat else 4
    if toe_down:
        return 8
    return 5 if toe_up else 1


def cop_limits(mode: int, hl: float, al: float, fl: float) -> tuple[float, float]:
    """Piecewise-constant COP limits (LL, UL) of a feasible mode, in the ankle-centred frame."""
    limits = {
        1: (-hl, fl - hl),
        2: (al, fl - hl),
        4: (-hl, -hl),
        5: (-hl, al),
        7: (al, al),
    }
    if mode not in limits:
        raise ValueError(f"contact mode {mode} is excluded; feasible modes are {FEASIBLE_MODES}")
    return limits[mode]

"""The contact-mode function (paper numbering) and its piecewise-constant COP limits."""

import pytest

from bobgym.models.contact_modes import FEASIBLE_MODES, contact_mode, cop_limits

HL, AL, FL = 0.081, 0.078, 0.23


@pytest.mark.parametrize(
    ("theta_foot", "theta_toe", "mode"),
    [
        (0.0, 0.0, 1),  # flat
        (0.05, 0.005, 1),  # within the heel-pad tolerance
        (-0.3, 0.0, 2),  # heel off, toe flat
        (0.2, 0.25, 4),  # on the heel, toe not bent below the foot
        (0.0, 0.4, 5),  # foot flat, toe lifted
        (-0.3, 0.2, 7),  # ball only
        (-0.3, -0.1, 3),  # toe tip only: excluded
        (0.2, 0.05, 8),  # toe bent below a nose-up foot: excluded
    ],
)
def test_modes(theta_foot, theta_toe, mode):
    assert contact_mode(theta_foot, theta_toe) == mode


def test_cop_limits_of_each_feasible_mode():
    assert cop_limits(1, HL, AL, FL) == (-HL, FL - HL)
    assert cop_limits(2, HL, AL, FL) == (AL, FL - HL)
    assert cop_limits(4, HL, AL, FL) == (-HL, -HL)
    assert cop_limits(5, HL, AL, FL) == (-HL, AL)
    assert cop_limits(7, HL, AL, FL) == (AL, AL)
    assert FEASIBLE_MODES == (1, 2, 4, 5, 7)
    with pytest.raises(ValueError, match="excluded"):
        cop_limits(3, HL, AL, FL)

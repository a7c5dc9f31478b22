"""The Boundary-of-Balance labeler: its physics (``model``), optimal control (``ocp``), the sweep
(``bob``), its datasets and recoveries, and their analysis (``analysis``)."""

#: x~ spacing (m) of a BoB grid unless told otherwise: the paper's, and every shipped dataset's
DEFAULT_SPACING = 0.02

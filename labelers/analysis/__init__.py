"""Analysis of labeled boundaries: the analytic LIP/XCoM bounds, the balance indicators, the
state-space report and its figures."""

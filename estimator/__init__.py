"""The learned balance estimator at run time: features of a state and the numpy ensemble.

Importable by the envs (it needs neither the labeler nor torch): ``Estimator.load(model)`` loads
the shipped artifact of a model, ``estimate(...)`` answers for a batch of states.
"""

from bobgym.estimator.features import FeatureLayout, features
from bobgym.estimator.network import CLASSES, Estimator, artifact_dir

__all__ = ["CLASSES", "Estimator", "FeatureLayout", "artifact_dir", "features"]

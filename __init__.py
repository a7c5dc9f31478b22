"""bobgym: biped balance in MuJoCo.

Push-recovery environments, a Boundary-of-Balance labeler and agents, built on the models in
``bobgym/models/mjcf``. Importing this package is cheap: it only arranges for the environments to
be registered with Gymnasium (see :mod:`bobgym._registration`).
"""

from bobgym._registration import install_gymnasium_hook

__version__ = "0.1.0"

install_gymnasium_hook()

"""Population-based optimisers behind one ask/tell interface.

Importing this package registers the built-in optimisers in ``gaitlab.registry.optimizers``:
``sade`` (Yu, Fung and Jing 2014, Section 4), ``de`` (DE/rand/1/bin, Storn and Price 1997) and
``jde`` (Brest et al. 2006). Other packages add optimisers through the ``gaitlab.optimizers``
entry-point group.
"""

from gaitlab.optim.base import Optimizer, OptimizeResult
from gaitlab.optim.de import DE
from gaitlab.optim.jde import JDE
from gaitlab.optim.sade import SaDE

__all__ = ["DE", "JDE", "OptimizeResult", "Optimizer", "SaDE"]

"""gaitlab: evolutionary biped gait optimisation after Yu, Fung and Jing (2014).

The numerics (``robot``, ``generators``, ``objective``, ``optim``, ``mappers``, ``walking``)
know nothing of Hydra or files; ``tasks`` and ``cli`` wire them to configs and Parquet.
"""

__version__ = "0.1.0"

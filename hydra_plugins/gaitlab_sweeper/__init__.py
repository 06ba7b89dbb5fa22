"""gaitlab's Hydra sweeper plug-in (``hydra/sweeper=gaitlab``, gaitlab's default)."""

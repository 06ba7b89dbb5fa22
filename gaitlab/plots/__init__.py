"""The paper's figures: one gait cycle (Figs 6, 8-13 and 16, 18-23) and an optimisation run
(Figs 5, 14, 15).

All figures are pyplot-free ``matplotlib.figure.Figure`` objects rendered by Agg, so plotting
works without a display and never switches the user's pyplot backend.
"""

from gaitlab.plots.gait import gait_figures
from gaitlab.plots.optimization import optimization_figures

__all__ = ["gait_figures", "optimization_figures"]

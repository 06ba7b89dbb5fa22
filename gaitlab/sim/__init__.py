"""MuJoCo in the loop: the biped's MJCF generated from its robot YAML, and gait playback.

``mjcf`` builds the model (no hand-written XML per robot); ``playback`` plays a gait on it
with position servos and judges the walk. MuJoCo is imported only here, on first use, so
the rest of gaitlab runs without it; ``require_mujoco`` gives a one-line message if it is
missing.
"""

from __future__ import annotations

from types import ModuleType

INSTALL_HINT = 'MuJoCo is not installed; install it with: pip install "gaitlab[sim]"'


def require_mujoco() -> ModuleType:
    """The ``mujoco`` module, or ImportError with a one-line installation hint."""
    try:
        import mujoco
    except ImportError:
        raise ImportError(INSTALL_HINT) from None
    return mujoco

"""Trajectory generators, registered by name: ``original`` (GAOFSF) and ``modified`` (Section 3)."""

from gaitlab.generators import modified, original
from gaitlab.generators.base import (
    JOINTS,
    PARAMETERS,
    R_FACTORS,
    GaitTrajectories,
    Generator,
    RProfile,
)
from gaitlab.generators.modified import ModifiedCPG
from gaitlab.generators.original import OriginalGAOFSF

__all__ = [
    "JOINTS",
    "PARAMETERS",
    "R_FACTORS",
    "GaitTrajectories",
    "Generator",
    "ModifiedCPG",
    "OriginalGAOFSF",
    "RProfile",
    "modified",
    "original",
]

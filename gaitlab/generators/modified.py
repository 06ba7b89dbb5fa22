"""The paper's modified, C2-continuous CPG (Section 3).

Hip: theta_h+ is a 3rd-order sine series in A1..A3 (eqs. 7, 9); theta_h- a 5th-order one in
B1..B5 (eqs. 6, 8), where B4 and B5 follow from eqs. (4)-(5) so that the hip velocity is
equal on both sides of t3 and t6 (eqs. 2-3). Knee (eq. 11, with the left knee's shift read as
t6 - t2): one 2 s periodic series of the time phi since the leg's own toe-off,

    theta_ks = sum_n R C_n sin(n omega_k phi) + sum_n R C_n + ck,   omega_k = 2 pi / (t6 - t0).
"""

from __future__ import annotations

import numpy as np

from gaitlab.generators.base import Generator, piecewise_hip_basis, sine_basis
from gaitlab.paper import MODIFIED_VECTOR
from gaitlab.registry import generators


def continuity_coefficients(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """B4 and B5 of eqs. (4)-(5) for each parameter vector (rows of X)."""
    A1, A2, A3, B1, B2, B3 = (X[:, k] for k in range(6))
    B5 = -(2 * A1 + 6 * A3 + 2 * B1 + 6 * B3) / 10
    B4 = (-A1 + 2 * A2 - 3 * A3 - B1 - 2 * B2 - 3 * B3 - 5 * B5) / 4
    return B4, B5


@generators.register("modified")
class ModifiedCPG(Generator):
    """Yu, Fung and Jing's modified GAOFSF: no knee lock, hip matched in velocity at t3, t6."""

    #: Section 6.1's searched parameters (score -1163.5).
    paper_params = MODIFIED_VECTOR
    paper_safety_factor = 0.01

    def hip_coefficients(self, X: np.ndarray) -> np.ndarray:
        B4, B5 = continuity_coefficients(X)
        return np.column_stack([X[:, 0:6], B4, B5])

    def hip_basis(self, t: np.ndarray, side: str) -> np.ndarray:
        return piecewise_hip_basis(self, t, side, minus_orders=5)

    def knee_basis(self, t: np.ndarray, side: str) -> np.ndarray:
        basis = sine_basis(3, 2 * np.pi / self.period, self.toe_off_phase(t, side))
        basis[0] += 1.0  # the constant sum_n R C_n of eq. (11)
        return basis

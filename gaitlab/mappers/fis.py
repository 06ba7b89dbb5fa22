"""The paper's step-length mapper: four first-order Takagi-Sugeno fuzzy systems (Section 5.4).

Each R factor has its own fuzzy inference system in the ANFIS form of Jang (1993), reference
[28] of the paper, with one input, the normalised desired step length D = step_length /
``step_scale`` (so Table 4's 0 ... 5 cm rows are D = 0 ... 1), and five rules:

* Gaussian memberships, eq. (36): mu_m(D) = exp(-0.5 ((D - c_m) / sigma)^2);
* firing strengths, eq. (37): w_m = mu_m (one input, so no product of memberships);
* normalised firing strengths, eq. (38): wbar_m = w_m / sum_m w_m;
* first-order consequents, eq. (39): f_m(D) = k_m1 + k_m2 D;
* output, eq. (40): R(D) = sum_m wbar_m f_m(D).

The premise parameters (c_m, sigma) stay fixed, as in the paper; only the consequents are
learnt, by least squares on eqs. (41)-(43): with U the N x 2M design matrix of eq. (43) (row n:
wbar_1, wbar_1 D, ..., wbar_M, wbar_M D at D(n)) and Y the N training outputs, K = (k_11, k_12,
..., k_M1, k_M2) solves U K = Y. The paper writes the normal-equation solution K = (U^T U)^-1
U^T Y (eq. 41), but with Table 4's N = 6 samples and 2M = 10 unknowns U^T U has rank 6 and is
singular. ``fit`` therefore uses ``numpy.linalg.lstsq`` (SVD based), which returns the
minimum-norm K among the exact solutions; it interpolates the six training rows to round-off.
The paper's Table 5 is another (near-)solution of the same system, so the consequents need
not match it.

Outputs are not clipped: R < 0 is allowed. An R factor scales a joint's excursion about its
offset, theta_hs = ch + R_hs F_h(t) (``gaitlab.generators.base``; R = 0 is standing, R = 1 the
base gait), so a negative R mirrors that joint's swing, a valid joint trajectory outside
Table 4's [0, 1]. The FIS fitted on the paper's Table 4 undershoots between its 0 and 1 cm
rows: R_hs,swing dips to -0.028 at 0.35 cm (the rules, centred at 1-5 cm, pass the rest
row's 0 with an overshoot), and the other three R factors stay >= 0. The dip is what lands
those small steps: clipping it to 0 was tried and made the largest step error of
``task=mappers`` (0 to 5 cm every mm) 0.88 mm instead of 0.06 mm, with the same 36/51
feasible. ``r_factors.png`` and ``mappers.png`` draw the R = 0 line, so the dip is visible.
"""

import numpy as np

from gaitlab.mappers.base import N_OUTPUTS, Shape, StepLengthMapper
from gaitlab.registry import mappers


@mappers.register("fis")
class FuzzyMapper(StepLengthMapper):
    """Four first-order Takagi-Sugeno FISs (eqs. 36-43), one per R column.

    Parameters
    ----------
    step_scale:
        Step length (m) that maps to D = 1; D = step_length / step_scale. Default 0.05 m.
    centres:
        Centres c_m of the Gaussian memberships on the D axis (eq. 36), one rule each.
        Default [0.2, 0.4, 0.6, 0.8, 1.0] (Section 5.4).
    sigma:
        Common width sigma_m of the Gaussian memberships on the D axis (eq. 36). Default 0.3.

    Fitted attributes
    -----------------
    consequents_:
        Array (4, M, 2): ``consequents_[j, m] = (k_m1, k_m2)`` of rule m of output j (eq. 39),
        outputs in Table 4's order (hs_support, ks_support, hs_swing, ks_swing).
    step_length_min_, step_length_max_:
        Range of the training step lengths (m).
    """

    name = "fis"

    def __init__(
        self,
        step_scale: float = 0.05,
        centres: list[float] = [0.2, 0.4, 0.6, 0.8, 1.0],  # noqa: B006 - copied below
        sigma: float = 0.3,
    ) -> None:
        if not (np.isfinite(step_scale) and step_scale > 0):
            raise ValueError(f"step_scale must be a finite number > 0 (metres), got {step_scale}")
        centres_list = [float(c) for c in centres]
        if not centres_list or not all(np.isfinite(centres_list)):
            raise ValueError(f"centres must be a non-empty list of finite numbers, got {centres}")
        if not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma must be a finite number > 0, got {sigma}")
        self.step_scale = float(step_scale)
        self.centres = centres_list
        self.sigma = float(sigma)

    @property
    def n_rules(self) -> int:
        """Number of rules M (one per membership centre)."""
        return len(self.centres)

    def normalise(self, step_lengths: np.ndarray) -> np.ndarray:
        """The FIS input D = step_length / step_scale."""
        return np.asarray(step_lengths, dtype=float) / self.step_scale

    def firing_strengths(self, D: np.ndarray) -> np.ndarray:
        """Normalised firing strengths wbar (N, M) at inputs D (N,), eqs. (36)-(38).

        Computed as a softmax of the log-memberships, so it stays finite far from all centres.
        """
        D = np.asarray(D, dtype=float)
        if D.ndim != 1:
            raise ValueError(f"D must be a 1-D array, got shape {D.shape}")
        z = -0.5 * ((D[:, None] - np.asarray(self.centres)[None, :]) / self.sigma) ** 2
        w = np.exp(z - z.max(axis=1, keepdims=True))
        return w / w.sum(axis=1, keepdims=True)

    def design_matrix(self, D: np.ndarray) -> np.ndarray:
        """U of eq. (43), shape (N, 2M): row n = wbar_1, wbar_1 D, ..., wbar_M, wbar_M D at D(n)."""
        D = np.asarray(D, dtype=float)
        wbar = self.firing_strengths(D)
        return np.stack([wbar, wbar * D[:, None]], axis=-1).reshape(D.size, 2 * self.n_rules)

    def _fit(self, x: np.ndarray, y: np.ndarray) -> None:
        # Eq. (41) as a least-squares problem: the minimum-norm solution of U K = Y, one column
        # of K per output (the four FISs are independent; lstsq solves each column separately).
        U = self.design_matrix(self.normalise(x))
        K, *_ = np.linalg.lstsq(U, y, rcond=None)  # (2M, 4), ordered as eq. (42)
        self.consequents_ = K.T.reshape(N_OUTPUTS, self.n_rules, 2)

    def _predict(self, x: np.ndarray) -> np.ndarray:
        # Eq. (40): sum_m wbar_m (k_m1 + k_m2 D) = U(D) K (not clipped, see the module docstring).
        U = self.design_matrix(self.normalise(x))
        return U @ self.consequents_.reshape(N_OUTPUTS, 2 * self.n_rules).T

    def _fitted_shapes(self) -> dict[str, Shape]:
        return {"consequents_": (N_OUTPUTS, self.n_rules, 2)}

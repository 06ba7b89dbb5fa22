"""The objective for gaits that walk: the paper's terms judged in continuous time, plus a
clearance that a position servo can keep.

The paper's objective (eqs. 13-24) judges its constraints at the samples of the evaluation
grid. Its best optima sit on the S8 boundary, with the swing sole grazing the floor: between
two samples 10 ms apart the sole dips below it, and for the last tenth of a second or more
before the landing it skims within a millimetre of the floor. A servo-driven foot does not
follow a trajectory to a millimetre: under gravity its position servo sags, tilting the
foot toe-down by about 0.01 rad, which lowers the toe 0.061 m ahead of the ankle by about
0.6 mm, so it touches down early, drags, and shortens the step (``task=simulate`` shows it).

``WalkableObjective`` is ``PaperObjective`` with ``continuous_time`` on (the sole and the knee
judged between the samples, gaitlab.continuous) and one constraint more:

    clearance_deficit = max(0, clearance - min z(t) over [t_off + clearance_time,
                                                         t_land - clearance_time])

the lowest height of the swing sole over the swing but its first and last ``clearance_time``
seconds, found between the samples too. A gait is feasible only when it keeps the clearance;
the deficit enters the score with its weight (``continuous_weights``). The default
clearance, 1.5 mm, exceeds the toe's drop under the servos' sag (up to about 0.9 mm) with
a margin; at 1 mm some of SHADE's best gaits still touch down early in MuJoCo and walk
under 0.9 of the nominal distance. The paper's own modified gait keeps 1.04 mm at
30 ms before landing, so it is not feasible here. Select it with ``objective=walkable``
(conf/objective/walkable.yaml).
"""

from __future__ import annotations

from typing import Any

from gaitlab.errors import check_number
from gaitlab.generators.base import Generator
from gaitlab.objective import MAX_LENGTH, PaperObjective
from gaitlab.registry import objectives
from gaitlab.robot import PlanarBiped


@objectives.register("walkable")
class WalkableObjective(PaperObjective):
    """``PaperObjective`` in continuous time with a swing-sole clearance.

    Parameters
    ----------
    robot, generator, dt, **paper:
        As for ``PaperObjective`` (every keyword of eqs. 13-24, ``continuous_weights``).
    clearance:
        The height (m) the swing sole must keep above the floor between lift-off and
        landing, but for ``clearance_time`` at either end.
    clearance_time:
        How long (s) after lift-off and before landing the sole may be lower than
        ``clearance``; less than half the swing (t5 - t2).
    """

    #: The objective's name in summary.parquet.
    name = "walkable"

    def __init__(
        self,
        robot: PlanarBiped,
        generator: Generator,
        dt: float = 0.01,
        clearance: float = 0.0015,
        clearance_time: float = 0.03,
        **paper: Any,
    ) -> None:
        paper.setdefault("continuous_time", True)
        if not paper["continuous_time"]:
            raise ValueError("objective=walkable judges in continuous time; continuous_time: true")
        super().__init__(robot, generator, dt, **paper)
        swing = generator.t5 - generator.t2
        self.clearance = check_number("clearance", clearance, 0, MAX_LENGTH, unit="m")
        self.clearance_time = check_number(
            "clearance_time",
            clearance_time,
            0,
            swing / 2,
            high_open=True,
            unit=f"s (less than half the swing, {swing:g} s)",
        )

"""What gaitlab accepts: the ranges of gait vectors and R factors, and the memory a task may use.

Ranges. The 11 gait parameters (eq. 25) are amplitudes and offsets of joint angles in
radians: any vector within [-2 pi, 2 pi] is accepted (the search box is [-1, 1], Section 4.3).
The R factors scale the Fourier terms of the hip and knee (Section 5): Table 4 lies in [0, 1]
(0 is standing, 1 the full gait); gaitlab accepts [0, 2], so that a gait may be scaled up as
well, while a negative R (a mirrored gait) or a huge one is refused.

Memory. Before a task allocates its large arrays it estimates them from dt, the population,
the generations, the walk length or the mapper grid (``*_bytes``), and ``check_memory``
refuses with one line above the limit: ``memory_limit_gb`` if set, else half of what is
available now (the smallest of the machine's available memory, the cgroup's headroom and
the process's address-space headroom under ``ulimit -v``). The estimates are upper bounds
calibrated with ``tracemalloc`` on the built-in objective; work that the objective already
does in blocks (candidates) is counted one block at a time.
"""

from __future__ import annotations

import math
import os
import resource
from pathlib import Path

from gaitlab.errors import UserError

#: Accepted range of every gait parameter x1..x11 (rad).
PARAMETER_RANGE = (-2 * math.pi, 2 * math.pi)
#: Accepted range of every R factor (Table 4 lies in [0, 1]).
R_RANGE = (0.0, 2.0)
#: Seeds are stored as 64-bit integers.
SEED_RANGE = (0, 2**63 - 1)
#: The largest count of evaluations or generations a run may have or a table hold.
MAX_COUNT = 10**15
#: Fraction of the available memory a task may plan to use when ``memory_limit_gb`` is null.
DEFAULT_FRACTION = 0.5

# Calibration (tracemalloc peaks of PaperObjective.evaluate, simulate and the frames written,
# with a margin): bytes per sample of one cycle for one candidate, per sample for the
# time bases and the written trajectory, per candidate and dimension of a population (SaDE
# keeps about 15 P x D arrays), per candidate for the terms, per history row, per walk sample
# and per row of a mapper comparison.
EVALUATION_BYTES = 800
TRAJECTORY_BYTES = 2500
POPULATION_BYTES = 8 * 20
TERMS_BYTES = 8 * 40
HISTORY_ROW_BYTES = 4000
WALK_SAMPLE_BYTES = 6000
GRID_ROW_BYTES = 2000
#: Candidates x samples per block of the objective (PaperObjective.BLOCK_SAMPLES).
BLOCK_SAMPLES = 4096


def _meminfo_available() -> int | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return None


def _cgroup_headroom() -> int | None:
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        used = Path("/sys/fs/cgroup/memory.current").read_text().strip()
    except OSError:
        return None
    if limit == "max":
        return None
    try:
        return max(int(limit) - int(used), 0)
    except ValueError:
        return None


def _address_space_headroom() -> int | None:
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY:
        return None
    used = 0
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                used = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return max(soft - used, 0)


def available_bytes() -> int:
    """Memory this process can still allocate: the least of the machine's, cgroup's, ulimit's."""
    found = [v for v in (_meminfo_available(), _cgroup_headroom(), _address_space_headroom()) if v]
    return min(found) if found else 4 * 2**30


def memory_limit(limit_gb: float | None = None) -> tuple[float, str]:
    """The limit in bytes and what set it (``memory_limit_gb`` or the default fraction)."""
    if limit_gb is not None:
        return float(limit_gb) * 1e9, "set by memory_limit_gb"
    return (
        DEFAULT_FRACTION * available_bytes(),
        f"{DEFAULT_FRACTION:g} of the memory available; set memory_limit_gb to change it",
    )


def check_memory(need: float, what: str, limit_gb: float | None = None) -> None:
    """UserError '<what> needs about N GB; the limit is M GB, ...' when ``need`` exceeds it."""
    limit, source = memory_limit(limit_gb)
    if need > limit:
        raise UserError(
            f"{what.replace('{need}', f'{need / 1e9:.3g}')}; the limit is {limit / 1e9:.3g} GB, "
            f"{source}"
        )


# -- estimates ----------------------------------------------------------------------------------


def cycle_samples(period: float, dt: float) -> float:
    """Samples of one gait cycle at period ``dt``."""
    return period / dt


def evaluation_bytes(samples: float, candidates: float) -> float:
    """Peak of one objective evaluation of ``candidates`` gaits, ``samples`` per cycle, plus the
    whole-cycle trajectory of the best gait (time bases, kinematics and the written frame)."""
    block = min(candidates, max(1.0, BLOCK_SAMPLES // max(samples / 2, 1.0)))
    return EVALUATION_BYTES * samples * block + TRAJECTORY_BYTES * samples


def search_bytes(samples: float, pop_size: float, dims: int, generations: float) -> dict:
    """The parts of a search's peak: evaluation, population and history (bytes each)."""
    return {
        "evaluation": evaluation_bytes(samples, pop_size),
        "population": (POPULATION_BYTES * dims + TERMS_BYTES) * pop_size,
        "history": HISTORY_ROW_BYTES * (generations + 1),
    }


def search_message(
    parts: dict, dt: float, pop_size: float, generations: float, population_key: str
) -> str:
    """'<key=value> needs about {need} GB for one population of P', naming the largest part
    (``search_bytes``' or ``playbacks``, a simulated objective's)."""
    largest = max(parts, key=parts.get)
    culprit = {
        "evaluation": f"dt={dt:g}",
        "population": f"{population_key}={int(pop_size)}",
        "history": f"optimizer.generations={int(generations)}",
        "playbacks": f"{population_key}={int(pop_size)} with objective.cycles and timestep",
    }[largest]
    where = f"for one population of {int(pop_size)}" if pop_size > 1 else "for one gait"
    if largest == "history":
        where = f"for the history of {int(generations)} generations"
    return f"{culprit} needs about {{need}} GB {where}"


def walk_bytes(samples: float) -> float:
    """Peak of a walk of ``samples`` samples (simulation, frames and figures)."""
    return WALK_SAMPLE_BYTES * samples


def grid_bytes(rows: float) -> float:
    """Peak of scoring and tabulating ``rows`` (mapper, commanded step) pairs."""
    return GRID_ROW_BYTES * rows

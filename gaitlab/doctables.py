"""The documentation's generated pages: every results table is written by a shown command.

``python -m gaitlab.doctables NAME ...`` (no name: all of them; ``--list`` names them) runs
each named table's gaitlab commands in a temporary directory, renders the table from the
files they write, and writes ``docs/generated/<NAME>.md``, which the docs pages include
with pymdownx.snippets (``--8<-- "generated/<NAME>.md"``). Each file starts with the
commands it came from, so rerunning them regenerates the page, and nothing in it is typed
by hand. ``tests/test_doctables.py`` regenerates the tables marked ``deterministic`` and
compares them with the committed files, so a change of gaitlab's results that the docs do
not show fails the suite.

Adding a table (e.g. a new ablation):

1. write a function ``render_<name>(runs: list[Run]) -> str`` that turns the runs' files
   (``run.dir``) or printout (``run.stdout``) into Markdown; for a sweep analysed by
   ``task=analyze``, ``ablation_table`` copies its ``ablation.md``;
2. add ``Table(name, commands, render, deterministic)`` to ``TABLES``: ``commands`` are
   gaitlab command lines without ``gaitlab``, run in order in one temporary directory;
   a command that names no ``hydra.run.dir`` (``hydra.sweep.dir`` for a sweep, ``-m``)
   gets ``run<k>`` (``sweep<k>``) for the k-th command, so name the directories that a
   later command reads (``hydra.sweep.dir=outputs/grid``, then ``analyze.sweeps=
   [outputs/grid]``) and the commands shown on the page work as they stand;
   ``deterministic`` tables (the same numbers on every machine, no wall times) are
   checked by the test suite, so keep them cheap;
3. run ``python -m gaitlab.doctables <name>`` and include ``generated/<name>.md`` in a
   docs page.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from gaitlab import cli, paper, records
from gaitlab.components import load_robot
from gaitlab.config import GROUPS, config_dir, register_configs
from gaitlab.records import PARAM_COLUMNS
from gaitlab.registry import generators
from gaitlab.schema import SimulateConfig
from gaitlab.sim.results import attach_simulations
from gaitlab.sweepdata import load_sweep
from gaitlab.tasks.describe import component_section, markdown_table, sections

#: Where the generated pages go, relative to the checkout.
GENERATED = Path("docs") / "generated"


@dataclass(frozen=True)
class Run:
    """One command's result: its directory (run or sweep) and what it printed."""

    args: tuple[str, ...]
    dir: Path
    stdout: str


@dataclass(frozen=True)
class Table:
    """A generated page: the commands that make it and how to render their results."""

    name: str
    commands: tuple[tuple[str, ...], ...]
    render: Callable[[list[Run]], str]
    deterministic: bool


def run_commands(commands: Sequence[Sequence[str]], directory: Path) -> list[Run]:
    """Run the commands in ``directory`` (see the module docstring for their directories)."""
    runs = []
    for k, args in enumerate(commands):
        key = "hydra.sweep.dir" if "-m" in args else "hydra.run.dir"
        given = [a.split("=", 1)[1] for a in args if a.startswith(f"{key}=")]
        out = given[-1] if given else ("sweep" if key == "hydra.sweep.dir" else "run") + str(k)
        full = [*args, *([] if given else [f"{key}={out}"]), "progress=false"]
        code, stdout, stderr = cli.run_captured(directory, full)
        if code != 0:
            raise RuntimeError(f"gaitlab {' '.join(args)} failed ({code}): {stderr.strip()}")
        runs.append(Run(tuple(args), directory / out, stdout))
    return runs


def _command_line(args: Sequence[str]) -> str:
    return " ".join(["gaitlab", *(f'"{a}"' if any(c in a for c in " [(") else a for a in args)])


def generate(tables: Sequence[Table], workdir: Path | None = None) -> dict[str, str]:
    """Each table's page: which commands made it, then the table. Tables with the same
    commands share one run of them. The commands run in a temporary directory, or in
    ``workdir/<table name>`` where a run of them may already be: sweeps resume, skipping
    their complete jobs, so an interrupted long table is not run again from the start."""
    pages = {}
    runs: dict[tuple[tuple[str, ...], ...], list[Run]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for table in tables:
            if table.commands not in runs:
                directory = Path(workdir or tmp) / table.name
                directory.mkdir(parents=True, exist_ok=workdir is not None)
                runs[table.commands] = run_commands(table.commands, directory)
            body = table.render(runs[table.commands])
            made = f"python -m gaitlab.doctables {table.name}"
            header = f"<!-- generated by `{made}`; do not edit -->\n"
            if table.commands:
                shown = "\n".join(_command_line(args) for args in table.commands)
                header += f"\n```bash\n{shown}\n```\n"
            pages[table.name] = f"{header}\n{body.rstrip()}\n"
    return pages


# -- renderers ----------------------------------------------------------------------------


def _evaluations(runs: list[Run]) -> list[pd.Series]:
    return [pd.read_parquet(run.dir / "evaluation.parquet").iloc[0] for run in runs]


def _largest_s(row: pd.Series) -> str:
    terms = {f"S{k}": float(row[f"S{k}"]) for k in range(1, 10)}
    name = max(terms, key=terms.get)
    return "all 0" if terms[name] == 0 else f"largest {name} = {terms[name]:.1e}"


def render_reproduction(runs: list[Run]) -> str:
    """The paper's two gaits as printed beside gaitlab's evaluations at dt 0.01 and 0.001 s."""
    mod01, mod001, orig01, orig001 = _evaluations(runs)
    printed = paper.PRINTED_RESULTS
    formats = {
        "score": ".2f",
        "f1": ".5f",
        "f2": ".5f",
        "step_length": ".7f",
        "max_swing_height": ".5f",
    }
    labels = {
        "score": "score",
        "f1": "f1 (m/s)",
        "f2": "f2 (m/s)",
        "step_length": "step (m)",
        "max_swing_height": "max swing height (m)",
    }
    lines = [
        "| | paper, modified (6.1) | dt = 0.01 s | dt = 0.001 s "
        "| paper, original (6.5) | dt = 0.01 s | dt = 0.001 s |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, fmt in formats.items():
        paper_cells = [
            f"{printed[kind][key]}" if key in printed[kind] else "in [0.01, 0.02]"
            for kind in ("modified", "original")
        ]
        ours = [format(float(row[key]), fmt) for row in (mod01, mod001, orig01, orig001)]
        lines.append(
            f"| {labels[key]} | {paper_cells[0]} | {ours[0]} | {ours[1]} "
            f"| {paper_cells[1]} | {ours[2]} | {ours[3]} |"
        )
    zmp = [
        f"[{row['zmp_min']:.4f}, {row['zmp_max']:.4f}]" for row in (mod01, mod001, orig01, orig001)
    ]
    margin = f"margin >= {paper.PRINTED_ZMP_MARGIN}"
    lines.append(
        f"| ZMP_y range (m) | {margin} | {zmp[0]} | {zmp[1]} | S1 = {printed['original']['S1']} "
        f"| {zmp[2]} | {zmp[3]} |"
    )
    s_cells = [_largest_s(row) for row in (mod01, mod001, orig01, orig001)]
    lines.append(
        f"| S1-S9 | all 0 | {s_cells[0]} | {s_cells[1]} | S1 = {printed['original']['S1']}, "
        f"rest 0 | {s_cells[2]} | {s_cells[3]} |"
    )
    feasible = ["yes" if row["feasible"] else "no" for row in (mod01, mod001, orig01, orig001)]
    lines.append(
        f"| feasible | | {feasible[0]} | {feasible[1]} | | {feasible[2]} | {feasible[3]} |"
    )
    return "\n".join(lines)


def render_torques(runs: list[Run]) -> str:
    """Peak joint torques, energy and net work per step of the paper's gaits."""
    rows = _evaluations(runs)
    heads = [
        "modified, dt = 0.01 s",
        "modified, dt = 0.001 s",
        "original, dt = 0.01 s",
        "original, dt = 0.001 s",
    ]
    quantities = {
        "peak_tau_hip": ("peak \\|tau\\| hip (N m)", ".4f"),
        "peak_tau_knee": ("peak \\|tau\\| knee (N m)", ".4f"),
        "peak_tau_ankle": ("peak \\|tau\\| ankle (N m)", ".4f"),
        "energy_per_step": ("energy per step (J)", ".4f"),
        "net_work_per_step": ("net work per step (J)", "+.4f"),
        "velocity_jumps": ("velocity jumps", "d"),
        "max_ground_impulse": ("largest ground-moment impulse (N m s)", ".4f"),
    }
    lines = ["| | " + " | ".join(heads) + " |", "|---" * (len(heads) + 1) + "|"]
    for key, (label, fmt) in quantities.items():
        values = [int(row[key]) if fmt == "d" else float(row[key]) for row in rows]
        lines.append(f"| {label} | " + " | ".join(format(v, fmt) for v in values) + " |")
    return "\n".join(lines)


def render_mappers(runs: list[Run]) -> str:
    """FIS against lookup table over commanded steps 0..5 cm."""
    frame = pd.read_parquet(runs[0].dir / "mappers.parquet")
    lines = [
        "| mapper | max \\|step error\\| (mm) | within 1 mm | swing height in Table 3's band "
        "| feasible |",
        "|---|---|---|---|---|",
    ]
    for mapper, group in frame.groupby("mapper", sort=True):
        n = len(group)
        error = group["step_error"].abs()
        lines.append(
            f"| {mapper} | {1000 * error.max():.3f} | {(error <= 0.001).sum()}/{n} "
            f"| {int(group['in_band'].sum())}/{n} | {int(group['feasible'].sum())}/{n} |"
        )
    return "\n".join(lines)


def render_config(runs: list[Run]) -> str:
    """Every config key (``gaitlab task=config``), then the keys of every built-in choice."""
    register_configs()
    GlobalHydra.instance().clear()
    parts = []
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        cfg = compose(config_name="config", overrides=["task=config"])
        for title, rows in sections(cfg, groups=()):
            heading = title.rstrip(":").replace(": (", " (")
            parts.append(f"## {heading}\n\n{markdown_table(rows)}")
        for group, choices in builtin_choices().items():
            parts.append(f"## {group}")
            for choice in choices:
                cfg = compose(config_name="config", overrides=["task=config", f"{group}={choice}"])
                title, rows = component_section(cfg, group)
                where = title.split(": ", 1)[1]
                parts.append(f"### {group}={choice}\n\n`{where}`\n\n{markdown_table(rows)}")
    GlobalHydra.instance().clear()
    return "\n\n".join(parts)


def builtin_choices() -> dict[str, list[str]]:
    """The choices of each component group that gaitlab itself ships (no plug-ins)."""
    choices = {}
    for group in ("robot", "generator", "objective", "optimizer", "mapper"):
        files = {p.stem for p in (config_dir() / group).glob("*.yaml")}
        registered = (
            {entry.name for entry in GROUPS[group].entries() if entry.origin == "gaitlab"}
            if group in GROUPS and group != "robot"
            else set()
        )
        choices[group] = sorted(files | registered)
    return choices


def render_parquet(runs: list[Run]) -> str:
    """The Parquet files and their columns, from ``gaitlab.records``' docstring."""
    doc = (records.__doc__ or "").split("Every Parquet file and its columns (units in brackets):")
    lines: list[str] = []
    for line in doc[1].strip("\n").splitlines():
        if not line.strip():
            lines.append("")
        elif line.startswith("    "):
            lines.append(line.strip())
        elif lines and lines[-1].startswith("### "):  # a heading over two lines
            lines[-1] += f" {line.strip()}"
        else:
            lines += ["", f"### {line.strip()}"]
    text = "\n".join(lines).replace("``", "`")
    return "Units are in brackets.\n" + text


def render_table4(runs: list[Run]) -> str:
    """gaitlab's searched R factors per step length beside the paper's Table 4."""
    frame = pd.read_parquet(runs[0].dir / "step_lengths.parquet")
    published = dict(zip(paper.TABLE4_STEPS, paper.TABLE4_R, strict=True))
    lines = [
        "| step (cm) | gaitlab R | paper R | achieved (m) | max swing height (m) "
        "| Table 3 lower bound (m) |",
        "|---|---|---|---|---|---|",
    ]
    for row in frame[frame["searched"]].itertuples():
        ours = " ".join(f"{getattr(row, c):.4f}" for c in records.R_COLUMNS)
        theirs = " ".join(f"{r:.4f}" for r in published[row.desired_step_length])
        lines.append(
            f"| {100 * row.desired_step_length:g} | {ours} | {theirs} | {row.step_length:.5f} "
            f"| {row.max_swing_height:.5f} | {row.swing_height_lower:.3f} |"
        )
    return "\n".join(lines)


def ablation_table(runs: list[Run]) -> str:
    """The last command's (``task=analyze``) ``ablation.md``, its heading demoted."""
    text = (runs[-1].dir / "ablation.md").read_text()
    return "\n".join(
        line.replace("# ", "### ", 1) if line.startswith("# ") else line
        for line in text.splitlines()
    )


EVALUATIONS = (
    ("task=evaluate",),
    ("task=evaluate", "dt=0.001"),
    ("task=evaluate", "generator=original"),
    ("task=evaluate", "generator=original", "dt=0.001"),
)

OPTIMIZER_GRID = (
    (
        "-m",
        "optimizer=sade,sade_qin2009,de,jde,shade,lshade,cma,nevergrad",
        "seed=0-9",
        "hydra/launcher=joblib",
        "hydra.sweep.dir=outputs/optimizers",
    ),
    ("task=simulate", "simulate.sweeps=[outputs/optimizers]"),
    (
        "task=analyze",
        "analyze.sweeps=[outputs/optimizers]",
        "analyze.by=[optimizer]",
        "analyze.baseline=[sade]",
        "analyze.figures=false",
    ),
)
GENERATOR_GRID = (
    (
        "-m",
        "optimizer=sade,de,jde",
        "generator=original,modified",
        "seed=0-9",
        "hydra/launcher=joblib",
        "hydra.sweep.dir=outputs/grid",
    ),
    ("task=simulate", "simulate.sweeps=[outputs/grid]"),
    ("task=analyze", "analyze.sweeps=[outputs/grid]", "analyze.figures=false"),
)

#: The constraint rules, the feasible-side polish and the DE family's restarts at the
#: paper's budget from a random start (``docs/guide/optimum.md``).
CONSTRAINT_OPTIONS = (
    (
        "-m",
        "optimizer=cma,cma_bipop,shade,lshade,jso",
        "optimizer.constraints=penalty,feasibility,epsilon",
        "seed=0-9",
        "hydra.sweep.dir=outputs/constraints",
    ),
    (
        "-m",
        "optimizer=cma,cma_bipop,shade,lshade,jso",
        "optimizer.polish=0.1",
        "seed=0-9",
        "hydra.sweep.dir=outputs/polish",
    ),
    (
        "-m",
        "optimizer=shade,lshade,jso",
        "optimizer.restart_spread=0.001",
        "seed=0-9",
        "hydra.sweep.dir=outputs/restarts",
    ),
    (
        "task=analyze",
        "analyze.sweeps=[outputs/constraints,outputs/polish,outputs/restarts]",
        "analyze.by=[optimizer,optimizer.constraints,optimizer.polish,optimizer.restart_spread]",
        "analyze.baseline=[cma_bipop,penalty,0.0,nan]",
        "analyze.figures=false",
    ),
)

#: The restart variants, jSO, SHADE and the start from the published gait at the paper's
#: budget, against that start (``docs/guide/optimum.md``).
OPTIMUM = (
    (
        "-m",
        "optimizer=cma,cma_ipop,cma_bipop,cma_published_start,jso,shade",
        "seed=0-9",
        "hydra.sweep.dir=outputs/optimum",
    ),
    (
        "task=analyze",
        "analyze.sweeps=[outputs/optimum]",
        "analyze.by=[optimizer]",
        "analyze.baseline=[cma_published_start]",
        "analyze.figures=false",
    ),
)
#: cma and the published start at dt = 0.001 s and the paper's budget.
OPTIMUM_FINE = (
    (
        "-m",
        "optimizer=cma,cma_published_start",
        "dt=0.001",
        "seed=0-9",
        "hydra.sweep.dir=outputs/optimum_fine",
    ),
    (
        "task=analyze",
        "analyze.sweeps=[outputs/optimum_fine]",
        "analyze.by=[optimizer]",
        "analyze.baseline=[cma_published_start]",
        "analyze.figures=false",
    ),
)
#: The published start at four times the paper's budget: where the search converges.
OPTIMUM_LONG = (
    (
        "-m",
        "optimizer=cma_published_start",
        "optimizer.generations=799",
        "seed=0-9",
        "hydra.sweep.dir=outputs/optimum_long",
    ),
)


def render_optimum_long(runs: list[Run]) -> str:
    """Each run's reported (best feasible) gait beside the best-scoring gait it evaluated."""
    runs_table = load_sweep(runs[0].dir).runs
    results = runs_table[runs_table["status"] == "complete"].sort_values("seed")
    lines = [
        "| seed | best feasible score (reported) | best score evaluated | that gait feasible |",
        "|---|---|---|---|",
    ]
    for row in results.itertuples():
        lines.append(
            f"| {row.seed} | {row.score:.4f} | {row.best_score:.4f} | "
            f"{'yes' if row.best_score_feasible else 'no'} |"
        )
    return "\n".join(lines)


#: task=simulate without its figures and animation.
NO_FIGURES = ("simulate.figures=false", "simulate.animation=false")
#: objective=mujoco: a CMA-ES search from a random start, one from the paper's published
#: gait (the model's optimum: a model-then-physics refinement), each then replayed by
#: task=simulate with its recorded settings.
MUJOCO_SEARCHES = (
    ("objective=mujoco", "optimizer=cma", "hydra.run.dir=outputs/mujoco_cma"),
    ("task=simulate", "simulate.source=outputs/mujoco_cma/summary.parquet", *NO_FIGURES),
    (
        "objective=mujoco",
        "optimizer=cma_published_start",
        "optimizer.generations=30",
        "hydra.run.dir=outputs/mujoco_published",
    ),
    ("task=simulate", "simulate.source=outputs/mujoco_published/summary.parquet", *NO_FIGURES),
)


def render_mujoco(runs: list[Run]) -> str:
    """The two objective=mujoco searches: their reported gait's walk, cost and replay."""
    lines = [
        "| search | evaluations | wall s | walked | distance / nominal | fall share "
        "| unplanned contact (s/step) | replayed distance - searched (m) |",
        "|---|---:|---:|---|---:|---:|---:|---:|",
    ]
    for search, replay in ((runs[0], runs[1]), (runs[2], runs[3])):
        row = pd.read_parquet(search.dir / "summary.parquet").iloc[0]
        again = pd.read_parquet(replay.dir / "simulation_summary.parquet").iloc[0]
        name = " ".join(a for a in search.args if not a.startswith("hydra."))
        lines.append(
            f"| `{name}` | {int(row['evaluations'])} | {row['wall_s']:.0f} "
            f"| {'yes' if row['walked'] else 'no'} | {row['distance_ratio']:.3f} "
            f"| {row['fall_share']:.3f} | {row['unplanned_contact_time']:.3f} "
            f"| {again['distance'] - row['distance']:.1e} |"
        )
    return "\n".join(lines)


#: Simulation in the loop, for sade, cma and shade: the model objective alone and the
#: two-stage search (seeds 0-9), objective=mujoco from a random start (seeds 0-2: each
#: search takes minutes),
#: every best gait then judged by task=simulate's defaults (5 cycles at 0.25 ms, an
#: ensemble of 3), the two-stage CMA-ES gaits also over the 48-variant robustness grid.
IN_THE_LOOP_OPTIMIZERS = "optimizer=sade,cma,shade"
IN_THE_LOOP = (
    (
        "-m",
        IN_THE_LOOP_OPTIMIZERS,
        "objective=walkable",
        "seed=0-9",
        "hydra/launcher=joblib",
        "hydra.sweep.dir=outputs/walkable",
    ),
    ("task=simulate", "simulate.sweeps=[outputs/walkable]"),
    (
        "-m",
        IN_THE_LOOP_OPTIMIZERS,
        "objective=mujoco",
        "search=two_stage",
        "seed=0-9",
        "hydra.sweep.dir=outputs/two_stage",
    ),
    ("task=simulate", "simulate.sweeps=[outputs/two_stage]"),
    (
        "-m",
        IN_THE_LOOP_OPTIMIZERS,
        "objective=mujoco",
        "seed=0-2",
        "hydra.sweep.dir=outputs/mujoco",
    ),
    ("task=simulate", "simulate.sweeps=[outputs/mujoco]"),
)


def _robustness_falls(X: np.ndarray, generator: str) -> list[int]:
    """Falls of each gait (rows of X) over task=simulate's robustness grid (its defaults)."""
    from gaitlab.sim.grid import grid_settings, run_many
    from gaitlab.sim.playback import SimSettings, steady_reference

    grid = SimulateConfig()
    variants = grid_settings(
        SimSettings(),
        grid.grid_kp,
        grid.grid_timeconst,
        grid.grid_friction,
        grid.grid_inertia,
    )
    robot, gen = load_robot(), generators.get(generator)()
    falls = []
    for x in X:
        reference = steady_reference(robot, gen, x, None, grid.cycles, SimSettings().timestep)
        rows = run_many([(robot, reference, v) for v in variants], workers=2)
        falls.append(sum(bool(r["fell"]) for r in rows))
    return falls


def render_in_the_loop(runs: list[Run]) -> str:
    """Per search and optimiser: task=simulate's verdict on the best gaits, their energy, the
    searches' wall time, and the two-stage CMA-ES gaits' falls over the robustness grid."""
    lines = [
        "| search | optimizer | runs | walked | distance / nominal (median) "
        "| energy per step (J, median) | wall s per search (median) | robustness falls |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    searches = (("objective=walkable", 0), ("two_stage", 2), ("objective=mujoco", 4))
    for label, index in searches:
        sweep = runs[index].dir
        frame = attach_simulations(load_sweep(sweep).runs, [sweep])
        for optimizer, group in frame.groupby("optimizer", sort=True):
            falls = ""
            if label == "two_stage" and optimizer == "cma":
                counts = _robustness_falls(
                    group[list(PARAM_COLUMNS)].to_numpy(), str(group["generator"].iloc[0])
                )
                falls = f"median {np.median(counts):g}, max {max(counts)} of 48"
            walked = int(group["sim_walked"].sum())
            lines.append(
                f"| {label} | {optimizer} | {len(group)} | {walked}/{len(group)} "
                f"| {group['sim_distance_ratio'].median():.3f} "
                f"| {group['sim_energy_per_step'].median():.3f} "
                f"| {group['wall_s'].median():.1f} | {falls} |"
            )
    return "\n".join(lines)


TABLES = {
    table.name: table
    for table in (
        Table("reproduction", EVALUATIONS, render_reproduction, deterministic=True),
        Table("torques", EVALUATIONS, render_torques, deterministic=True),
        Table("mappers", (("task=mappers",),), render_mappers, deterministic=True),
        Table("config", (), render_config, deterministic=True),
        Table("parquet", (), render_parquet, deterministic=True),
        Table("table4", (("task=step_lengths",),), render_table4, deterministic=False),
        Table("optimizers", OPTIMIZER_GRID, ablation_table, deterministic=False),
        Table("grid", GENERATOR_GRID, ablation_table, deterministic=False),
        Table("constraints", CONSTRAINT_OPTIONS, ablation_table, deterministic=False),
        Table("optimum", OPTIMUM, ablation_table, deterministic=False),
        Table("optimum_fine", OPTIMUM_FINE, ablation_table, deterministic=False),
        Table("optimum_long", OPTIMUM_LONG, render_optimum_long, deterministic=False),
        Table("mujoco", MUJOCO_SEARCHES, render_mujoco, deterministic=False),
        Table("in_the_loop", IN_THE_LOOP, render_in_the_loop, deterministic=False),
    )
}


def write(names: Sequence[str], root: Path, workdir: Path | None = None) -> list[Path]:
    """Generate the named tables into ``root/docs/generated/<name>.md``."""
    written = []
    for name, page in generate([TABLES[name] for name in names], workdir).items():
        target = root / GENERATED / f"{name}.md"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(page)
        written.append(target)
    return written


def main(argv: list[str] | None = None) -> None:
    """``python -m gaitlab.doctables [NAME ...] [--root DIR] [--list]``."""
    parser = argparse.ArgumentParser(prog="python -m gaitlab.doctables", description=__doc__)
    parser.add_argument("names", nargs="*", help="tables to generate (default: all)")
    parser.add_argument("--root", type=Path, default=Path.cwd(), help="the checkout")
    parser.add_argument("--list", action="store_true", help="list the tables")
    parser.add_argument(
        "--workdir",
        type=Path,
        help="run the commands in DIR/<table> (resuming what is there) instead of a temporary one",
    )
    args = parser.parse_args(argv)
    if args.list:
        for table in TABLES.values():
            print(f"{table.name}{'' if table.deterministic else '  (not checked by the tests)'}")
        return
    unknown = [n for n in args.names if n not in TABLES]
    if unknown:
        parser.error(f"unknown table {unknown[0]!r}; known: {', '.join(TABLES)}")
    for path in write(args.names or list(TABLES), args.root, args.workdir):
        print(path)


if __name__ == "__main__":
    sys.exit(main())

"""task=report: rebuild the paper's Sections 6.1-6.7 and set them beside the paper's numbers.

The report runs the other tasks through the ``gaitlab`` CLI (one child process runs them one
after the other: ``gaitlab.commands``), each into its own directory
under ``report.dir`` (default ``outputs/paper-report``). A part is reused only when the
config it ran with (its ``.hydra/config.yaml``) equals the config it would run with now and
its result file is there; otherwise its directory is moved aside (``<part>.previous-<k>``:
nothing is deleted) and it runs again; a part that fails or is interrupted puts the moved
directory back, and what the failed run left (its ``.hydra`` and log) goes to
``<part>.failed-<k>``. The
optimisation grid of ``report.seeds`` seeds has its own sweep directory per seed count
(``grid-<n>seeds``), resumed job by job, so parts built on 2 seeds are never mixed with
parts built on 3. Then it writes ``report.md`` with the regenerated figures 5-29 and Tables
4 and 5, each beside the paper's printed numbers (``gaitlab.paper``) with the difference,
and conclusions computed from the results.
"""

from __future__ import annotations

import itertools
import json
import logging
import re
import subprocess
import sys
import tempfile
import time
from contextlib import suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np
import pandas as pd
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf

from gaitlab import progress
from gaitlab.children import child_environment
from gaitlab.config import config_dir, register_configs
from gaitlab.generators import ModifiedCPG
from gaitlab.io import read_table, read_text, union_tables, write_atomic, yaml_problem
from gaitlab.layout import job_key
from gaitlab.mappers import PAPER_TABLE4, PAPER_TABLE5, FuzzyMapper
from gaitlab.objective import PaperObjective
from gaitlab.paper import PRINTED_RESULTS, PRINTED_ZMP_MARGIN, TABLE5_MISPRINT
from gaitlab.plots.notes import figure_note, gait_figure_numbers, walk_figure_numbers
from gaitlab.tasks.common import UserError, check_config, load_robot

log = logging.getLogger(__name__)

GENERATORS = ("modified", "original")
OPTIMIZERS = ("sade", "de", "jde")


class Commands:
    """``gaitlab`` commands run one after the other in one child process
    (``python -m gaitlab.commands``, started by the first), as a user would run them; their
    output goes to each command's own directory and log. ``close()`` ends the process."""

    def __init__(self) -> None:
        self._process: subprocess.Popen | None = None
        self._stderr: IO[bytes] | None = None

    def run(self, *args: str) -> None:
        """``gaitlab ARGS``; a UserError naming the command if it fails."""
        if self._process is None:
            env = {k: v for k, v in child_environment().items() if k != "HYDRA_FULL_ERROR"}
            self._stderr = tempfile.TemporaryFile()  # noqa: SIM115 (closed by close())
            self._process = subprocess.Popen(
                [sys.executable, "-m", "gaitlab.commands"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=self._stderr,
                text=True,
                env=env,
            )
        assert self._process.stdin is not None and self._process.stdout is not None
        self._process.stdin.write(json.dumps(list(args)) + "\n")
        self._process.stdin.flush()
        reply = self._process.stdout.readline()
        if not reply:  # the process ended: what it wrote says why
            assert self._stderr is not None
            self._stderr.seek(0)
            error = self._stderr.read().decode(errors="replace")
            self.close()
            raise UserError(f"`gaitlab {' '.join(args)}` failed: {error.strip()[-300:]}")
        done = json.loads(reply)
        if done["code"] != 0:
            raise UserError(f"`gaitlab {' '.join(args)}` failed: {done['stderr'].strip()[-300:]}")

    def close(self) -> None:
        """End the child process (after the command it runs, if any)."""
        if self._process is not None:
            with suppress(OSError):
                self._process.stdin.close()  # type: ignore[union-attr]
            try:
                self._process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            self._process.stdout.close()  # type: ignore[union-attr]
            self._process = None
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None


def _part_table(path: Path) -> pd.DataFrame:
    """A table of one of the report's parts (a directory: its Parquet files as one),
    read back checked (``gaitlab.io.read_table``): a part left by an earlier report in
    ``report.dir`` is reused, and it may have been handed on or edited."""
    path = Path(path)
    if not path.is_dir():
        return read_table(path).to_pandas()
    files = sorted(path.glob("*.parquet"))
    if not files:
        raise UserError(f"{path}: no Parquet files; allowed: a part the report wrote")
    return union_tables([read_table(file) for file in files]).to_pandas()


@dataclass
class ReportPlan:
    """A checked report job."""

    root: Path
    seeds: int
    launcher: str
    seed: int
    show_progress: bool = True
    steps: progress.Steps | None = None  # set by run: the parts as they start
    commands: Commands = field(default_factory=Commands)  # the parts' gaitlab commands


def prepare(cfg: DictConfig) -> ReportPlan:
    """Check the settings (nothing is run or written)."""
    check_config(cfg)
    section = cfg.report
    if section.launcher not in ("joblib", "basic"):
        raise UserError(f"report.launcher must be joblib or basic, got {section.launcher!r}")
    root = Path(section.dir)
    if root.exists() and not root.is_dir():
        raise UserError(f"report.dir {root} exists and is not a directory")
    check_command_line_path(root.resolve())
    return ReportPlan(
        root.resolve(), int(section.seeds), section.launcher, int(cfg.seed), bool(cfg.progress)
    )


#: What ``check_command_line_path`` allows, for its message.
PLAIN_PATH = "a path without $, quotes, backslashes, commas, brackets, braces or parentheses"


def check_command_line_path(root: Path) -> None:
    """UserError unless the report's commands (``hydra.run.dir=<root>/<part>``,
    ``analyze.sweeps=[<root>/...]``) hand their children ``root`` as written: Hydra reads
    a command line's values as its syntax (``${...}`` resolves, also ``${oc.env:NAME}``;
    a comma makes a sweep)."""
    text = str(root / "part")
    parser = OverridesParser.create()
    for override, value in ((f"hydra.run.dir={text}", text), (f"analyze.sweeps=[{text}]", [text])):
        try:
            (parsed,) = parser.parse_overrides([override])
            same = not parsed.is_sweep_override() and parsed.value() == value
        except HydraException:
            same = False
        if not same or "$" in text:
            raise UserError(f"report.dir = {str(root)!r}; allowed: {PLAIN_PATH}")


def _composed(overrides: list[str]) -> dict:
    """The task config that ``gaitlab OVERRIDES`` runs with (no hydra node), as a dict."""
    register_configs()
    if GlobalHydra.instance().is_initialized():
        cfg = compose(config_name="config", overrides=overrides)
    else:
        with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
            cfg = compose(config_name="config", overrides=overrides)
    return OmegaConf.to_container(cfg, resolve=True)


def same_config(out: Path, overrides: list[str]) -> bool:
    """True when the run in ``out`` ran with the config that ``overrides`` give now."""
    saved = out / ".hydra" / "config.yaml"
    if not saved.is_file():
        return False
    try:
        text = read_text(saved)
        if yaml_problem(text) is not None:  # too deep, or an alias bomb: no match
            return False
        before = OmegaConf.to_container(OmegaConf.create(text), resolve=False)
    except Exception:  # an unreadable config is no match
        return False
    return before == _composed(overrides)


def part(plan: ReportPlan, name: str, result: str, *args: str) -> Path:
    """Run one part into ``root/name`` unless it ran there with the same config."""
    out = plan.root / name
    if plan.steps is not None:
        plan.steps.start(name)
    overrides = [*args, f"seed={plan.seed}", "progress=false"]
    if (out / result).is_file() and same_config(out, overrides):
        log.info("  %s: reusing %s (same config)", name, out)
        return out
    kept = None
    if out.exists():  # another config's files: never mixed with this one's, never deleted
        kept = _free_name(out, "previous")
        out.rename(kept)
        log.info("  %s: the run of another config moved to %s", name, kept)
    start = time.perf_counter()
    try:
        plan.commands.run(*overrides, f"hydra.run.dir={out}")
    except BaseException:
        if kept is not None:  # the moved directory back in its place
            if out.exists():  # what the failed run left (its .hydra and log)
                out.rename(_free_name(out, "failed"))
            kept.rename(out)
        raise
    log.info("  %s: %.1f s", name, time.perf_counter() - start)
    return out


def _free_name(path: Path, word: str) -> Path:
    """``<path>.<word>-<k>`` with the first k that names nothing yet."""
    return next(
        path.with_name(f"{path.name}.{word}-{k}")
        for k in itertools.count(1)
        if not path.with_name(f"{path.name}.{word}-{k}").exists()
    )


def grid_dir(plan: ReportPlan) -> Path:
    """The grid's sweep directory: one per seed count, so seed counts never mix."""
    return plan.root / f"grid-{plan.seeds}seeds"


def run_grid(plan: ReportPlan) -> Path:
    """The 3 x 2 x seeds optimisation grid at the paper's budget (resumed job by job)."""
    sweep = grid_dir(plan)
    if plan.steps is not None:
        plan.steps.start("grid")
    expected = len(OPTIMIZERS) * len(GENERATORS) * plan.seeds
    results = sweep / "results"
    if results.is_dir() and len(list(results.glob("*.parquet"))) >= expected:
        log.info("  grid: reusing %d results in %s", expected, results)
        return sweep
    start = time.perf_counter()
    launcher = [] if plan.launcher == "basic" else [f"hydra/launcher={plan.launcher}"]
    plan.commands.run(
        "-m",
        f"optimizer={','.join(OPTIMIZERS)}",
        f"generator={','.join(GENERATORS)}",
        f"seed=0-{plan.seeds - 1}",
        "progress=false",
        *launcher,
        f"hydra.sweep.dir={sweep}",
    )
    log.info("  grid: %d jobs in %.1f s", expected, time.perf_counter() - start)
    return sweep


# -- Markdown helpers ---------------------------------------------------------------------


def table(header: list[str], rows: list[list[object]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def figure(path: Path, root: Path, caption: str, numbers: str | None = None) -> str:
    """A Markdown image (relative to the report) with its numbers (computed from the data it
    was drawn from, ``gaitlab.plots.notes``) and its one-line note, or a note that it is
    missing."""
    if not path.is_file():
        return f"*({caption}: not produced)*"
    text = " ".join(part for part in (numbers, figure_note(path)) if part)
    image = f"![{caption}]({path.relative_to(root).as_posix()})"
    return f"{image}\n\n*{caption}.* {text}\n" if text else image


def walk_figure(path: Path, root: Path, caption: str, walk_dir: Path) -> str:
    """``figure`` of a walk figure with the numbers of the walk in ``walk_dir``."""
    numbers = None
    if path.is_file():
        numbers = walk_figure_numbers(
            path,
            _part_table(walk_dir / "walk.parquet"),
            _part_table(walk_dir / "walk_steps.parquet"),
        )
    return figure(path, root, caption, numbers)


def demote(markdown: str, below: int) -> str:
    """Headings of an embedded Markdown file moved under a level-``below`` heading."""
    levels = [len(h) for h in re.findall(r"^(#+) ", markdown, flags=re.M)]
    shift = below + 1 - min(levels, default=below + 1)
    return re.sub(r"^(#+) ", lambda m: "#" * (len(m[1]) + shift) + " ", markdown, flags=re.M)


def fmt(value: float, digits: int = 4) -> str:
    """A number for the tables."""
    return f"{value:.{digits}g}" if np.isfinite(value) else "-"


# -- sections -----------------------------------------------------------------------------


def best_run(results: pd.DataFrame, sweep: Path, optimizer: str, generator: str) -> Path:
    """The job directory of the best run of one optimiser on one generator."""
    rows = results[(results.optimizer == optimizer) & (results.generator == generator)]
    best = rows.sort_values("score").iloc[0]
    job = sweep / job_key(optimizer, generator, best.seed, best.config_hash)
    if (job / "summary.parquet").is_file():
        return job
    raise UserError(f"the grid has no job directory for the best {optimizer}/{generator} run")


#: The figures of gaitlab's best SaDE gait that the report shows, with their captions.
BEST_GAIT_FIGURES = {"stick_figure": "stick figure (cf. Figs 6-7, 16-17)", "zmp": "ZMP_y"}


def gait_section(plan: ReportPlan, generator: str, evaluation: Path, sweep: Path) -> str:
    """Sections 6.1-6.5 for one generator: the paper's vector and gaitlab's search."""
    from gaitlab.plots import gait_figures, optimization_figures
    from gaitlab.plots.gait import GAIT_FIGURES

    root = plan.root
    ev = _part_table(evaluation / "evaluation.parquet").iloc[0]
    results = _part_table(sweep / "results")
    sade = results[(results.optimizer == "sade") & (results.generator == generator)]
    paper = PRINTED_RESULTS[generator]
    terms = ["score", "f1", "f2", *(f"S{k}" for k in range(1, 10))]
    best = sade.sort_values("score").iloc[0]
    rows = []
    for term in terms:
        printed = paper.get(term, 0.0)
        digits = 7 if term == "score" else 4
        rows.append(
            [
                term,
                fmt(printed, digits),
                fmt(ev[term], digits),
                fmt(ev[term] - printed, 3),
                fmt(sade[term].median(), digits),
                fmt(best[term], digits),
            ]
        )
    job = best_run(results, sweep, "sade", generator)
    figures = root / "figures"
    history = _part_table(job / "history.parquet")
    optimization_figures(history, figures, prefix=f"{generator}_best_")
    robot = load_robot()
    best_trajectory = _part_table(job / "best_trajectory.parquet")
    gait_figures(
        best_trajectory, robot, figures, prefix=f"{generator}_best_", names=BEST_GAIT_FIGURES
    )
    trajectory = _part_table(evaluation / "trajectory.parquet")
    column = GENERATORS.index(generator)  # the paper's figure numbers differ per generator
    best_figures = figures / f"{generator}_best_"
    paper_figs = [
        figure(
            Path(f"{best_figures}convergence.png"),
            root,
            f"Fig. {(5, 15)[column]}: convergence of the best SaDE run",
        )
    ]
    paper_figs += [
        figure(
            evaluation / f"{name}.png",
            root,
            f"Fig. {numbers[column]}: {name.replace('_', ' ')}",
            gait_figure_numbers(f"{name}.png", trajectory),
        )
        for name, numbers in GAIT_FIGURES.items()
    ]
    if generator == "modified":
        paper_figs.append(
            figure(
                Path(f"{best_figures}strategy_probabilities.png"),
                root,
                "Fig. 14: strategy probabilities of the best SaDE run",
            )
        )
    paper_figs += [
        figure(
            Path(f"{best_figures}{name}.png"),
            root,
            f"gaitlab's best SaDE gait: {title}",
            gait_figure_numbers(f"{name}.png", best_trajectory),
        )
        for name, title in BEST_GAIT_FIGURES.items()
    ]
    section = "6.1-6.4" if generator == "modified" else "6.5"
    text = [
        f"## Section {section}: the {generator} generator\n",
        f"The paper's published vector evaluated by gaitlab (`gaitlab task=evaluate "
        f"generator={generator}`), and gaitlab's own SaDE search at the paper's budget "
        f"(30 x 200, seeds 0-{plan.seeds - 1}; best run: `{job.name}`).\n",
        table(
            [
                "term",
                "paper",
                "gaitlab, paper's vector",
                "difference",
                "gaitlab SaDE median",
                "gaitlab SaDE best run",
            ],
            rows,
        ),
        "",
        f"Step length of the paper's vector: {ev.step_length:.6f} m (paper 0.05 m); maximum "
        f"swing height {ev.max_swing_height:.5f} m; ZMP_y in [{ev.zmp_min:.4f}, "
        f"{ev.zmp_max:.4f}] m, a margin of {0.061 - max(abs(ev.zmp_min), abs(ev.zmp_max)):.4f} m "
        f"to the 0.061 m edge; feasible: {bool(ev.feasible)}. SaDE runs feasible: "
        f"{int(sade.feasible.sum())}/{len(sade)}.\n",
        "Figures of the paper's vector (gait) and of gaitlab's best SaDE run (convergence, "
        "strategies):\n",
        *paper_figs,
        "",
    ]
    return "\n".join(text)


def grid_section(plan: ReportPlan, analysis: Path) -> str:
    """The ablation over optimisers and generators (beyond the paper)."""
    root = plan.root
    text = (
        demote((analysis / "ablation.md").read_text(), 2)
        if (analysis / "ablation.md").is_file()
        else "*(ablation.md not produced)*"
    )
    return "\n".join(
        [
            "## Optimisers and generators across seeds (beyond the paper)\n",
            "`gaitlab task=analyze` on the grid, baseline SaDE on the modified generator. The "
            "paper reports one SaDE run per generator.\n",
            text,
            figure(analysis / "convergence.png", root, "convergence across seeds (cf. Figs 5, 15)"),
            figure(
                analysis / "strategy_probabilities.png",
                root,
                "SaDE strategy probabilities across seeds (cf. Fig. 14)",
            ),
            figure(analysis / "score_f1_boxes.png", root, "best score and f1 per group"),
            figure(
                analysis / "ecdf_evaluations_to_feasible.png",
                root,
                "evaluations to the first feasible gait",
            ),
            "",
        ]
    )


def table4_section(plan: ReportPlan, lengths: Path, walk_lengths: Path) -> str:
    """Section 6.6: Table 4 as gaitlab found it beside the paper's, and Figs 24-26."""

    root = plan.root
    found = _part_table(lengths / "step_lengths.parquet").sort_values(
        "desired_step_length", ascending=False
    )
    columns = ["R_hs_support", "R_ks_support", "R_hs_swing", "R_ks_swing"]
    paper = dict(zip(np.round(PAPER_TABLE4.step_lengths, 4), PAPER_TABLE4.R, strict=True))
    rows = []
    for _, row in found.iterrows():
        ours = row[columns].to_numpy(dtype=float)
        theirs = paper.get(round(row.desired_step_length, 4))
        diff = "-" if theirs is None else " ".join(f"{d:+.3f}" for d in ours - theirs)
        rows.append(
            [
                f"{100 * row.desired_step_length:.0f}",
                " ".join(f"{v:.4f}" for v in ours),
                "-" if theirs is None else " ".join(f"{v:.4f}" for v in theirs),
                diff,
                f"{row.step_length:.5f}",
                f"{row.max_swing_height:.5f}",
                f"{row.swing_height_lower:.4f}",
                bool(row.feasible),
            ]
        )
    return "\n".join(
        [
            "## Section 6.6: R factors per step length (Table 4)\n",
            "`gaitlab task=step_lengths`: SaDE (30 x 200) searches R = (hs_support, ks_support, "
            "hs_swing, ks_swing) in [0, 1] for each step length on the paper's modified gait, "
            "with Table 3's lower bound of the swing height.\n",
            table(
                [
                    "step (cm)",
                    "gaitlab R",
                    "paper R",
                    "difference",
                    "achieved (m)",
                    "max swing height (m)",
                    "Table 3 lower bound (m)",
                    "feasible",
                ],
                rows,
            ),
            "",
            "The R factors are not unique: several R vectors land the same step inside the band, "
            "so differences of a few hundredths are expected; what the paper claims (the step is "
            "achieved, the swing height is in band, no premature landing) is checked in the last "
            "three columns.\n",
            figure(lengths / "r_factors.png", root, "R factors against step length"),
            walk_figure(
                walk_lengths / "walk_steps.png",
                root,
                "Fig. 24: step lengths achieved",
                walk_lengths,
            ),
            walk_figure(
                walk_lengths / "walk_swing_height.png",
                root,
                "Fig. 25: swing-foot height",
                walk_lengths,
            ),
            walk_figure(walk_lengths / "walk_zmp.png", root, "Fig. 26: ZMP_y", walk_lengths),
            "",
        ]
    )


def table5_section(plan: ReportPlan, walk_fis: Path, mappers: Path) -> str:
    """Section 6.7: the FIS (Table 5), arbitrary steps (Figs 27-29), mapper comparison."""

    root = plan.root
    fis = FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R)
    names = ["hs_support", "ks_support", "hs_swing", "ks_swing"]
    rows = []
    for j, name in enumerate(names):
        for m in range(5):
            ours, theirs = fis.consequents_[j, m], PAPER_TABLE5[j, m]
            rows.append(
                [
                    f"FLS_{name}",
                    m + 1,
                    f"{ours[0]:.4f}, {ours[1]:.4f}",
                    f"{theirs[0]:.4f}, {theirs[1]:.4f}",
                    f"{ours[0] - theirs[0]:+.4f}, {ours[1] - theirs[1]:+.4f}",
                ]
            )
    steps = _part_table(walk_fis / "walk_steps.parquet")
    walk_rows = [
        [
            int(r.step),
            f"{r.commanded_step:.3f}",
            f"{r.achieved_step:.5f}",
            f"{1000 * r.step_error:+.3f}",
            f"{r.max_swing_height:.5f}",
            "yes" if r.premature_landing else "no",
        ]
        for r in steps.itertuples()
    ]
    comparison = (
        demote((mappers / "mappers.md").read_text(), 3)
        if (mappers / "mappers.md").is_file()
        else "*(mappers.md not produced)*"
    )
    return "\n".join(
        [
            "## Section 6.7: the fuzzy inference system (Table 5) and arbitrary steps\n",
            "Consequents (k_m1, k_m2) fitted by gaitlab on the paper's Table 4 (least squares, "
            "minimum norm: U^T U of eq. 41 is singular) beside Table 5:\n",
            table(["FIS", "rule m", "gaitlab", "paper", "difference"], rows),
            "",
            "Table 5's rule 4 of FLS_hs,support repeats k_31 = 7.3103 twice: a misprint. Apart "
            f"from it the largest difference is {_table5_gap(fis.consequents_):.3f}, along "
            "directions that the six training points barely constrain.\n",
            "A walk from rest through the paper's commanded steps, FIS fitted on the paper's "
            "Table 4 (`gaitlab task=walk`):\n",
            table(
                [
                    "step",
                    "commanded (m)",
                    "achieved (m)",
                    "error (mm)",
                    "max swing height (m)",
                    "premature landing",
                ],
                walk_rows,
            ),
            "",
            figure(
                walk_fis / "zmp_step_changes.png",
                root,
                "Fig. 27: ZMP_y under step-length changes from rest",
            ),
            walk_figure(
                walk_fis / "walk_steps.png", root, "Fig. 28: arbitrary step lengths", walk_fis
            ),
            walk_figure(
                walk_fis / "walk_swing_height.png", root, "Fig. 29: swing-foot height", walk_fis
            ),
            figure(walk_fis / "walk.gif", root, "the walk, animated"),
            "",
            "### Mappers compared (0 to 5 cm every 1 mm, `gaitlab task=mappers`)\n",
            comparison,
            figure(mappers / "mappers.png", root, "mapper comparison"),
            "",
        ]
    )


def paper_table4_steps() -> np.ndarray:
    """Steps that the paper's Table 4 rows achieve in gaitlab's model (the paper's gait)."""

    robot = load_robot()
    objective = PaperObjective(robot, ModifiedCPG())
    X = np.tile(ModifiedCPG.paper_params, (len(PAPER_TABLE4.R), 1))
    return objective.evaluate(X, np.asarray(PAPER_TABLE4.R))["step_length"]


def differences_section(
    evaluations: dict[str, Path], sweep: Path, lengths: Path, walk_fis: Path
) -> str:
    """Where gaitlab and the paper differ, with the numbers and the reasons."""

    ev = {g: _part_table(p / "evaluation.parquet").iloc[0] for g, p in evaluations.items()}
    results = _part_table(sweep / "results")
    medians = results.groupby(["optimizer", "generator"]).score.median()
    mod, orig = ev["modified"], ev["original"]
    printed_mod, printed_orig = PRINTED_RESULTS["modified"], PRINTED_RESULTS["original"]
    margin = 0.061 - max(abs(mod.zmp_min), abs(mod.zmp_max))
    margin_gap = 1000 * (PRINTED_ZMP_MARGIN - margin)
    best_group = medians.idxmin()
    n_seeds = int(results.seed.nunique())
    sade_mod = results[(results.optimizer == "sade") & (results.generator == "modified")]
    beat = int((sade_mod.score <= printed_mod["score"]).sum())
    soonest = results.groupby("optimizer").evaluations_to_feasible.median().idxmin()
    by_generator = medians.unstack("generator")
    modified_better = [o for o in by_generator.index if by_generator.loc[o].idxmin() == "modified"]
    found = _part_table(lengths / "step_lengths.parquet")
    ours_error = 1000 * (found.step_length - found.desired_step_length).abs().max()
    paper_error = 1000 * np.abs(paper_table4_steps() - PAPER_TABLE4.step_lengths).max()
    history = _part_table(sweep / "history")
    late = history[
        (history.optimizer == "sade")
        & (history.generator == "modified")
        & (history.generation >= 100)
    ]
    p_late = late[["p1", "p2", "p3", "p4"]].median()
    steps = _part_table(walk_fis / "walk_steps.parquet")
    inner = steps[(steps.commanded_step > 0) & (steps.step > 1)]
    walk_error = 1000 * inner.step_error.abs().max()
    return "\n".join(
        [
            "## Where gaitlab agrees with the paper and where not\n",
            f"- **Agrees:** the paper's modified vector gives score {mod.score:.2f} (paper "
            f"{printed_mod['score']}, printed from its rounded f1 = {printed_mod['f1']}; "
            f"gaitlab's f1 is {mod.f1:.5f}), a {mod.step_length:.5f} m step, f2 = {mod.f2:.5f} "
            f"m/s (paper {printed_mod['f2']}) and every S term at most "
            f"{max(mod[f'S{k}'] for k in range(1, 10)):.3g}; the original vector gives "
            f"{orig.score:.2f} (paper {printed_orig['score']}), f1 = {orig.f1:.4f} "
            f"({printed_orig['f1']}) and f2 = {orig.f2:.4f} ({printed_orig['f2']}). "
            "The modified CPG is C2 "
            "and the original's velocity jumps at t3, t6 and the knee lock's ends, as Section 3 "
            "says.",
            f"- **S1 of the original gait:** the paper prints {printed_orig['S1']} m (ZMP_y "
            f"outside the sole); gaitlab finds |ZMP_y| <= "
            f"{max(abs(orig.zmp_min), abs(orig.zmp_max)):.4f} m and S1 = {orig.S1:.2g}. "
            "gaitlab takes accelerations in closed form from each trajectory piece; a velocity "
            "jump then changes the ZMP by a step, not the spike that a finite-difference "
            "acceleration across the jump would give (the paper reports an abrupt change in "
            "ZMP_y there, Fig. 23).",
            f"- **ZMP margin of the modified gait:** {margin:.4f} m against the paper's 'at least "
            f"{PRINTED_ZMP_MARGIN} m' (Fig. 13): {margin_gap:.1f} mm "
            f"{'less' if margin_gap > 0 else 'more'}, just before each landing, where the "
            "landing sample is taken with the landing foot still swinging.",
            f"- **Which optimiser is best:** over {n_seeds} seed(s) the lowest median score is "
            f"{best_group[0]} on {best_group[1]} ({medians[best_group]:.1f}), "
            + (
                "which is SaDE on the modified generator, the paper's choice"
                if tuple(best_group) == ("sade", "modified")
                else f"{medians['sade', 'modified'] - medians[best_group]:.1f} below SaDE on the "
                f"modified generator ({medians['sade', 'modified']:.1f})"
            )
            + f". The paper ran SaDE once and compared with no other optimiser; gaitlab's SaDE "
            f"matches or beats that run ({printed_mod['score']}) in {beat} of {len(sade_mod)} "
            f"seeds, and {soonest} reaches a feasible gait soonest (median evaluations).",
            "- **The original generator searched anew** scores "
            f"{printed_orig['score'] - medians['sade', 'original']:.1f} better than the paper's "
            f"original gait (SaDE median {medians['sade', 'original']:.1f} against "
            f"{printed_orig['score']}) because the smooth-acceleration model does not penalise "
            "its velocity jumps through S1; the modified generator has the lower median for "
            + (", ".join(modified_better) if modified_better else "no optimiser")
            + ".",
            "- **Fig. 14's labels:** the paper's text calls strategy 1 the one that uses the best "
            "vector, but in eqs. (27)-(30) that is eq. (29), gaitlab's strategy 3. Median "
            f"probabilities over generations 100-200 of the {n_seeds} SaDE runs on the modified "
            f"generator: p1 = {p_late.p1:.3f} (rand/1), p2 = {p_late.p2:.3f} (rand/2), "
            f"p3 = {p_late.p3:.3f} (eq. 29, with the best vector), p4 = {p_late.p4:.3f} "
            "(eq. 30). The paper: two strategies suppressed after about 60 generations and the "
            "best-involving one above the remaining one from generation 100 on.",
            f"- **Table 4:** gaitlab's R factors differ from the paper's by up to "
            f"{_table4_gap(found):.3f}: the step length and the swing band leave R "
            f"underdetermined. gaitlab's rows land their steps within {ours_error:.3f} mm; the "
            f"paper's own rows land within {paper_error:.3f} mm in gaitlab's model.",
            "- **Table 5:** rule 4 of FLS_hs,support is misprinted (k_41 = k_42 = k_31); the "
            "other consequents differ because eq. (41) is singular here and the paper's solver "
            "('50 training cycles') is not given. gaitlab's consequents reproduce Table 4 to "
            "1e-6; the paper's three other FISs reproduce it to 1e-3 in gaitlab's FIS "
            "(tests/test_mappers.py).",
            "- **Starting and stopping:** "
            + (
                "from rest (R = 0) the first step or the step back to rest lands prematurely; "
                if steps.premature_landing.any()
                else "the first step from rest and the step back to rest land cleanly "
                "(gaitlab.walking.StartStop times each joint's transition there); "
            )
            + "the paper shows neither case. The commanded steps of Figs 28-29 land within "
            f"{walk_error:.3f} mm"
            + (
                " with no premature landing."
                if not inner.premature_landing.any()
                else ", with a premature landing."
            ),
            "",
        ]
    )


def _table5_gap(consequents: np.ndarray) -> float:
    """The largest difference from Table 5, leaving out its misprinted rule 4 of hs_support."""

    gap = np.abs(consequents - PAPER_TABLE5)
    gap[TABLE5_MISPRINT] = 0.0
    return float(gap.max())


def _table4_gap(found: pd.DataFrame) -> float:
    """The largest difference between gaitlab's and the paper's Table 4 entries."""

    paper = dict(zip(np.round(PAPER_TABLE4.step_lengths, 4), PAPER_TABLE4.R, strict=True))
    columns = ["R_hs_support", "R_ks_support", "R_hs_swing", "R_ks_swing"]
    gaps = [
        np.abs(row[columns].to_numpy(dtype=float) - paper[round(row.desired_step_length, 4)]).max()
        for _, row in found.iterrows()
        if round(row.desired_step_length, 4) in paper
    ]
    return float(max(gaps))


def run(plan: ReportPlan, out_dir: Path) -> list[Path]:
    """Run or reuse every part, then write report.md."""
    try:
        return _build(plan)
    finally:
        plan.commands.close()


def _build(plan: ReportPlan) -> list[Path]:
    start = time.perf_counter()
    root = plan.root
    root.mkdir(parents=True, exist_ok=True)
    log.info("building the paper report in %s", root)
    plan.steps = progress.Steps(9, "report", plan.show_progress)
    evaluations = {
        g: part(
            plan,
            f"evaluate_{g}",
            "evaluation.parquet",
            "task=evaluate",
            f"generator={g}",
            "plots=true",
        )
        for g in GENERATORS
    }
    sweep = run_grid(plan)
    analysis = part(
        plan,
        "analyze",
        "ablation.md",
        "task=analyze",
        f"analyze.sweeps=[{sweep}]",
        "analyze.baseline=[sade,modified]",
    )
    lengths = part(plan, "step_lengths", "step_lengths.parquet", "task=step_lengths")
    walk_lengths = part(
        plan,
        "walk_lengths",
        "walk_steps.parquet",
        "task=walk",
        f"walk.mapper_file={lengths / 'mapper.json'}",
        "walk.steps=[0.0,0.05,0.04,0.03,0.02,0.01]",
        "walk.animation=false",
    )
    walk_fis = part(plan, "walk_fis", "walk_steps.parquet", "task=walk", "mapper=fis")
    mappers = part(plan, "mappers", "mappers.md", "task=mappers")
    plan.steps.start("report.md")
    sections = [
        "# gaitlab's reproduction of Yu, Fung and Jing (2014), Sections 6.1-6.7\n",
        "Made by `gaitlab task=report`; every number and figure below was computed by the "
        "commands named in its section. The paper's numbers are as printed.\n",
        gait_section(plan, "modified", evaluations["modified"], sweep),
        gait_section(plan, "original", evaluations["original"], sweep),
        grid_section(plan, analysis),
        table4_section(plan, lengths, walk_lengths),
        table5_section(plan, walk_fis, mappers),
        differences_section(evaluations, sweep, lengths, walk_fis),
    ]
    elapsed = time.perf_counter() - start
    sections.append(f"Report built in {elapsed:.0f} s.\n")
    report = write_atomic(root / "report.md", lambda tmp: tmp.write_text("\n".join(sections)))
    plan.steps.close()
    log.info("report: %s (%.1f s)", report, elapsed)
    return [report]

"""Tests of gaitlab.plots: the paper's gait figures and the optimisation figures are written
as complete PNG files, atomically (no temporary files left behind)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gaitlab.generators.modified import ModifiedCPG
from gaitlab.objective import PaperObjective
from gaitlab.plots import gait_figures, optimization_figures
from gaitlab.plots.gait import GAIT_FIGURES, landing_indices, world_positions
from gaitlab.records import OPTIMIZER_HISTORY, trajectory_frame

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
GAIT_FILES = tuple(GAIT_FIGURES)


@pytest.fixture(scope="module")
def trajectory(robot) -> pd.DataFrame:
    """The paper's modified gait (Section 6.1) over one cycle, as in task=evaluate."""
    generator = ModifiedCPG()
    objective = PaperObjective(robot, generator, dt=0.01)
    X = np.array(generator.paper_params)[None, :]
    return trajectory_frame(objective.simulate(X, np.ones((1, 4))))


def synthetic_history(generations: int = 40, sade: bool = True) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    g = np.arange(generations)
    best = -1160 + 2e4 * np.exp(-g / 4.0)
    rows = {
        "generation": g,
        "evaluations": 30 * (g + 1),
        "best": best,
        "mean": best + 1e5 * np.exp(-g / 6.0) + 5.0,
        "std": np.exp(-g / 6.0) * 1e4,
        "best_feasible": np.where(g >= 20, best, np.nan),
    }
    frame = pd.DataFrame(rows)
    if sade:
        p = rng.dirichlet(np.ones(4), size=generations)
        for j in range(4):
            frame[f"p{j + 1}"] = p[:, j]
            frame[f"CR{j + 1}"] = rng.uniform(0, 1, generations)
            frame[f"F{j + 1}"] = rng.uniform(0, 1, generations)
    else:
        for column in OPTIMIZER_HISTORY:
            frame[column] = np.nan
    return frame


def assert_pngs(paths: list[Path], expected: list[Path]) -> None:
    assert sorted(paths) == sorted(expected)
    for path in expected:
        assert path.is_file(), path
        data = path.read_bytes()
        assert data[:8] == PNG_SIGNATURE, path
        assert len(data) > 5_000, (path, len(data))
        assert data[-8:-4] == b"IEND", path  # complete file


def assert_no_temporaries(directory: Path) -> None:
    leftovers = [
        p.name for p in directory.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"
    ]
    assert leftovers == []


def test_gait_figures(tmp_path, robot, trajectory):
    written = gait_figures(trajectory, robot, tmp_path)
    assert_pngs(written, [tmp_path / f"{name}.png" for name in GAIT_FILES])
    assert_no_temporaries(tmp_path)
    assert len(list(tmp_path.iterdir())) == len(GAIT_FILES)


def test_gait_figures_draws_only_the_named_ones(tmp_path, robot, trajectory):
    names = ["zmp", "stick_figure"]
    written = gait_figures(trajectory, robot, tmp_path, "best_", safety_factor=0.01, names=names)
    assert_pngs(written, [tmp_path / "best_stick_figure.png", tmp_path / "best_zmp.png"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["best_stick_figure.png", "best_zmp.png"]
    with pytest.raises(ValueError, match=r"no gait figure \['knee'\]; the figures: \["):
        gait_figures(trajectory, robot, tmp_path, names=["knee"])


def test_world_frame_steps_forward(robot, trajectory):
    """Support switches at t2 and t5; the figure's support foot advances by one step each
    time, and the hip moves continuously (the paper's gait lands within 0.01 mm)."""
    t = trajectory["t"].to_numpy()
    landings = landing_indices(trajectory)
    np.testing.assert_allclose(t[landings], [0.7, 1.7], atol=1e-9)
    pos = world_positions(trajectory, robot)
    right, left = pos["right_sole"], pos["left_sole"]
    # Each foot stays at one place while it supports, one step (0.05 m) ahead of the other.
    on = trajectory["support"].to_numpy() == "right"
    np.testing.assert_allclose(
        right[on], np.broadcast_to(right[on][0], right[on].shape), atol=1e-12
    )
    np.testing.assert_allclose(
        left[~on & (t > 1)], np.broadcast_to([0.10, 0.0], left[~on & (t > 1)].shape), atol=1e-4
    )
    np.testing.assert_allclose(right[on][0], [0.05, 0.0], atol=1e-4)
    np.testing.assert_allclose(left[0], [0.0, 0.0], atol=1e-12)
    hip_step = np.abs(np.diff(pos["hip"], axis=0)).max()
    assert hip_step < 0.002  # m per 0.01 s sample: no jump at the support switches
    # The trunk stays upright above the hip.
    np.testing.assert_allclose(pos["trunk_top"][:, 0], pos["hip"][:, 0], atol=1e-12)


def test_optimization_figures(tmp_path):
    written = optimization_figures(synthetic_history(), tmp_path)
    assert_pngs(written, [tmp_path / "convergence.png", tmp_path / "strategy_probabilities.png"])
    # Non-SaDE runs (p1..p4 null) get the convergence plot only.
    other = tmp_path / "de"
    written = optimization_figures(synthetic_history(sade=False), other, prefix="de_")
    assert_pngs(written, [other / "de_convergence.png"])
    # A single generation still plots.
    written = optimization_figures(synthetic_history(1), tmp_path, prefix="one_")
    assert (tmp_path / "one_convergence.png").is_file()
    assert_no_temporaries(tmp_path)
    assert_no_temporaries(other)


# -- readable figures, legends and animations ---------------------------------------------


def legend_labels(fig) -> list[list[str]]:
    """The labels of each figure-level legend, in order."""
    return [[t.get_text() for t in legend.get_texts()] for legend in fig.legends]


def test_stick_figure_is_a_sequence_with_a_matching_legend(robot, trajectory):
    from gaitlab.plots.gait import snapshot_indices, stick_figure_plot

    shots = snapshot_indices(trajectory)
    t = trajectory["t"].to_numpy()
    # Every 0.25 s and both landings, without near-repeats.
    np.testing.assert_allclose(t[shots], [0, 0.25, 0.5, 0.7, 1.0, 1.25, 1.5, 1.7], atol=1e-9)
    fig = stick_figure_plot(trajectory, robot)
    assert legend_labels(fig) == [
        ["right leg", "left leg", "support leg (solid)", "swing leg (dashed)", "trunk"]
    ]
    ax = fig.axes[0]
    # Support legs solid, swing legs dashed, one of each per posture (legs and feet).
    styles = [line.get_linestyle() for line in ax.get_lines() if line.get_color() != "k"]
    assert styles.count("-") >= 2 * len(shots) and styles.count("--") == 2 * len(shots)
    # The postures do not overlap: each trunk lies right of the previous posture's feet.
    trunks = [line.get_xdata()[0] for line in ax.get_lines() if line.get_linewidth() == 3.0]
    assert len(trunks) == len(shots) and np.all(np.diff(trunks) > 2 * 0.061)
    labels = [text.get_text() for text in ax.texts]
    assert labels.count("t = 0.70 s\nlanding") == 1 and "t = 1.70 s\nlanding" in labels


def test_landing_figure_dimensions_the_step(robot, trajectory):
    from gaitlab.plots.gait import landing_plot

    fig = landing_plot(trajectory, robot, desired_step=0.05)
    texts = [text.get_text() for text in fig.axes[0].texts]
    assert "step 0.05000 m (desired 0.05 m)" in texts
    assert "right swing leg, t = 0.70 s" in fig.axes[0].get_title()


@pytest.fixture(scope="module")
def animated(tmp_path_factory, robot, trajectory) -> tuple[Path, list[Path]]:
    """Every gait figure with the animation, prefixed ``best_``: their directory and files."""
    out = tmp_path_factory.mktemp("animated")
    return out, gait_figures(trajectory, robot, out, prefix="best_", animation=True)


def test_gait_animation_is_wide_and_one_cycle(animated):
    from PIL import Image

    out, written = animated
    gif = out / "best_gait.gif"
    assert gif in written and (out / "best_landing.png") in written
    with Image.open(gif) as image:
        assert image.width >= 800
        assert image.n_frames == 50  # 2 s cycle at 25 frames a second, in real time
        assert image.info["duration"] == 40


def test_every_written_figure_has_a_note(animated):
    from gaitlab.plots.notes import FIGURE_NOTES, figure_note

    for path in animated[1]:
        assert figure_note(path) == FIGURE_NOTES[path.name.removeprefix("best_")]
    for name in ("walk_steps.png", "walk_swing_height.png", "walk_zmp.png", "walk.gif"):
        assert figure_note(Path("x") / name)
    assert figure_note("modified_best_zmp.png") == FIGURE_NOTES["zmp.png"]
    assert figure_note("unknown.png") is None


@pytest.fixture(scope="module")
def short_walk(robot):
    """A short walk with the FIS fitted on the paper's Table 4: rest, 5 cm, 1.7 cm, rest;
    every joint's transition at the step's start (``start_stop=None``), so that the first
    step from rest lands prematurely and the figures mark it."""
    from gaitlab.mappers import PAPER_TABLE4, FuzzyMapper
    from gaitlab.tasks.walk import _lower_bounds, steps_frame, walk_frame
    from gaitlab.walking import simulate_walk

    generator = ModifiedCPG()
    mapper = FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R)
    commanded = np.array([0.0, 0.05, 0.017, 0.0])
    result = simulate_walk(
        robot, generator, np.array(generator.paper_params), commanded, mapper, 0.01, 1e-3, None
    )
    lower = _lower_bounds(commanded)
    return walk_frame(result), steps_frame(result, lower), lower


def test_walk_steps_error_panel_fits_the_errors(short_walk):
    from gaitlab.plots.walk import achieved_steps_plot

    walk, steps, _ = short_walk
    fig = achieved_steps_plot(walk, steps)
    bottom = fig.axes[1]
    error = np.abs(steps["step_error"].to_numpy()) * 1000
    lo, hi = bottom.get_ylim()
    assert error.max() < hi <= max(1.3 * error.max(), 0.005) + 1e-12 and lo == -hi
    # The last landing's marker is inside the x range (not clipped at the edge).
    assert bottom.get_xlim()[1] > steps["end"].max()


def test_swing_height_marks_and_legend(short_walk):
    from gaitlab.plots.walk import swing_height_plot

    walk, steps, lower = short_walk
    assert steps["premature_landing"].any()  # without StartStop the first step dips
    fig = swing_height_plot(walk, steps, lower)
    labels = legend_labels(fig)[0]
    for label in (
        "swing foot height",
        "Table 3 band",
        "Table 3 lower bound",
        "step with a premature landing",
        "lowest point before landing",
        "landing",
    ):
        assert label in labels
    hatched = [p for p in fig.axes[0].patches if p.get_hatch() == "//"]
    assert len(hatched) == int(steps["premature_landing"].sum())
    assert all(p.get_facecolor()[3] == 0 for p in hatched)  # hatch only: no brown overlap


def test_r_factors_legends_by_factor_and_source():
    from gaitlab.mappers import PAPER_TABLE4, FuzzyMapper
    from gaitlab.plots.walk import r_factors_plot

    table = pd.DataFrame(
        {"desired_step_length": PAPER_TABLE4.step_lengths}
        | {f"R_{n}": PAPER_TABLE4.R[:, j] for j, n in enumerate(R_NAMES)}
    )
    fis = FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R)
    fig = r_factors_plot(table, fis)
    assert legend_labels(fig) == [
        ["$R_{hs,support}$", "$R_{ks,support}$", "$R_{hs,swing}$", "$R_{ks,swing}$"],
        ["gaitlab", "paper Table 4", "fis fit"],
    ]
    # The FIS's negative R_hs,swing between 0 and 1 cm is shown, with its value.
    notes = [text.get_text() for text in fig.axes[0].texts]
    assert len(notes) == 1 and notes[0].startswith("-0.028 at 0.3")


R_NAMES = ("hs_support", "ks_support", "hs_swing", "ks_swing")


# -- captions computed from the figure's data ---------------------------------------------


def paper_trajectory(robot, generator_class) -> pd.DataFrame:
    generator = generator_class()
    objective = PaperObjective(robot, generator, dt=0.01)
    X = np.array(generator.paper_params)[None, :]
    return trajectory_frame(objective.simulate(X, np.ones((1, 4))))


def caption_numbers(text: str) -> list[float]:
    import re

    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+", text)]


@pytest.mark.parametrize("generator", ["modified", "original"])
def test_gait_captions_are_the_figures_own_numbers(robot, generator):
    """The landing caption quotes the step and sole height that its figure dimensions, for
    each generator's own gait (not the modified gait's step for the original's Fig. 17)."""
    from gaitlab.generators.original import OriginalGAOFSF
    from gaitlab.plots.gait import landing_plot
    from gaitlab.plots.notes import FIGURE_NOTES, gait_figure_numbers

    trajectory = paper_trajectory(
        robot, {"modified": ModifiedCPG, "original": OriginalGAOFSF}[generator]
    )
    caption = gait_figure_numbers("original_best_landing.png", trajectory)
    texts = [text.get_text() for text in landing_plot(trajectory, robot).axes[0].texts]
    step = next(float(t.split()[1]) for t in texts if t.startswith("step "))
    sole = next(float(t.split()[2]) for t in texts if " sole " in t)
    t_landing, caption_step, caption_sole = caption_numbers(caption)
    assert (caption_step, caption_sole) == (step, sole)
    k = landing_indices(trajectory)[0]
    assert t_landing == round(trajectory["t"].iloc[k], 2)
    assert caption_step == round(trajectory["swing_foot_y"].iloc[k], 5)
    zmp_caption = gait_figure_numbers("zmp.png", trajectory)
    peak = np.abs(trajectory["zmp_y"].to_numpy()).max()
    assert caption_numbers(zmp_caption)[0] == round(peak, 4)
    # The notes themselves quote no gait's numbers.
    for name in ("landing.png", "swing_foot_height.png", "walk_swing_height.png"):
        assert not caption_numbers(FIGURE_NOTES[name])


def test_walk_captions_are_the_walks_own_numbers(short_walk):
    """Figs 25 / 29's caption says how low the swing sole came and which steps landed
    prematurely in this walk (the dip it quoted belonged to another walk)."""
    from gaitlab.plots.notes import walk_figure_numbers

    walk, steps, _ = short_walk
    caption = walk_figure_numbers("walk_swing_height.png", walk, steps)
    lowest, t_lowest = caption_numbers(caption)[:2]
    z = walk["swing_foot_z"].to_numpy() * 1000
    assert lowest == round(z.min(), 3) and t_lowest == round(walk["t"].iloc[z.argmin()], 2)
    bad = steps.loc[steps["premature_landing"], "step"].tolist()
    assert bad and caption.endswith(
        "premature landing in step(s) " + ", ".join(map(str, bad)) + "."
    )
    error = walk_figure_numbers("walk_steps.png", walk, steps)
    largest = np.abs(steps["achieved_step"] - steps["commanded_step"]).max() * 1000
    assert abs(caption_numbers(error)[0]) == round(largest, 4)


@pytest.mark.parametrize("joint", ["hs", "ks"])
def test_phase_portraits_show_both_legs(trajectory, joint):
    """Where the two loops coincide, the left leg's samples (dots) are drawn over the right
    leg's broad line, so neither hides the other."""
    from gaitlab.plots.gait import phase_portrait_plot

    ax = phase_portrait_plot(trajectory, joint).axes[0]
    right, left = (
        next(line for line in ax.get_lines() if line.get_label().startswith(side))
        for side in ("right", "left")
    )
    np.testing.assert_array_equal(right.get_xdata()[:-1], trajectory[f"theta_r{joint}"])
    np.testing.assert_array_equal(left.get_ydata()[:-1], trajectory[f"omega_l{joint}"])
    assert left.get_zorder() > right.get_zorder()
    assert left.get_linestyle() == "None" and left.get_marker() == "o"
    assert right.get_linewidth() > 2 * left.get_markersize() / 2 and right.get_alpha() < 1


def synthetic_simulation(samples: int = 200) -> pd.DataFrame:
    """Columns of simulation.parquet that the MuJoCo figures draw (no MuJoCo needed)."""
    t = np.linspace(0.0, 2.0, samples)
    forward = 0.025 * t
    return pd.DataFrame(
        {
            "t": t,
            "base_x": forward,
            "base_z": -0.107 + 0.002 * np.sin(2 * np.pi * t),
            "base_pitch": 0.01 * np.sin(2 * np.pi * t),
            "cop_x": forward + 0.001,
            "model_zmp_x": forward,
            "sole_x_right": forward - 0.02,
            "sole_x_left": forward + 0.02,
        }
    )


def test_simulation_base_shows_hip_height_and_cop_under_zmp():
    """The hip's height is its height above the floor (base_z + the MJCF's hip height), the
    legend names what it lists, and the model's ZMP is drawn over the simulated CoP."""
    from gaitlab.plots.simulation import base_plot, cop_plot

    frame = synthetic_simulation()
    landings = np.array([0.7, 1.7])
    fig = base_plot(frame, landings, hip_height=0.3)
    height = fig.axes[1].get_lines()[0].get_ydata()
    np.testing.assert_allclose(height, frame["base_z"] + 0.3)
    assert fig.axes[1].get_ylabel() == "hip height z (m)"
    assert legend_labels(fig) == [["landing"]]
    top = cop_plot(frame, landings).axes[0]
    lines = {line.get_label(): line for line in top.get_lines()}
    zmp = lines["model ZMP (eq. 1) on the simulated foot"]
    cop = lines["simulated centre of pressure"]
    assert zmp.get_zorder() > cop.get_zorder() and zmp.get_linewidth() < cop.get_linewidth()


def test_forward_is_the_papers_y_in_every_figure(robot, trajectory, short_walk, tmp_path):
    """One name for the walking direction: the paper's y, in the kinematics figures, the
    walk and the MuJoCo ones, and in the titles of the MuJoCo animation."""
    from gaitlab.plots.gait import landing_plot, stick_figure_plot
    from gaitlab.plots.simulation import base_plot, cop_plot, simulation_animation
    from gaitlab.plots.walk import achieved_steps_plot

    frame = synthetic_simulation(40).assign(support=["right"] * 20 + ["left"] * 20)
    for j in ("rhs", "rks", "ras", "lhs", "lks", "las"):
        frame[f"q_{j}"] = 0.1
    figures = [
        stick_figure_plot(trajectory, robot),
        landing_plot(trajectory, robot),
        achieved_steps_plot(*short_walk[:2]),
        base_plot(frame, np.array([0.7]), 0.3),
        cop_plot(frame, np.array([0.7])),
        simulation_animation(frame, robot, tmp_path / "simulation.gif", hip_height=0.3),
    ]
    labels = [
        label
        for fig in figures
        for ax in fig.axes
        for label in (ax.get_xlabel(), ax.get_ylabel(), ax.get_title())
    ]
    forward = [label for label in labels if "forward" in label or label.startswith("hip y")]
    assert len(forward) == 6, forward
    assert all("y (" in label and "the paper's frame" in label for label in forward), forward
    assert "hip y = " in figures[-1].axes[0].get_title()
    assert not [label for label in labels if " x (" in label or "hip x" in label]


# -- convergence: the end of the runs visible, benchmarks on a log scale ------------------


def test_run_convergence_shows_the_end_on_a_log_gap_axis():
    """Below the full run, every score's gap to the run's best on a log axis: the last
    generations' improvements (here 1e-3 and less) are visible where a linear or symlog
    axis spanning 1e4 flattens them."""
    from gaitlab.plots.optimization import convergence_plot

    history = synthetic_history(60)
    fig = convergence_plot(history)
    top, bottom = fig.axes
    assert bottom.get_yscale() == "log"
    best = history["best"].to_numpy()
    gap_line = bottom.get_lines()[-1]
    floor = bottom.get_ylim()[0]
    np.testing.assert_allclose(gap_line.get_ydata(), np.maximum(best - best.min(), floor))
    late = gap_line.get_ydata()[-10:-1]
    assert floor < late.min() < 1e-2 and np.all(np.diff(late) < 0)  # still visibly falling
    assert f"{best.min():.2f}" in bottom.get_title()


def sweep_history(groups: int, benchmark: bool = False, runs: int = 3) -> pd.DataFrame:
    rng = np.random.default_rng(1)
    rows = []
    for k in range(groups):
        for seed in range(runs):
            evaluations = 30 * np.arange(1, 101)
            error = 10.0 * np.exp(-evaluations / (300 + 40 * k + 10 * seed))
            best = error if benchmark else -1180 + 1e4 * error + rng.uniform(0, 1e-3)
            rows.append(
                pd.DataFrame(
                    {
                        "key": f"g{k}s{seed}",
                        "optimizer": f"opt{k:02d}",
                        "generator": "none" if benchmark else "modified",
                        "evaluations": evaluations,
                        "best": np.minimum.accumulate(best),
                    }
                )
            )
    return pd.concat(rows, ignore_index=True)


def test_sweep_convergence_gap_panel_and_benchmark_log_scale():
    from gaitlab.plots.analysis import convergence_plot, is_benchmark, palette

    by = ["optimizer", "generator"]
    gait = sweep_history(2)
    fig = convergence_plot(gait, by, palette(gait, by), is_benchmark(gait))
    top, bottom = fig.axes
    assert bottom.get_yscale() == "log" and "Figs 5 / 15" in top.get_title()
    medians = [line.get_ydata() for line in bottom.get_lines()]
    assert all(np.all(m >= bottom.get_ylim()[0]) for m in medians)
    final = gait[gait["evaluations"] == gait["evaluations"].max()]
    by_group = final.groupby("optimizer")["best"]
    expected = by_group.median().to_numpy() - by_group.quantile(0.25).min()
    np.testing.assert_allclose([m[-1] for m in medians], expected)
    assert expected[1] / expected[0] > 1.5  # the groups' ends apart on the log axis
    # A benchmark sweep: one log axis of the error, errors below 1 kept apart from 0.
    bench = sweep_history(2, benchmark=True)
    assert is_benchmark(bench) and not is_benchmark(gait)
    fig = convergence_plot(bench, by, palette(bench, by), True)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log" and "paper" not in ax.get_title()
    assert ax.get_title().startswith("Error to the optimum")
    ends = sorted(line.get_ydata()[-1] for line in ax.get_lines())
    assert ends[0] < ends[1] / 1.5 < 1e-2 and ax.get_ylim()[0] < ends[0]


def test_many_groups_get_distinct_colours_and_styles():
    from matplotlib.colors import to_rgba

    from gaitlab.plots.analysis import convergence_plot, palette

    by = ["optimizer", "generator"]
    history = sweep_history(13, benchmark=True, runs=1)
    colours = palette(history, by)
    assert len({to_rgba(c) for c in colours.values()}) == 13
    ax = convergence_plot(history, by, colours, True).axes[0]
    looks = {(to_rgba(line.get_color()), line.get_linestyle()) for line in ax.get_lines()}
    assert len(looks) == 13


def test_benchmark_score_boxes_have_no_f1_panel():
    from gaitlab.plots.analysis import score_boxes_plot

    runs = pd.DataFrame(
        {
            "optimizer": ["de", "de", "sade", "sade"],
            "generator": "none",
            "status": "complete",
            "score": [3e-17, 6e-18, 1e-18, 6e-20],
            "f1": np.nan,
            "feasible": True,
        }
    )
    by = ["optimizer", "generator"]
    (ax,) = score_boxes_plot(runs, by, benchmark=True).axes
    assert ax.get_yscale() == "log" and ax.get_ylabel().startswith("error")
    assert [a.get_ylabel() for a in score_boxes_plot(runs, by).axes][1] == "f1 [m/s]"

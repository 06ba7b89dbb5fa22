"""The peer harness of ``python -m gaitlab.bench --peers`` (gaitlab.peers): a peer's run is
judged by gaitlab's rule on its first evaluations, and its comparisons are Holm-adjusted
Mann-Whitney tests with a verdict."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from gaitlab.analysis import holm
from gaitlab.best_known import BEST_KNOWN
from gaitlab.components import load_robot
from gaitlab.generators import ModifiedCPG
from gaitlab.objective import PaperObjective
from gaitlab.peers import (
    PEERS,
    BudgetedObjective,
    block_tables,
    peer_comparisons,
    run_peer,
    verdict,
)


@pytest.fixture(scope="module")
def objective() -> PaperObjective:
    return PaperObjective(load_robot("kondo_khr3hv"), ModifiedCPG(), dt=0.01)


class Recorded:
    """The objective with every evaluated row and its terms kept, in order."""

    def __init__(self, objective: PaperObjective) -> None:
        self.objective, self.rows, self.scores, self.feasible = objective, [], [], []
        self.lower, self.upper, self.generator = (
            objective.lower,
            objective.upper,
            objective.generator,
        )

    def evaluate(self, X: np.ndarray) -> dict[str, np.ndarray]:
        terms = self.objective.evaluate(X)
        self.rows += list(X)
        self.scores += list(terms["score"])
        self.feasible += list(terms["feasible"])
        return terms


# seed 1 from the published gait: its best-scoring gait is infeasible, a feasible one found
@pytest.mark.parametrize(("start", "seed"), [("random", 3), ("published", 1)])
def test_pycma_at_a_tiny_budget_reports_by_gaitlabs_rule(objective, start, seed) -> None:
    pycma = next(p for p in PEERS if p.name == "pycma")
    recorded = Recorded(objective)
    row = run_peer(pycma, recorded, seed=seed, start=start, budget=200)
    assert row["evaluations"] == 200 and row["optimizer"] == "pycma" and row["start"] == start
    scores = np.array(recorded.scores[:200])
    feasible = np.array(recorded.feasible[:200], dtype=bool)
    X = np.array(recorded.rows[:200])
    assert np.all(np.abs(X) <= 1)  # in the box [-1, 1]^11
    assert np.isfinite(row["score"]) and row["feasible"] == bool(feasible.any())
    # the rule on the first 200 evaluations (lambda = 11: the last batch overshoots): the
    # best feasible score, else the best score
    expected = scores[feasible].min() if feasible.any() else scores.min()
    assert row["score"] == expected and row["best_score"] == scores.min()
    if start == "published":
        assert row["feasible"] and row["score"] > row["best_score"]


def test_evaluations_past_the_budget_are_scored_but_not_observed(objective) -> None:
    f = BudgetedObjective(objective, budget=5)
    X = np.random.default_rng(0).uniform(-1, 1, (8, 11))
    scores = f(X)
    assert scores.shape == (8,) and f.left == 0 and f.seen.evaluations == 5
    assert f.seen.best_score == objective.evaluate(X[:5])["score"].min()
    f(X[5:])
    assert f.seen.evaluations == 5


def test_peer_comparisons_are_holm_adjusted_mann_whitney_with_verdicts() -> None:
    ours = np.arange(10.0)
    scores = {
        "ours": ours,
        "worse peer": ours + 20.0,  # every run above ours: exact p = 2 / C(20, 10)
        "same peer": ours + 0.5,  # interleaved: no difference
        "better peer": ours - 20.0,
    }
    runs = pd.DataFrame(
        [
            {"optimizer": name, "status": "complete", "score": s}
            for name, values in scores.items()
            for s in values
        ]
    )
    peers = ["worse peer", "same peer", "better peer"]
    frame = peer_comparisons(runs, "ours", peers)
    raw = [stats.mannwhitneyu(scores[p], ours, method="exact").pvalue for p in peers]
    assert frame["p"].to_numpy() == pytest.approx(raw)
    assert raw[0] == pytest.approx(2 / 184756)
    assert frame["p_holm"].to_numpy() == pytest.approx(holm(raw))
    # Holm by hand: sorted p_(1) = p_(2) = 2 / C(20, 10) times 3 and 2, then monotone
    assert frame.loc["worse peer", "p_holm"] == pytest.approx(3 * 2 / 184756)
    assert list(frame["verdict"]) == ["better", "tied", "worse"]
    assert verdict(0.049, -2.0, -1.0) == "better" and verdict(0.05, -2.0, -1.0) == "tied"


def test_block_tables_rank_the_optimisers_and_give_every_verdict() -> None:
    rng = np.random.default_rng(0)
    centres = {"ours": -1192.0, "close peer": -1191.9, "far peer": -1150.0}
    runs = pd.DataFrame(
        [
            {
                "optimizer": name,
                "status": "complete",
                "score": centre + rng.normal(0, 0.5),
                "feasible": name != "far peer" or seed < 3,
                "evaluations": 6030,
                "cpu_s": np.nan if name == "ours" else 1.25,
            }
            for name, centre in centres.items()
            for seed in range(10)
        ]
    )
    text = block_tables(runs, ["ours"], ["close peer", "far peer"], 0.01)
    lines = text.splitlines()
    labels = {"ours": "**ours** (gaitlab)", "close peer": "close peer", "far peer": "far peer"}
    order = runs.groupby("optimizer")["score"].median().sort_values().index
    table = [line for line in lines if line.count(" | ") == 5 and "median [IQR]" not in line]
    assert [line.split(" | ")[0][2:] for line in table] == [labels[n] for n in order]
    far = next(line for line in table if line.startswith("| far peer"))
    assert "| 3/10 |" in far and far.endswith("| 6,030 | 1.2 |")
    rows = {line.split(" | ")[0][2:]: line for line in table}
    ours = runs.loc[runs["optimizer"] == "ours", "score"]
    assert f"| {ours.median() - BEST_KNOWN[0.01].score:.2f} |" in rows[labels["ours"]]
    comparison = {line.split(" | ")[0][2:]: line for line in lines if "Holm" in line}
    assert comparison["far peer"].split(" | ")[1].startswith("better (p = 1.1e-05")
    assert comparison["close peer"].split(" | ")[1].startswith("tied")

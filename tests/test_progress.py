"""gaitlab.progress: a tqdm bar on a terminal only, plain lines otherwise, nothing when off."""

from __future__ import annotations

import io
import sys

from gaitlab import progress


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_bar_only_on_a_terminal(monkeypatch):
    monkeypatch.setattr(sys, "stdout", io.StringIO())
    assert progress.bar(10, "sade", True) is None  # a pipe or a log file: plain lines
    terminal = FakeTerminal()
    monkeypatch.setattr(sys, "stdout", terminal)
    assert progress.bar(10, "sade", False) is None  # progress=false
    bar = progress.bar(10, "sade", True, unit="gen")
    assert bar is not None
    bar.update(10)
    bar.close()
    assert "sade: 100%" in terminal.getvalue() and "10/10" in terminal.getvalue()


def test_steps_as_plain_lines_or_a_bar(monkeypatch, capsys):
    with progress.Steps(2, "report", True) as steps:
        steps.start("grid")
        steps.start("analyze")
    assert capsys.readouterr().out == "report: grid\nreport: analyze\n"
    with progress.Steps(2, "report", False) as steps:
        steps.start("grid")
    assert capsys.readouterr().out == ""
    terminal = FakeTerminal()
    monkeypatch.setattr(sys, "stdout", terminal)
    with progress.Steps(2, "walk", True) as steps:
        steps.start("simulating")
        steps.start("figures")
    assert "walk: figures" in terminal.getvalue() and "2/2" in terminal.getvalue()

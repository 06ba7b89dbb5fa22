"""Config-key help: schema metadata, docstring Parameters sections and task=config."""

from __future__ import annotations

import dataclasses
import inspect

from gaitlab.config import GROUPS
from gaitlab.docs import docstring_parameters, parameter_help
from gaitlab.objective import PaperObjective
from gaitlab.robot import PlanarBiped
from gaitlab.schema import GaitlabConfig


def test_docstring_parameters_numpy_style():
    doc = """Summary.

    Parameters
    ----------
    a, b : float
        Two at once. More text.
    c:
        One, e.g. this
        over two lines.

    Returns
    -------
    x:
        Not a parameter.
    """
    assert docstring_parameters(doc) == {
        "a": "Two at once.",
        "b": "Two at once.",
        "c": "One, e.g. this over two lines.",
    }


def test_a_section_of_one_parameter_keeps_its_description():
    doc = """Summary.

    Parameters
    ----------
    spread:
        Standard deviation of the sample, as a fraction of the box.
    """
    assert docstring_parameters(doc) == {
        "spread": "Standard deviation of the sample, as a fraction of the box."
    }


def test_every_config_key_has_help():
    def walk(schema: type, prefix: str = "") -> None:
        for f in dataclasses.fields(schema):
            assert f.metadata.get("help"), f"{prefix}{f.name} has no help"
            default = getattr(schema(), f.name)
            if dataclasses.is_dataclass(default):
                walk(type(default), f"{f.name}.")

    walk(GaitlabConfig)
    classes = [PaperObjective, PlanarBiped]
    classes += [  # gaitlab's own components (plug-ins document theirs as they like)
        entry.obj
        for registry in GROUPS.values()
        for entry in registry.entries()
        if entry.obj.__module__.startswith("gaitlab.")
    ]
    supplied = {"robot", "generator", "dt"}  # passed to the objective by the tasks
    for cls in classes:
        helps = parameter_help(cls)
        names = list(inspect.signature(cls.__init__).parameters)[1:]
        missing = [n for n in names if not helps.get(n) and n not in supplied]
        assert not missing, (cls.__qualname__, missing)


def test_task_config_lists_sade(run_cli, tmp_path):
    proc = run_cli(tmp_path, "task=config", "optimizer=sade")
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "optimizer: gaitlab.optim.sade.SaDE" in out
    line = next(x for x in out.splitlines() if x.strip().startswith("optimizer.learning_period"))
    assert line.split()[1:3] == ["int", "5"] and "eq. 33" in line
    assert "(undocumented)" not in out
    assert any(x.split()[:1] == ["step_length"] for x in out.splitlines())

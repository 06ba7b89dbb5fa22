"""One-line help for every config key: from the schema's field metadata and from the
components' numpy-style docstrings.

* ``field_help(dataclass)``: ``{field: help}`` from ``dataclasses.field(metadata={"help":
  ...})`` (``gaitlab.schema``).
* ``parameter_help(cls)``: ``{parameter: first sentence}`` from the ``Parameters`` section of
  the docstrings of ``cls`` and its bases (the class docstring, then ``__init__``'s), in the
  numpy style used throughout gaitlab::

      Parameters
      ----------
      step_scale:
          Step length (m) that maps to D = 1. Default 0.05 m.
      lower, upper : float
          One entry may name several parameters.

* ``key_rows(cls, values)``: (key, type, default, help) rows of a component's ``__init__``.

It imports nothing of gaitlab's, so any layer may use it.
"""

from __future__ import annotations

import dataclasses
import inspect
import re
import textwrap
from collections.abc import Mapping
from typing import Any

_SECTION = re.compile(r"^\s*Parameters\s*\n\s*-{3,}\s*\n", re.M)
_HEADING = re.compile(r"^\s*\S[^\n]*\n\s*-{3,}\s*$", re.M)


def first_sentence(text: str) -> str:
    """The first sentence of ``text`` on one line (up to '. ' or the end)."""
    flat = " ".join(text.split())
    match = re.search(r"(?<!e\.g)(?<!i\.e)(?<!eq)(?<!eqs)\.(\s|$)", flat)
    return flat[: match.start() + 1] if match else flat


def _parameters_section(doc: str) -> str:
    match = _SECTION.search(doc)
    if not match:
        return ""
    rest = doc[match.end() :]
    following = _HEADING.search(rest)
    return rest[: following.start()] if following else rest


def docstring_parameters(doc: str | None) -> dict[str, str]:
    """``{name: description}`` of a numpy-style ``Parameters`` section (empty if none)."""
    # dedent, not cleandoc: cleandoc takes the first line apart, so a section of one
    # parameter would lose its description's indent and read it as a name
    section = textwrap.dedent(_parameters_section(inspect.cleandoc(doc or "")))
    out: dict[str, str] = {}
    names: list[str] = []
    lines: list[str] = []

    def flush() -> None:
        for name in names:
            out.setdefault(name, first_sentence(" ".join(lines)))

    for line in section.splitlines():
        if line and not line[0].isspace():
            flush()
            head = line.split(":", 1)[0] if ":" in line else line
            names = [n.strip() for n in head.split(",") if n.strip().isidentifier()]
            lines = []
        elif line.strip():
            lines.append(line.strip())
    flush()
    return out


def parameter_help(cls: type) -> dict[str, str]:
    """Help per ``__init__`` parameter of ``cls`` from its and its bases' docstrings."""
    out: dict[str, str] = {}
    for klass in inspect.getmro(cls):
        for doc in (klass.__doc__, getattr(klass.__dict__.get("__init__"), "__doc__", None)):
            for name, text in docstring_parameters(doc).items():
                out.setdefault(name, text)
    return out


def field_help(schema: type) -> dict[str, str]:
    """``{field: help}`` of a dataclass from each field's ``metadata["help"]``."""
    return {f.name: f.metadata.get("help", "") for f in dataclasses.fields(schema)}


def type_name(annotation: Any) -> str:
    """A short readable name of a type annotation."""
    if annotation is inspect.Parameter.empty:
        return "any"
    if isinstance(annotation, str):
        return annotation
    if isinstance(annotation, type):
        return annotation.__name__
    return str(annotation).replace("typing.", "")


def key_rows(cls: type, values: Mapping[str, Any] | None = None) -> list[tuple[str, str, str, str]]:
    """(key, type, default, help) for each ``__init__`` parameter of ``cls``; ``values``
    (e.g. the composed config) replaces a default with the value in force."""
    helps = parameter_help(cls)
    rows = []
    for name, param in list(inspect.signature(cls.__init__).parameters.items())[1:]:
        if param.kind in (param.VAR_POSITIONAL, param.VAR_KEYWORD):
            continue
        value = param.default if values is None or name not in values else values[name]
        default = "required" if value is inspect.Parameter.empty else repr(value)
        rows.append((name, type_name(param.annotation), default, helps.get(name, "")))
    return rows

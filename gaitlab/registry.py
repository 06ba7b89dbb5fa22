"""A small registry of named components, extended by installed packages through entry points.

gaitlab keeps one registry per kind of component (robot models, trajectory generators,
optimisers, step-length mappers, objectives). Built-in components register themselves with the
``register`` decorator; any installed distribution can add more by declaring an entry point
in the registry's group (``gaitlab.robots``, ``gaitlab.generators``, ``gaitlab.optimizers``,
``gaitlab.mappers``, ``gaitlab.objectives``). Entry points are loaded lazily, the first time
a registry is read. A config file's ``_target_`` may only name a registered component
(``gaitlab.components.check_targets``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cache
from importlib.metadata import EntryPoints, entry_points
from typing import Generic, TypeVar

T = TypeVar("T")


@cache
def installed_entry_points() -> EntryPoints:
    """Every installed distribution's entry points, read once per process: each
    ``entry_points(group=...)`` reads every distribution's metadata again (about 7 ms a
    group here), and the registries read five groups."""
    return entry_points()


class UnknownComponentError(LookupError):
    """Raised when a name is not in a registry; the message lists what is available."""


@dataclass(frozen=True)
class Entry(Generic[T]):
    """One registered component: its name, the object and where it came from."""

    name: str
    obj: T
    origin: str


class Registry(Generic[T]):
    """Named components of one kind, built-in or discovered through an entry-point group."""

    def __init__(self, kind: str, group: str) -> None:
        self.kind = kind
        self.group = group
        self._entries: dict[str, Entry[T]] = {}
        self._discovered = False

    def register(self, name: str, *, origin: str = "gaitlab") -> Callable[[T], T]:
        """Decorator that adds ``obj`` under ``name``; the object is returned unchanged."""

        def add(obj: T) -> T:
            self._add(name, obj, origin)
            return obj

        return add

    def _add(self, name: str, obj: T, origin: str) -> None:
        known = self._entries.get(name)
        if known is not None and known.obj is not obj:
            raise ValueError(f"{self.kind} {name!r} is registered twice ({known.origin}, {origin})")
        self._entries[name] = Entry(name, obj, origin)

    def _discover(self) -> None:
        if self._discovered:
            return
        self._discovered = True
        for ep in installed_entry_points().select(group=self.group):
            dist = f"{ep.dist.name} {ep.dist.version}" if ep.dist is not None else "unknown"
            obj = ep.load()
            if ep.name not in self._entries:
                self._add(ep.name, obj, f"{dist} (entry point {self.group})")

    def get(self, name: str) -> T:
        """The component registered as ``name``; an unknown name lists the available ones."""
        self._discover()
        try:
            return self._entries[name].obj
        except KeyError:
            raise UnknownComponentError(
                f"unknown {self.kind} {name!r}; available: {', '.join(self.names())}"
            ) from None

    def names(self) -> list[str]:
        """Sorted names of every registered component."""
        self._discover()
        return sorted(self._entries)

    def entries(self) -> Iterator[Entry[T]]:
        """Every entry, sorted by name."""
        self._discover()
        for name in sorted(self._entries):
            yield self._entries[name]

    def name_of(self, obj: object) -> str:
        """The name under which ``obj`` (or the class of ``obj``) is registered."""
        self._discover()
        for entry in self._entries.values():
            if entry.obj is obj or entry.obj is type(obj):
                return entry.name
        raise UnknownComponentError(f"{obj!r} is not a registered {self.kind}")

    def __contains__(self, name: object) -> bool:
        self._discover()
        return name in self._entries


robots: Registry = Registry("robot model", "gaitlab.robots")
generators: Registry = Registry("generator", "gaitlab.generators")
optimizers: Registry = Registry("optimizer", "gaitlab.optimizers")
mappers: Registry = Registry("mapper", "gaitlab.mappers")
objectives: Registry = Registry("objective", "gaitlab.objectives")

ALL: dict[str, Registry] = {
    "robots": robots,
    "generators": generators,
    "optimizers": optimizers,
    "mappers": mappers,
    "objectives": objectives,
}

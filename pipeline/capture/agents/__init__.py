"""The other agents the robot watches (`python -m pipeline observe`), found by name.

Each module of this package is one agent: its params section's dataclass (``observe.<name>``
in params.yaml), its simulation and ``AGENT``, an ``Agent`` saying how the observe stage
validates, plans, steps, draws and describes it. The registry is every module's ``AGENT``,
in the order of their random streams (``stream``: the agent's generator is
``default_rng([observe.seed, stream])``, fixed per agent, so adding an agent changes no
other agent's draws). A new agent: one module here, and its section and name in params.yaml
(``observe.agents``).
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from functools import cache
from typing import Callable, Protocol

from pipeline.errors import ParamError


class Actor(Protocol):
    """A running demonstration: the physics (or kinematics) of the other agent."""

    asked: list  # the notes the plan asks for: [(press start s, note, key, press pose)], or []
    time: float  # s since the start (physics steps / physics rate)

    def command(self, t: float) -> None: ...

    def step(self) -> list: ...  # one physics step: the MIDI events it caused

    def view_state(self) -> tuple[list[float], list[float]]: ...  # (the figure's state, the keys m)

    def sounding(self) -> list[int]: ...

    def close(self) -> None: ...


class Agent:
    """An observed agent as the observe stage sees it; each agent module subclasses it.

    ``cfg`` is the agent's own params section (an instance of ``config``); ``reference`` the
    dict ``load_reference`` of every agent filled from the babbling recording (with its
    ``path`` and ``sha256``)."""

    name: str  # the file name (<name>.mcap), the params section (observe.<name>), the rows' key
    stream: int  # its random stream (see the module docstring)
    config: type  # the dataclass of observe.<name>
    label: str  # its row in the accuracy summary
    urdf = None  # the model whose hand is tracked (its glove's centre: the hand point)

    def validate(self, cfg, key: str, source: str) -> None:
        """ParamError naming ``key``.<field> for a bad value of the section."""

    def duration(self, cfg) -> float:
        raise NotImplementedError

    def load_reference(self, cfg, babble, babbling, source: str) -> dict:
        """What the agent needs from the robot's babbling recording (empty: nothing)."""
        return {}

    def log_reference(self, reference: dict, babbling, log) -> None:
        pass

    def make(self, scene, cfg, rng, reference: dict | None) -> Actor:
        raise NotImplementedError

    def figure(self, cfg) -> Callable:
        """client -> the agent's body in a render client (observer.Figure)."""
        raise NotImplementedError

    def model(self, cfg) -> dict:
        """The agent's model, for the recording's metadata."""
        raise NotImplementedError

    def demonstration(self, cfg, actor: Actor, reference: dict | None, times) -> dict:
        """What was demonstrated, for the recording's metadata (``times``: the samples', s)."""
        raise NotImplementedError

    def log_capture(self, stats, log) -> None:
        pass


def require_vector(key: str, value, n: int, source: str) -> None:
    """ParamError unless ``value`` is ``n`` finite numbers."""
    if not (len(value) == n and all(math.isfinite(v) for v in value)):
        raise ParamError(key, f"expected {n} finite numbers, got {list(value)}", source)


def discover() -> frozenset[str]:
    """The agents' names, without importing them (what the evaluation's tables check against)."""
    return frozenset(m.name for m in pkgutil.iter_modules(__path__))


@cache
def registry() -> dict[str, Agent]:
    """name -> Agent, every module of this package, in stream order."""
    found = [importlib.import_module(f"{__name__}.{name}").AGENT for name in sorted(discover())]
    streams = [a.stream for a in found]
    if len(set(streams)) != len(streams):
        raise RuntimeError(f"two observed agents share a random stream: {streams}")
    return {a.name: a for a in sorted(found, key=lambda a: a.stream)}


def names() -> tuple[str, ...]:
    return tuple(registry())


def check_name(name: str, source: str = "params.yaml", key: str = "observe.agents") -> None:
    """A ParamError naming ``key`` and the known agents unless ``name`` is one (no import)."""
    if name not in discover():
        raise ParamError(key, f"unknown agent {name!r}; expected one of {sorted(discover())}", source)


def get(name: str, source: str = "params.yaml", key: str = "observe.agents") -> Agent:
    """The agent called ``name``; a ParamError naming ``key`` and the known agents otherwise."""
    found = registry()
    if name not in found:
        raise ParamError(key, f"unknown agent {name!r}; expected one of {list(found)}", source)
    return found[name]

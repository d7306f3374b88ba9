"""What the controllers share: the gains base class, the bookkeeping,
and the Drake system that runs a controller core at its own rate.

A controller *core* (:class:`~footfall.sim.lqr.PlanLQR`) has
``solve(t, q, v) -> u`` [N m], a ``last`` dict (``"u"``) and ``stats``
(:class:`ControllerStats`). :func:`controller_system` wraps one in a
LeafSystem. The PD controller has no core: the plant's actuators run it, and
the re-planner (:mod:`~footfall.sim.mpc`) steps the simulator itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np

from footfall.errors import ParameterError

#: A foot that touches down after this fraction of its planned swing counts
#: as in stance (an early touchdown); earlier, it is taken as still swinging [-].
EARLY_CONTACT = 0.6


@dataclass(frozen=True)
class Gains:
    """Base of each controller's gains: a frozen dataclass of numbers and
    tuples of numbers, each checked when it is made (a bad value raises
    :class:`~footfall.errors.ParameterError`)."""

    #: the controller these gains belong to (``simulate(controller=...)``)
    controller = ""

    def _number(self, name: str, *, positive: bool = False, signed: bool = False) -> None:
        """Field ``name`` is a finite number >= 0 (> 0 if ``positive``, of
        either sign if ``signed``)."""
        value = checked_number(
            self._where(name), getattr(self, name), positive=positive, signed=signed
        )
        object.__setattr__(self, name, value)

    def _numbers(self, name: str, length: int | None = None, *, positive: bool = False) -> None:
        """Field ``name`` is a sequence of finite numbers >= 0 (> 0 if
        ``positive``), of ``length`` entries if given; stored as a tuple."""
        value = getattr(self, name)
        try:
            values = tuple(float(v) for v in value)
        except (TypeError, ValueError):
            raise ParameterError(
                f"{self._where(name)} must be a sequence of numbers, got {value!r}"
            ) from None
        if length is not None and len(values) != length:
            raise ParameterError(
                f"{self._where(name)} takes {length} numbers, got {len(values)}: {values}"
            )
        bad = [v for v in values if not math.isfinite(v) or v < 0 or (positive and v == 0)]
        if not values or bad:
            raise ParameterError(
                f"{self._where(name)} must be numbers {'> 0' if positive else '>= 0'}, got {values}"
            )
        object.__setattr__(self, name, values)

    def _where(self, name: str) -> str:
        return f"{type(self).__name__}.{name}"

    @classmethod
    def names(cls) -> list[str]:
        """The gains' field names."""
        return [f.name for f in fields(cls)]

    @classmethod
    def from_text(cls, items: Sequence[str]) -> Gains:
        """Gains from ``NAME=VALUE`` strings (the CLI's ``--gain``), the rest
        at their defaults; a tuple-valued gain takes comma-separated numbers,
        e.g. ``r=2,2``."""
        defaults = cls()
        values = {}
        for item in items:
            name, sep, text = item.partition("=")
            name = name.strip().replace("-", "_")
            if not sep or name not in cls.names():
                raise ParameterError(
                    f"gain {item!r}: the {cls.controller} controller's gains are "
                    f"{', '.join(cls.names())}; give NAME=VALUE, e.g. "
                    f"{cls.names()[0]}={_text(getattr(defaults, cls.names()[0]))}"
                )
            try:
                parts = [float(x) for x in text.split(",")]
            except ValueError:
                raise ParameterError(f"gain {item!r}: {text!r} is not a number") from None
            values[name] = tuple(parts) if isinstance(getattr(defaults, name), tuple) else parts[0]
            if not isinstance(getattr(defaults, name), tuple) and len(parts) != 1:
                raise ParameterError(f"gain {item!r}: {name} takes one number")
        return cls(**values)


def checked_number(where: str, value, *, positive: bool = False, signed: bool = False) -> float:
    """`value` as a float if it is a finite number >= 0 (> 0 if ``positive``,
    of either sign if ``signed``), else a ParameterError naming `where`."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ParameterError(f"{where} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (not signed and value < 0) or (positive and value == 0):
        want = "finite" if signed else "> 0" if positive else ">= 0"
        raise ParameterError(f"{where} must be {want}, got {value}")
    return value


def _text(value) -> str:
    return ",".join(f"{v:g}" for v in value) if isinstance(value, tuple) else f"{value:g}"


@dataclass
class ControllerStats:
    """Bookkeeping of a controller core over a run."""

    solves: int = 0
    solve_time: float = 0.0  # [s], wall clock, all solves
    contact_modes: dict = field(default_factory=dict)  # mode -> control steps in it

    def count(self, mode: tuple, seconds: float) -> None:
        """Book one solve in contact mode ``mode`` that took ``seconds`` [s]."""
        self.solves += 1
        self.solve_time += seconds
        self.contact_modes[mode] = self.contact_modes.get(mode, 0) + 1


def controller_system(core, model, t0: float, control_period: float):
    """A Drake LeafSystem that runs ``core.solve(t, q, v) -> u`` every
    ``control_period`` [s] and holds its torque in between.

    Input ``state`` (the plant's state port); output ``actuation`` [N m].
    Discrete state: the controller's clock t [s] (from ``t0``, one
    ``control_period`` per update) and the actuation; the torque computed at
    an update reaches the plant at the next one, as on a real robot. The
    system's ``core`` attribute is ``core``.
    """
    from pydrake.systems.framework import BasicVector, LeafSystem

    nq, nv, nu = model.nq, model.nv, model.nu

    class ControllerSystem(LeafSystem):
        def __init__(self):
            super().__init__()
            self.core = core
            self.state_port = self.DeclareVectorInputPort("state", nq + nv)
            self.state_index = self.DeclareDiscreteState(np.concatenate([[t0], np.zeros(nu)]))
            self.DeclarePeriodicDiscreteUpdateEvent(control_period, 0.0, self._update)
            self.actuation_port = self.DeclareVectorOutputPort(
                "actuation", nu, self._output, {self.xd_ticket()}
            )

        def _update(self, context, discrete_state):
            x = self.state_port.Eval(context)
            t = context.get_discrete_state(self.state_index).get_value()[0]
            u = core.solve(t, x[:nq], x[nq:])
            discrete_state.get_mutable_vector(self.state_index).SetFromVector(
                np.concatenate([[t + control_period], u])
            )

        def _output(self, context, output: BasicVector):
            output.SetFromVector(
                context.get_discrete_state(self.state_index).get_value()[1 : 1 + nu]
            )

    return ControllerSystem()

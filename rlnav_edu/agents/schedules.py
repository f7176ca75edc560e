"""Schedules for step sizes α and exploration rates ε.

A schedule is a small frozen dataclass called with a counter ``t`` (episodes or
steps, whichever the agent documents) and returning a float::

    epsilon = linear(1.0, 0.05, 500)
    epsilon(0), epsilon(250), epsilon(10_000)   # 1.0, 0.525, 0.05

Agents accept either a plain number (a :class:`Constant`) or a schedule, through
:func:`as_schedule`. Schedules round-trip through JSON (:meth:`to_config`,
:func:`schedule_from_config`) so saved agents keep them.

Convergence of tabular TD control needs step sizes with
:math:`\\sum_t \\alpha_t = \\infty` and :math:`\\sum_t \\alpha_t^2 < \\infty`
(Sutton & Barto 2018, eq. 2.7); a constant α (the book's examples) keeps
tracking instead, which is why a few constant-α SARSA runs on the cliff end in
odd greedy policies.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

__all__ = [
    "Constant",
    "Exponential",
    "Linear",
    "Schedule",
    "as_schedule",
    "constant",
    "exponential",
    "linear",
    "rate_from_config",
    "rate_to_config",
    "schedule_from_config",
]


class Schedule:
    """Base class: ``schedule(t) -> float`` for a counter ``t >= 0``."""

    kind: str = ""

    def __call__(self, t: int) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def to_config(self) -> dict[str, Any]:
        """A JSON-serialisable dict, inverted by :func:`schedule_from_config`."""
        return {"kind": self.kind, **asdict(self)}


@dataclass(frozen=True)
class Constant(Schedule):
    """:math:`x_t = x` for every ``t``."""

    value: float
    kind = "constant"

    def __call__(self, t: int) -> float:
        return self.value


@dataclass(frozen=True)
class Linear(Schedule):
    """Linear interpolation from ``start`` to ``end`` over ``duration`` counts, then ``end``.

    .. math::  x_t = x_0 + (x_\\mathrm{end} - x_0)\\,\\min(t / T, 1)
    """

    start: float
    end: float
    duration: int
    kind = "linear"

    def __post_init__(self) -> None:
        if self.duration <= 0:
            raise ValueError(f"linear schedule duration must be > 0, got {self.duration}")

    def __call__(self, t: int) -> float:
        if t >= self.duration:
            return self.end
        fraction = max(t, 0) / self.duration
        return self.start + (self.end - self.start) * fraction


@dataclass(frozen=True)
class Exponential(Schedule):
    """Geometric decay from ``start`` by ``decay`` per count, never below ``minimum``.

    .. math::  x_t = \\max(x_\\min,\\; x_0\\,\\lambda^t), \\qquad 0 < \\lambda \\le 1
    """

    start: float
    decay: float
    minimum: float = 0.0
    kind = "exponential"

    def __post_init__(self) -> None:
        if not 0 < self.decay <= 1:
            raise ValueError(f"exponential schedule decay must be in (0, 1], got {self.decay}")

    def __call__(self, t: int) -> float:
        return max(self.minimum, self.start * self.decay ** max(t, 0))


def constant(value: float) -> Constant:
    """A :class:`Constant` schedule."""
    return Constant(float(value))


def linear(start: float, end: float, duration: int) -> Linear:
    """A :class:`Linear` schedule from ``start`` to ``end`` over ``duration`` counts."""
    return Linear(float(start), float(end), int(duration))


def exponential(start: float, decay: float, minimum: float = 0.0) -> Exponential:
    """An :class:`Exponential` schedule ``max(minimum, start * decay**t)``."""
    return Exponential(float(start), float(decay), float(minimum))


_KINDS: dict[str, type[Schedule]] = {"constant": Constant, "linear": Linear, "exponential": Exponential}


def as_schedule(value: float | Schedule, name: str = "value") -> Schedule:
    """A schedule from a number (constant) or a schedule (returned unchanged).

    ``name`` only labels the error message (``"alpha"``, ``"epsilon"``).
    """
    if isinstance(value, Schedule):
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{name} must be a number or a Schedule (constant/linear/exponential), "
                        f"got {type(value).__name__}")
    return Constant(float(value))


def schedule_from_config(config: dict[str, Any] | float) -> Schedule:
    """Rebuild a schedule from :meth:`Schedule.to_config` (a bare number means constant)."""
    if isinstance(config, (int, float)) and not isinstance(config, bool):
        return Constant(float(config))
    if not isinstance(config, dict) or config.get("kind") not in _KINDS:
        raise ValueError(f"not a schedule config: {config!r}; expected a dict with 'kind' in "
                         f"{sorted(_KINDS)}")
    fields = {key: value for key, value in config.items() if key != "kind"}
    return _KINDS[config["kind"]](**fields)


def rate_to_config(value: float | Schedule) -> float | dict[str, Any]:
    """A step size or ε as an agent file stores it: a number, or a schedule's config."""
    return value.to_config() if isinstance(value, Schedule) else float(value)


def rate_from_config(config: dict[str, Any] | float) -> float | Schedule:
    """Invert :func:`rate_to_config`; a constant comes back as the plain number a user passes."""
    schedule = schedule_from_config(config)
    return schedule.value if schedule.kind == "constant" else schedule

"""Schedules for α and ε: values, bounds, JSON round trip, errors."""

from __future__ import annotations

import json

import pytest

from rlnav_edu.agents.schedules import (
    Constant,
    Exponential,
    Linear,
    as_schedule,
    constant,
    exponential,
    linear,
    schedule_from_config,
)


def test_constant():
    assert [constant(0.1)(t) for t in (0, 10, 10**6)] == [0.1, 0.1, 0.1]


def test_linear_interpolates_then_holds():
    schedule = linear(1.0, 0.05, 500)
    assert schedule(0) == 1.0
    assert schedule(250) == pytest.approx(0.525)
    assert schedule(500) == pytest.approx(0.05)
    assert schedule(10_000) == pytest.approx(0.05)
    assert schedule(-3) == 1.0
    assert linear(0.0, 1.0, 4)(1) == 0.25  # increasing works too


def test_exponential_decays_to_its_floor():
    schedule = exponential(1.0, 0.5, minimum=0.1)
    assert [schedule(t) for t in range(5)] == [1.0, 0.5, 0.25, 0.125, 0.1]
    assert exponential(2.0, 0.9)(2) == pytest.approx(2.0 * 0.81)


@pytest.mark.parametrize("schedule", [constant(0.3), linear(0.5, 0.1, 20), exponential(1.0, 0.99, 0.05)])
def test_json_round_trip(schedule):
    config = json.loads(json.dumps(schedule.to_config()))
    again = schedule_from_config(config)
    assert again == schedule and type(again) is type(schedule)
    assert [again(t) for t in range(0, 50, 7)] == [schedule(t) for t in range(0, 50, 7)]


def test_as_schedule():
    assert as_schedule(0.5) == Constant(0.5)
    schedule = Linear(1.0, 0.0, 3)
    assert as_schedule(schedule) is schedule
    assert schedule_from_config(0.2) == Constant(0.2)
    with pytest.raises(TypeError, match="epsilon must be a number or a Schedule"):
        as_schedule("0.1", "epsilon")
    with pytest.raises(TypeError):
        as_schedule(True)


def test_errors():
    with pytest.raises(ValueError, match="duration"):
        linear(1.0, 0.0, 0)
    with pytest.raises(ValueError, match="decay"):
        Exponential(1.0, 1.5)
    with pytest.raises(ValueError, match="not a schedule config"):
        schedule_from_config({"kind": "cosine"})

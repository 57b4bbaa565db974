"""The statistics of figures and checks (hlc.campaign.measures) on signals with known values."""

import math

import numpy as np
import pytest

from hlc.campaign.measures import statistic


def test_ripple_is_the_rms_of_the_oscillation_about_the_trend():
    t = np.linspace(0.0, 2.0, 4001)
    amplitude = 3.0
    y = 50.0 + 20.0 * t + amplitude * np.sin(2 * np.pi * 10 * t)  # a ramp plus 10 Hz
    assert statistic(t, y, "ripple") == pytest.approx(amplitude / math.sqrt(2), rel=2e-3)
    assert statistic(t, 50.0 + 20.0 * t, "ripple") == pytest.approx(0.0, abs=1e-9)
    # std mixes the trend in: the ramp alone has a std of 20 * 2 / sqrt(12)
    assert statistic(t, 50.0 + 20.0 * t, "std") == pytest.approx(40 / math.sqrt(12), rel=1e-3)


def test_ripple_counts_an_event_row_once():
    t = np.array([0.0, 1.0, 1.0, 2.0, 3.0])
    y = np.array([0.0, 1.0, 5.0, 0.0, 1.0])  # the duplicated time is an event (left, right)
    once = statistic(np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 1.0, 0.0, 1.0]), "ripple")
    assert statistic(t, y, "ripple") == pytest.approx(once)
    assert statistic(t[:2], y[:2], "ripple") is None  # too short for a trend


def test_time_weighted_mean_and_first_time():
    t = np.array([0.0, 1.0, 1.0, 3.0])
    y = np.array([0.0, 0.0, 2.0, 2.0])
    assert statistic(t, y, "mean") == pytest.approx(4.0 / 3.0)
    assert statistic(t, y, "first_time") == 1.0
    assert statistic(t, np.zeros(4), "first_time") is None
    moving = np.array([0.0, 1.0, 1.0, 0.0])
    assert statistic(np.array([0.0, 1.0, 2.0, 2.0]), moving, "last_time") == 2.0  # left limit
    assert statistic(t, np.zeros(4), "last_time") is None

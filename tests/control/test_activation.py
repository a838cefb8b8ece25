"""Sigmoidal activations: exact zeros inside, ones beyond the boundary, C1 across the band."""

import numpy as np

from maris_vision.control.activation import (
    activation_above,
    activation_below,
    activation_interval,
    inner_target,
    ramp,
)


def test_ramp_ends_and_midpoint():
    assert ramp(-1.0) == 0.0 and ramp(0.0) == 0.0
    assert ramp(1.0) == 1.0 and ramp(2.0) == 1.0
    assert np.isclose(ramp(0.5), 0.5)


def test_ramp_is_c1():
    u = np.linspace(-0.5, 1.5, 20001)
    d = np.diff(ramp(u)) / np.diff(u)
    assert np.max(np.abs(np.diff(d))) < 1e-3  # derivative continuous: no jump anywhere, ends included
    assert np.all(d >= 0)


def test_one_sided_and_interval():
    assert activation_above(0.5, 1.0, 0.2) == 0.0
    assert activation_above(1.0, 1.0, 0.2) == 1.0 and activation_above(1.5, 1.0, 0.2) == 1.0
    assert 0.0 < activation_above(0.9, 1.0, 0.2) < 1.0
    assert activation_below(0.5, 0.0, 0.2) == 0.0 and activation_below(-0.1, 0.0, 0.2) == 1.0
    x = np.array([-1.0, 0.1, 0.5, 0.95, 2.0])
    a = activation_interval(x, 0.0, 1.0, 0.2)
    assert a[0] == 1.0 and a[2] == 0.0 and a[-1] == 1.0 and 0 < a[1] < 1 and 0 < a[3] < 1
    assert activation_interval(5.0, -np.inf, 1.0, 0.2) == 1.0 and activation_interval(-5.0, -np.inf, 1.0, 0.2) == 0.0


def test_inner_target_is_nearest_zero_activation_point():
    assert inner_target(0.95, 0.0, 1.0, 0.2) == 0.8
    assert inner_target(0.5, 0.0, 1.0, 0.2) == 0.5
    assert inner_target(-3.0, 0.0, 1.0, 0.2) == 0.2

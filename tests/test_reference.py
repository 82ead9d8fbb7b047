"""Infinity reference (spec §6)."""
import math

import numpy as np
import pytest

from hippo_core.reference import InfinityReference


def test_paper_reference_values():
    ref = InfinityReference()
    pos, vel, acc = ref.sample(0.0)
    assert np.array_equal(pos, [0.0, 0.0, 0.0])
    p, _, _ = ref.sample(7.5)          # x peaks at t = 7.5 s (π t/15 = π/2)
    assert math.isclose(p[0], 4.0) and math.isclose(p[1], 8 * math.sin(math.pi / 4)) and math.isclose(p[2], 0.75)
    assert math.isclose(np.linalg.norm(vel), 1.19, abs_tol=0.005)   # 1.19 m/s at t = 0 (spec §12.14)


@pytest.mark.parametrize("t", [0.3, 11.0, 47.9])
def test_velocity_and_acceleration_are_derivatives(t):
    ref = InfinityReference(ax=3.0, ay=5.0, z_rate=0.2, period=45.0)
    h = 1e-5
    (pp, vp, _), (pm, vm, _) = ref.sample(t + h), ref.sample(t - h)
    _, v, a = ref.sample(t)
    assert np.allclose((pp - pm) / (2 * h), v, atol=1e-7)
    assert np.allclose((vp - vm) / (2 * h), a, atol=1e-6)


def test_bad_reference_rejected():
    with pytest.raises(ValueError, match="period"):
        InfinityReference(period=0.0)
    with pytest.raises(ValueError, match="'ax' must be a finite"):
        InfinityReference(ax=float("nan"))

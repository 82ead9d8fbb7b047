"""The water's current in the one plant step (docs/currents.md)."""
import math

import numpy as np
import pytest

from hippo_core.currents import current_vector, current_walk
from hippo_core.design import plant_options, plant_state
from hippo_core.params import P_D, P_M, load_vehicle
from hippo_core.plant import Plant
from hippo_core.step import current_update

TS_NS = 10_000_000


def _drift(plant, seconds):
    for k in range(int(round(seconds / 0.01))):
        assert plant.step(k * TS_NS, np.zeros(4))
    return plant.x


def test_zero_current_is_todays_plant():
    """No current, or a current of speed 0: the plant step takes today's path (its options say so), and the
    trajectories are the same bit for bit."""
    assert plant_options(0.01)[0]["current_on"] == 0 and plant_options(0.01, current="0,45")[0]["current_on"] == 0
    x0 = [0, 0, 0, 0.1, -0.05, 0.3, 0.5, 0.1, 0.0, 0.2, 0.1, -0.1]
    a, b = Plant(0.01, x0=x0, disturbance_scale=1.0), Plant(0.01, x0=x0, disturbance_scale=1.0, current="0,45")
    for k in range(200):
        a.step(k * TS_NS, [0.5, 0.4, 0.6, 0.3])
        b.step(k * TS_NS, [0.5, 0.4, 0.6, 0.3])
    assert np.array_equal(a.x, b.x) and not b.current.any()


def test_a_hull_moving_with_the_water_drifts_at_its_speed():
    """A passive hull whose velocity over ground is the current's feels no relative flow: it drifts at the
    current's velocity, exactly, in any direction (and the attitude stays level)."""
    vc = current_vector("0.3,120,20")
    assert math.isclose(np.linalg.norm(vc), 0.3) and vc[2] < 0          # elevation + up: −z in NED
    p = Plant(0.01, x0=[0, 0, 0, 0, 0, 0.7, *(np.array([[math.cos(0.7), math.sin(0.7), 0],
                                                        [-math.sin(0.7), math.cos(0.7), 0], [0, 0, 1]]) @ vc),
                        0, 0, 0], current="0.3,120,20")
    x = _drift(p, 10.0)
    assert np.allclose(x[0:3], 10.0 * vc, atol=1e-9) and np.allclose(x[3:6], [0, 0, 0.7], atol=1e-12)


@pytest.mark.parametrize("spec,axis", [("0.25,0", 0), ("0.25,90", 1), ("0.25,0,90", 2)])
def test_a_hull_at_rest_is_carried_to_the_current_speed(spec, axis):
    """From rest, the quadratic drag of the relative flow takes the hull to the current's speed:
    v_r(t) = v_r0 / (1 + d v_r0 t / M) along the flow (surge, sway, heave)."""
    P = load_vehicle().packed()
    vc = current_vector(spec)
    p = Plant(0.01, current=spec, max_substep=1e-3)
    t = 8.0
    x = _drift(p, t)
    v0 = 0.25
    vr = v0 / (1 + P[P_D + axis] * v0 * t / P[P_M + axis])
    speed = abs(x[6 + axis])
    assert math.isclose(speed, v0 - vr, rel_tol=1e-6) and speed < np.linalg.norm(vc)
    assert np.allclose(np.delete(x[6:9], axis), 0.0, atol=1e-12)


def test_gauss_markov_mean_variance_and_correlation_time():
    """The seeded walk: mean, stationary variance and correlation time 1/μ within 5 % (200 000 ticks, 20 000
    correlation times), the same draws for the same seed, and the speed bound held."""
    mu, sigma = current_walk("5,0.05")
    mean = current_vector("0.2,30")
    n = 200_000
    vc = np.empty(3)
    series = np.empty((n, 3))
    for k in range(n):
        current_update(k, TS_NS, 7, mean, mu, sigma, 10.0, k == 0, vc)
        series[k] = vc
    assert np.allclose(series.mean(axis=0), mean, atol=0.05 * np.linalg.norm(mean))
    var = series.var(axis=0)
    assert np.all(np.abs(var / sigma ** 2 - 1) < 0.05), var / sigma ** 2
    dev = series - series.mean(axis=0)
    lag = 5                                                   # e^(−μ·5 Ts) = 1/e: lag 5 is one correlation time
    rho = np.sum(dev[lag:] * dev[:-lag], axis=0) / np.sum(dev * dev, axis=0)
    tau = -lag * 0.01 / np.log(rho)
    assert np.all(np.abs(tau * mu - 1) < 0.05), tau
    again = np.empty(3)
    for k in range(3):
        current_update(k, TS_NS, 7, mean, mu, sigma, 10.0, k == 0, again)
    assert np.array_equal(again, series[2])
    bounded = np.empty(3)
    for k in range(2000):
        current_update(k, TS_NS, 7, mean, mu, 0.5, 0.3, k == 0, bounded)
        assert np.linalg.norm(bounded) <= 0.3 * (1 + 1e-12)


def test_bad_current_specs():
    for bad in ("0.2", "a,b", "-1,0", "0.2,0,100", "nan,3"):
        with pytest.raises(ValueError, match=f"current .{bad}.: "):
            current_vector(bad)
    for bad in ("0,0.1", "1", "1,-2"):
        with pytest.raises(ValueError, match="MU,SIGMA"):
            current_walk(bad)
    with pytest.raises(ValueError, match="above current_max"):
        plant_options(0.01, current="2,0")
    assert plant_state()[0]["current_drawn"] == 0

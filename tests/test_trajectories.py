"""The trajectory library (hippo_core.trajectories, docs/trajectories.md)."""
import math

import numpy as np
import pytest

from hippo_core.params import load_vehicle
from hippo_core.reference import InfinityReference
from hippo_core.trajectories import (PIECE_WIDTH, SEG_WIDTH, TABLE_HEADER, TrajectoryError, make_trajectory,
                                     turn_utilisation, vehicle_limits)


def _waypoints(tmp_path, pts, name="wp.yaml"):
    p = tmp_path / name
    if name.endswith(".csv"):
        p.write_text("x,y,z\n" + "".join(",".join(str(c) for c in q) + "\n" for q in pts))
    else:
        p.write_text("".join(f"- [{', '.join(str(c) for c in q)}]\n" for q in pts))
    return str(p)


SQUARE = [[0, 0, 0], [4, 0, 0.5], [4, 3, 0.5], [0, 3, 1.0], [0, 0, 0]]      # closed
OPEN = [[0, 0, 0], [3, 1, 0.2], [5, -1, 0.5], [8, 0, 0.5]]


def families(tmp_path):
    return [make_trajectory("circle", {"radius": 3, "speed": 0.8}),
            make_trajectory("helix", {"radius": 2, "speed": 0.6, "pitch": 0.8, "direction": -1}),
            make_trajectory("lawnmower", {"legs": 3, "leg": 6, "spacing": 4, "turn_radius": 1.5, "speed": 0.7}),
            make_trajectory("waypoints", {"speed": 0.6, "accel": 0.25}, file=_waypoints(tmp_path, SQUARE)),
            make_trajectory("waypoints", {"speed": 0.6, "accel": 0.25}, file=_waypoints(tmp_path, OPEN, "o.csv"))]


def _breaks(tr):
    d = tr.description
    n = int(d[1]) if int(d[0]) >= 2 else 0
    w = SEG_WIDTH if int(d[0]) == 2 else PIECE_WIDTH
    return np.array([d[TABLE_HEADER + i * w] for i in range(1, n)])


@pytest.mark.parametrize("params", [{}, {"ax": 3.0, "ay": 5.0, "z_rate": 0.2, "period": 45.0}])
def test_infinity_is_the_reference_bit_for_bit(params):
    tr, ref = make_trajectory("infinity", params), InfinityReference(**params)
    for t in np.linspace(0.0, 130.0, 1001):
        a, b = np.concatenate(tr.sample(t)), np.concatenate(ref.sample(t))
        assert np.array_equal(a, b), t


def test_derivatives_are_those_of_the_position(tmp_path):
    rng = np.random.default_rng(3)
    h = 1e-5
    for tr in families(tmp_path):
        br = _breaks(tr)
        ts = rng.uniform(0.5, tr.horizon - 0.5, 40)
        ts = [t for t in ts if br.size == 0 or np.min(np.abs(br - t)) > 1e-3]   # one piece either side
        for t in ts:
            (pp, vp, _), (pm, vm, _), (_, v, a) = tr.sample(t + h), tr.sample(t - h), tr.sample(t)
            assert np.allclose((pp - pm) / (2 * h), v, atol=1e-6), (tr.name, t)
            assert np.allclose((vp - vm) / (2 * h), a, atol=1e-5), (tr.name, t)


def test_continuity_at_waypoints_and_turn_ends(tmp_path):
    eps = 1e-9
    for tr in families(tmp_path)[2:]:
        br = _breaks(tr)
        assert br.size >= 2
        for t in br:
            (p0, v0, a0), (p1, v1, a1) = tr.sample(t - eps), tr.sample(t + eps)
            assert np.linalg.norm(p1 - p0) < 1e-6 and np.linalg.norm(v1 - v0) < 1e-6, (tr.name, t)
            if tr.name == "waypoints":        # C²: the acceleration too
                assert np.linalg.norm(a1 - a0) < 1e-6, (tr.name, t)
            else:                             # a turn's end: the jump is the turn's v²/r, no more
                p = tr.params
                assert np.linalg.norm(a1 - a0) <= p["speed"] ** 2 / p["turn_radius"] * (1 + 1e-9)


def test_waypoints_pass_through_points_and_repeat_when_closed(tmp_path):
    tr = families(tmp_path)[3]
    knots = np.concatenate([[0.0], _breaks(tr)])
    for t, q in zip(knots, SQUARE[:-1]):
        assert np.allclose(tr.sample(t)[0], q, atol=1e-12)
    T = tr.horizon
    for t in (0.0, 1.3, T - 0.2):
        for a, b in zip(tr.sample(t), tr.sample(t + T)):
            assert np.allclose(a, b, atol=1e-9)
    op = families(tmp_path)[4]
    end = op.sample(op.horizon + 5.0)
    assert np.allclose(end[0], OPEN[-1]) and not end[1].any() and not end[2].any()


def test_limits_held(tmp_path):
    for tr in families(tmp_path)[3:]:
        s = tr.sample_many(np.linspace(0.0, tr.horizon, 40001))
        assert np.linalg.norm(s[:, 3:6], axis=1).max() <= 0.6 * (1 + 1e-6)
        assert np.linalg.norm(s[:, 6:9], axis=1).max() <= 0.25 * (1 + 1e-3)
    lm = families(tmp_path)[2]
    s = lm.sample_many(np.linspace(0.0, lm.horizon, 20001))
    assert np.allclose(np.linalg.norm(s[:, 3:6], axis=1), 0.7)


def test_feasibility_report():
    lim = vehicle_limits()
    assert math.isclose(lim.speed, math.sqrt(4 * 3.0 / 4.56), rel_tol=1e-12)
    a1 = float(lim.lateral_at(1.0))
    assert 0.05 < a1 < 2.0 and lim.lateral_at(1.2) < a1 and lim.lateral_at(lim.speed) == 0.0
    P = load_vehicle().packed()            # the envelope is where the steady turn needs all the motors have
    assert turn_utilisation(1.0, a1 - 0.01, P) <= 1.0 < turn_utilisation(1.0, a1 + 0.01, P)
    assert math.isclose(turn_utilisation(lim.speed, 0.0, P), 1.0, rel_tol=1e-9)   # straight at full thrust
    f = make_trajectory("circle", {"radius": 3, "speed": 0.8}).feasibility()
    assert math.isclose(f.peak_speed, 0.8, rel_tol=1e-9) and math.isclose(f.peak_lateral, 0.8 ** 2 / 3, rel_tol=1e-6)
    assert f.feasible
    bad = make_trajectory("circle", {"radius": 1.0 / (1.2 * a1), "speed": 1.0}).feasibility()   # 20 % beyond
    assert not bad.feasible and math.isclose(bad.lateral_fraction, 1.2, rel_tol=0.02) and "INFEASIBLE" in bad.report()
    assert f.vertical_fraction < 1e-12                                  # level: nothing to pitch against


def test_vertical_limit():
    """A straight climb needs the restoring moment W sin γ of pitch from the motors the thrust leaves:
    sin γ_max(V) = 4h_a(T̄ − d_u V²/4)/W (docs/trajectories.md §4); a wide helix is such a climb."""
    from hippo_core.params import P_D, P_HA, P_TMAX, P_W
    from hippo_core.trajectories import climb_utilisation

    P = load_vehicle().packed()
    V = 0.5
    s_max = 4 * P[P_HA] * (P[P_TMAX] - P[P_D] * V * V / 4) / P[P_W]
    util, frac = climb_utilisation(V, math.asin(s_max), 0.0, P)
    assert math.isclose(float(util), 1.0, rel_tol=1e-9) and math.isclose(float(frac), 1.0, rel_tol=1e-9)
    for sign in (1.0, -1.0):                                            # a dive as a climb
        assert math.isclose(float(climb_utilisation(V, sign * 0.3, 0.0, P)[1]), math.sin(0.3) / s_max, rel_tol=1e-9)
    # curving up costs pitch torque beyond the straight climb's
    assert climb_utilisation(V, 0.3, 0.5, P)[1] > climb_utilisation(V, 0.3, 0.0, P)[1]
    for want in (0.7, 1.2):
        g = math.asin(want * s_max)
        R = 6.0
        tr = make_trajectory("helix", {"radius": R, "speed": V * math.cos(g), "pitch": 2 * math.pi * R * math.tan(g)})
        f = tr.feasibility()
        assert math.isclose(f.vertical_fraction, want, rel_tol=1e-6), f.report()
        assert math.isclose(abs(f.peak_climb), math.degrees(g), rel_tol=1e-6) and f.feasible == (want < 1.0)
    assert "INFEASIBLE" in f.report() and "pitch torque" in f.report()


def test_vertical_plane_motion():
    """a_v is the acceleration normal to the path in its vertical plane: none along the path, all of the
    path's up-normal; a start from rest (a clamped spline's first bend) asks for no pull-up."""
    from hippo_core.trajectories import path_trajectory, vertical_plane_motion

    rng = np.random.default_rng(0)
    v = rng.normal(size=(50, 3))
    assert np.allclose(vertical_plane_motion(v, 0.7 * v)[2], 0.0, atol=1e-12)
    up = np.array([0.0, 0.0, -1.0])
    n = up - (v @ up / np.sum(v * v, axis=1))[:, None] * v              # the path's up-normal
    V, gamma, a_v = vertical_plane_motion(v, n + 0.3 * v)
    assert np.allclose(a_v, np.linalg.norm(n, axis=1)) and np.allclose(np.sin(gamma), -v[:, 2] / V)
    pts = [(0.0, 0.0, 0.0), (3.0, 1.0, 0.2), (5.0, -1.0, 0.5), (8.0, 0.0, 0.5)]
    f = path_trajectory(pts, [0] * 4, 2_000_000_000, {"speed": 0.5, "accel": 0.2}).feasibility()
    assert f.feasible and f.vertical_fraction < 0.5, f.report()


@pytest.mark.parametrize("pts,entry", [([[1, 2, 3]], "1 point"),
                                       ([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 1, 0]], "entry 2"),
                                       ([[0, 0, 0], [1, 0, 0], [2, float("nan"), 0]], "entry 2")])
def test_bad_waypoints_name_file_and_entry(tmp_path, pts, entry):
    f = _waypoints(tmp_path, pts)
    with pytest.raises(TrajectoryError) as e:
        make_trajectory("waypoints", file=f)
    assert f in str(e.value) and entry in str(e.value)


def test_bad_csv_and_infeasible_speed(tmp_path):
    f = _waypoints(tmp_path, [[0, 0, 0], [1, 0, 0], [1, 0, 0]], "d.csv")
    with pytest.raises(TrajectoryError, match="line 4"):
        make_trajectory(f"waypoints:{f}")
    g = _waypoints(tmp_path, OPEN)
    with pytest.raises(TrajectoryError, match="speed 2.5 m/s is beyond"):
        make_trajectory(f"waypoints:{g}", ["speed=2.5"])
    with pytest.raises(TrajectoryError, match="no parameter 'radius'"):
        make_trajectory("lawnmower", ["radius=2"])
    with pytest.raises(TrajectoryError, match="twice 'turn_radius'"):
        make_trajectory("lawnmower", ["spacing=1", "turn_radius=1"])


def test_path_trajectory_starts_at_its_stamp_and_rejects_stamps_going_back():
    from hippo_core.trajectories import path_trajectory

    pts = [[0, 0, 0], [3, 1, 0.2], [5, -1, 0.5]]
    tr = path_trajectory(pts, [0, 0, 0], 5_000_000_000, {"speed": 0.6, "accel": 0.25})
    assert np.array_equal(tr.sample(5.0)[0], pts[0]) and not tr.sample(4.0)[1].any()   # at rest until it starts
    assert np.allclose(tr.sample(5.0 + tr.horizon + 1.0)[0], pts[-1])
    s = tr.sample_many(np.linspace(5.0, 5.0 + tr.horizon, 20001))
    assert np.linalg.norm(s[:, 3:6], axis=1).max() <= 0.6 * (1 + 1e-6)
    with pytest.raises(TrajectoryError, match="Path, pose 2: its stamp"):
        path_trajectory(pts, [0, 2, 1], 0)
    with pytest.raises(TrajectoryError, match="Path, pose 1: repeats"):
        path_trajectory([[0, 0, 0], [0, 0, 0]], [0, 0], 0)
    assert make_trajectory("path").name == "path"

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


def test_turning_climb_is_both_limits_at_once():
    """The motors at once (docs/trajectories.md §4): the steady turning climb from the model's own balance
    is the steady turn of ``turn_utilisation`` when level and the vertical-plane motion of ``climb_utilisation``
    when it does not turn; held open loop from its state with its wrench, the model flies it (speed, flight-path
    angle, course rate and attitude stay: a sign error in a term or a rate leaves the body unsteady); and a
    helix needs more of the motors than its turn alone and its climb alone (a missing thrust, yaw or pitch term
    would make it equal one of them), reaching all they have at its demand fraction 1."""
    from hippo_core.model import vehicle_derivative
    from hippo_core.params import P_CD, P_HA, P_TMAX
    from hippo_core.trajectories import climb_utilisation, demand_fraction, turning_climb_utilisation

    P = load_vehicle().packed()
    lim = vehicle_limits()
    for V in (0.3, 0.6, 1.0):
        a = 0.8 * float(lim.lateral_at(V))
        for sign in (1.0, -1.0):
            row = turning_climb_utilisation(V, 0.0, sign * a / V, 0.0, P)[0]
            assert math.isclose(row[4], float(turn_utilisation(V, a, P)), rel_tol=1e-9)
        for gamma, a_v in ((0.3, 0.0), (-0.4, 0.2), (0.2, -0.3)):
            util, frac = climb_utilisation(V, gamma, a_v, P)
            row = turning_climb_utilisation(V, gamma, 0.0, a_v / V, P)[0]
            assert math.isclose(row[4], float(util), rel_tol=1e-9) and math.isclose(row[5], float(frac), rel_tol=1e-9)
        # the fraction's first crossing is the lateral limit's and the straight climb's
        assert math.isclose(demand_fraction(V, 0.0, a / V, 0.0, P), a / float(lim.lateral_at(V)), rel_tol=5e-3)
        s_max = float(climb_utilisation(V, math.pi / 2, 0.0, P)[1]) ** -1     # sin γ_max(V): W sin γ_max = what is left
        assert math.isclose(demand_fraction(V, 0.3, 0.0, 0.0, P), math.sin(0.3) / s_max, rel_tol=1e-4)

    def fly(V, gamma, chi_dot, seconds=3.0, h=1e-3):
        row = turning_climb_utilisation(V, gamma, chi_dot, 0.0, P)[0]
        f, tr, tp, ty, v, w, theta = row[0], row[1], row[2], row[3], row[7], row[8], row[9]
        u = math.sqrt(V * V - v * v - w * w)
        x = np.array([0.0, 0.0, 0.0, 0.0, theta, 0.0, u, v, w, -math.sin(theta) * chi_dot, 0.0,
                      math.cos(theta) * chi_dot])
        x0, k = x.copy(), [np.empty(12) for _ in range(4)]
        for _ in range(int(round(seconds / h))):                       # RK4 of the model, the wrench held
            vehicle_derivative(x, f, tr, tp, ty, P, k[0])
            vehicle_derivative(x + 0.5 * h * k[0], f, tr, tp, ty, P, k[1])
            vehicle_derivative(x + 0.5 * h * k[1], f, tr, tp, ty, P, k[2])
            vehicle_derivative(x + h * k[2], f, tr, tp, ty, P, k[3])
            x = x + h / 6 * (k[0] + 2 * k[1] + 2 * k[2] + k[3])
        xd = np.empty(12)
        vehicle_derivative(x, f, tr, tp, ty, P, xd)
        return row, x0, x, xd

    for V, gamma, chi_dot in ((0.6, 0.25, 0.3), (0.8, -0.3, -0.2), (0.4, 0.5, 0.5)):
        row, x0, x, xd = fly(V, gamma, chi_dot)
        assert row[6] < 1e-10                                             # no sway or heave force left
        assert np.allclose(x[3:5], x0[3:5], atol=1e-6) and np.allclose(x[6:12], x0[6:12], atol=1e-6)
        assert math.isclose(float(np.linalg.norm(xd[0:3])), V, rel_tol=1e-6)
        assert math.isclose(-xd[2] / V, math.sin(gamma), rel_tol=1e-6, abs_tol=1e-9)
        assert math.isclose(xd[5], chi_dot, rel_tol=1e-6)                 # ψ̇ = χ̇: the course turns with it
        assert math.isclose(x[5], chi_dot * 3.0, rel_tol=1e-6)
    # a helix: more than its turn and its climb each, and all of the motors at its demand fraction 1
    V, gamma, chi_dot = 0.5, 0.35, 0.35
    both = turning_climb_utilisation(V, gamma, chi_dot, 0.0, P)[0][4]
    turn = turning_climb_utilisation(V, 0.0, chi_dot * math.cos(gamma), 0.0, P)[0][4]
    climb = float(climb_utilisation(V, gamma, 0.0, P)[0])
    assert both > max(turn, climb) + 0.05, (both, turn, climb)
    frac = demand_fraction(V, gamma, chi_dot, 0.0, P)
    edge = turning_climb_utilisation(V, math.asin(math.sin(gamma) / frac), chi_dot / frac, 0.0, P)[0]
    assert math.isclose(edge[4], 1.0, rel_tol=1e-4)
    T = np.abs(edge[0] / 4 + np.array([-1, 1, -1, 1]) * edge[1] / (4 * P[P_CD]) + np.array([-1, -1, 1, 1]) * edge[2] /
               (4 * P[P_HA]) + np.array([1, -1, -1, 1]) * edge[3] / (4 * P[P_HA]))
    assert math.isclose(T.max() / P[P_TMAX], edge[4], rel_tol=1e-12)   # L⁻¹ of spec §4, written out


def test_the_feasibility_report_holds_a_helix_to_the_motors_at_once():
    """A tight, steep helix the lateral and the vertical check each pass at 80 % needs more than 80 % of the
    motors at once: the report says so, the draws of the missions preset keep no such mission, and a level
    circle's combined fraction is its lateral one."""
    from hippo_experiments import mission_draws as md

    tr = make_trajectory("helix", {"radius": 1.0, "speed": 0.5, "pitch": 3.0})
    f = tr.feasibility()
    assert max(f.speed_fraction, f.lateral_fraction, f.vertical_fraction) <= 0.8 < f.combined_fraction < 1.0, f.report()
    assert "turning climb" in f.report() and f.feasible
    c = make_trajectory("circle", {"radius": 3, "speed": 0.6}).feasibility()
    assert math.isclose(c.combined_fraction, c.lateral_fraction, rel_tol=5e-3)
    for seed in range(3):
        d = md.draw_mission("helix", seed)
        assert d["combined_fraction"] <= md.FEASIBLE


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

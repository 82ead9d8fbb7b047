"""The HippoCampus stack's cascade (docs/hippocampus.md): each stage against hand-derived values, the
mixer's round trip, and the closed loop on the paper's reference."""
import math

import numpy as np
import pytest

from hippo_core.actuators import (HIPPOCAMPUS_CURVE, curve_command, curve_thrust, mix_commands,
                                  motors_from_wrench)
from hippo_core.controller import Controller
from hippo_core.design import controller_options, controller_state
from hippo_core.gains import GainError, default_gain_table, resolve_gain_table
from hippo_core.laws import (D_SIZE, D_Y, LAW_IDS, LAW_LABELS, MEM_SIZE, attitude_from_thrust, evaluate_law,
                             so3_error, thrust_vector)
from hippo_core.model import rotation_matrix
from hippo_core.params import P_CD, P_HA, P_TMAX

C = np.array(HIPPOCAMPUS_CURVE)


def _gains(**kw):
    spec = {"position_gain": 1.0, "velocity_gain": 1.0, "feed_forward": 0.0, "K_p": [5.0, 10.0, 10.0],
            "K_d": [1.0, 1.0, 1.0]}
    spec.update(kw)
    return resolve_gain_table("hippocampus", spec)


def _state(pos=(0, 0, 0), att=(0, 0, 0), nu=(0, 0, 0), om=(0, 0, 0)):
    return np.array([*pos, *att, *nu, *om], dtype=float)


def test_selectable_with_the_published_gains():
    assert "hippocampus" in LAW_IDS and LAW_LABELS["hippocampus"] == "HippoCampus"
    G = default_gain_table("hippocampus")
    assert G[:, 1].tolist() == [1.0, 1.0, 0.0, 5.0, 10.0, 10.0, 1.0, 1.0, 1.0]
    with pytest.raises(GainError, match="position_gain"):
        _gains(position_gain=0.0)


def test_thrust_vector_by_hand(P):
    F = np.empty(3)
    # at the origin, at rest: F = k_p e + k_v Ẋ_ref
    thrust_vector(_state(), np.array([1.0, 2.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0]), _gains(), P, F)
    assert F == pytest.approx([1.5, 2.0, 0.0], abs=1e-15)
    # heading east at 1 m/s: the world velocity is (0, 1, 0), so k_v (Ẋ_ref − Ẋ) = (0, −2, 0) with k_v = 2
    thrust_vector(_state(att=(0, 0, math.pi / 2), nu=(1, 0, 0)), np.array([1.0, 0, 0, 0, 0, 0, 0, 0, 0]),
                  _gains(velocity_gain=2.0), P, F)
    assert F == pytest.approx([1.0, -2.0, 0.0], abs=1e-12)
    # the model feed-forward: M_u Ẍ_ref + |X_u|u|| ‖Ẋ_ref‖ Ẋ_ref, M_u = 1.43 + 1.11, |X_u|u|| = 4.56
    thrust_vector(_state(), np.array([0, 0, 0, 0.3, 0.4, 0, 0.1, 0, -0.2]), _gains(feed_forward=1.0,
                  position_gain=1e-9, velocity_gain=1e-9), P, F)
    assert F == pytest.approx([2.54 * 0.1 + 4.56 * 0.5 * 0.3, 4.56 * 0.5 * 0.4, 2.54 * -0.2], abs=1e-8)
    # hippo3 (linear damping only): M_u Ẍ_ref + |X_u| Ẋ_ref, M_u = 2.31 + 1.11, |X_u| = 5.39
    from hippo_core.params import load_vehicle

    thrust_vector(_state(), np.array([0, 0, 0, 0.3, 0.4, 0, 0.1, 0, -0.2]), _gains(feed_forward=1.0,
                  position_gain=1e-9, velocity_gain=1e-9), load_vehicle("hippo3").packed(), F)
    assert F == pytest.approx([3.42 * 0.1 + 5.39 * 0.3, 5.39 * 0.4, 3.42 * -0.2], abs=1e-8)


def test_attitude_from_thrust_by_hand():
    Rd = np.empty((3, 3))
    fb = np.array([1.0, 0.0, 0.0])
    assert attitude_from_thrust(np.array([1.0, 1.0, 0.0]), 0.0, fb, Rd)        # north-east: yaw 45°, level
    assert Rd == pytest.approx(rotation_matrix(0.0, 0.0, math.pi / 4), abs=1e-15)
    attitude_from_thrust(np.array([2.0, 0.0, -2.0]), 0.0, fb, Rd)                # forward and up: pitch +45°
    assert Rd == pytest.approx(rotation_matrix(0.0, math.pi / 4, 0.0), abs=1e-15)
    attitude_from_thrust(np.array([0.0, 1.0, 0.0]), 0.3, fb, Rd)                 # desired roll about x_d = east
    assert Rd == pytest.approx(rotation_matrix(0.3, 0.0, math.pi / 2), abs=1e-12)
    # no thrust vector: the fallback direction (the stack's last valid attitude)
    fb = np.array([0.0, -1.0, 0.0])
    assert not attitude_from_thrust(np.zeros(3), 0.0, fb, Rd)
    assert Rd[:, 0] == pytest.approx(fb) and Rd == pytest.approx(rotation_matrix(0.0, 0.0, -math.pi / 2), abs=1e-15)
    # straight up: still a rotation
    attitude_from_thrust(np.array([0.0, 0.0, -1.0]), 0.0, np.array([1.0, 0, 0]), Rd)
    assert Rd @ Rd.T == pytest.approx(np.eye(3), abs=1e-12) and np.linalg.det(Rd) == pytest.approx(1.0)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_so3_error_by_hand(axis):
    """R = R_d · rotation about one body axis by α: e_R = sin α along that axis (a rotation of R_d)."""
    e = np.empty(3)
    a = 0.4
    Rd = rotation_matrix(0.1, -0.2, 0.7)
    rot = [rotation_matrix(a, 0, 0), rotation_matrix(0, a, 0), rotation_matrix(0, 0, a)][axis]
    so3_error(Rd @ rot, Rd, e)
    want = np.zeros(3)
    want[axis] = math.sin(a)
    assert e == pytest.approx(want, abs=1e-14)


def test_law_output_by_hand(P):
    """Level, heading north, the reference 1 m east, at rest: F_d = (0, 1, 0), x_d east, R_d = yaw 90°:
    f = 0, e_R = (0, 0, sin(−90°)) = (0, 0, −1), τ_sp = (0, 0, K_p,z) = 10 → U = (0, 0, 0, 10 h_a)."""
    U, diag = np.empty(4), np.empty(D_SIZE)
    dnew = np.empty(MEM_SIZE)
    x = _state(om=(0.0, 0.0, 0.5))
    evaluate_law(LAW_IDS["hippocampus"], 0.0, x, np.array([0, 1.0, 0, 0, 0, 0, 0, 0, 0]), _gains(), P,
                 controller_options()[0], controller_state()[0], dnew, U, diag)
    assert U == pytest.approx([0.0, 0.0, 0.0, P[P_HA] * (10.0 - 1.0 * 0.5)], abs=1e-14)
    assert diag[D_Y + 4] == pytest.approx(-1.0) and dnew[0:3] == pytest.approx([0.0, 1.0, 0.0], abs=1e-15)
    # a roll error acts through C_d (the mixer's ±0.25 on each motor), pitch through h_a
    x = _state(att=(0.2, 0.1, 0.0))
    evaluate_law(LAW_IDS["hippocampus"], 0.0, x, np.array([1.0, 0, 0, 0, 0, 0, 0, 0, 0]), _gains(), P,
                 controller_options()[0], controller_state()[0], dnew, U, diag)
    e = np.empty(3)
    so3_error(rotation_matrix(0.2, 0.1, 0.0), np.eye(3), e)
    assert U[0] == pytest.approx(math.cos(0.1))                          # (R e1)·(1, 0, 0)
    assert U[1:] == pytest.approx([-5.0 * e[0] * P[P_CD], -10.0 * e[1] * P[P_HA], -10.0 * e[2] * P[P_HA]], rel=1e-12)
    # L⁻¹U is the stack's mixer matrix (±0.25 entries) times the setpoints
    T = np.empty(4)
    motors_from_wrench(U[0], U[1], U[2], U[3], P, T)
    sp = np.array([U[0], U[1] / P[P_CD], U[2] / P[P_HA], U[3] / P[P_HA]])
    assert np.abs(T) == pytest.approx(0.25 * np.abs(np.array([[1, -1, -1, 1], [1, 1, -1, -1], [1, -1, 1, -1],
                                                             [1, 1, 1, 1]]) @ sp), rel=1e-12)


def test_controller_scales_all_four_together(vehicle):
    """A wrench beyond the motors: the command is L⁻¹U divided by its largest utilisation (the stack's
    mixer), so the largest |T_i| is the limit and the ratios of the four stay."""
    c = Controller("hippocampus", vehicle=vehicle, sample_period=0.01)
    out = c.step(0, _state(), np.array([30.0, -5.0, 2.0, 0, 0, 0, 0, 0, 0]))
    T = np.empty(4)
    motors_from_wrench(*out.wrench, vehicle.packed(), T)
    lim = vehicle.packed()[P_TMAX]
    assert np.max(np.abs(T)) > lim and out.saturated
    assert np.max(np.abs(out.torque)) == pytest.approx(lim) and out.torque == pytest.approx(T * lim / np.max(np.abs(T)))
    assert out.torque_sat == pytest.approx(out.torque)


def test_thrust_curve_and_its_dead_band():
    """F(n) = a n² + b n + c: F(50) = 12.855 N; no thrust below the root n₀ = 6.575 rev/s (13.15 % of full speed)."""
    n0 = (-C[1] + math.sqrt(C[1] ** 2 - 4 * C[0] * C[2])) / (2 * C[0])
    assert n0 / 50.0 == pytest.approx(0.1315, abs=1e-4)
    assert curve_thrust(1.0, C, 3.0) == pytest.approx(3.0)
    assert curve_thrust(0.99 * n0 / 50, C, 3.0) == 0.0 and curve_thrust(1.01 * n0 / 50, C, 3.0) > 0.0
    u = 0.6
    F = C[0] * (u * 50) ** 2 + C[1] * u * 50 + C[2]
    assert curve_thrust(u, C, 3.0) == pytest.approx(3.0 * F / 12.855, rel=1e-4)


def test_mixer_round_trip():
    """The mixer inverts the curve: curve(mix(T)) = T within the limit; a tiny thrust asks for the edge of
    the dead band; beyond the limit all four are scaled down together in command space."""
    for T in np.linspace(-3.0, 3.0, 61):
        if abs(T) < 1e-6:
            continue
        assert curve_thrust(curve_command(T, C, 3.0), C, 3.0) == pytest.approx(T, rel=1e-12, abs=1e-12)
    assert curve_command(1e-4, C, 3.0) == pytest.approx(0.1315, abs=1e-3)
    assert curve_command(0.0, C, 3.0) == 0.0
    u = np.empty(4)
    T = np.array([6.0, 3.0, -1.5, 0.0])
    assert mix_commands(T, C, 3.0, u)
    raw = np.array([curve_command(t, C, 3.0) for t in T])
    assert np.max(np.abs(u)) == pytest.approx(1.0) and u == pytest.approx(raw / np.max(np.abs(raw)))
    assert not mix_commands(np.array([1.0, -1.0, 0.5, 0.0]), C, 3.0, u) and np.max(np.abs(u)) < 1.0


@pytest.mark.closed_loop
def test_tracks_the_paper_reference():
    """Headless, 100 Hz, the paper's reference, the published gains: the vehicle follows the figure-eight
    (each coordinate correlates with the reference's after 20 s) at a distance well inside the reference's
    own extent (the published gains lag by metres on this vehicle: docs/hippocampus.md §6)."""
    from hippo_experiments.headless import Scenario, run

    r = run(Scenario(law="hippocampus", mode="sampled", rate_hz=100.0, duration=40.0))
    assert r.diverged_at is None
    late = r.t_log >= 20.0
    err = np.linalg.norm(r.ref[late] - r.state[late, 0:3], axis=1)
    assert np.all(np.isfinite(err)) and np.mean(err) < 0.6 * np.mean(np.linalg.norm(r.ref[late], axis=1))
    for i in range(3):
        assert np.corrcoef(r.state[late, i], r.ref[late, i])[0, 1] > 0.9


def test_tuned_variant_is_the_same_cascade(P):
    """``hippocampus_tuned`` runs the same kernel (same gains → same wrench); only its default gains differ."""
    x = _state(att=(0.1, -0.2, 0.4), nu=(0.5, 0.05, 0.0), om=(0.1, 0.2, -0.3))
    ref = np.array([1.0, -0.5, 0.3, 0.4, 0.2, 0.0, 0.1, 0.0, 0.0])
    out = []
    for law in ("hippocampus", "hippocampus_tuned"):
        U, diag, dnew = np.empty(4), np.empty(D_SIZE), np.empty(MEM_SIZE)
        evaluate_law(LAW_IDS[law], 0.0, x, ref, _gains(), P, controller_options()[0], controller_state()[0], dnew, U,
                     diag)
        out.append(U)
    assert np.array_equal(out[0], out[1])
    assert not np.array_equal(default_gain_table("hippocampus"), default_gain_table("hippocampus_tuned"))


@pytest.mark.closed_loop
def test_tuned_gains_track_closer_than_the_published():
    from hippo_experiments.headless import Scenario, run

    e = {law: run(Scenario(law=law, mode="sampled", duration=40.0)).metrics["mean_after_20s"]
         for law in ("hippocampus", "hippocampus_tuned")}
    assert e["hippocampus_tuned"] < 0.2 * e["hippocampus"]


@pytest.mark.closed_loop
def test_the_scenarios_vehicle_is_the_model_and_the_plant():
    """Scenario.vehicle_file (what --vehicle sets in every runner) builds the run exactly as the vehicle
    object handed to run() does, is not the paper's run, and keys a campaign job of its own."""
    from hippo_core.params import load_vehicle
    from hippo_experiments.campaign import job_key
    from hippo_experiments.headless import Scenario, run

    s = Scenario(law="concave_passive", mode="sampled", duration=3.0, vehicle_file="hippo3")
    by_name, by_object = run(s), run(Scenario(law="concave_passive", mode="sampled", duration=3.0),
                                     vehicle=load_vehicle("hippo3"))
    paper = run(Scenario(law="concave_passive", mode="sampled", duration=3.0))
    assert np.array_equal(by_name.state, by_object.state) and not np.array_equal(by_name.state, paper.state)
    assert job_key(s, "v") != job_key(Scenario(law="concave_passive", mode="sampled", duration=3.0), "v")

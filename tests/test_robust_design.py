"""The robust design (docs/sampled-data-design.md §10, issue 10): its estimator, and the closed-loop
targets of the issue it meets, at the issue's conditions (100 Hz, paper scenario, 100 s, mean error
after 20 s). Each figure asserted here is one docs/reality.md's robustness table reports."""
import math

import numpy as np
import pytest

from hippo_core.controller import Controller
from hippo_core.design import (PUBLISHED, SampledDesign, controller_options, make_design, noise_sigmas,
                               robust_design, velocity_gains)
from hippo_core.params import load_vehicle, mismatched
from hippo_core.plant import Plant
from hippo_core.reference import InfinityReference
from hippo_experiments.headless import Scenario, run, run_many

LAWS = ("pd", "passive", "concave_passive")


def _errors(design, laws=LAWS, **kw):
    """{law: (mean error after 20 s, saturation fraction)} of one condition."""
    res = run_many([Scenario(law=law, mode="sampled", design=design, **kw) for law in laws], workers=1)
    return {law: (r["mean_after_20s"], r["saturation_fraction"]) for law, r in zip(laws, res)}


# ---- the estimator ---------------------------------------------------------------------------------
@pytest.mark.unit
def test_velocity_gains_are_the_fixed_point_of_the_riccati_recursion():
    """scipy's DARE for the 2-state filter (velocity, disturbance acceleration) equals the limit of the
    Kalman filter's covariance recursion iterated from an arbitrary start (an independent computation)."""
    ts = 0.01
    sigma = noise_sigmas("tank")
    process = (0.1, 0.5, 0.5, 2.0)
    K = velocity_gains(sigma, process, ts)
    A = np.array([[1.0, ts], [0.0, 1.0]])
    C = np.array([[1.0, 0.0]])
    for g, (s_meas, s_a, s_j) in enumerate(((sigma[2], process[0], process[1]), (sigma[3], process[2], process[3]))):
        Q = np.diag([(s_a * ts) ** 2, (s_j * ts) ** 2])
        R = s_meas ** 2
        P = np.eye(2)
        for _ in range(200000):
            S = (C @ P @ C.T)[0, 0] + R
            L = P @ C.T / S
            P_next = A @ (P - L @ C @ P) @ A.T + Q
            if np.max(np.abs(P_next - P)) < 1e-18:
                break
            P = P_next
        L = (P @ C.T / ((C @ P @ C.T)[0, 0] + R))[:, 0]
        assert np.allclose(K[g], L, rtol=1e-6), (g, K[g], L)
        assert 0.0 < K[g, 0] < 1.0 and K[g, 1] > 0.0
    assert not velocity_gains((0.0, 0.0, 0.0, 0.0), process, ts).any()


def _estimation_errors(mismatch, dist):
    """(measurement error, estimate error) of ν, ω over 35 s of a robust C-Passive run at tank noise."""
    vehicle = load_vehicle()
    ts = 0.01
    ctrl = Controller("concave_passive", vehicle=vehicle, sample_period=ts, design=robust_design("tank"))
    plant = Plant(ts, vehicle=mismatched(vehicle, mismatch, 4), disturbance_scale=dist, noise="tank", seed=4)
    ref = InfinityReference()
    out = ctrl.kernel_args()[-1][0]
    err_meas, err_est = [], []
    for k in range(4000):
        t_ns = k * 10_000_000
        truth = plant.x.copy()
        z = plant.measure(t_ns)
        c = ctrl.step(t_ns, z, np.concatenate(ref.sample(t_ns / 1e9)))
        if k > 500:
            err_meas.append(z[6:12] - truth[6:12])
            err_est.append(out["x_law"][6:12] - truth[6:12])
        plant.step(t_ns, c.torque)
    return np.array(err_meas), np.array(err_est)


@pytest.mark.closed_loop
@pytest.mark.parametrize("mismatch,dist,rate_gain", [(0.0, 0.0, 1.3), (0.2, 1.0, 1.05)])
def test_the_estimator_removes_velocity_noise_without_bias(mismatch, dist, rate_gain):
    """The velocities the law sees (robust design, tank noise) are at least twice closer to the truth than
    the measurement (measured: 3.4–3.7× with the model exact, 3.2–3.6× with a plant 20 % off and the
    disturbance); the rates are closer too, less so where the model is off (1.5–1.8×, and 1.1–1.5×:
    the angular model error is large against 0.3°/s of noise); no bias in any (the disturbance states
    absorb what the model gets wrong)."""
    em, ee = _estimation_errors(mismatch, dist)
    rms_m, rms_e = np.sqrt((em ** 2).mean(0)), np.sqrt((ee ** 2).mean(0))
    assert np.all(rms_e[:3] < 0.5 * rms_m[:3]), (rms_e, rms_m)                 # u, v, w
    assert np.all(rms_e[3:] * rate_gain < rms_m[3:]), (rms_e, rms_m)          # p, q, r
    assert np.all(np.abs(ee.mean(0)) < 0.15 * rms_m), ee.mean(0) / rms_m


# ---- the targets -----------------------------------------------------------------------------
@pytest.mark.closed_loop
def test_no_imperfection_c_passive_stays_within_the_paper_figures():
    """Without noise, lag or mismatch the robust design keeps C-Passive ≤ 0.018 / 0.037 m (issue 10)."""
    d = make_design("robust", estimator_noise="tank")
    for dist, target in ((False, 0.018), (True, 0.037)):
        e = _errors(d, disturbance=dist)
        assert e["concave_passive"][0] <= target, e
        assert e["concave_passive"][0] < min(e["pd"][0], e["passive"][0]), e


@pytest.mark.closed_loop
@pytest.mark.parametrize("seed", [0, 5])
def test_tank_noise_today_loses_the_reference_the_robust_design_tracks_and_c_passive_leads(seed):
    """tank noise: today's design (§3–§9) loses the reference (C-Passive > 0.5 m); the robust design keeps
    C-Passive ≤ 0.030 m without and ≤ 0.050 m with the disturbance, the best of the three laws."""
    today = _errors(SampledDesign(), laws=("concave_passive",), odom_noise="tank", seed=seed)
    assert today["concave_passive"][0] > 0.5
    d = robust_design("tank")
    for dist, target in ((False, 0.030), (True, 0.050)):
        e = _errors(d, odom_noise="tank", seed=seed, disturbance=dist)
        assert e["concave_passive"][0] <= target, e
        assert e["concave_passive"][0] < min(e["pd"][0], e["passive"][0]), e


@pytest.mark.closed_loop
def test_a_known_50_ms_motor_lag_and_an_unknown_20_ms_one():
    """Motors with τ = 50 ms that the controller knows: C-Passive ≤ 0.020 / 0.040 m (today's design:
    0.46 m without disturbance); τ = 20 ms that it does not know: no worse than Passive."""
    today = _errors(SampledDesign(), laws=("concave_passive",), motor_lag="0.05")
    assert today["concave_passive"][0] > 0.3
    known = robust_design("tank", model_motor_lag=0.05)
    for dist, target in ((False, 0.020), (True, 0.040)):
        e = _errors(known, motor_lag="0.05", disturbance=dist)
        assert e["concave_passive"][0] <= target, e
    unknown = robust_design("tank")
    for dist in (False, True):
        e = _errors(unknown, laws=("passive", "concave_passive"), motor_lag="0.02", disturbance=dist)
        assert e["concave_passive"][0] <= e["passive"][0], e


@pytest.mark.closed_loop
def test_mismatch_without_disturbance_c_passive_best_and_bounded():
    """A plant 20 % off the model (8 draws, no disturbance): C-Passive is the best law and ≤ 0.3 m."""
    d = robust_design("tank")
    for seed in range(8):
        e = _errors(d, mismatch=0.2, seed=seed)
        assert e["concave_passive"][0] <= 0.3, (seed, e)
        assert e["concave_passive"][0] < min(e["pd"][0], e["passive"][0]), (seed, e)


@pytest.mark.closed_loop
def test_mismatch_with_disturbance_c_passive_best_and_actuator_limited_where_it_is_large():
    """A plant 20 % off the model with the disturbance (8 draws): C-Passive is the best law in each. The
    draw with the largest error (seed 0, 0.31 m; Passive 0.32 m) is limited by the motors: with 25 %
    more torque on plant and model, it falls below 0.1 m."""
    import dataclasses

    d = robust_design("tank")
    for seed in range(8):
        e = _errors(d, mismatch=0.2, seed=seed, disturbance=True)
        assert e["concave_passive"][0] < min(e["pd"][0], e["passive"][0]), (seed, e)
    v = load_vehicle()
    strong = dataclasses.replace(v, motor_limit=1.25 * v.motor_limit)
    weak = run(Scenario(law="concave_passive", mode="sampled", design=d, mismatch=0.2, seed=0, disturbance=True))
    more = run(Scenario(law="concave_passive", mode="sampled", design=d, mismatch=0.2, seed=0, disturbance=True),
               vehicle=strong)
    assert weak.metrics["mean_after_20s"] > 0.25 and more.metrics["mean_after_20s"] < 0.1


@pytest.mark.closed_loop
def test_everything_at_once_50_draws():
    """tank noise, τ = 50 ms motors the controller takes for 25 ms, a plant 20 % off, the disturbance:
    over 50 draws C-Passive is the best law in ≥ 90 % and its median ≤ 0.08 m (issue 10; measured
    47/50 and 0.051 m, as in the campaign)."""
    d = robust_design("tank", model_motor_lag=0.025)
    sc = [Scenario(law=law, mode="sampled", design=d, odom_noise="tank", motor_lag="0.05", mismatch=0.2, seed=seed,
                   disturbance=True, log_rate_hz=1.0) for seed in range(50) for law in LAWS]
    res = run_many(sc, workers=2)
    e = np.array([r["mean_after_20s"] for r in res]).reshape(50, 3)
    best = np.sum(e[:, 2] < np.minimum(e[:, 0], e[:, 1]))
    assert best >= 45 and np.median(e[:, 2]) <= 0.08, (best, np.median(e[:, 2]))


@pytest.mark.closed_loop
def test_the_robust_preset_and_its_overrides():
    """make_design: 'sampled' is today's design bit for bit; 'robust' assumes tank noise unless told, turns
    its estimator off for none, takes the controller's motor lag and any field as an override."""
    assert make_design() == SampledDesign() and make_design(published=True) == PUBLISHED
    r = make_design("robust")
    assert r.estimator_noise == noise_sigmas("tank") and r.velocity_estimator and r.describe() == "robust"
    quiet = make_design("robust", estimator_noise="none")
    assert not quiet.velocity_estimator and not quiet.disturbance_feedforward
    o = controller_options(0.01, make_design("robust", model_motor_lag=(0.05, 0.03), guidance_gain=4.0))[0]
    assert (o["model_tau_up"], o["model_tau_down"], o["guidance_gain"]) == (0.05, 0.03, 4.0)
    assert math.isclose(o["attitude_cap"], 0.3 / (0.01 + 0.05))
    with pytest.raises(ValueError, match="unknown design"):
        make_design("fast")
    with pytest.raises(ValueError, match="approach_speed"):
        make_design("robust", approach_speed=-1.0)


@pytest.mark.ros
def test_the_controller_node_builds_the_robust_design_as_the_headless_runner_does():
    import rclpy
    from rclpy.parameter import Parameter

    from hippo_controller.controller_node import ControllerNode
    from ros_harness import domain_id

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    try:
        node = ControllerNode(context=ctx, parameter_overrides=[
            Parameter("design", value="robust"), Parameter("model_motor_lag", value=[0.05, 0.05])])
        want = controller_options(0.01, make_design("robust", model_motor_lag=0.05))
        assert node.controller.options.tobytes() == want.tobytes()
        node.destroy_node()
        with pytest.raises(Exception, match="design"):
            ControllerNode(context=ctx, parameter_overrides=[Parameter("design", value="fast")])
    finally:
        ctx.try_shutdown()

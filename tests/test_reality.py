"""The plant's imperfections (issue 10), through the one plant step: odometry noise and random-walk
biases (seeded, counter-based), the motors' first-order lag, model mismatch; the same in the
simulator node and the headless loop."""
import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry

from hippo_core.design import NOISE_PROFILES, motor_lag, noise_sigmas
from hippo_core.params import ParameterError, load_vehicle, mismatched
from hippo_core.plant import Plant
from hippo_experiments.headless import Scenario, ScenarioError, run
from hippo_ros.common import RELIABLE, ns_from_stamp
from ros_harness import Suite

PERIOD_NS = 10_000_000


@pytest.mark.unit
def test_noise_statistics_match_the_profile():
    """Sample σ within 5 % over 10⁵ draws per component, mean near 0, components uncorrelated."""
    plant = Plant(0.01, noise="tank", seed=3)
    z = np.array([plant.measure(k * PERIOD_NS) for k in range(100_000)])
    want = np.repeat(noise_sigmas("tank"), 3)
    assert np.allclose(np.std(z, axis=0), want, rtol=0.05)
    assert np.all(np.abs(np.mean(z, axis=0)) < 4 * want / math.sqrt(z.shape[0]))
    c = np.corrcoef(z.T)
    assert np.max(np.abs(c - np.eye(12))) < 0.02
    # the profiles are the issue's, in m, deg, m/s, deg/s
    assert NOISE_PROFILES["good"] == (1e-3, 0.1, 5e-3, 0.1)
    assert noise_sigmas("1e-3,0.1,5e-3,0.1") == noise_sigmas("good")
    with pytest.raises(ValueError, match="odometry noise 'loud'"):
        noise_sigmas("loud")


@pytest.mark.unit
def test_noise_is_a_function_of_seed_and_tick():
    a, b, c = Plant(0.01, noise="harsh", seed=1), Plant(0.01, noise="harsh", seed=1), Plant(0.01, noise="harsh", seed=2)
    za = [a.measure(k * PERIOD_NS) for k in range(50)]
    zb = [b.measure(k * PERIOD_NS) for k in range(50)]
    zc = [c.measure(k * PERIOD_NS) for k in range(50)]
    assert np.array_equal(za, zb) and not np.allclose(za, zc)
    assert np.array_equal(Plant(0.01).measure(0), np.zeros(12))          # no noise: the true state itself


@pytest.mark.unit
def test_bias_random_walk_grows_like_sqrt_t():
    """With only a bias walk of σ_b per √s, the measured position after T s has σ ≈ σ_b √T over seeds."""
    ends = []
    for seed in range(400):
        p = Plant(0.01, bias_walk=(0.01, 0.0, 0.0, 0.0), seed=seed)
        for k in range(100):
            z = p.measure(k * PERIOD_NS)
        ends.append(z[0])
    assert math.isclose(np.std(ends), 0.01 * math.sqrt(1.0), rel_tol=0.15)


@pytest.mark.unit
def test_motor_lag_step_response():
    """Spin-up from 0 to a step T_c: T(t) = T_c (1 − e^(−t/τ_up)) at every tick; spin-down with τ_down."""
    tau_up, tau_down = 0.05, 0.02
    plant = Plant(0.01, motor_lag=(tau_up, tau_down))
    cmd = np.array([1.0, -1.0, 0.5, 2.0])
    for k in range(1, 31):
        plant.step((k - 1) * PERIOD_NS, cmd)
        t = k * 0.01
        assert np.allclose(plant._state[0]["motor"], cmd * (1 - math.exp(-t / tau_up)), rtol=1e-12, atol=1e-14)
    start = plant._state[0]["motor"].copy()
    for k in range(1, 11):
        plant.step((30 + k - 1) * PERIOD_NS, np.zeros(4))
        assert np.allclose(plant._state[0]["motor"], start * math.exp(-k * 0.01 / tau_down), rtol=1e-12, atol=1e-14)
    # the applied torque of a tick is the mean over it, between the torques at its ends
    assert np.all(np.abs(plant.applied) <= np.abs(start))
    assert motor_lag("0.05") == (0.05, 0.05) and motor_lag("0.05,0.02") == (0.05, 0.02)
    with pytest.raises(ValueError, match="motor lag"):
        motor_lag("-1")


@pytest.mark.unit
def test_mismatch_draws_are_reproducible_and_within_their_ranges():
    v = load_vehicle()
    a, b, c = mismatched(v, 0.2, 7), mismatched(v, 0.2, 7), mismatched(v, 0.2, 8)
    assert a == b and a != c and mismatched(v, 0.0, 7) == v
    m = a.mass / v.mass
    assert 0.8 <= m <= 1.2
    assert np.all((0.8 <= np.array(a.inertia) / v.inertia) & (np.array(a.inertia) / v.inertia <= 1.2))
    assert np.all((0.7 <= np.array(a.damping_linear) / v.damping_linear)
                  & (np.array(a.damping_linear) / v.damping_linear <= 1.3))
    w = a.restoring_moment / v.restoring_moment
    assert 0.8 <= w <= 1.2
    with pytest.raises(ParameterError, match="mismatch"):
        mismatched(v, 0.7, 1)


@pytest.mark.closed_loop
def test_headless_summary_names_every_imperfection():
    r = run(Scenario(law="passive", mode="sampled", duration=1.0, odom_noise="good", motor_lag="0.02",
                     mismatch=0.1, seed=5))
    s = r.summary()
    assert (s["odom_noise"], s["motor_lag"], s["mismatch"], s["seed"]) == ("good", "0.02", 0.1, 5)
    with pytest.raises(ScenarioError, match="odometry noise"):
        Scenario(mode="sampled", odom_noise="loud").validate()
    with pytest.raises(ScenarioError, match="sampled mode"):
        Scenario(mode="paper", odom_noise="good").validate()
    from hippo_core.design import make_design

    with pytest.raises(ScenarioError, match="robust design belongs to the sampled mode"):
        Scenario(mode="paper", design=make_design("robust")).validate()


def _lockstep(seed, ctl=None, **sim):
    s = Suite(sim={"duration": 5.0, "disturbance": True, "odometry_noise": "tank", "motor_lag": [0.05, 0.03],
                   "mismatch": 0.2, "seed": seed, **sim}, ctl={"control_law": "concave_passive", **(ctl or {})})
    truth, cov = [], []
    s.probe.node.create_subscription(Odometry, "ground_truth/odometry",
                                     lambda m: truth.append((ns_from_stamp(m.header.stamp), m)), RELIABLE)
    s.probe.node.create_subscription(Odometry, "odometry", lambda m: cov.append((list(m.pose.covariance),
                                                                                 list(m.twist.covariance))), RELIABLE)
    try:
        s.run_to_end()
        s.spin_until(lambda: len({ns for ns, _ in truth}) >= 501, timeout=30)
        _, X = s.probe.odometry_array()
        from hippo_core.conventions import YawUnwrapper, state_from_odometry

        yaw, seen = YawUnwrapper(), {}
        for ns, m in sorted(truth, key=lambda p: p[0]):
            seen.setdefault(ns, state_from_odometry(m, yaw))
        T = np.array([seen[k] for k in sorted(seen)])
        return X, T, cov[0], sorted(s.probe.cmd)
    finally:
        s.close()


@pytest.mark.ros
def test_lockstep_with_noise_lag_and_mismatch_equals_headless_and_is_seeded():
    X1, T1, cov, cmd1 = _lockstep(11)
    r = run(Scenario(law="concave_passive", mode="sampled", duration=5.0, disturbance=True, odom_noise="tank",
                     motor_lag="0.05,0.03", mismatch=0.2, seed=11))
    assert T1.shape == r.state.shape
    assert np.max(np.abs(T1[:, :3] - r.state[:, :3])) < 1e-9          # the true states agree
    assert np.max(np.abs(X1[:, :3] - T1[:, :3])) > 1e-3                 # and the controller saw noisy ones
    sp, sa, sv, sr = noise_sigmas("tank")
    assert np.allclose(np.diag(np.reshape(cov[0], (6, 6))), [sp ** 2] * 3 + [sa ** 2] * 3)
    assert np.allclose(np.diag(np.reshape(cov[1], (6, 6))), [sv ** 2] * 3 + [sr ** 2] * 3)
    X2, T2, _, cmd2 = _lockstep(11)
    assert np.array_equal(T1, T2) and cmd1 == cmd2                     # one seed: bitwise the same run
    X3, T3, _, _ = _lockstep(12)
    assert not np.allclose(T1, T3)                                      # another seed: another run


# ---- toward a design that survives them (experimental options of the sampled-data design) -------------
from hippo_core.design import SampledDesign, estimator_gains  # noqa: E402

ROBUST = dict(guidance="velocity", guidance_gain=8.0, derivative_filter=0.1)


@pytest.mark.unit
def test_estimator_gains_solve_the_scalar_riccati_equation():
    """scipy's DARE for the kinematic filter equals the closed form P = (q + √(q² + 4qr))/2, L = P/(P + r)."""
    sp, sa, sv, sr = noise_sigmas("tank")
    ts = 0.01
    for (s_meas, s_rate), L in zip(((sp, sv), (sa, sr)), estimator_gains((sp, sa, sv, sr), ts)):
        q, r = (s_rate * ts) ** 2, s_meas ** 2
        P = (q + math.sqrt(q * q + 4 * q * r)) / 2
        assert math.isclose(L, P / (P + r), rel_tol=1e-9)
    assert estimator_gains((0, 0, 0, 0), ts) == [0.0, 0.0]


@pytest.mark.closed_loop
@pytest.mark.parametrize("law", ["passive", "concave_passive"])
def test_velocity_guidance_filters_and_estimator_track_under_tank_noise(law):
    """Tank noise (5 mm, 0.3°, 1 cm/s, 0.3°/s): today's design loses the reference (> 0.5 m mean error
    after 20 s); velocity guidance with analytic Θ̇_d, command filters and the kinematic Kalman filter
    tracks within 3 cm, and changes little without noise."""
    sc = dict(law=law, mode="sampled", duration=40.0, odom_noise="tank", seed=2, log_rate_hz=1.0)
    today = run(Scenario(**sc)).metrics["mean_after_20s"]
    robust = SampledDesign(**ROBUST, estimator_noise=noise_sigmas("tank"))
    new = run(Scenario(**sc, design=robust)).metrics["mean_after_20s"]
    assert today > 0.5 and new < 0.03
    calm = run(Scenario(**dict(sc, odom_noise="none"), design=robust)).metrics["mean_after_20s"]
    assert calm < 0.02


@pytest.mark.ros
def test_the_controller_node_takes_the_experimental_design_options():
    """The node builds the same controller options as the headless runner for the same design."""
    import rclpy
    from rclpy.parameter import Parameter

    from hippo_controller.controller_node import ControllerNode
    from hippo_core.design import controller_options
    from ros_harness import domain_id

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    try:
        node = ControllerNode(context=ctx, parameter_overrides=[
            Parameter("guidance", value="velocity"), Parameter("guidance_gain", value=8.0),
            Parameter("derivative_filter", value=0.1), Parameter("estimator_noise", value="tank")])
        want = controller_options(0.01, SampledDesign(**ROBUST, estimator_noise=noise_sigmas("tank")))
        assert node.controller.options.tobytes() == want.tobytes()
        node.destroy_node()
        with pytest.raises(Exception, match="odometry noise 'loud'"):
            ControllerNode(context=ctx, parameter_overrides=[Parameter("estimator_noise", value="loud")])
    finally:
        ctx.try_shutdown()


@pytest.mark.closed_loop
def test_headless_bias_walk_reaches_the_plant():
    a = run(Scenario(law="passive", mode="sampled", duration=2.0, bias_walk=(0.05, 0.0, 0.0, 0.0), seed=1))
    b = run(Scenario(law="passive", mode="sampled", duration=2.0))
    assert a.summary()["bias_walk"] == [0.05, 0.0, 0.0, 0.0] and not np.allclose(a.state, b.state)
    with pytest.raises(ScenarioError, match="bias_walk"):
        Scenario(mode="sampled", bias_walk=(0.1, -1.0, 0.0, 0.0)).validate()


@pytest.mark.ros
def test_lockstep_with_the_robust_design_equals_headless():
    """The robust design (estimator, disturbance states, the controller's motor-lag model) through the ROS
    lockstep equals the headless run of the same seed, with noise, lag and mismatch, to 1e-9 m."""
    from hippo_core.design import make_design

    X1, T1, _, _ = _lockstep(7, ctl={"design": "robust", "model_motor_lag": [0.05, 0.03]})
    r = run(Scenario(law="concave_passive", mode="sampled", duration=5.0, disturbance=True, odom_noise="tank",
                     motor_lag="0.05,0.03", mismatch=0.2, seed=7,
                     design=make_design("robust", model_motor_lag=(0.05, 0.03))))
    assert T1.shape == r.state.shape
    assert np.max(np.abs(T1[:, :3] - r.state[:, :3])) < 1e-9

"""Closed-loop behaviour of the headless runner: the paper's claims, the spec's numerical facts,
and the sampled mode against the continuous-time one."""
import numpy as np
import pytest

from hippo_core.params import P_TMAX
from hippo_experiments.headless import Scenario, ScenarioError, paper_comparison, run, run_many


@pytest.fixture(scope="module")
def comparison():
    res = run_many(paper_comparison(mode="paper", duration=100.0))
    return {(s["law"], s["disturbance"]): s for s in res}


def test_paper_claims_without_disturbance(comparison):
    """Fig. 5: all three track; C-Passive < Passive < PD in mean error after 20 s."""
    m = {law: comparison[(law, "off")]["mean_after_20s"] for law in ("pd", "passive", "concave_passive")}
    assert all(comparison[(law, "off")]["max_after_20s"] < 0.3 for law in m)
    assert m["concave_passive"] < m["passive"] < m["pd"]


def test_paper_claims_with_disturbance(comparison):
    """Fig. 7: PD diverges from the reference, Passive stays bounded, C-Passive is best."""
    pd, pa, cp = (comparison[(law, "on")] for law in ("pd", "passive", "concave_passive"))
    assert pd["mean_after_20s"] > 1.0 and pd["max_after_20s"] > 5.0
    assert pa["max_after_20s"] < 0.5
    assert cp["mean_after_20s"] < pa["mean_after_20s"] and cp["rms"] < pa["rms"]


@pytest.mark.parametrize("law", ["pd", "passive", "concave_passive", "concave_pd"])
def test_each_law_tracks_short_horizon(law, P):
    r = run(Scenario(law=law, duration=12.0))
    assert r.diverged_at is None
    late = r.t >= 6.0
    assert np.max(r.error[late]) < 0.25, law
    assert np.all(np.abs(r.torque_sat) <= P[P_TMAX])


@pytest.mark.parametrize("law,t_thrust", [("passive", 0.16), ("concave_passive", 0.23)])
def test_no_thrust_while_turning_on_the_spot(law, t_thrust):
    """Spec §4/§13: the initial yaw demand saturates all motors in the yaw pattern: f = 0 until ≈ t_thrust."""
    r = run(Scenario(law=law, duration=0.4, log_rate_hz=1e4))
    f = r.torque_sat.sum(axis=1)
    first = r.t_log[np.nonzero(np.abs(f) > 1e-12)[0][0]]
    assert abs(first - t_thrust) < 0.01
    assert np.all(r.saturated[1:int(0.1 / 1e-4)])


def test_saturation_invariant_along_runs(P):
    lim = P[P_TMAX]
    r = run(Scenario(law="concave_passive", disturbance=True, duration=5.0, log_rate_hz=1e4))
    assert np.all(np.abs(r.torque_sat) <= lim)
    free = ~r.saturated
    assert np.array_equal(r.torque_sat[free], r.torque[free])
    assert np.all(np.abs(r.torque[r.saturated]).max(axis=1) > lim)


@pytest.mark.parametrize("law", ["pd", "passive", "concave_pd"])
def test_coarser_step_changes_little_except_concave_passive(law):
    """Spec §13: Passive, C-PD and PD without disturbance are unchanged to 4 digits at h = 1e-3."""
    a = run(Scenario(law=law)).metrics["mean_after_20s"]
    b = run(Scenario(law=law, step=1e-3)).metrics["mean_after_20s"]
    assert abs(a - b) / a < 1e-4


def test_concave_passive_needs_the_fine_step():
    """Spec §9/§13: the C-Passive rate loop (λ ≈ −2.45e4 1/s) is unstable for ode3 at h = 1e-3."""
    fine = run(Scenario(law="concave_passive", duration=30.0)).metrics
    coarse = run(Scenario(law="concave_passive", duration=30.0, step=1e-3)).metrics
    assert fine["mean_after_20s"] < 0.03
    assert coarse["saturation_fraction"] > 0.95 and coarse["mean_after_20s"] > 10 * fine["mean_after_20s"]


@pytest.mark.parametrize("law", ["pd", "passive"])
def test_sampled_mode_converges_to_paper_mode(law):
    """The sampled loop at a high rate agrees with the continuous-time loop (O(Ts) difference)."""
    ref = run(Scenario(law=law, duration=20.0, log_rate_hz=1000))
    diffs = []
    for rate in (2000.0, 10000.0):
        s = run(Scenario(law=law, duration=20.0, mode="sampled", rate_hz=rate, log_rate_hz=1000))
        diffs.append(np.max(np.abs(s.state[:, 0:3] - ref.state[:, 0:3])))
    assert diffs[1] < 1e-3                 # 10 kHz: within a millimetre over 20 s
    assert diffs[1] < diffs[0] / 3         # and converging with Ts


@pytest.mark.parametrize("law,rate", [("pd", 100.0), ("passive", 200.0), ("passive", 1000.0)])
def test_sampled_substep_is_converged(law, rate):
    """Halving the RK4 substep (1 ms → 0.5 ms) changes a closed-loop run by < 1e-8 m.

    (Passive at 100 Hz is left out on purpose: its rate loop has a discrete pole of −1.45 and
    chatters at the limit (spec §13); that loop amplifies any perturbation, round-off included.)"""
    a = run(Scenario(law=law, mode="sampled", rate_hz=rate, duration=10.0, disturbance=True))
    b = run(Scenario(law=law, mode="sampled", rate_hz=rate, duration=10.0, disturbance=True, max_substep=5e-4))
    assert np.max(np.abs(a.state[:, 0:3] - b.state[:, 0:3])) < 1e-8


def test_disturbance_injections(P):
    """Spec §5/§12.2: the authors add d(t) to v̇ (an acceleration, τ_d = M d); as a generalised force
    the same numbers give v̇ += M⁻¹ d."""
    from hippo_core.disturbance import INJECT_ACCELERATION, INJECT_FORCE, add_disturbance, disturbance_signal

    t = 3.7
    acc, force = np.zeros(12), np.zeros(12)
    add_disturbance(t, 1.0, INJECT_ACCELERATION, P, acc)
    add_disturbance(t, 1.0, INJECT_FORCE, P, force)
    d = np.array([disturbance_signal(t, i) for i in range(6)])
    assert np.array_equal(acc[6:], d) and np.all(acc[:6] == 0)
    assert np.allclose(force[6:], d / P[0:6], rtol=1e-15)
    assert np.isclose(d[0], 0.2 * np.sin(0.1 * t + 1.0)) and np.isclose(d[5], 0.1 * np.sin(0.15 * t + 3.0))


@pytest.mark.parametrize("kw,match", [
    ({"law": "lqr"}, "unknown control law 'lqr'"),
    ({"mode": "fast"}, "unknown mode 'fast'"),
    ({"mode": "sampled", "rate_hz": 0.0}, "'rate_hz' must be a positive"),
    ({"mode": "sampled", "rate_hz": -5.0}, "'rate_hz' must be a positive"),
    ({"step": 0.0}, "'step' must be a positive"),
    ({"duration": -1.0}, "'duration' must be a positive"),
    ({"x0": (0.0,) * 11}, "'x0' must be 12 finite numbers"),
    ({"x0": (float("nan"),) * 12}, "'x0' must be 12 finite numbers"),
])
def test_bad_scenarios_rejected(kw, match):
    with pytest.raises(ScenarioError, match=match):
        run(Scenario(**kw))


def test_duration_must_be_whole_periods():
    with pytest.raises(ScenarioError, match="not a whole number of control periods"):
        run(Scenario(mode="sampled", rate_hz=100.0, duration=0.015))


@pytest.fixture(scope="module")
def latency_runs():
    sc = [Scenario(law="concave_passive", disturbance=True, mode="sampled", rate_hz=100.0, delay_ticks=d, predict=p)
          for d, p in ((0, False), (1, False), (1, True))]
    return dict(zip(("none", "delayed", "predicted"), run_many(sc)))


def test_one_period_latency_costs_concave_passive_under_disturbance(latency_runs):
    assert latency_runs["none"]["mean_after_20s"] < 0.037
    # the command acting a period late: the error after 20 s more than doubles
    assert latency_runs["delayed"]["mean_after_20s"] > 2 * latency_runs["none"]["mean_after_20s"]


def test_prediction_recovers_the_targets_within_a_millimetre(latency_runs):
    """With the one-step prediction through the queued command: the targets (mean ≤ 0.037 m, max ≤
    0.24 m after 20 s, with disturbance) within 1 mm, and the no-latency mean error within 1 mm."""
    p = latency_runs["predicted"]
    assert abs(p["mean_after_20s"] - latency_runs["none"]["mean_after_20s"]) < 1e-3
    assert p["mean_after_20s"] <= 0.037 + 1e-3 and p["max_after_20s"] <= 0.24 + 1e-3


def test_delay_applies_commands_late(P):
    """delay_ticks = 2: the applied torque at sample k is the command computed at k − 2 (zero before)."""
    r = run(Scenario(law="pd", mode="sampled", rate_hz=100.0, duration=0.5, delay_ticks=2))
    ref = run(Scenario(law="pd", mode="sampled", rate_hz=100.0, duration=0.5))
    assert np.all(r.torque_sat[:2] == 0.0)
    assert np.array_equal(r.torque_sat[2:4], np.clip(r.torque[0:2], -P[P_TMAX], P[P_TMAX]))
    assert not np.array_equal(r.state[-1], ref.state[-1])

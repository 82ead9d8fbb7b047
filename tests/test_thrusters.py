"""The plant's thrusters (docs/hippocampus.md §7): ideal = today's plant bit for bit; the HippoCampus
profile's curve, dead band, reverse asymmetry, rotor lag and transport delay; the controller's inverse."""
import math

import numpy as np
import pytest
import yaml

from hippo_core.actuators import SATURATION_MODES, curve_thrust, saturate, wrench_from_motors
from hippo_core.controller import Controller
from hippo_core.params import P_TMAX
from hippo_core.plant import Plant
from hippo_core.step import advance_plant
from hippo_core.thrusters import THRUSTER_PROFILES, load_thrusters, thruster_overrides

HC = THRUSTER_PROFILES["hippocampus"]
TS = 0.01


def _plant(vehicle, thrusters, **kw):
    return Plant(TS, vehicle=vehicle, thrusters=thrusters, **kw)


def _motor(p):
    return p._state[0]["motor"].copy()


def test_ideal_is_the_plant_without_a_thruster_stage(vehicle, P):
    """``ideal``: every tick is exactly (==) the RK4 advance under L·sat(command), the plant as it was."""
    p = _plant(vehicle, "ideal")
    x = np.zeros(12)
    work = [np.empty(12) for _ in range(5)]
    rng = np.random.default_rng(3)
    for k in range(50):
        cmd = rng.uniform(-4.0, 4.0, 4)
        sat = np.empty(4)
        saturate(cmd, P, SATURATION_MODES["clip"], sat)
        advance_plant(k * TS, x, TS, p.n_sub, *wrench_from_motors(sat, P), P, 0.0, 0, *work)
        p.step(k * 10_000_000, cmd)
        assert np.array_equal(p.x, x) and np.array_equal(p.applied, sat)


def test_profile_values_and_overrides(tmp_path):
    assert HC.curve == (3.313e-3, 0.1086, -0.8576) and HC.n_max == 50.0 and HC.reverse == 0.78
    assert HC.lag == 0.05 and HC.delay == 0.11 and HC.delay_ticks(0.01) == 11
    o = thruster_overrides(HC, reverse=0.9, lag=0.0, delay=0.02)
    assert (o.reverse, o.lag, o.delay, o.curve) == (0.9, 0.0, 0.02, HC.curve)
    f = tmp_path / "mine.yaml"
    f.write_text("base: hippocampus\nreverse: {value: 0.5, unit: '1'}\ndelay: 0\n")
    m = load_thrusters(str(f))
    assert m.name == "mine" and m.reverse == 0.5 and m.delay == 0.0 and m.curve == HC.curve
    with pytest.raises(ValueError, match="reverse must be in"):
        thruster_overrides(HC, reverse=1.5)
    with pytest.raises(ValueError, match="give one of ideal, hippocampus"):
        load_thrusters("t300")
    f.write_text("base: hippocampus\nspeed: 3\n")
    with pytest.raises(ValueError, match="unknown field"):
        load_thrusters(str(f))
    # fields(): the profile as a file that loads back to it (launch.sh writes the --thruster-* overrides so)
    for p in (HC, o, load_thrusters("ideal"), thruster_overrides(HC, curve="0.004,0.1,-0.5", n_max=40)):
        f.write_text(yaml.safe_dump({"thrusters": p.fields()}))
        assert load_thrusters(str(f)).fields() == p.fields(), p


def test_step_response_delay_then_first_order_rotor(vehicle, P):
    """A step to half speed at t = 0: no thrust for the 11 ticks of the delay, then the rotor speed
    u(t) = ½(1 − e^(−(t − 0.11)/τ)) exactly, and the thrust is the curve's at that speed."""
    lim = P[P_TMAX]
    p = _plant(vehicle, "hippocampus")
    C = HC.curve_array()
    for k in range(80):
        p.step(k * 10_000_000, np.full(4, 0.5 * lim))
        t_end = (k + 1) * TS
        if k < 11:
            assert np.all(p.applied == 0.0) and np.all(p.x == 0.0)
        else:
            u = 0.5 * (1.0 - math.exp(-(t_end - 0.11) / 0.05))
            assert _motor(p) == pytest.approx(np.full(4, curve_thrust(u, C, lim)), rel=1e-9, abs=1e-12)
    assert _motor(p)[0] == pytest.approx(curve_thrust(0.5, C, lim), rel=1e-5)     # 13.8 τ after the delay


def test_dead_band_asymmetry_and_limit(vehicle, P):
    lim = P[P_TMAX]
    nodelay = thruster_overrides(HC, lag=0.0, delay=0.0)
    # below 13.15 % of full speed: no thrust at all, the vehicle stays exactly where it is
    p = _plant(vehicle, nodelay)
    for k in range(20):
        p.step(k * 10_000_000, np.array([0.13, -0.13, 0.1, 0.05]) * lim)
    assert np.all(p.applied == 0.0) and np.all(p.x == 0.0)
    # reverse gives 0.78 of the forward thrust at the same |command|; full command gives the motor limit;
    # beyond it the command saturates
    p = _plant(vehicle, nodelay)
    p.step(0, np.array([0.6, -0.6, 1.0, 2.0]) * lim)
    a = p.applied
    assert a[1] == pytest.approx(-0.78 * a[0], rel=1e-12) and a[2] == pytest.approx(lim) and a[3] == pytest.approx(lim)
    F = lambda n: 3.313e-3 * n * n + 0.1086 * n - 0.8576          # noqa: E731
    assert a[0] == pytest.approx(lim * F(30.0) / F(50.0), rel=1e-12)
    assert 0.0 < F(0.1316 * 50) and F(0.1314 * 50) < 0.0


def test_allocation_inverts_the_curve(vehicle, P):
    """The controller's allocation ``hippocampus`` sends the commands whose thrust (through the same curve,
    no lag, no delay) is L⁻¹U: the plant then applies exactly the thrusts the law asked for."""
    nodelay = thruster_overrides(HC, lag=0.0, delay=0.0)
    c = Controller("hippocampus", vehicle=vehicle, sample_period=TS, allocation=nodelay)
    lin = Controller("hippocampus", vehicle=vehicle, sample_period=TS)
    x = np.zeros(12)
    ref = np.array([0.5, 0.2, 0.1, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    out, want = c.step(0, x, ref), lin.step(0, x, ref)
    assert not want.saturated and np.any(np.abs(out.torque - want.torque) > 1e-3)     # commands ≠ thrusts
    p = _plant(vehicle, nodelay)
    p.step(0, out.torque)
    assert p.applied == pytest.approx(want.torque, rel=1e-9, abs=1e-12)


@pytest.mark.ros
def test_lockstep_with_the_stack_equals_headless():
    """Simulator ``thrusters`` hippocampus, controller ``hippocampus`` with the ``hippocampus`` allocation, in
    lockstep over DDS: the odometry equals the headless run's state to 1e-9 m (the one plant step)."""
    from hippo_experiments.headless import Scenario, run
    from ros_harness import Suite

    s = Suite(sim={"duration": 3.0, "thrusters": "hippocampus"},
              ctl={"control_law": "hippocampus", "allocation": "hippocampus"})
    try:
        s.run_to_end()
        _, X = s.probe.odometry_array()
        summary = s.sim.summary()
    finally:
        s.close()
    r = run(Scenario(law="hippocampus", mode="sampled", duration=3.0, thrusters="hippocampus",
                     allocation="hippocampus"))
    assert X.shape == r.state.shape and summary["zero_torque_ticks"] == 0
    assert np.max(np.abs(X[:, :3] - r.state[:, :3])) < 1e-9
    assert np.max(np.abs(r.state[-1, :3])) > 0.05          # it moved (after the 110 ms delay)


def test_the_sensing_estimator_takes_the_thrusts_of_a_curve_allocation(P, tmp_path):
    """With a curve allocation the motor commands are rotor speeds: the estimator (node and headless alike,
    ``estimator_step``) propagates the thrusts the curve gives them, as the controller step's own model
    does. Without a lag (an allocation file with ``lag: 0``): bit for bit an estimator fed those thrusts;
    fed the bare commands it is not."""
    from hippo_core.estimator import Estimator
    from hippo_core.sensing import load_sensing

    prof = load_sensing("vision")
    plant = Plant(TS, sensing=prof, seed=2)
    no_lag = tmp_path / "no_lag.yaml"
    no_lag.write_text("base: hippocampus\nlag: 0\n")
    curved, by_thrust, bare = (Estimator(prof, TS, allocation=str(no_lag)), Estimator(prof, TS),
                               Estimator(prof, TS))
    C, lim = load_thrusters("hippocampus").curve_array(), P[P_TMAX]
    for k in range(60):
        cmd = lim * np.array([0.9, 0.5, -0.3, 0.12]) * math.cos(0.1 * k)
        sat = np.empty(4)
        saturate(cmd, P, SATURATION_MODES["clip"], sat)
        thrust = np.array([curve_thrust(c / lim, C, lim) for c in sat])
        s = plant.sense(k * 10_000_000)
        curved.step(k * 10_000_000, s, cmd)
        by_thrust.step(k * 10_000_000, s, thrust)
        bare.step(k * 10_000_000, s, cmd)
    assert np.array_equal(curved.x, by_thrust.x) and not np.allclose(curved.x, bare.x, atol=1e-9)


@pytest.mark.parametrize("seed", [2, 3, 4])
def test_the_sensing_estimator_lags_the_rotor_as_the_controller_does(P, tmp_path, seed):
    """With the ``hippocampus`` allocation the estimator assumes the thrusters' 50 ms rotor lag, on the
    rotor speed with the thrust through the curve (``rotor_over``, the controller step's model), and on a
    plant with those thrusters (no transport delay, so the command's tick is known) it keeps the velocity
    (an open-loop flight of 6 s through the dead band, vision fixes): a few cm/s RMS, against 0.26-0.40
    m/s with the curve and no lag, the model it had (docs/hippocampus.md §7; it lost the vehicle: 2.5 m)."""
    from hippo_core.estimator import Estimator
    from hippo_core.sensing import load_sensing

    prof = load_sensing("vision")
    no_lag = tmp_path / "no_lag.yaml"
    no_lag.write_text("base: hippocampus\nlag: 0\n")
    plant = Plant(TS, sensing=prof, seed=seed, thrusters=thruster_overrides(HC, delay=0.0))
    ests = {"rotor": Estimator(prof, TS, allocation="hippocampus"), "no lag": Estimator(prof, TS, allocation=str(no_lag))}
    err = {n: [] for n in ests}
    lim, prev = P[P_TMAX], np.zeros(4)
    for k in range(600):
        cmd = lim * (np.array([0.6, 0.4, -0.3, 0.2]) * math.cos(0.05 * k) + 0.1 * math.sin(0.3 * k))
        s = plant.sense(k * 10_000_000)
        for n, e in ests.items():
            e.step(k * 10_000_000, s, prev)        # the command that acted over the tick just ended
            err[n].append(np.linalg.norm(e.x[6:9] - plant.x[6:9]))
        plant.step(k * 10_000_000, cmd)
        prev = cmd
    rms = {n: float(np.sqrt(np.mean(np.square(v[100:])))) for n, v in err.items()}
    assert rms["rotor"] < 0.05 and rms["rotor"] < 0.25 * rms["no lag"], rms


def _rotor_loop(vehicle, design, ticks=300):
    """C-Passive (``design``) with the ``hippocampus`` allocation and the 11-tick prediction on the
    ``hippocampus`` thrusters (curve, dead band, reverse, rotor lag, delay), on the true state, toward a
    point 0.3 m off: per tick the state the law ran on (x_law), the true state, the controller's and the
    plant's rotor speeds."""
    n = HC.delay_ticks(TS)
    c = Controller("concave_passive", vehicle=vehicle, sample_period=TS, design=design, predict_ticks=n,
                   allocation="hippocampus")
    p = _plant(vehicle, "hippocampus")
    out, cstate = c.kernel_args()[6], c.kernel_args()[4]
    ref = np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    X, XL, Rc, Rp = (np.empty((ticks, k)) for k in (12, 12, 4, 4))
    for k in range(ticks):
        X[k] = p.x
        res = c.step(k * 10_000_000, p.x, ref)
        XL[k] = out[0]["x_law"]
        p.step(k * 10_000_000, res.torque)
        Rc[k], Rp[k] = cstate[0]["motor"], p._state[0]["rotor"]
    return n, X, XL, Rc, Rp


def test_the_prediction_lags_the_rotor_speed_through_the_curve(vehicle):
    """With a curve allocation the controller's model of its motors is the plant's thrusters (docs/
    hippocampus.md §7): the rotor speed lags the command (the profile's 50 ms), the thrust is the curve's
    of it, substep by substep. So over curve + lag + 110 ms delay the state the law runs on, predicted 11
    ticks ahead from the true state, is the plant's state 11 ticks later to 1e-9 (the code before, whose
    model lagged the thrust and took no lag from the profile: 7.8e-3 m off in position on this run)."""
    from hippo_core.design import robust_design

    n, X, XL, _, _ = _rotor_loop(vehicle, robust_design("none"))    # no estimator: x_law = prediction of x
    err = np.abs(XL[:-n] - X[n:])
    assert np.max(np.abs(X[:, :3] - X[0, :3])) > 0.02               # it moved, through the dead band
    assert err[:, :3].max() < 1e-9 and err[:, 9:].max() < 1e-8


def test_the_estimator_model_tracks_the_plants_rotors(vehicle):
    """The robust design's model-based estimator propagates the same rotor model: its rotor speeds are
    the plant's at every tick (the code before held thrusts in N there: 3.6 off)."""
    from hippo_core.design import robust_design

    _, _, _, Rc, Rp = _rotor_loop(vehicle, robust_design("tank"), ticks=150)
    assert np.max(np.abs(Rp)) > 0.2 and np.max(np.abs(Rc - Rp)) < 1e-12


def test_linear_allocation_keeps_the_thrust_lag_model():
    """The rotor model is selected by a curve allocation with a lag only: ``linear`` (and no lag) keep
    the model of before (the thrust lags), so those runs stay bit for bit."""
    from hippo_core.design import controller_options, robust_design

    lin = controller_options(TS, robust_design("tank", 0.05), 11)[0]
    curved = controller_options(TS, robust_design("tank"), 11, allocation="hippocampus")[0]
    nolag = controller_options(TS, robust_design("tank"), 11, allocation=thruster_overrides(HC, lag=0.0))[0]
    assert lin["rotor_model"] == 0 and nolag["rotor_model"] == 0 and nolag["model_tau_up"] == 0.0
    assert curved["rotor_model"] == 1 and curved["model_tau_up"] == HC.lag and curved["rotor_substeps"] == 10


def test_closed_loop_on_the_stacks_thrusters_tracks():
    """hippo3 on the ``hippocampus`` thrusters, C-Passive (robust design) with their allocation and the
    prediction: it tracks, unsaturated (the thrust-lag model before: 1.7 m over 20–30 s, 3 m over 100 s;
    docs/hippocampus.md §11)."""
    from hippo_core.design import robust_design
    from hippo_experiments.headless import Scenario, run

    r = run(Scenario(law="concave_passive", mode="sampled", duration=30.0, vehicle_file="hippo3",
                     design=robust_design("tank", 0.05), thrusters="hippocampus", allocation="hippocampus",
                     predict=True, log_rate_hz=1.0))
    late = r.t >= 20.0
    assert r.error[late].mean() < 0.01 and r.saturated[late].mean() < 0.1


def test_the_command_across_the_dead_band_leads_the_rotor(vehicle, P):
    """``rotor_lead``: a rotor that must cross the dead band gets the command whose first-order rotor
    ends the tick at the speed of the thrust a first-order thrust lag would reach, T_d + (T_now − T_d)
    e^(−Ts/τ) (exactly, through the plant's own rotor step); a rotor out of the band, with a command of its
    sign, gets the stack's mixer's command unchanged."""
    from hippo_core.design import controller_options, robust_design
    from hippo_core.step import rotor_lead, rotor_tick

    o = controller_options(TS, robust_design("tank"), 11, allocation="hippocampus")[0]
    C, lim, e = HC.curve_array(), P[P_TMAX], math.exp(-TS / HC.lag)
    for u_now, u_d in ((0.0, 0.4), (0.3, -0.5), (0.05, 0.2), (-0.2, 0.6)):
        u = rotor_lead(u_d, u_now, o, lim)
        assert u != u_d
        rotor = np.full(4, u_now)
        rotor_tick(np.full(4, u), rotor, o, lim, np.empty(4))
        T_now, T_d = curve_thrust(u_now, C, lim), curve_thrust(u_d, C, lim)
        if abs(u) < 1.0:
            assert curve_thrust(rotor[0], C, lim) == pytest.approx(T_d + (T_now - T_d) * e, rel=1e-9, abs=1e-12)
    assert rotor_lead(0.4, 0.0, o, lim) > 0.4                      # from rest it drives the rotor through the band
    assert rotor_lead(0.5, 0.3, o, lim) == 0.5 and rotor_lead(-0.4, -0.6, o, lim) == -0.4

"""The sensing estimator's world-frame current state v̂_c (issue 22, docs/sensing.md §2 "A current
state"): its model is the plant's own in a current, it finds a constant current and keeps the
position where the filter without it is metres off, it stays near zero in still water, and without
it the filter is the 24-state one of before."""
import numpy as np
import pytest

from hippo_core.design import make_design
from hippo_core.estimator import I_C, N_X, N_X_CURRENT, Estimator, _derivative
from hippo_core.model import vehicle_derivative
from hippo_core.params import P_M, P_VC, load_vehicle
from hippo_core.sensing import SENSING_PROFILES, load_sensing
from hippo_experiments.headless import Scenario, fly_sensed

WALK = 0.01          # m/s per √s: the σ of the tests' current state


def _fly(current, walk, seconds, seed=0, trajectory="circle", in_water=True):
    """The closed loop tick by tick through the classes the nodes use (``headless.fly_sensed``: plant →
    sensors → estimator → C-Passive, the robust design made for the estimate) on a trajectory in a current;
    with the current state the controller's model takes v̂_c of the tick (the controller node's
    ``estimated_current``; ``in_water`` False: still water, as before); returns (the estimate's position
    RMS after 20 s, the tracking error after 20 s, v̂_c and the true v_c per tick)."""
    prof = SENSING_PROFILES["vision"].replace(estimator_current_walk=walk)
    sc = Scenario(law="concave_passive", mode="sampled", odom_noise="tank", seed=seed, duration=seconds,
                  sensing=prof, design=make_design("robust"), trajectory=trajectory, current=current)
    pe, err, vch, vc = [], [], [], []
    for t, ref, plant, est in fly_sensed(sc, in_water):
        if t >= 20.0:
            pe.append(np.sum((est.x[0:3] - plant.x[0:3]) ** 2))
            err.append(np.linalg.norm(plant.x[0:3] - ref[0]))
        vch.append(est.current)
        vc.append(plant.current)
    return float(np.sqrt(np.mean(pe))), float(np.mean(err)), np.array(vch), np.array(vc)


def test_the_current_states_model_is_the_plants():
    """ẋ of the 27-state filter is ``vehicle_derivative`` with v̂_c in P's v_c entries (the plant's
    current model: n(x) of ν_r = ν − Rᵀv_c, ν̇ − ω × Rᵀv_c), and v̂_c enters nothing else."""
    P = load_vehicle().packed()
    rng = np.random.default_rng(3)
    x = np.zeros(N_X_CURRENT)
    x[0:12] = rng.normal(0.0, 0.3, 12)
    x[12:24] = rng.normal(0.0, 0.01, 12)
    x[I_C:I_C + 3] = (0.15, -0.1, 0.03)
    f, tr, tp, ty = 3.0, 0.1, -0.2, 0.05
    got = np.empty(N_X_CURRENT)
    _derivative(x, f, tr, tp, ty, P, got)
    Pc = P.copy()
    Pc[P_VC:P_VC + 3] = x[I_C:I_C + 3]
    want = np.empty(12)
    vehicle_derivative(x[0:12], f, tr, tp, ty, Pc, want)
    want[6:12] += x[12:18]
    assert np.array_equal(got[0:12], want)
    assert np.all(got[12:] == 0.0)                      # d, b and v̂_c: random walks
    still = np.empty(N_X)
    _derivative(x[:N_X].copy(), f, tr, tp, ty, P, still)
    assert np.max(np.abs(still[6:9] - got[6:9])) > 1e-3   # the current does change ν̇
    assert np.all(P[P_VC:P_VC + 3] == 0.0)              # the controller's P is left alone


def test_the_current_state_is_a_profile_field():
    vis = load_sensing("vision")
    assert Estimator(vis, 0.01).n_states == N_X
    assert np.all(Estimator(vis, 0.01).current == 0.0)
    est = Estimator(vis.replace(estimator_current_walk=WALK), 0.01)
    assert est.n_states == N_X_CURRENT and est.full_state.shape == (N_X_CURRENT,)
    with pytest.raises(ValueError, match="estimator_current_walk"):
        vis.replace(estimator_current_walk=-0.01)


def test_the_estimator_finds_a_constant_current_and_keeps_the_position():
    """A 0.2 m/s current toward 135° on the circle: v̂_c within 0.04 m/s of it from 30 s on (measured
    0.033; 0.023 with the controller's still-water model), the
    estimate's position RMS ≤ 3 cm and the reference kept, 2-3 cm with the controller's model in the
    estimated water (docs/currents.md §3; ≈ 0.11 m with its still-water model, whose d̂ must follow the
    current's drag around the circle), where the filter without the current state (the one of
    before, bit for bit) is far off and loses the reference (1-3 m)."""
    rms, err, vch, vc = _fly("0.2,135", WALK, 40.0)
    late = slice(3000, None)
    assert np.max(np.linalg.norm(vch[late] - vc[late], axis=1)) < 0.04
    assert rms <= 0.03 and err < 0.05
    _, err_still, _, _ = _fly("0.2,135", WALK, 40.0, in_water=False)
    assert err_still > 2 * err, (err_still, err)
    rms0, err0, vch0, _ = _fly("0.2,135", 0.0, 40.0)
    assert np.all(vch0 == 0.0)
    assert rms0 > 0.3 and err0 > 0.3                    # the filter of before loses the reference


def test_in_still_water_the_current_estimate_stays_near_zero():
    """No current: |v̂_c| stays below a quarter of the missions' 0.2 m/s after 20 s, and the estimate and
    the tracking stay near the 24-state filter's (measured, seeds 1 / 2: position RMS 3.0 / 2.1 cm
    against 2.0 / 1.3 cm, error 0.031 / 0.018 m against 0.023 / 0.014 m, |v̂_c| ≤ 0.029 / 0.039 m/s:
    the current state's start-up from σ 0.3 m/s is inside this short run)."""
    for seed in (1, 2):
        rms, err, vch, _ = _fly("", WALK, 40.0, seed=seed)
        assert np.max(np.linalg.norm(vch[2000:], axis=1)) < 0.05
        assert rms <= 0.035 and err < 0.04


def test_the_laws_model_in_a_current_is_the_plants():
    """``model_forces``, the laws' n(x): with no current in P ``body_forces`` at τ = 0 exactly (every run
    of before bit for bit); with v_c in P, M ν̇ of the plant's ``vehicle_derivative`` at τ = 0 in that
    water (n(x_r) − M (ω × Rᵀv_c))."""
    from hippo_core.model import body_forces, model_forces

    P = load_vehicle().packed()
    rng = np.random.default_rng(5)
    M = P[P_M:P_M + 6]
    for _ in range(20):
        x = rng.normal(0.0, 0.4, 12)
        assert model_forces(x, P) == body_forces(x, P, 0.0, 0.0, 0.0, 0.0)
        Pc = P.copy()
        Pc[P_VC:P_VC + 3] = rng.normal(0.0, 0.2, 3)
        xdot = np.empty(12)
        vehicle_derivative(x, 0.0, 0.0, 0.0, 0.0, Pc, xdot)
        got = np.array(model_forces(x, Pc))
        assert np.allclose(got, M * xdot[6:12], rtol=1e-12, atol=1e-12)
        assert np.max(np.abs(got - np.array(body_forces(x, P, 0.0, 0.0, 0.0, 0.0)))) > 1e-4


def test_the_controller_takes_the_current_it_is_given():
    """``Controller.step``'s ``current``: None is still water (the zeros' answer exactly), a current
    changes the law's model terms and so the command, a bad one is refused with the reason."""
    from hippo_core.controller import Controller

    x = np.zeros(12)
    x[6] = 0.5
    ref = np.array([1.0, 0.5, 0.2, 0.8, 0.0, 0.0, 0.0, 0.0, 0.0])
    design = make_design("robust")
    out = {}
    for name, vc in (("none", None), ("zeros", (0.0, 0.0, 0.0)), ("current", (0.2, -0.1, 0.0))):
        c = Controller("concave_passive", sample_period=0.01, design=design)
        out[name] = c.step(0, x, ref, vc).wrench
    assert np.array_equal(out["none"], out["zeros"])
    assert np.max(np.abs(out["current"] - out["none"])) > 1e-3
    c = Controller("concave_passive", sample_period=0.01, design=design)
    for bad in ((0.1, 0.2), (0.1, float("nan"), 0.0)):
        with pytest.raises(ValueError, match="current must be 3 finite numbers"):
            c.step(0, x, ref, bad)

"""Control laws: the passivity equations they solve, the Controller interface, compiled = interpreted."""
import functools
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hippo_core.controller import Controller
from hippo_core.gains import GainError, default_gain_table
from hippo_core.design import PUBLISHED, SampledDesign, controller_options, controller_state
from hippo_core.laws import D_K, D_SIZE, D_Y, G_Q4, LAW_IDS, MEM_SIZE, evaluate_law
from hippo_core.model import euler_rate_matrix, vehicle_derivative
from hippo_core.params import P_M
from hippo_experiments.headless import Scenario, run

# Tiers (tests/conftest.py): the tests that run a simulation (run(Scenario(...))) are marked closed_loop
# here; the conftest hook gives every unmarked test of this module the unit marker.

state = st.tuples(*([st.floats(-2, 2)] * 3 + [st.floats(-0.5, 0.5)] * 2 + [st.floats(-4, 4)]
                    + [st.floats(0.1, 1.2)] + [st.floats(-0.3, 0.3)] * 2 + [st.floats(-0.5, 0.5)] * 3))
refpos = st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-1, 1))


@functools.lru_cache(maxsize=None)
def _default_gains(law):
    return default_gain_table(law)


def _gains(law):
    """The default gain table of ``law``: the gain file read once per run, not once per example."""
    return _default_gains(law).copy()


def _eval(law, x, xref, P):
    U, dnew, diag = np.empty(4), np.zeros(MEM_SIZE), np.empty(D_SIZE)
    evaluate_law(LAW_IDS[law], 1.0, np.array(x), np.array(xref), _gains(law), P,
                 controller_options()[0], controller_state()[0], dnew, U, diag)
    return U, diag


@settings(max_examples=150)
@given(state, refpos, st.sampled_from(["passive", "concave_passive"]))
def test_passive_laws_solve_eqs_7_and_9(P, x, xref, law):
    """With the derivative feed-forward at 0 (first sample) and the input applied unsaturated:
    eq. (7)  (M1 ν̇)ᵀ M1 Γ = −Q2 ŷ2    and    eq. (9)  M2 ω̇ = −M2⁻¹ Q4 ŷ4,
    so V̇2|Γ frozen = −Q2 ŷ2² and V̇4|ω_f frozen = −ŷ4ᵀ Q4 ŷ4 (the dissipation equalities of §IV-B)."""
    from hippo_core.geometry import direction

    x = np.array(x)
    U, diag = _eval(law, x, xref, P)
    xdot = np.empty(12)
    vehicle_derivative(x, U[0], U[1], U[2], U[3], P, xdot)
    M1, M2 = P[0:3], P[3:6]
    G = np.array(direction(x[6], x[7], x[8]))
    Q2, Q4, y2, y4 = diag[D_K + 1], diag[D_K + 5:D_K + 8], diag[D_Y + 1], diag[D_Y + 5:D_Y + 8]
    lhs7 = (M1 * xdot[6:9]) @ (M1 * G)
    assert math.isclose(lhs7, -Q2 * y2, rel_tol=1e-9, abs_tol=1e-9 * (1 + abs(Q2 * y2)))
    assert np.allclose(M2 * xdot[9:12], -Q4 * y4 / M2, rtol=1e-8, atol=1e-9 * (1 + np.max(np.abs(Q4 * y4 / M2))))


@pytest.mark.closed_loop
@pytest.mark.parametrize("law", ["passive", "concave_passive"])
@pytest.mark.parametrize("disturbance", [False, True])
def test_sigma3_dissipation_along_trajectory(law, disturbance, P):
    """Σ3 (paper §IV-B.3): V̇3 = ŷ3ᵀ T(Θ) û3 − ŷ3ᵀ Q3 ŷ3 with û3 = ω − ω_f = ŷ4, checked step by step
    on the ode3 trajectory wherever no motor saturates (Θ̇_d is the numerical derivative, so the
    equality holds to the derivative's O(h) error)."""
    r = run(Scenario(law=law, disturbance=disturbance, duration=6.0, log_rate_hz=1e4))
    D, h = r.diag, 1e-4
    V3, Q3, y3, y4 = D[:, 2], D[:, D_K + 2:D_K + 5], D[:, D_Y + 2:D_Y + 5], D[:, D_Y + 5:D_Y + 8]
    s3 = np.einsum("ki,kij,kj->k", y3, np.array([euler_rate_matrix(s[3], np.clip(s[4], -1, 1)) for s in r.state]), y4)
    s3 -= np.sum(Q3 * y3 * y3, axis=1)
    ok = ~r.saturated
    use = ok[:-1] & ok[1:] & (r.t_log[:-1] >= 1.0)
    assert use.sum() > 10000
    dV = np.diff(V3)[use]
    supply = (0.5 * h * (s3[:-1] + s3[1:]))[use]
    assert np.max(dV - supply) < 1e-10                  # never more storage than supplied (step-wise)
    assert abs(dV.sum() - supply.sum()) <= 0.02 * np.abs(supply).sum()


def test_controller_interface_and_first_instant(vehicle):
    """At t = 0 from rest the passive law demands a huge yaw rate: every motor saturates (spec §4, §13)."""
    c = Controller("passive", vehicle=vehicle)
    out = c.compute(0.0, np.zeros(12), np.zeros(3))
    assert out.torque.shape == (4,) and out.wrench.shape == (4,)
    assert out.storage.shape == (4,) and out.gains.shape == (8,) and out.outputs.shape == (8,)
    assert np.allclose(out.gains, default_gain_table("passive")[:, 1], rtol=1e-12)   # the gains at V = 0: k_max
    out2 = c.compute(1e-2, np.zeros(12), np.array([0.008, 0.008, 0.001]))
    assert out2.saturated and np.max(np.abs(out2.torque)) > 1e3


@pytest.mark.closed_loop
def test_controller_matches_sampled_loop(vehicle):
    """Controller.compute called once per period reproduces the sampled loop's commands exactly."""
    r = run(Scenario(law="concave_passive", mode="sampled", rate_hz=200.0, duration=0.5))
    c = Controller("concave_passive", vehicle=vehicle, sample_period=0.005)
    for k in range(r.t_log.size):
        out = c.compute(r.t_log[k], r.state[k], r.ref[k])
        assert np.array_equal(out.wrench, r.wrench[k]), k
        assert np.array_equal(out.torque, r.torque[k]), k


def test_set_law_rejects_unknown_and_keeps_old(vehicle):
    c = Controller("pd", vehicle=vehicle)
    with pytest.raises(GainError, match="valid laws: pd, passive, concave_passive, concave_pd, hippocampus, hippocampus_tuned"):
        c.set_law("sliding_mode")
    assert c.law == "pd"
    with pytest.raises(ValueError, match="12 entries"):
        c.compute(0.0, np.zeros(11), np.zeros(3))


@pytest.mark.closed_loop
def test_compiled_kernels_agree_with_interpreted_python(root):
    """The numba-compiled loop and the same code run as plain Python give the same trajectory."""
    code = ("import json,numpy as np;from hippo_experiments.headless import run,Scenario;"
            "print(json.dumps({l:run(Scenario(law=l,duration=0.01,log_rate_hz=1e4)).state[-1].tolist() "
            "for l in ['pd','passive','concave_passive','concave_pd','hippocampus']}))")
    env = dict(os.environ, HIPPO_JIT="0")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    interpreted = json.loads(out.stdout.strip().splitlines()[-1])
    for law, xs in interpreted.items():
        compiled = run(Scenario(law=law, duration=0.01, log_rate_hz=1e4)).state[-1]
        assert np.allclose(compiled, xs, rtol=1e-12, atol=1e-14), law


# The kernels the nodes run, tick by tick, through the Controller and Plant holders: the controller step
# (robust design: the estimator with its disturbance states, the governor, the command filters and the
# bounded guidance; sampled design: the governor; a latency with prediction) and the plant step (motor
# lag, measurement noise with random-walk biases, mismatch, disturbance), for every law.
_NODE_KERNELS = """
import json, sys
import numpy as np
from hippo_core.controller import Controller
from hippo_core.design import make_design
from hippo_core.params import load_vehicle, mismatched
from hippo_core.plant import Plant
from hippo_core.reference import InfinityReference
ticks = int(sys.argv[1])
ref = InfinityReference()
out = {}
for law in ("pd", "passive", "concave_passive", "concave_pd"):
    for name, design, delay in (("robust", make_design("robust", model_motor_lag=0.02), 0),
                                ("sampled", make_design("sampled"), 0), ("predict", make_design("sampled"), 2)):
        ctrl = Controller(law, sample_period=0.01, design=design, predict_ticks=delay)
        plant = Plant(0.01, vehicle=mismatched(load_vehicle(), 0.2, 7), disturbance_scale=1.0, motor_lag=(0.03, 0.02),
                      noise="tank", bias_walk=(1e-3, 1e-3, 1e-3, 1e-3), seed=5, delay_ticks=delay)
        rows = []
        for k in range(ticks):
            ns = k * 10_000_000
            z = plant.measure(ns)
            o = ctrl.step(ns, z, np.concatenate(ref.sample((ns + delay * 10_000_000) / 1e9)))
            plant.step(ns, o.torque)
            rows.append(list(z) + list(o.torque) + list(o.torque_sat) + list(o.storage) + list(o.gains) + list(plant.x))
        out[law + "/" + name] = rows
print(json.dumps(out))
"""


@pytest.mark.closed_loop
def test_node_kernels_compiled_agree_with_interpreted_python(root):
    """controller_step and plant_step as the nodes call them (noise, biases, motor lag, mismatch,
    disturbance; the robust estimator, the governor, the prediction): compiled and interpreted give the
    same measurements, commands, diagnostics and states over a sampled run, for every law."""
    ticks = 80
    runs = {}
    for jit in ("0", "1"):
        out = subprocess.run([sys.executable, "-c", _NODE_KERNELS, str(ticks)], env=dict(os.environ, HIPPO_JIT=jit),
                             capture_output=True, text=True, timeout=900)
        assert out.returncode == 0, out.stderr
        runs[jit] = json.loads(out.stdout.strip().splitlines()[-1])
    assert set(runs["0"]) == set(runs["1"]) and len(runs["0"]) == 12
    for key in runs["0"]:
        a, b = np.array(runs["0"][key], dtype=float), np.array(runs["1"][key], dtype=float)
        assert a.shape == (ticks, 12 + 4 + 4 + 4 + 8 + 12)
        assert np.array_equal(np.isnan(a), np.isnan(b)), key
        assert np.allclose(a, b, rtol=1e-11, atol=1e-12, equal_nan=True), \
            (key, float(np.nanmax(np.abs(a - b))))
        assert np.nanmax(np.abs(a[:, 12:16])) > 0.1, key                  # the commands did something


# ---- the sampled-data design (docs/sampled-data-design.md) ----------------------------------
from hippo_core.geometry import slider  # noqa: E402
from hippo_core.laws import discrete_rate  # noqa: E402


@given(st.floats(1e-6, 1e7), st.floats(1e-5, 1.0))
def test_mapped_loop_is_stable_for_any_gain_and_period(a, ts):
    """The discrete pole 1 − a_d·Ts of the mapped loop is e^(−a·Ts): inside the unit circle, positive."""
    ad = discrete_rate(a, ts)
    pole = 1.0 - ad * ts
    assert 0.0 <= pole < 1.0
    assert math.isclose(pole, math.exp(-a * ts), rel_tol=1e-9, abs_tol=1e-15)
    assert 0.0 < ad <= a * (1 + 1e-12)          # never a larger rate than the continuous one


@given(st.floats(1e-3, 1e5))
def test_mapped_rate_reduces_to_continuous_as_ts_vanishes(a):
    for ts in (1e-6 / a, 1e-8 / a):
        assert math.isclose(discrete_rate(a, ts), a, rel_tol=1e-5)
    assert discrete_rate(a, 0.0) == a


@given(st.floats(1e-4, 0.05), st.lists(st.floats(0.0, 1e4), min_size=2, max_size=30))
def test_concave_property_survives_the_mapping(P, ts, rhos):
    """Q4,2 of C-Passive after the mapping: still the largest at V4 = 0 and non-increasing in V4
    (a concave factor, paper Definition 1), because a_d is increasing in a."""
    m2 = P[P_M + 4]                                             # M_q: the pitch entry of M2
    k_min, k_max, beta, eta = _gains("concave_passive")[G_Q4 + 1]   # the pitch row of Q4
    def q(v):
        return m2 * m2 * discrete_rate(slider(v, k_min, k_max, beta, eta) / (m2 * m2), ts)
    vals = [q(v) for v in sorted(rhos)]
    for x, y in zip(vals, vals[1:]):
        assert y <= x * (1 + 1e-12)
    assert q(0.0) >= max(vals) * (1 - 1e-12)
    assert q(1e12) <= q(0.0)


@pytest.mark.closed_loop
def test_design_rescues_concave_passive_at_100hz(P):
    """Sampled at 100 Hz, C-Passive as published saturates all the time and loses the reference;
    with the sampled-data design it tracks (spec §13; issue targets ≤ 0.018 m mean after 20 s)."""
    published = run(Scenario(law="concave_passive", mode="sampled", rate_hz=100.0, duration=30.0, design=PUBLISHED))
    design = run(Scenario(law="concave_passive", mode="sampled", rate_hz=100.0, duration=30.0))
    assert published.metrics["saturation_fraction"] > 0.95 and published.metrics["mean_after_20s"] > 1.0
    assert design.metrics["mean_after_20s"] < 0.02 and design.metrics["max_after_20s"] < 0.03
    assert np.mean(design.saturated[design.t >= 5.0]) < 0.05      # past the start-up transient
    # and it is the Σ4 mapping that matters: the rate loop's effective Q4 stays below M2²/Ts
    q4 = design.diag[:, D_K + 5:D_K + 8]
    m2, ts = P[P_M + 3:P_M + 6], 1.0 / 100.0
    assert np.all(q4[1:] <= m2 ** 2 / ts * (1 + 1e-12))       # deadbeat at most: pole e^(−aTs) ≥ 0


def test_wrapped_yaw_derivative(vehicle):
    """ψ_d crossing north (2π → 0) between two samples: the design differences it wrapped."""
    x = np.zeros(12)
    x[6] = 1.0
    for design, bound in ((SampledDesign(), 10.0), (PUBLISHED, None)):
        c = Controller("passive", vehicle=vehicle, sample_period=0.01, design=design)
        c.compute(0.0, x, np.array([1.0, -0.01, 0.0]))       # ψ_d = wrapTo2Pi(−0.01) ≈ 6.273
        out = c.compute(0.01, x, np.array([1.0, 0.01, 0.0]))  # ψ_d ≈ 0.01
        y4_yaw = abs(out.outputs[7])                          # ŷ4 = ω − ω_f, ω = 0: ω_f carries Θ̇_d
        if bound:
            assert y4_yaw < bound
        else:
            assert y4_yaw > 100.0                             # (0.01 − 6.273)/0.01 ≈ −626 rad/s


# ---- the saturation governor of the concave factors (docs/sampled-data-design.md §9) -------------
from hippo_core.laws import G_Q3, governed, governor_update  # noqa: E402
from hippo_core.params import P_TMAX  # noqa: E402


@given(st.floats(0.0, 1.0), st.floats(1e-4, 0.05), st.floats(1.001, 10.0), st.floats(0.0, 0.999))
def test_governor_falls_while_the_motors_saturate_and_recovers_after(P, lam, ts, over, under):
    """λ falls by Ts/τ_down per sample whose command saturates a motor and rises by Ts/τ_up per sample
    that does not, and never leaves [0, 1]."""
    lim = P[P_TMAX]
    saturating = np.array([4.0 * lim * over, 0.0, 0.0, 0.0])      # every motor at `over` × its limit
    inside = np.array([4.0 * lim * under, 0.0, 0.0, 0.0])
    o = controller_options(ts)[0]                                # the design's time constants
    down, up = SampledDesign().governor_tau_down, SampledDesign().governor_tau_up
    assert o.gov_tau_down == down and o.gov_tau_up == up
    assert math.isclose(governor_update(lam, saturating, P, o), max(0.0, lam - o.ts / down), abs_tol=1e-15)
    assert math.isclose(governor_update(lam, inside, P, o), min(1.0, lam + o.ts / up), abs_tol=1e-15)


@given(st.floats(0.0, 1.0), st.lists(st.floats(0.0, 1e4), min_size=2, max_size=30))
def test_governed_gain_is_still_a_concave_factor(lam, rhos):
    """The governed pitch-attitude gain k_min + λ(k_c(V3) − k_min) of C-Passive: between k_min and the
    concave factor, largest at V3 = 0 and non-increasing in V3; λ = 1 is the concave factor, λ = 0 k_min."""
    G = _gains("concave_passive")
    row = G_Q3 + 1
    o = controller_options(0.01)[0]                              # the design governs Q3,θ
    assert o.governed[row] and sum(o.governed) == 1
    def k(v, lam_):
        return governed(slider(v, *G[row]), G, row, True, o, lam_)
    vals = [k(v, lam) for v in sorted(rhos)]
    for a, b in zip(vals, vals[1:]):
        assert b <= a * (1 + 1e-12)
    for v in rhos:
        assert G[row, 0] * (1 - 1e-12) <= k(v, lam) <= slider(v, *G[row]) * (1 + 1e-12)
        assert k(v, 1.0) == slider(v, *G[row]) and k(v, 0.0) == G[row, 0]
        assert governed(slider(v, *G[row]), G, row, False, o, lam) == slider(v, *G[row])  # governor off
        assert governed(slider(v, *G[row - 1]), G, row - 1, True, o, lam) == slider(v, *G[row - 1])  # ungoverned row


@pytest.mark.closed_loop
@pytest.mark.parametrize("ax,ay", [(6.0, 6.0), (3.0, 12.0), (5.0, 10.0)])
def test_governor_keeps_concave_passive_ahead_of_passive_near_the_speed_limit(ax, ay):
    """With disturbance at 1.4–1.5 m/s of peak reference speed (100 Hz): without the governor the sampled
    C-Passive loses the reference (metres of error) where Passive does not; with it C-Passive is better
    than Passive. Without disturbance there the governor changes little."""
    sc = dict(mode="sampled", rate_hz=100.0, ax=ax, ay=ay, disturbance=True)
    passive = run(Scenario(law="passive", **sc)).metrics["mean_after_20s"]
    plain = run(Scenario(law="concave_passive", design=SampledDesign(governor=False), **sc)).metrics["mean_after_20s"]
    governed_ = run(Scenario(law="concave_passive", **sc)).metrics["mean_after_20s"]
    assert plain > 2.0 * passive and plain > 1.0
    assert governed_ < passive
    calm = dict(sc, disturbance=False)
    a = run(Scenario(law="concave_passive", design=SampledDesign(governor=False), **calm)).metrics["mean_after_20s"]
    b = run(Scenario(law="concave_passive", **calm)).metrics["mean_after_20s"]
    assert b < run(Scenario(law="passive", **calm)).metrics["mean_after_20s"] and abs(b - a) < 0.01


@pytest.mark.unit
def test_kernels_load_numba_without_coverage_and_leave_it_importable():
    """hippo_core._jit holds coverage off while numba imports (numba imports it when installed: 0.15-0.2 s
    of every node and CLI process); afterwards it imports as before, and a coverage run keeps it."""
    probe = ("import sys, hippo_core._jit as j\n"
             "print(j.ENABLED, 'coverage' in sys.modules)\n"
             "import coverage\nprint(coverage.__name__)\n")
    env = {k: v for k, v in os.environ.items() if k not in ("HIPPO_JIT", "COVERAGE_PROCESS_START")}
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "False", "coverage"], out.stdout
    out = subprocess.run([sys.executable, "-c", "import coverage, numba.misc.coverage_support as c\n"
                          "import hippo_core._jit\nprint(c.coverage_available)"], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.split() == ["True"], (out.stdout, out.stderr)

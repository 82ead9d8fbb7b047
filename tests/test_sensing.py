"""The vehicle's own senses and the estimator (issue 19, docs/sensing.md): each sensor's statistics,
rates, delays and outages, seeded determinism, the estimator against the truth, its consistency
(NEES), the delayed fix handled exactly, rejected bad fixes, and the closed loop on the estimate."""
import dataclasses
import math

import numpy as np
import pytest

from hippo_core.controller import Controller
from hippo_core.design import design_for_estimate, make_design
from hippo_core.estimator import BUFFER, Estimator, estimate_quality
from hippo_core.plant import Plant
from hippo_core.reference import InfinityReference
from hippo_core.sensing import GRAVITY, HISTORY, SENSING_PROFILES, load_sensing, sensing_overrides, tags_seen
from hippo_experiments.headless import Scenario, ScenarioError, controller_design, run

TS = 0.01
NS = 10_000_000
VISION = SENSING_PROFILES["vision"]
MOCAP = SENSING_PROFILES["mocap"]
QUIET = VISION.replace(gyro_bias_walk=0.0, gyro_bias_initial=0.0, accel_bias_walk=0.0, accel_bias_initial=0.0,
                       outage_every=0.0, outage_length=0.0)


def _samples(profile, n, x=None, seed=0, moving=False):
    """The samples of n ticks of a plant at rest (or moved by hand each tick with ``moving``)."""
    plant = Plant(TS, sensing=profile, seed=seed)
    if x is not None:
        plant.x[:] = x
    out = []
    for k in range(n):
        if moving:
            plant.x[0] = 0.01 * k
            plant.x[5] = 0.001 * k
        out.append(plant.sense(k * NS)[0].copy())
    return plant, out


@pytest.mark.unit
def test_each_sensor_has_its_sigma_over_1e5_draws():
    prof = QUIET.replace(fix_rate=100.0, fix_delay=0.0)
    _, s = _samples(prof, 100_000)
    gyro = np.array([r["gyro"] for r in s])
    accel = np.array([r["accel"] for r in s])
    p = np.array([r["pressure"] for r in s])
    fixes = np.array([np.r_[r["fix_position"], r["fix_attitude"]] for r in s if r["fix"]])
    assert len(fixes) == 100_000
    for got, want in ((gyro.std(axis=0), prof.gyro_noise), (accel.std(axis=0), prof.accel_noise),
                      (p.std(), prof.pressure_noise), (fixes[:, 0:3].std(axis=0), prof.fix_sigma_position),
                      (fixes[:, 5].std(), math.radians(prof.fix_sigma_angle))):
        assert np.all(np.abs(np.atleast_1d(got) / want - 1.0) < 0.05), (got, want)
    # the means: the truth (rates 0; specific force of a vehicle at rest (0, 0, −g) in FRD; p_atm at depth 0)
    assert np.all(np.abs(gyro.mean(axis=0)) < 4 * prof.gyro_noise / math.sqrt(1e5))
    assert np.allclose(accel.mean(axis=0), [0.0, 0.0, -GRAVITY], atol=4 * prof.accel_noise / math.sqrt(1e5))
    assert abs(p.mean() - prof.p_atm) < 4 * prof.pressure_noise / math.sqrt(1e5)


@pytest.mark.unit
def test_the_biases_walk_with_their_sigma_per_root_second():
    prof = VISION.replace(gyro_noise=0.0, accel_noise=0.0, gyro_bias_initial=0.0, accel_bias_initial=0.0,
                          gyro_bias_walk=1e-3, accel_bias_walk=2e-3)
    _, s = _samples(prof, 100_001)
    g = np.diff(np.array([r["gyro"] for r in s]), axis=0)
    a = np.diff(np.array([r["accel"] for r in s]), axis=0)
    assert np.all(np.abs(g.std(axis=0) / (1e-3 * math.sqrt(TS)) - 1) < 0.05)
    assert np.all(np.abs(a.std(axis=0) / (2e-3 * math.sqrt(TS)) - 1) < 0.05)
    # the turn-on biases: seeded draws of σ = gyro_bias_initial, constant without a walk
    prof0 = VISION.replace(gyro_noise=0.0, gyro_bias_walk=0.0)
    b = np.array([_samples(prof0, 2, seed=sd)[1][1]["gyro"] for sd in range(300)]).ravel()
    assert abs(b.std() / prof0.gyro_bias_initial - 1.0) < 0.1


@pytest.mark.unit
def test_rates_and_the_delay_of_a_fix():
    prof = QUIET.replace(imu_rate=50.0, pressure_rate=25.0, fix_rate=10.0, fix_delay=0.1, fix_sigma_position=0.0,
                         fix_sigma_angle=0.0)
    plant, s = _samples(prof, 200, moving=True)
    assert [k for k, r in enumerate(s) if r["imu"]] == list(range(0, 200, 2))
    assert [k for k, r in enumerate(s) if r["has_pressure"]] == list(range(0, 200, 4))
    fixes = [(k, r) for k, r in enumerate(s) if r["fix"]]
    assert [k for k, _ in fixes] == list(range(10, 200, 10))
    for k, r in fixes:      # stamped when taken, delivered 100 ms (10 ticks) later, the pose of its stamp
        assert r["fix_stamp_ns"] == (k - 10) * NS
        assert r["fix_position"][0] == pytest.approx(0.01 * (k - 10))
        assert r["fix_attitude"][2] == pytest.approx(0.001 * (k - 10))
        assert r["fix_full"] == 0
    with pytest.raises(ValueError, match="divide the tick rate"):
        Plant(TS, sensing=VISION.replace(imu_rate=30.0))
    with pytest.raises(ValueError, match="whole number of ticks"):
        Plant(TS, sensing=VISION.replace(fix_delay=0.015))
    with pytest.raises(ValueError, match="longer than"):
        Plant(TS, sensing=VISION.replace(fix_delay=HISTORY * TS))


@pytest.mark.unit
def test_an_imu_faster_than_the_tick_samples_the_plant_between_ticks():
    """imu_rate 400 Hz on the 100 Hz tick: four samples per tick, three of them between the ticks, stamped
    when taken, each the IMU of the plant's state at its instant: the same as the samples of a plant
    ticking at 400 Hz under the same command, noise-free (the plant records its state at each quarter
    of its step). Then their noise: σ per sample within 5 % over 10⁵ samples."""
    exact = QUIET.replace(imu_rate=400.0, gyro_noise=0.0, accel_noise=0.0)
    cmd = np.array([0.08, 0.02, -0.03, 0.05])
    fast, slow = Plant(TS, sensing=exact, disturbance_scale=1.0), Plant(TS / 4, sensing=exact, disturbance_scale=1.0)
    fine = {}
    for k in range(81):
        r = slow.sense(k * NS // 4)[0]
        fine[k * NS // 4] = (r["gyro"].copy(), r["accel"].copy())
        slow.step(k * NS // 4, cmd)
    for k in range(21):
        r = fast.sense(k * NS)[0]
        n = int(r["n_sub"])
        assert n == (0 if k == 0 else 3) and r["imu"] == 1
        got = [(int(r["sub_stamp_ns"][j]), r["sub_gyro"][j], r["sub_accel"][j]) for j in range(n)]
        got.append((k * NS, r["gyro"], r["accel"]))
        assert [ns for ns, _, _ in got] == [k * NS - i * NS // 4 for i in range(n, -1, -1)]
        for ns, g, a in got:
            assert np.max(np.abs(g - fine[ns][0])) < 1e-9 and np.max(np.abs(a - fine[ns][1])) < 1e-9, (k, ns)
        fast.step(k * NS, cmd)
    noisy = Plant(TS, sensing=QUIET.replace(imu_rate=400.0))
    gyro = []
    for k in range(25_001):
        r = noisy.sense(k * NS)[0]
        gyro.extend(r["sub_gyro"][:int(r["n_sub"])].copy())
        gyro.append(r["gyro"].copy())
    gyro = np.array(gyro)
    assert len(gyro) == 100_001
    assert np.all(np.abs(gyro.std(axis=0) / QUIET.gyro_noise - 1.0) < 0.05)
    with pytest.raises(ValueError, match="whole multiple"):
        Plant(TS, sensing=VISION.replace(imu_rate=250.0))


@pytest.mark.closed_loop
def test_50_hz_control_with_a_100_hz_imu_tracks_on_vision():
    """Issue 19's "beyond": the controller at 50 Hz, the IMU at 100 Hz (two samples per tick, the
    estimator's time update split at the one between), vision fixes, disturbance on: the vision targets
    (mean error after 20 s <= 0.05 m with disturbance) and the estimator's (position RMS <= 2 cm, velocity
    RMS <= 3 cm/s) hold."""
    r = run(Scenario(law="concave_passive", mode="sampled", rate_hz=50.0, duration=60.0, disturbance=True,
                     design=make_design("robust"), sensing="vision", seed=2, log_rate_hz=10.0))
    m = r.estimator_metrics()
    assert r.metrics["mean_after_20s"] <= 0.05, r.metrics
    assert m["est_position_rms_m"] <= 0.02 and m["est_velocity_rms_mps"] <= 0.03, m


@pytest.mark.unit
def test_outages_scripted_and_random():
    prof = QUIET.replace(fix_rate=100.0, fix_delay=0.0, outage_window=(0.5, 0.25))
    _, s = _samples(prof, 100)
    missing = [k for k, r in enumerate(s) if not r["fix"]]
    assert missing == list(range(50, 75))
    # the seeded on/off chain: mean time between outages 2 s, mean length 0.5 s → 20 % of the fixes lost
    prof = QUIET.replace(fix_rate=100.0, fix_delay=0.0, outage_every=2.0, outage_length=0.5)
    plant, s = _samples(prof, 100_000)
    have = np.array([r["fix"] for r in s], dtype=int)
    lost = 1.0 - have.mean()
    assert lost == pytest.approx(0.5 / 2.5, abs=0.03)
    runs = np.diff(np.r_[0, (have == 0).astype(int), 0])
    lengths = (np.flatnonzero(runs == -1) - np.flatnonzero(runs == 1)) * TS
    assert lengths.mean() == pytest.approx(0.5, rel=0.15)
    assert plant.fixes_lost == int((have == 0).sum())


@pytest.mark.unit
def test_the_tag_field_gives_a_fix_only_with_a_tag_in_view():
    """The apriltag profile's outages come from its tag field's geometry (docs/sensing.md §1): the
    floor's tags 0.75 m below the start, the camera looking down."""
    tags = load_sensing("apriltag")
    assert len(tags.tag_positions) == 91 and tags.outage_every == 0.0
    level = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    footprint = tags_seen(tags, level)
    # the camera (0.123 m ahead, 0.021 m below the centre) 0.729 m above the floor sees ± 0.729 tan(34.4°)
    # = ± 0.50 m across the hull (east: the tags at −0.3, 0, 0.3) and 0.123 ± 0.729 tan(23.15°) = −0.19 ..
    # 0.44 m along it (north: the tags at 0 and 0.25): 3 × 2
    assert footprint == 6
    assert tags_seen(tags, [0.0, 0.0, 0.0, math.pi, 0.0, 0.0]) == 0          # upside down: facing away
    assert tags_seen(tags, [0.0, 3.0, 0.0, 0.0, 0.0, 0.0]) == 0              # beyond the field's east end
    assert tags_seen(tags, [0.0, 2.2, 0.0, 0.0, 0.0, 0.0]) > 0               # its edge seen across the hull
    assert tags_seen(tags, [0.0, 2.2, 0.0, 0.0, 0.0, math.pi / 2]) == 0      # ... not along it
    assert tags_seen(tags, [0.0, 0.0, 0.9, 0.0, 0.0, 0.0]) == 0              # below the floor's tags
    # out of range: 0.5 m of detection range does not reach the floor 0.75 m down, 0.4 m deeper it does
    near = tags.replace(tag_range=0.5)
    assert tags_seen(near, level) == 0 and tags_seen(near, [0.0, 0.0, 0.4, 0.0, 0.0, 0.0]) > 0
    # in the sensor step: fixes at 10 Hz, 100 ms late, while tags are seen; none (counted lost) when not
    prof = tags.replace(gyro_bias_walk=0.0, gyro_bias_initial=0.0, accel_bias_walk=0.0, accel_bias_initial=0.0)
    plant = Plant(TS, sensing=prof, seed=0)
    have = []
    for k in range(200):
        plant.x[3] = math.pi if 100 <= k < 150 else 0.0      # upside down over ticks 100..149
        have.append(int(plant.sense(k * NS)[0]["fix"]))
    got = [k for k, f in enumerate(have) if f]
    taken = [k - 10 for k in got]                            # a fix delivered at k was taken at k − 10
    assert taken == [j for j in range(0, 190, 10) if not 100 <= j < 150]
    assert plant.fixes_lost == 5


@pytest.mark.unit
def test_the_profiles_tank_reference_keeps_a_tag_in_view():
    """Along the apriltag profile's reference (level, heading along the path) a tag is in view at every
    instant of a period; along the paper's curve the field is left (docs/sensing.md §1)."""
    tags = load_sensing("apriltag")
    assert tags.reference == (0.6, 1.2, 0.0, 60.0)

    def seen(ref):
        out = []
        for t in np.arange(0.0, ref.period, 0.1):
            p, v, _ = ref.sample(t)
            out.append(tags_seen(tags, [p[0], p[1], p[2], 0.0, 0.0, math.atan2(v[1], v[0])]))
        return np.array(out)

    tank = seen(InfinityReference(*tags.reference))
    assert tank.min() >= 1
    paper = seen(InfinityReference())
    assert (paper == 0).mean() > 0.9


@pytest.mark.unit
def test_the_markov_profiles_give_the_samples_of_before():
    """vision and mocap, bit for bit the samples of main before the tag field (d5e794c: this hash)."""
    import hashlib
    h = hashlib.sha256()
    for name in ("vision", "mocap"):
        plant = Plant(0.01, sensing=SENSING_PROFILES[name], seed=3)
        for k in range(3000):
            plant.x[0], plant.x[1], plant.x[5] = 0.01 * k, 0.002 * k, 0.001 * k
            h.update(plant.sense(k * 10_000_000)[0].tobytes())
        h.update(np.int64(plant.fixes_lost).tobytes())
    assert h.hexdigest() == "0dbff97ceb454f8c2c8bf669438014b85e51deed4709b812e9d84aa6cb55a562"


@pytest.mark.unit
def test_a_tag_field_file_is_checked(tmp_path):
    f = tmp_path / "field.yaml"
    f.write_text("tag_grid: {first: [0, 0, 1], step: [0.5, 0.5], count: [2, 3]}\ncamera_fov: [60, 40]\n")
    p = load_sensing(str(f))
    assert p.tag_positions == ((0.0, 0.0, 1.0), (0.5, 0.0, 1.0), (0.0, 0.5, 1.0), (0.5, 0.5, 1.0), (0.0, 1.0, 1.0),
                               (0.5, 1.0, 1.0)) and p.camera_fov == (60.0, 40.0)
    for text, what in (("tag_grid: {first: [0, 0], step: [1, 1], count: [1, 1]}", "tag_grid|values"),
                       ("tag_grid: [1, 2]", "tag_grid"), ("camera_fov: [200, 40]", "camera_fov"),
                       ("tag_range: -1", "tag_range"), ("tag_normal: [0, 0, 2]", "tag_normal"),
                       ("tag_positions: [[0, 0, .nan]]", "tag_positions"),
                       ("reference: {ax: 1, ay: 2}", "reference"),
                       ("reference: {ax: 1, ay: 2, z_rate: 0, period: 0}", "reference")):
        f.write_text(text + "\n")
        with pytest.raises(ValueError, match=what):
            load_sensing(str(f))


@pytest.mark.unit
def test_the_samples_are_a_function_of_the_seed():
    a = _samples(VISION, 300, seed=3, moving=True)[1]
    b = _samples(VISION, 300, seed=3, moving=True)[1]
    c = _samples(VISION, 300, seed=4, moving=True)[1]
    assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b))
    assert any(x.tobytes() != y.tobytes() for x, y in zip(a, c))


@pytest.mark.unit
def test_specific_force_of_a_rolled_vehicle_at_rest():
    prof = QUIET.replace(accel_noise=0.0)
    phi, theta = 0.3, -0.2
    x = np.zeros(12)
    x[3], x[4] = phi, theta
    plant = Plant(TS, sensing=prof)
    plant.x[:] = x
    f = plant.sense(0)[0]["accel"]
    # f = ν̇ − Rᵀ(0, 0, g); ν̇ = 0 at rest (translation; the restoring moment acts on ω only)
    want = -GRAVITY * np.array([-math.sin(theta), math.cos(theta) * math.sin(phi), math.cos(theta) * math.cos(phi)])
    assert np.allclose(f, want, atol=1e-12)


@pytest.mark.unit
def test_profiles_files_and_overrides(tmp_path):
    assert load_sensing("vision") is VISION and load_sensing("ideal").ideal
    # the lab's AprilTag setup, a data file named like a profile (hippo_core/data/sensing_apriltag.yaml)
    tags = load_sensing("apriltag")
    assert (tags.name, tags.fix, tags.fix_rate, tags.fix_delay, tags.fix_sigma_position) == ("apriltag", "vision", 10.0,
                                                                                              0.1, 0.1)
    assert tags.fix_sigma_angle == pytest.approx(math.degrees(0.1), abs=0.01) and tags.imu_rate == VISION.imu_rate
    f = tmp_path / "tags.yaml"
    f.write_text("base: vision\nfix_rate: 5\nfix_sigma_position: 0.02\noutage_window: [10, 2]\n")
    p = load_sensing(str(f))
    assert (p.name, p.fix_rate, p.fix_sigma_position, p.outage_window, p.fix_delay) == ("tags", 5.0, 0.02, (10.0, 2.0), 0.1)
    # a bundled file's profile as the base: its fields, then the file's (the walk of the current state here)
    f.write_text("base: vision_current\nestimator_current_walk: 0.022\n")
    vc = load_sensing(str(f))
    assert vc == load_sensing("vision_current").replace(name="tags", estimator_current_walk=0.022)
    f.write_text("base: sonar\n")
    with pytest.raises(ValueError, match="'base' must be one of ideal, mocap, vision, apriltag, vision_current"):
        load_sensing(str(f))
    f.write_text("fix_rat: 5\n")
    with pytest.raises(ValueError, match="unknown field.*fix_rat"):
        load_sensing(str(f))
    with pytest.raises(ValueError, match="give one of ideal, mocap, vision"):
        load_sensing("sonar")
    q = sensing_overrides(VISION, vision_rate=20, vision_delay=0.05, vision_sigma="0.01,1", vision_outage="0,0")
    assert (q.fix_rate, q.fix_delay, q.fix_sigma_position, q.fix_sigma_angle, q.outage_every) == (20, 0.05, 0.01, 1, 0)
    with pytest.raises(ValueError, match="two numbers|2 numbers"):
        sensing_overrides(VISION, vision_sigma="0.01")
    with pytest.raises(ValueError, match="other than 'ideal'"):
        sensing_overrides(load_sensing("ideal"), vision_rate=5)
    with pytest.raises(ScenarioError, match="sampled mode"):
        Scenario(mode="paper", sensing="vision").validate()


# ---- the estimator ------------------------------------------------------------------------------

def _loop(profile, n, seed=0, disturbance=0.0, law="concave_passive", design=None, motor_lag=0.0):
    """The closed loop tick by tick through the classes the nodes use: plant → sensors → estimator →
    controller (the robust design made for the estimate); ``motor_lag``: the motors' τ, known to the
    estimator (a given ``design`` must assume it too). Returns (truths, estimates, covs, est)."""
    if design is None:
        design = design_for_estimate(make_design("robust", model_motor_lag=motor_lag), estimate_quality(profile, TS))
    ctrl = Controller(law, sample_period=TS, design=design)
    plant = Plant(TS, sensing=profile, seed=seed, disturbance_scale=disturbance, motor_lag=(motor_lag, motor_lag))
    est = Estimator(profile, TS, model_motor_lag=(motor_lag, motor_lag))
    ref = InfinityReference()
    cmd = np.zeros(4)
    xs, xh, covs = [], [], []
    for k in range(n):
        t_ns = k * NS
        s = plant.sense(t_ns)
        est.step(t_ns, s, cmd)
        cmd = ctrl.step(t_ns, est.x, np.concatenate(ref.sample(t_ns / 1e9))).torque
        xs.append(plant.x.copy())
        xh.append(est.x)
        covs.append(est.covariance)
        plant.step(t_ns, cmd)
    return np.array(xs), np.array(xh), np.array(covs), est


def _nees(xs, xh, covs):
    e = xs - xh
    e[:, 5] = (e[:, 5] + np.pi) % (2 * np.pi) - np.pi
    return np.einsum("ki,ki->k", e, np.linalg.solve(covs, e[..., None])[..., 0])


@pytest.mark.closed_loop
@pytest.mark.parametrize("seed", [0, 1])
def test_the_estimate_follows_the_truth_with_vision(seed):
    """Issue 19's estimator targets with vision, disturbance on (100 s, after 20 s): position RMS <= 2 cm,
    velocity RMS <= 3 cm/s; every fix delivered was used or lost to an outage."""
    r = run(Scenario(law="concave_passive", mode="sampled", duration=100.0, disturbance=True,
                     design=make_design("robust"), sensing="vision", seed=seed, log_rate_hz=10.0))
    m = r.estimator_metrics()
    assert m["est_position_rms_m"] <= 0.02 and m["est_velocity_rms_mps"] <= 0.03, m
    c = r.sensor_counts
    assert c["rejected"] == 0 and c["fixes_used"] + c["lost"] == 1000, c   # stamps 0, 0.1, ..., 99.9 s


@pytest.mark.closed_loop
def test_the_estimator_is_consistent_nees_in_its_band():
    """The average NEES over N seeded runs (Bar-Shalom's consistency test), after the first 5 s: its mean
    within a factor 1.5 of its expectation 12 (the filter neither over- nor underconfident by more than
    that), and inside the band of a factor 2 at 95 % of the ticks. The two-sided 95 % χ²(12 N)/N band
    itself is measured in docs/sensing.md §2 (bench/estimator_nees.py): it is not met."""
    N = 16
    nees = np.array([_nees(*_loop(VISION, 1500, seed=sd)[:3]) for sd in range(N)])[:, 500:]
    anees = nees.mean(axis=0)
    assert 12 / 1.5 <= anees.mean() <= 12 * 1.5, anees.mean()
    assert np.mean((anees >= 6) & (anees <= 24)) >= 0.95
    # the NEES of one run is χ²-like, not degenerate: its spread across the runs is that of 12 dof
    assert 0.3 < nees.std(axis=0).mean() / math.sqrt(2 * 12) < 3.0


@pytest.mark.unit
def test_a_late_fix_gives_the_estimate_of_a_fix_on_time():
    """The buffer reruns the filter from the fix's stamp: at the tick of its arrival the estimate is the one
    of a filter that had the fix on time, bit for bit."""
    prof = QUIET.replace(fix_delay=0.0)
    plant = Plant(TS, sensing=prof, seed=1)
    samples = []
    for k in range(120):
        plant.x[6] = 0.2                       # the truth moves (the estimator's model does not know why)
        plant.x[0] += 0.2 * TS
        samples.append(plant.sense(k * NS).copy())
    on_time, late = Estimator(prof, TS), Estimator(prof, TS)
    cmd = np.zeros(4)
    held = None
    for k, s in enumerate(samples):
        on_time.step(k * NS, s, cmd)
        s2 = s.copy()
        if s[0]["fix"] and k == 50:            # the fix of tick 50 reaches the late estimator at tick 57
            held = s.copy()
            s2[0]["fix"] = 0
        if k == 57:
            s2[0]["fix"], s2[0]["fix_full"], s2[0]["fix_stamp_ns"] = 1, 0, held[0]["fix_stamp_ns"]
            s2[0]["fix_position"], s2[0]["fix_attitude"] = held[0]["fix_position"], held[0]["fix_attitude"]
        late.step(k * NS, s2, cmd)
        if 50 <= k < 57:
            assert not np.array_equal(late.x, on_time.x)
        if k == 57:
            assert np.array_equal(late.x, on_time.x) and np.array_equal(late.covariance, on_time.covariance)
    assert late.counts["replayed"] == 7


@pytest.mark.unit
def test_bad_fixes_are_rejected_and_counted_the_estimate_unharmed():
    """A fix with a NaN, a stamp from the future or one older than the buffer: rejected and counted, and the
    estimate is bit for bit the one of an estimator that never got it."""
    prof = QUIET.replace(fix_delay=0.0)
    plant = Plant(TS, sensing=prof)
    ref, bad = Estimator(prof, TS), Estimator(prof, TS)
    cmd = np.zeros(4)
    old = 10 * (BUFFER // 10 + 1)             # a fix tick whose stamp 0 is older than the buffer
    spoil = {20: lambda r: r["fix_position"].__setitem__(1, np.nan),    # not finite
             30: lambda r: r.__setitem__("fix_stamp_ns", 31 * NS),      # from the future
             old: lambda r: r.__setitem__("fix_stamp_ns", 0)}           # from before the buffer
    for k in range(old + 20):
        s = plant.sense(k * NS)
        s_bad, s_ref = s.copy(), s.copy()
        if k in spoil:
            assert s[0]["fix"]
            spoil[k](s_bad[0])
            s_ref[0]["fix"] = 0
        ref.step(k * NS, s_ref, cmd)
        bad.step(k * NS, s_bad, cmd)
        assert np.array_equal(ref.x, bad.x) and np.array_equal(ref.covariance, bad.covariance)
    assert bad.counts["rejected"] == 3 and ref.counts["rejected"] == 0
    assert bad.counts["fixes_used"] == ref.counts["fixes_used"]


@pytest.mark.closed_loop
def test_vision_today_loses_the_reference_the_estimator_keeps_it():
    """Today's design fed held 10 Hz fixes, 100 ms late (the rest of the state as today, tank noise) tracks
    several times worse than the same sensors through the estimator (issue 19's table had it lose the curve
    over 100 s; here, over 60 s, it stays near it at about 0.12 m: docs/sensing.md §4)."""
    n = 6000
    xs, xh, _, _ = _loop(VISION, n)
    ref = InfinityReference()
    t = np.arange(n) * TS
    X_ref = np.array([ref.sample(tt)[0] for tt in t])
    err_est = np.linalg.norm(xs[2000:, 0:3] - X_ref[2000:], axis=1).mean()
    # today's: the controller sees the true attitude, velocities and rates and the last fix's position
    ctrl = Controller("concave_passive", sample_period=TS, design=make_design("robust"))
    plant = Plant(TS, sensing=VISION, noise="tank")
    held = np.zeros(3)
    err = []
    for k in range(n):
        s = plant.sense(k * NS)[0]
        if s["fix"]:
            held = s["fix_position"].copy()
        z = plant.measure(k * NS)
        z[0:3] = held
        cmd = ctrl.step(k * NS, z, np.concatenate(ref.sample(k * TS))).torque
        if k >= 2000:
            err.append(np.linalg.norm(plant.x[0:3] - X_ref[k]))
        if not plant.step(k * NS, cmd):
            err.append(np.inf)
            break
    assert err_est < 0.05, err_est
    assert np.mean(err) > 3 * err_est, (np.mean(err), err_est)


@pytest.mark.closed_loop
def test_headless_sensed_run_is_the_tick_loop_of_the_classes():
    """The compiled headless loop with a sensing profile computes what the classes do tick by tick (the
    nodes' path): the same truth and estimate, bit for bit."""
    n = 600
    sc = Scenario(law="concave_passive", mode="sampled", duration=n * TS, design=make_design("robust"),
                  sensing="vision", seed=2, disturbance=True)
    r = run(sc)
    xs, xh, _, _ = _loop(VISION, n + 1, seed=2, disturbance=1.0, design=controller_design(sc))
    assert np.array_equal(r.state[:n], xs[:n]) and np.array_equal(r.estimate[:n], xh[:n])
    assert r.summary()["sensing"] == "vision" and np.isfinite(r.nees).all()


@pytest.mark.closed_loop
def test_with_slow_motors_the_guidance_cap_follows_their_lag():
    """design_for_estimate caps the guidance gain at 1/(2τ) of the motors' lag it assumes (uncapped with
    instant motors). Motion capture, motors of 50 ms known to the controller and the estimator,
    disturbance, 40 s: with the cap C-Passive tracks and beats Passive; uncapped (the design before) it
    saturates the slow motors and does worse than with the cap by more than twice."""
    import dataclasses

    q = estimate_quality(MOCAP, TS)
    assert design_for_estimate(make_design("robust"), q).guidance_gain == 0.0
    capped = design_for_estimate(make_design("robust", model_motor_lag=0.05), q)
    assert capped.guidance_gain == pytest.approx(10.0)
    ref = InfinityReference()
    X_ref = np.array([ref.sample(k * TS)[0] for k in range(4000)])

    def err(law, design=None):
        xs = _loop(MOCAP, 4000, seed=1, disturbance=1.0, law=law, design=design, motor_lag=0.05)[0]
        return np.linalg.norm(xs[2000:, 0:3] - X_ref[2000:], axis=1).mean()

    cp, pa = err("concave_passive"), err("passive")
    cp_uncapped = err("concave_passive", dataclasses.replace(capped, guidance_gain=0.0))
    assert cp < pa and cp < 0.08, (cp, pa)
    assert cp_uncapped > 2 * cp, (cp_uncapped, cp)


def test_the_design_takes_the_sigma_of_the_filter_as_it_is_run():
    """estimate_quality is the σ of the estimator with the process noise it runs with: the robust process
    (a plant off the model) estimates worse at rest than the nominal one, and the headless runner's design
    for a scenario with it assumes that σ, not the nominal filter's."""
    nominal, robust = estimate_quality(VISION, TS), estimate_quality(VISION, TS, process="robust")
    assert robust[2] > 1.5 * nominal[2] and robust[3] > 1.5 * nominal[3], (nominal, robust)
    s = Scenario(mode="sampled", sensing="vision", design=make_design("robust", model_motor_lag=0.025),
                 estimator_process="robust")
    assert controller_design(s).estimator_noise == pytest.approx(robust)
    # a plant declared off the model: the robust design's own cap of Q1 (10 1/s) bounds the lag's (20 1/s)
    assert controller_design(s).guidance_gain == pytest.approx(10.0)
    assert controller_design(dataclasses.replace(s, estimator_process="nominal")).guidance_gain == pytest.approx(20.0)
    assert controller_design(Scenario(mode="sampled", sensing="vision", design=make_design("robust"))
                             ).estimator_noise == pytest.approx(nominal)


# The designs for an estimate on the paper's infinity curve, as they were before the speed rule (the
# guidance cap Q̄1 of docs/sensing.md §3; the position σ of estimate_quality at 100 Hz): the sensing
# preset's figures stand on these
PAPER_CURVE_DESIGNS = {   # (profile, estimator process, motor lag assumed): (guidance_gain, σ_p)
    ("vision", "nominal", 0.0): (0.0, 0.010902), ("vision", "nominal", 0.025): (20.0, 0.010902),
    ("vision", "robust", 0.0): (10.0, 0.019781), ("vision", "robust", 0.025): (10.0, 0.019781),
    ("mocap", "nominal", 0.0): (0.0, 0.00031657), ("mocap", "nominal", 0.025): (20.0, 0.00031657),
    ("mocap", "robust", 0.0): (10.0, 0.00033196), ("mocap", "robust", 0.025): (10.0, 0.00033196),
    ("apriltag", "nominal", 0.0): (0.0, 0.015293), ("apriltag", "nominal", 0.025): (20.0, 0.015293),
    ("apriltag", "robust", 0.0): (10.0, 0.034293), ("apriltag", "robust", 0.025): (10.0, 0.034293),
}


def _rms_speed(trajectory):
    """|Ẋ_ref| RMS over the trajectory's horizon, worked out here apart from reference_speed."""
    t = np.linspace(0.0, trajectory.horizon, 20001)
    return float(np.sqrt(np.mean([np.sum(trajectory.sample(ti)[1] ** 2) for ti in t])))


@pytest.mark.unit
@pytest.mark.parametrize("key", sorted(PAPER_CURVE_DESIGNS))
def test_on_the_paper_curve_the_design_for_an_estimate_is_that_of_before(key):
    """On the paper's infinity curve (RMS speed 0.84 m/s) the reference's speed over the estimate's σ is
    above the published gain range (k_max 50 1/s), or above the cap the design has anyway (the robust
    process's σ: apriltag 24.6 against 10), so the speed rule leaves the design as it was: guidance cap,
    σ and every other field equal to the design made without the reference's speed, and the cap the
    value of before."""
    profile, process, lag = key
    gain, sigma_p = PAPER_CURVE_DESIGNS[key]
    s = Scenario(mode="sampled", sensing=profile, estimator_process=process, design=make_design("robust", model_motor_lag=lag))
    d = controller_design(s)
    q = estimate_quality(s.sensing_profile, TS, process=process)
    assert d == design_for_estimate(s.design, q, off_model=process == "robust")       # no speed given: before
    assert d.guidance_gain == gain and d.estimator_noise[0] == pytest.approx(sigma_p, rel=1e-4)
    v = _rms_speed(s.reference)
    assert v == pytest.approx(0.8437, abs=1e-4)
    assert v / q[0] >= 50.0 or v / q[0] > gain > 0.0, v / q[0]       # above k_max, or above the other cap


@pytest.mark.unit
def test_on_the_tank_curve_the_guidance_cap_is_its_speed_over_the_estimates_sigma():
    """On the apriltag profile's tank curve (the paper's ×0.15, RMS speed 0.126 m/s) the guidance cap is
    Q̄1 = V_rms/σ_p = 0.1257 / 0.0153 = 8.22 1/s (docs/sensing.md §3 item 4), below the lag's 1/(2τ) and
    the off-model 10 1/s, which it replaces where it is lower. The design before left Q1 uncapped
    (0: up to k_max 50) here and C-Passive saturated 79 % of the time."""
    tags = load_sensing("apriltag")
    ax, ay, z_rate, period = tags.reference

    def design(process="nominal", lag=0.0):
        return controller_design(Scenario(mode="sampled", sensing="apriltag", ax=ax, ay=ay, z_rate=z_rate, period=period,
                                          estimator_process=process, design=make_design("robust", model_motor_lag=lag)))

    tank = Scenario(ax=ax, ay=ay, z_rate=z_rate, period=period).reference
    v = _rms_speed(tank)
    assert v == pytest.approx(0.12567, abs=1e-4)
    sigma_p = estimate_quality(tags, TS)[0]
    assert design().guidance_gain == pytest.approx(v / sigma_p, rel=1e-12) == pytest.approx(8.22, abs=0.01)
    assert design(lag=0.025).guidance_gain == pytest.approx(8.22, abs=0.01)          # below 1/(2τ) = 20
    robust_sigma = estimate_quality(tags, TS, process="robust")[0]
    assert design("robust").guidance_gain == pytest.approx(v / robust_sigma) == pytest.approx(3.66, abs=0.01)  # below 10


@pytest.mark.unit
def test_the_speed_cap_of_a_reference_at_rest_or_a_fast_one_is_none():
    """speed_cap: none (0) for a reference at rest or where V/σ_p reaches the published gain range
    (k_max of C-Passive's Q1, 50 1/s); a bad speed is refused with a reason. The path trajectory before
    a Path (at rest) is given its cruise speed, the speed any Path will be flown at."""
    from hippo_core.design import guidance_top, speed_cap
    from hippo_core.trajectories import make_trajectory, reference_speed

    assert guidance_top() == 50.0
    assert speed_cap(0.0, 0.01) == 0.0 and speed_cap(0.5, 0.01) == 0.0 and speed_cap(0.49, 0.01) == pytest.approx(49.0)
    with pytest.raises(ValueError, match="reference speed"):
        speed_cap(float("nan"), 0.01)
    with pytest.raises(ValueError, match="position σ"):
        speed_cap(0.1, 0.0)
    assert reference_speed(make_trajectory("path", {"speed": 0.4})) == 0.4
    assert reference_speed(make_trajectory("circle", {"speed": 0.3})) == pytest.approx(0.3)


@pytest.mark.closed_loop
def test_on_the_tank_curve_the_speed_cap_stops_c_passive_chattering(monkeypatch):
    """apriltag on its tank curve, no disturbance, 100 s, seed 0 (the bench's run): with the design's speed cap C-Passive
    saturates under 10 % of the time and tracks better than with Q1 uncapped, the design of before
    (the speed rule switched off), which chatters: saturated most of the time."""
    import hippo_core.design

    tags = load_sensing("apriltag")
    ax, ay, z_rate, period = tags.reference
    s = Scenario(law="concave_passive", mode="sampled", sensing="apriltag", seed=0, duration=100.0, ax=ax, ay=ay,
                 z_rate=z_rate, period=period, design=make_design("robust"))
    assert controller_design(s).guidance_gain > 0.0
    capped = run(s).summary()
    monkeypatch.setattr(hippo_core.design, "speed_cap", lambda speed, sigma_p: 0.0)
    assert controller_design(s).guidance_gain == 0.0
    uncapped = run(s).summary()
    assert capped["saturation_fraction"] < 0.1 < 0.5 < uncapped["saturation_fraction"], (capped, uncapped)
    assert capped["mean_after_20s"] < uncapped["mean_after_20s"], (capped, uncapped)


def test_the_design_for_an_estimate_assumes_a_curve_allocations_lag():
    """With a curve allocation whose thrusters lag and no motor lag of the design's own, the design for an
    estimate assumes the thrusters' lag (the cap Q1 <= 1/(2 tau)), as the controller's rotor model and the
    estimator do; a lag of the design's own and the linear allocation keep the design as it was
    (docs/hippocampus.md §7)."""
    from hippo_core.estimator import design_for_sensing

    prof, d = load_sensing("vision"), make_design("robust")
    plain = design_for_sensing(d, prof, 0.01)
    assert plain.model_motor_lag == (0.0, 0.0)
    curved = design_for_sensing(d, prof, 0.01, allocation="hippocampus")
    assert curved == dataclasses.replace(plain, model_motor_lag=(0.05, 0.05), guidance_gain=10.0)
    own = dataclasses.replace(d, model_motor_lag=(0.02, 0.02))
    assert design_for_sensing(own, prof, 0.01, allocation="hippocampus") == design_for_sensing(own, prof, 0.01)
    assert design_for_sensing(d, prof, 0.01, allocation="linear") == plain

"""The vehicle's own senses (docs/sensing.md): an IMU, a pressure sensor and delayed pose fixes.

A :class:`SensingProfile` says what the vehicle measures (``ideal``: today's full odometry; ``mocap``,
``vision``, or a YAML file of every field); ``sensor_options`` turns it into the record the kernel
reads, and ``sense`` (a numba kernel, called by ``Plant.sense`` in the simulator node and by the
headless loop alike) writes the samples of one tick into a ``SENSOR_SAMPLE`` record:

* IMU (every ``imu_every`` ticks, or ``imu_per_tick`` samples per tick: an IMU faster than the tick, its
  samples at t_k − (m − 1 − j)·Ts/m of the plant's states recorded by ``plant_step``): gyro ω + b_g + σ n and accelerometer, the specific force in the
  body frame f = ν̇ + ω × ν − Rᵀ(0, 0, g) + b_a + σ n, ν̇ from the plant's own derivative under the
  motors' torques at the tick (spec §3) and the disturbance; the biases start from a seeded turn-on
  draw and walk (σ per √s);
* pressure (every ``pressure_every`` ticks): p = p_atm + ρg·z + σ n [Pa];
* a pose fix taken every ``fix_every`` ticks and delivered ``fix_delay_ticks`` later, stamped with the
  time it was taken: position and yaw (vision) or the full pose (motion capture), each with its σ;
  no fix during an outage (a seeded on/off Markov chain over the fix samples with the mean time
  between outages and the mean length, and a scripted window for tests), or, with a tag field
  (``tag_positions``), no fix unless a tag's centre lies in the camera's view (``tag_in_view``: a
  pinhole camera at a mount pose on the vehicle, its field of view and a detection range;
  docs/sensing.md §1, "Outages from the tag field").

Every random number is counter-based (``hippo_core.step.gaussian``: a function of seed, tick and
stream), so the node and the headless loop, and a rerun, draw the same.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Optional

import numpy as np

from ._jit import njit
from .actuators import wrench_from_motors
from .design import MAX_IMU_PER_TICK
from .integrators import plant_derivative
from .model import rotation_matrix
from .step import _uniform, gaussian

GRAVITY = 9.81          # m/s² (the vehicle's restoring moment uses the same g, params.yaml)

MAX_TAGS = 256          # tags of a field the kernel holds (the lab's: 91)
SENSOR_OPTIONS = np.dtype([
    ("enabled", "u1"), ("period_ns", "i8"), ("seed", "u8"),
    ("imu_every", "i8"), ("imu_per_tick", "i8"), ("gyro_sigma", "f8"), ("gyro_walk", "f8"), ("gyro_bias0", "f8"),
    ("accel_sigma", "f8"), ("accel_walk", "f8"), ("accel_bias0", "f8"),
    ("pressure_every", "i8"), ("pressure_sigma", "f8"), ("rho_g", "f8"), ("p_atm", "f8"),
    ("fix_every", "i8"), ("fix_delay_ticks", "i8"), ("fix_full", "u1"),
    ("fix_sigma_position", "f8"), ("fix_sigma_angle", "f8"),
    ("outage_start_p", "f8"), ("outage_end_p", "f8"), ("window_start_ns", "i8"), ("window_end_ns", "i8"),
    # the tag field (tag_count 0: none, the Markov outages alone): tag centres (NED, m), their faces' normal,
    # the camera (its position in the body frame FRD, m; R_bc: body ← camera optical frame; tan of half the
    # field of view across the image's x and y) and the detection range (m)
    ("tag_count", "i8"), ("tags", "f8", (MAX_TAGS, 3)), ("tag_normal", "f8", (3,)), ("cam_position", "f8", (3,)),
    ("cam_R", "f8", (3, 3)), ("cam_tan_x", "f8"), ("cam_tan_y", "f8"), ("tag_range", "f8"),
])
HISTORY = 128           # ticks of true pose kept for the delayed fixes (the longest fix delay)
SENSOR_STATE = np.dtype([
    ("gyro_bias", "f8", (3,)), ("accel_bias", "f8", (3,)), ("has_bias", "u1"), ("outage", "u1"),
    ("history", "f8", (HISTORY, 6)), ("fixes_lost", "i8"),
])
SENSOR_SAMPLE = np.dtype([
    ("imu", "u1"), ("gyro", "f8", (3,)), ("accel", "f8", (3,)),
    # an IMU faster than the tick: the n_sub samples before the tick's own (oldest first), at sub_stamp_ns
    ("n_sub", "i8"), ("sub_stamp_ns", "i8", (MAX_IMU_PER_TICK - 1,)),
    ("sub_gyro", "f8", (MAX_IMU_PER_TICK - 1, 3)), ("sub_accel", "f8", (MAX_IMU_PER_TICK - 1, 3)),
    ("has_pressure", "u1"), ("pressure", "f8"),
    ("fix", "u1"), ("fix_full", "u1"), ("fix_stamp_ns", "i8"), ("fix_position", "f8", (3,)),
    ("fix_attitude", "f8", (3,)),
])

# streams of the counter-based random numbers (``measure`` uses 0..23)
_S_GYRO, _S_ACCEL, _S_GYRO_WALK, _S_ACCEL_WALK, _S_BIAS0 = 100, 103, 106, 109, 112
_S_PRESSURE, _S_FIX, _S_OUTAGE = 118, 120, 130
_S_SUB = 140            # the sub-tick IMU samples: 140..151 (gyro, accel, their walks), counter k·m + j


@dataclasses.dataclass(frozen=True)
class SensingProfile:
    """What the vehicle measures, with the units of each field (docs/sensing.md §1 gives the sources)."""

    name: str = "ideal"
    imu_rate: float = 100.0              # Hz
    gyro_noise: float = 3.4e-3           # rad/s, σ per sample (3.394e-4 rad/s/√Hz at 100 Hz)
    gyro_bias_walk: float = 3.9e-5       # rad/s per √s
    gyro_bias_initial: float = 8.7e-3    # rad/s, σ of the turn-on bias
    accel_noise: float = 0.04            # m/s², σ per sample (0.004 m/s²/√Hz at 100 Hz)
    accel_bias_walk: float = 6e-3        # m/s² per √s
    accel_bias_initial: float = 0.1      # m/s², σ of the turn-on bias
    pressure_rate: float = 100.0         # Hz
    pressure_noise: float = 100.0        # Pa, σ (≈ 1 cm)
    rho_g: float = 1.0e4                 # Pa/m (hippo_simulation's barometer: p = p_atm + 1e4·depth)
    p_atm: float = 101325.0              # Pa
    fix: str = "vision"                  # "vision": position and yaw; "mocap": the full pose; "none"
    fix_rate: float = 10.0               # Hz
    fix_delay: float = 0.1               # s, from the time a fix is taken to its delivery
    fix_sigma_position: float = 0.05     # m per axis
    fix_sigma_angle: float = 2.0         # deg (yaw; every angle for mocap)
    outage_every: float = 20.0           # s, mean time between outages (0: none)
    outage_length: float = 1.0           # s, mean length of an outage
    outage_window: tuple = (0.0, 0.0)    # (start, length) s of a scripted outage (length 0: none)
    # the tag field (docs/sensing.md §1, "Outages from the tag field"); empty: none (outages as above)
    tag_positions: tuple = ()            # ((x, y, z), ...) tag centres, m, NED world frame
    tag_normal: tuple = (0.0, 0.0, -1.0)     # the tags' faces' outward normal (NED; up: on the floor)
    camera_position: tuple = (0.123, 0.0, 0.021)   # m, body frame FRD (HippoCampus vertical camera)
    camera_rpy: tuple = (0.0, 0.0, 90.0)   # deg, ZYX Euler angles of the optical frame (x right, y down,
    #                                       z the optical axis) in the body frame FRD (looking down)
    camera_fov: tuple = (68.75, 46.3)    # deg, full field of view across the image's x and y
    tag_range: float = 2.0               # m, the farthest camera-to-tag distance a tag is detected at
    # the infinity reference (a_x m, a_y m, ż m/s, P s) the setup is flown on (the tag field is placed
    # about its origin); empty: none named
    reference: tuple = ()
    # the estimator's world-frame current state v̂_c (docs/sensing.md §2, "A current state"): a random walk
    # of this σ per component (m/s per √s; 0: no current state, the 24-state filter of before) from a
    # start of v̂_c = 0 with the σ below (m/s per component)
    estimator_current_walk: float = 0.0
    estimator_current_initial: float = 0.3

    @property
    def ideal(self) -> bool:
        return self.name == "ideal"

    def replace(self, **changes) -> "SensingProfile":
        out = dataclasses.replace(self, **changes)
        out.validate()
        return out

    def validate(self, rate_hz: Optional[float] = None) -> None:
        """Raise ValueError naming the field; with ``rate_hz`` also check that every sensor rate divides
        the tick rate and the fix delay is a whole number of ticks."""
        for name in ("imu_rate", "pressure_rate", "fix_rate", "rho_g"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"sensing '{name}' must be a positive number, got {v!r}")
        for name in ("gyro_noise", "gyro_bias_walk", "gyro_bias_initial", "accel_noise", "accel_bias_walk",
                     "accel_bias_initial", "pressure_noise", "p_atm", "fix_delay", "fix_sigma_position",
                     "fix_sigma_angle", "outage_every", "outage_length", "estimator_current_walk",
                     "estimator_current_initial"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"sensing '{name}' must be a finite number >= 0, got {v!r}")
        if self.fix not in FIX_KINDS:
            raise ValueError(f"sensing 'fix' must be one of {', '.join(FIX_KINDS)}, got {self.fix!r}")
        if self.outage_every > 0 and not self.outage_length > 0:
            raise ValueError("sensing 'outage_length' must be > 0 when 'outage_every' is (0,0: no outages)")
        w = tuple(self.outage_window)
        if len(w) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in w):
            raise ValueError(f"sensing 'outage_window' must be (start, length) >= 0 in s, got {self.outage_window!r}")
        self._validate_tags()
        if rate_hz is None or self.ideal:
            return
        m = self.imu_rate / rate_hz
        if m > 1.0 + 1e-9:
            if abs(m - round(m)) > 1e-9 * m or round(m) > MAX_IMU_PER_TICK:
                raise ValueError(f"sensing 'imu_rate' = {self.imu_rate:g} Hz must divide the tick rate {rate_hz:g} Hz "
                                 f"or be a whole multiple of it, at most {MAX_IMU_PER_TICK}×")
        for name in (("imu_rate",) if m <= 1.0 + 1e-9 else ()) + ("pressure_rate", "fix_rate"):
            v = getattr(self, name)
            n = rate_hz / v
            if name != "imu_rate" and n < 1.0:      # faster than the tick: one sample per tick is taken
                n = v / rate_hz
            if abs(n - round(n)) > 1e-9 * n or round(n) < 1:
                raise ValueError(f"sensing '{name}' = {v:g} Hz must divide the tick rate {rate_hz:g} Hz"
                                 + ("" if name == "imu_rate" else " or be a whole multiple of it (one sample per tick)"))
        d = self.fix_delay * rate_hz
        if abs(d - round(d)) > 1e-6:
            raise ValueError(f"sensing 'fix_delay' = {self.fix_delay:g} s must be a whole number of ticks "
                             f"(1/{rate_hz:g} s)")
        if round(d) >= HISTORY:
            raise ValueError(f"sensing 'fix_delay' = {self.fix_delay:g} s is longer than the {HISTORY} ticks kept")

    def _validate_tags(self) -> None:
        tags = self.tag_positions
        if not isinstance(tags, tuple) or len(tags) > MAX_TAGS or not all(
                isinstance(t, tuple) and len(t) == 3 and all(_finite(v) for v in t) for t in tags):
            raise ValueError(f"sensing 'tag_positions' must be at most {MAX_TAGS} (x, y, z) tuples of finite m")
        for name, n in (("tag_normal", 3), ("camera_position", 3), ("camera_rpy", 3), ("camera_fov", 2)):
            v = getattr(self, name)
            if not (isinstance(v, tuple) and len(v) == n and all(_finite(e) for e in v)):
                raise ValueError(f"sensing '{name}' must be {n} finite numbers, got {v!r}")
        if not math.isclose(math.sqrt(sum(e * e for e in self.tag_normal)), 1.0, abs_tol=1e-6):
            raise ValueError(f"sensing 'tag_normal' must be a unit vector, got {self.tag_normal!r}")
        if not all(0.0 < v < 180.0 for v in self.camera_fov):
            raise ValueError(f"sensing 'camera_fov' must be two angles in (0, 180) deg, got {self.camera_fov!r}")
        ref = self.reference
        if ref != () and not (isinstance(ref, tuple) and len(ref) == 4 and all(_finite(v) for v in ref) and ref[3] > 0):
            raise ValueError(f"sensing 'reference' must be (a_x, a_y, z_rate, period > 0) in m, m, m/s, s, got {ref!r}")
        if not (_finite(self.tag_range) and self.tag_range > 0):
            raise ValueError(f"sensing 'tag_range' must be a positive number of m, got {self.tag_range!r}")


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def tag_grid(first, step, count) -> tuple:
    """The centres of a rectangular tag grid: ``first`` (x, y, z) m, ``step`` (dx, dy) m, ``count`` (nx, ny),
    x fastest; the YAML form ``tag_grid: {first:, step:, count:}`` of a profile."""
    (x0, y0, z0), (dx, dy), (nx, ny) = (tuple(float(v) for v in first), tuple(float(v) for v in step),
                                        tuple(int(v) for v in count))
    if nx < 1 or ny < 1:
        raise ValueError(f"sensing 'tag_grid': count must be two numbers >= 1, got {count!r}")
    return tuple((x0 + i * dx, y0 + j * dy, z0) for j in range(ny) for i in range(nx))


FIX_KINDS = ("vision", "mocap", "none")

SENSING_PROFILES = {
    "ideal": SensingProfile(name="ideal"),
    # motion capture: the full pose at 100 Hz, 10 ms late, σ 1 mm and 0.1°, no outages
    "mocap": SensingProfile(name="mocap", fix="mocap", fix_rate=100.0, fix_delay=0.01, fix_sigma_position=1e-3,
                            fix_sigma_angle=0.1, outage_every=0.0, outage_length=0.0),
    # AprilTag vision as the HippoCampus stack has it (field-facts: 10 Hz frames, hippo_simulation's
    # fake_vision 100 ms and 5 cm), yaw 2°, an outage of 1 s on average every 20 s
    "vision": SensingProfile(name="vision"),
}
# named profiles that are data files (hippo_core/data); vision_current: vision with the estimator's current
# state (docs/sensing.md §2, "A current state")
PROFILE_FILES = {"apriltag": "sensing_apriltag.yaml", "vision_current": "sensing_vision_current.yaml"}


def load_sensing(spec) -> SensingProfile:
    """A profile name (``SENSING_PROFILES``), a YAML file of fields (``base:`` names the profile it
    starts from, default vision), or a SensingProfile."""
    if isinstance(spec, SensingProfile):
        spec.validate()
        return spec
    text = str(spec).strip()
    if text in SENSING_PROFILES:
        return SENSING_PROFILES[text]
    import os

    if text in PROFILE_FILES:
        return load_sensing(os.path.join(os.path.dirname(__file__), "data", PROFILE_FILES[text]))

    if not os.path.isfile(text):
        raise ValueError(f"sensing '{spec}': give one of {', '.join([*SENSING_PROFILES, *PROFILE_FILES])} or a YAML "
                         "file of a profile")
    import yaml

    with open(text) as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ValueError(f"sensing file {text}: expected a mapping of profile fields")
    data = dict(data.get("sensing", data))
    name = str(data.pop("base", "vision"))
    if name in SENSING_PROFILES:
        base = SENSING_PROFILES[name]
    elif name in PROFILE_FILES:                  # a bundled file's profile (apriltag, vision_current)
        base = load_sensing(name)
    else:
        raise ValueError(f"sensing file {text}: 'base' must be one of {', '.join([*SENSING_PROFILES, *PROFILE_FILES])}")
    try:
        if "tag_grid" in data:
            g = data.pop("tag_grid")
            if not isinstance(g, dict) or set(g) != {"first", "step", "count"}:
                raise ValueError("'tag_grid' must be a mapping of first: [x, y, z], step: [dx, dy], count: [nx, ny]")
            if "tag_positions" in data:
                raise ValueError("give 'tag_grid' or 'tag_positions', not both")
            data["tag_positions"] = tag_grid(g["first"], g["step"], g["count"])
        if "reference" in data:
            r = data["reference"]
            if not isinstance(r, dict) or set(r) != {"ax", "ay", "z_rate", "period"}:
                raise ValueError("'reference' must be a mapping of ax, ay, z_rate, period (m, m, m/s, s)")
            data["reference"] = tuple(float(r[k]) for k in ("ax", "ay", "z_rate", "period"))
        for name in ("outage_window", "tag_normal", "camera_position", "camera_rpy", "camera_fov"):
            if name in data:
                data[name] = tuple(float(v) for v in data[name])
        if "tag_positions" in data:
            data["tag_positions"] = tuple(tuple(float(v) for v in t) for t in data["tag_positions"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"sensing file {text}: {exc}") from None
    fields = {f.name for f in dataclasses.fields(SensingProfile)}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ValueError(f"sensing file {text}: unknown field(s) {', '.join(unknown)}; valid: {', '.join(sorted(fields | {'tag_grid'}))}")
    data.setdefault("name", os.path.splitext(os.path.basename(text))[0])
    try:
        return base.replace(**data)
    except TypeError as exc:
        raise ValueError(f"sensing file {text}: {exc}") from None


def sensing_overrides(profile: SensingProfile, vision_rate=None, vision_delay=None, vision_sigma=None,
                      vision_outage=None) -> SensingProfile:
    """The single overrides of the command lines: ``--vision-rate HZ``, ``--vision-delay S``,
    ``--vision-sigma M,DEG``, ``--vision-outage S_EVERY,S_LONG`` (0,0: none); None keeps the field."""
    ch = {}
    if vision_rate is not None:
        ch["fix_rate"] = float(vision_rate)
    if vision_delay is not None:
        ch["fix_delay"] = float(vision_delay)
    if vision_sigma is not None:
        vals = _numbers(vision_sigma, 2, "--vision-sigma M,DEG")
        ch["fix_sigma_position"], ch["fix_sigma_angle"] = vals
    if vision_outage is not None:
        vals = _numbers(vision_outage, 2, "--vision-outage S_EVERY,S_LONG")
        ch["outage_every"], ch["outage_length"] = vals
    if not ch:
        return profile
    if profile.ideal:
        raise ValueError("the --vision-* overrides need a sensing profile other than 'ideal'")
    return profile.replace(**ch)


def _numbers(spec, n, what):
    try:
        vals = tuple(float(v) for v in (spec.split(",") if isinstance(spec, str) else spec))
    except (TypeError, ValueError):
        vals = ()
    if len(vals) != n:
        raise ValueError(f"{what}: give {n} numbers separated by a comma, got {spec!r}")
    return vals


def sensor_options(profile: SensingProfile, period: float, seed: int = 0) -> np.ndarray:
    """The kernel's record of a profile at a tick period (s) and noise seed."""
    o = np.zeros(1, dtype=SENSOR_OPTIONS).view(np.recarray)
    r = o[0]
    if profile.ideal:
        return o
    profile.validate(1.0 / period)
    rate = 1.0 / period
    r["enabled"] = 1
    r["period_ns"] = int(round(period * 1e9))
    r["seed"] = int(seed)
    r["imu_every"], r["imu_per_tick"] = imu_timing(profile, period)
    r["gyro_sigma"], r["gyro_walk"], r["gyro_bias0"] = profile.gyro_noise, profile.gyro_bias_walk, profile.gyro_bias_initial
    r["accel_sigma"], r["accel_walk"], r["accel_bias0"] = (profile.accel_noise, profile.accel_bias_walk,
                                                           profile.accel_bias_initial)
    r["pressure_every"] = max(1, int(round(rate / profile.pressure_rate)))
    r["pressure_sigma"], r["rho_g"], r["p_atm"] = profile.pressure_noise, profile.rho_g, profile.p_atm
    r["fix_every"] = 0 if profile.fix == "none" else max(1, int(round(rate / profile.fix_rate)))
    r["fix_delay_ticks"] = int(round(profile.fix_delay * rate))
    r["fix_full"] = 1 if profile.fix == "mocap" else 0
    r["fix_sigma_position"], r["fix_sigma_angle"] = profile.fix_sigma_position, math.radians(profile.fix_sigma_angle)
    if profile.outage_every > 0:
        dt = max(1.0 / profile.fix_rate, period)      # (one fix per tick at most)
        r["outage_start_p"] = min(1.0, dt / profile.outage_every)
        r["outage_end_p"] = min(1.0, dt / profile.outage_length)
    start, length = profile.outage_window
    if length > 0:
        r["window_start_ns"] = int(round(start * 1e9))
        r["window_end_ns"] = int(round((start + length) * 1e9))
    if profile.tag_positions:
        r["tag_count"] = len(profile.tag_positions)
        r["tags"][: len(profile.tag_positions)] = np.asarray(profile.tag_positions, dtype=float)
        r["tag_normal"] = profile.tag_normal
        r["cam_position"] = profile.camera_position
        r["cam_R"] = rotation_matrix(*(math.radians(a) for a in profile.camera_rpy))
        r["cam_tan_x"], r["cam_tan_y"] = (math.tan(math.radians(a) / 2.0) for a in profile.camera_fov)
        r["tag_range"] = profile.tag_range
    return o


def imu_timing(profile: SensingProfile, period: float) -> tuple:
    """(imu_every, imu_per_tick): an IMU at a divisor of the tick rate samples every imu_every ticks, one at a
    whole multiple m of it takes m samples per tick (1 for ideal)."""
    if profile.ideal:
        return 1, 1
    m = profile.imu_rate * period
    if m > 1.0 + 1e-9:
        return 1, int(round(m))
    return int(round(1.0 / m)), 1


def sensor_state() -> np.ndarray:
    return np.zeros(1, dtype=SENSOR_STATE).view(np.recarray)


def sensor_sample() -> np.ndarray:
    return np.zeros(1, dtype=SENSOR_SAMPLE).view(np.recarray)


@njit
def specific_force(t, x, motor, P, dist_scale, injection, out):
    """The accelerometer's true reading: f = ν̇ + ω × ν − Rᵀ(0, 0, g) in the body frame (FRD), with ν̇ of
    the plant (spec §3 + §5) under the motor torques ``motor`` at time t."""
    f, tr, tp, ty = wrench_from_motors(motor, P)
    xdot = np.empty(12)
    plant_derivative(t, x, f, tr, tp, ty, P, dist_scale, injection, xdot)
    u, v, w, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    phi, theta = x[3], x[4]
    # Rᵀ(0, 0, g): the third row of R times g
    gx = -math.sin(theta) * GRAVITY
    gy = math.cos(theta) * math.sin(phi) * GRAVITY
    gz = math.cos(theta) * math.cos(phi) * GRAVITY
    out[0] = xdot[6] + (q * w - r * v) - gx
    out[1] = xdot[7] + (r * u - p * w) - gy
    out[2] = xdot[8] + (p * v - q * u) - gz


@njit
def _imu_sample(t, x, motor, P, dist_scale, injection, dt, seed, c, base, walk_base, gyro_sigma, accel_sigma,
                gyro_walk, accel_walk, s, gyro, accel):
    """One IMU sample at time t of the state x under ``motor``: the biases walk over dt, then the gyro and
    the accelerometer with their noise (counter c, streams base.., walk_base..)."""
    sf = np.empty(3)
    specific_force(t, x, motor, P, dist_scale, injection, sf)
    for i in range(3):
        s.gyro_bias[i] += gyro_walk * math.sqrt(dt) * gaussian(seed, c, walk_base + i)
        s.accel_bias[i] += accel_walk * math.sqrt(dt) * gaussian(seed, c, walk_base + 3 + i)
        gyro[i] = x[9 + i] + s.gyro_bias[i] + gyro_sigma * gaussian(seed, c, base + i)
        accel[i] = sf[i] + s.accel_bias[i] + accel_sigma * gaussian(seed, c, base + 3 + i)


@njit
def tag_in_view(pose, o) -> int:
    """How many of the field's tags the camera sees from the vehicle's pose (x, y, z, φ, θ, ψ) (NED,
    rad): a tag is seen iff its centre lies in front of the pinhole camera inside its field of view
    (|x_c/z_c| ≤ tan(fov_x/2), |y_c/z_c| ≤ tan(fov_y/2) in the optical frame), no farther than
    ``tag_range`` from it, and its face turned to the camera (docs/sensing.md §1)."""
    R = rotation_matrix(pose[3], pose[4], pose[5])
    cam = np.empty(3)
    for i in range(3):
        cam[i] = pose[i] + R[i, 0] * o.cam_position[0] + R[i, 1] * o.cam_position[1] + R[i, 2] * o.cam_position[2]
    seen = 0
    d = np.empty(3)
    db = np.empty(3)
    for n in range(o.tag_count):
        face = 0.0
        for i in range(3):
            d[i] = o.tags[n, i] - cam[i]
            face -= d[i] * o.tag_normal[i]
        if face <= 0.0 or d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > o.tag_range * o.tag_range:
            continue
        for i in range(3):          # body frame: Rᵀ d
            db[i] = R[0, i] * d[0] + R[1, i] * d[1] + R[2, i] * d[2]
        xc = o.cam_R[0, 0] * db[0] + o.cam_R[1, 0] * db[1] + o.cam_R[2, 0] * db[2]
        yc = o.cam_R[0, 1] * db[0] + o.cam_R[1, 1] * db[1] + o.cam_R[2, 1] * db[2]
        zc = o.cam_R[0, 2] * db[0] + o.cam_R[1, 2] * db[1] + o.cam_R[2, 2] * db[2]
        if zc > 0.0 and abs(xc) <= o.cam_tan_x * zc and abs(yc) <= o.cam_tan_y * zc:
            seen += 1
    return seen


@njit
def _tags_seen(pose, so):
    return tag_in_view(pose, so[0])


def tags_seen(profile: SensingProfile, pose, period: float = 0.01) -> int:
    """How many tags of ``profile``'s field the camera sees from ``pose`` (x, y, z, φ, θ, ψ)."""
    return int(_tags_seen(np.asarray(pose, dtype=float)[:6].copy(), sensor_options(profile, period).view(np.ndarray)))


@njit
def sense(t_ns, x, motor, sub_x, sub_motor, P, dist_scale, injection, so, ss, out):
    """The sensor samples of the tick at t_ns of the true state x (12,), with the motors' torques
    ``motor`` (4,) acting at that instant; writes ``out`` (a SENSOR_SAMPLE record). ``sub_x``,
    ``sub_motor``: the plant's states and torques at the sub-tick instants of the tick before (the
    records of ``plant_step``, design.PLANT_STATE), read when the IMU takes several samples per tick.
    Call once per tick, in order (the biases, the outage chain and the pose history are state)."""
    o = so[0]
    s = ss[0]
    r = out[0]
    r.imu = 0
    r.has_pressure = 0
    r.fix = 0
    r.n_sub = 0
    if o.enabled == 0:
        return
    k = t_ns // o.period_ns
    ts = o.period_ns / 1e9
    t = t_ns / 1e9
    if s.has_bias == 0:
        for i in range(3):
            s.gyro_bias[i] = o.gyro_bias0 * gaussian(o.seed, 0, _S_BIAS0 + i)
            s.accel_bias[i] = o.accel_bias0 * gaussian(o.seed, 0, _S_BIAS0 + 3 + i)
        s.has_bias = 1
    slot = k % HISTORY
    for i in range(6):
        s.history[slot, i] = x[i]
    m = o.imu_per_tick
    if m > 1 and k > 0:
        # the samples between the last tick and this one, from the plant's records of its last step
        dt = ts / m
        for j in range(m - 1):
            r.sub_stamp_ns[j] = t_ns - (m - 1 - j) * (o.period_ns // m)
            _imu_sample(r.sub_stamp_ns[j] / 1e9, sub_x[j], sub_motor[j], P, dist_scale, injection, dt, o.seed,
                        k * m + j, _S_SUB, _S_SUB + 6, o.gyro_sigma, o.accel_sigma, o.gyro_walk, o.accel_walk, s,
                        r.sub_gyro[j], r.sub_accel[j])
        r.n_sub = m - 1
    if k % o.imu_every == 0:
        dt = o.imu_every * ts / m
        sf = np.empty(3)
        specific_force(t, x, motor, P, dist_scale, injection, sf)
        for i in range(3):
            s.gyro_bias[i] += o.gyro_walk * math.sqrt(dt) * gaussian(o.seed, k, _S_GYRO_WALK + i)
            s.accel_bias[i] += o.accel_walk * math.sqrt(dt) * gaussian(o.seed, k, _S_ACCEL_WALK + i)
            r.gyro[i] = x[9 + i] + s.gyro_bias[i] + o.gyro_sigma * gaussian(o.seed, k, _S_GYRO + i)
            r.accel[i] = sf[i] + s.accel_bias[i] + o.accel_sigma * gaussian(o.seed, k, _S_ACCEL + i)
        r.imu = 1
    if k % o.pressure_every == 0:
        r.pressure = o.p_atm + o.rho_g * x[2] + o.pressure_sigma * gaussian(o.seed, k, _S_PRESSURE)
        r.has_pressure = 1
    if o.fix_every <= 0:
        return
    j = k - o.fix_delay_ticks                   # the tick the fix delivered now was taken at
    if j < 0 or j % o.fix_every != 0:
        return
    # the outage chain advances once per fix sample: on → off with outage_start_p, off → on with outage_end_p
    if o.outage_start_p > 0.0:
        u = _uniform(o.seed, j, _S_OUTAGE)
        if s.outage == 0:
            if u < o.outage_start_p:
                s.outage = 1
        elif u < o.outage_end_p:
            s.outage = 0
    t_fix = j * o.period_ns
    hs = j % HISTORY
    if (s.outage != 0 or (o.window_start_ns <= t_fix < o.window_end_ns)
            or (o.tag_count > 0 and tag_in_view(s.history[hs], o) == 0)):
        s.fixes_lost += 1
        return
    for i in range(3):
        r.fix_position[i] = s.history[hs, i] + o.fix_sigma_position * gaussian(o.seed, j, _S_FIX + i)
        r.fix_attitude[i] = s.history[hs, 3 + i] + o.fix_sigma_angle * gaussian(o.seed, j, _S_FIX + 3 + i)
    r.fix = 1
    r.fix_full = o.fix_full
    r.fix_stamp_ns = t_fix


__all__ = ["SensingProfile", "SENSING_PROFILES", "PROFILE_FILES", "FIX_KINDS", "load_sensing", "sensing_overrides", "sensor_options",
           "sensor_state", "sensor_sample", "sense", "imu_timing", "tag_in_view", "tags_seen", "tag_grid", "MAX_TAGS", "MAX_IMU_PER_TICK", "specific_force", "SENSOR_OPTIONS", "SENSOR_STATE",
           "SENSOR_SAMPLE", "GRAVITY", "HISTORY"]

"""``Plant``: the one plant step (``hippo_core.step.plant_step``) with its state.

The simulator node advances its vehicle with ``Plant.step`` once per tick; the headless sampled loop
hands the same arrays (``kernel_args``) to the compiled loop, which calls the same step.
"""
from __future__ import annotations

import numpy as np

from ._jit import kernel_view
from .design import plant_options, plant_state
from .currents import DEFAULT_CURRENT_MAX
from .integrators import DEFAULT_MAX_SUBSTEP
from .params import VehicleParams, load_vehicle
from .sensing import SENSING_PROFILES, load_sensing, sense, sensor_options, sensor_sample, sensor_state
from .step import measure, plant_step


class Plant:
    """The vehicle x (12,) with its actuators, disturbance and command latency, advanced tick by tick."""

    def __init__(self, period: float, vehicle: VehicleParams | None = None, x0=None,
                 max_substep: float = DEFAULT_MAX_SUBSTEP, disturbance_scale: float = 0.0,
                 injection: str = "acceleration", saturation: str = "clip", delay_ticks: int = 0,
                 motor_lag=(0.0, 0.0), noise="none", bias_walk=(0.0, 0.0, 0.0, 0.0), seed: int = 0,
                 sensing="ideal", current=None, current_walk=None, current_max: float = DEFAULT_CURRENT_MAX,
                 thrusters="ideal"):
        """``vehicle``: the plant's parameters (with model mismatch, not the controller's); ``sensing``:
        what the vehicle measures (``hippo_core.sensing.load_sensing``: ideal, mocap, vision, a YAML file
        or a SensingProfile); ``current``, ``current_walk``, ``current_max``: the water's current
        (docs/currents.md); ``thrusters``: how a command becomes thrust (``hippo_core.thrusters``: ideal,
        hippocampus, a YAML file or a ThrusterProfile). The rest: ``hippo_core.design.plant_options``."""
        from .thrusters import load_thrusters

        self.vehicle = vehicle or load_vehicle()
        self.thrusters = load_thrusters(thrusters)
        self._P = self.vehicle.packed()
        self.sensing = SENSING_PROFILES["ideal"] if sensing is None else load_sensing(sensing)
        self._s_opts, self._s_state, self._sample = sensor_options(self.sensing, period, seed), sensor_state(), sensor_sample()
        self._opts = plant_options(period, max_substep, disturbance_scale, injection, saturation, delay_ticks,
                                   motor_lag, noise, bias_walk, seed, imu_per_tick=int(self._s_opts[0]["imu_per_tick"]) or 1,
                                   current=current, current_walk=current_walk, current_max=current_max,
                                   thrusters=thrusters)
        self._state = plant_state()
        self._kopts, self._kstate = kernel_view(self._opts), kernel_view(self._state)
        self._applied = self._state["applied"].view(np.ndarray)[0]    # a view of the field (no record look-up)
        self._period_ns, self._n_sub = int(self._opts[0]["period_ns"]), int(self._opts[0]["n_sub"])
        self._queue = np.zeros((max(1, int(self._opts[0]["delay_ticks"])), 4))
        self._work = tuple(np.empty(12) for _ in range(5))
        self.x = np.zeros(12) if x0 is None else np.array(x0, dtype=float)
        self._ksense = tuple(kernel_view(a) for a in (self._s_opts, self._s_state, self._sample))

    @property
    def period_ns(self) -> int:
        return self._period_ns

    @property
    def n_sub(self) -> int:
        return self._n_sub

    @property
    def applied(self) -> np.ndarray:
        """The motor torques that acted over the last tick (after latency and saturation)."""
        return self._applied.copy()

    @property
    def current(self) -> np.ndarray:
        """The water's current v_c (NED, m/s) over the last tick (ground truth)."""
        return self._state[0]["current"].copy()

    @property
    def noise_sigma(self) -> np.ndarray:
        """σ of the measured position, attitude, linear velocity, angular rate (m, rad, m/s, rad/s)."""
        return self._opts[0]["noise_sigma"].copy()

    def measure(self, t_ns: int) -> np.ndarray:
        """The odometry of tick t_ns as the controller sees it (true state + noise + biases); once per tick."""
        z = np.empty(12)
        measure(int(t_ns), self.x, self._kopts, self._kstate, z)
        return z

    def sense(self, t_ns: int) -> np.ndarray:
        """The sensor samples of tick t_ns (a SENSOR_SAMPLE record: IMU, pressure, the fix delivered
        now); once per tick, before ``step`` of that tick. Empty with the ideal sensing."""
        o, st = self._opts[0], self._state[0]
        sense(int(t_ns), self.x, st["motor"].view(np.ndarray), st["sub_x"].view(np.ndarray),
              st["sub_motor"].view(np.ndarray), self._P, float(o["dist_scale"]), int(o["injection"]), *self._ksense)
        return self._sample

    def sensor_args(self):
        """(sensor options, sensor state, sample): what ``sense`` takes after the plant's arguments."""
        return self._ksense

    @property
    def fixes_lost(self) -> int:
        """Pose fixes not delivered (outages)."""
        return int(self._s_state[0]["fixes_lost"])

    def set_disturbance(self, scale: float) -> None:
        """Scale of d(t) from the next tick on (0: off)."""
        self._opts[0]["dist_scale"] = float(scale)

    def kernel_args(self):
        """(P, options, state, queue): what ``plant_step`` takes after (t_ns, x, command)."""
        return self._P, self._kopts, self._kstate, self._queue

    def step(self, t_ns: int, command) -> bool:
        """Advance x over the tick starting at t_ns under the requested motor torques ``command`` (4,);
        False when the state became non-finite."""
        cmd = np.ascontiguousarray(command, dtype=float)
        if cmd.shape != (4,):
            raise ValueError(f"a motor command has 4 torques, got shape {cmd.shape}")
        return bool(plant_step(int(t_ns), self.x, cmd, *self.kernel_args(), *self._work))

"""Offline check (docs/sensing.md §4): a strapdown EKF (the IMU as the input of the attitude and velocity
states, no vehicle model) against the suite's model-based estimator on the same sensed closed loop (the
controller runs on the model-based estimate), everything at once (vision, motors 50 ms taken for 25 ms,
F = 0.2, disturbance). A measurement of what a model-free propagation would give, not an estimator of
the suite: numpy, tick by tick, each fix applied at its own tick (what the buffered rerun gives).
Run: python bench/strapdown_check.py SEED [TICKS [F [LAG]]]   (after 20 s: position and velocity RMS)
"""
import math
import sys

import numpy as np

from hippo_core.controller import Controller
from hippo_core.design import make_design
from hippo_core.estimator import ESTIMATOR_PROCESS_PRESETS, Estimator, design_for_sensing
from hippo_core.model import euler_rate_matrix, rotation_matrix
from hippo_core.params import load_vehicle, mismatched
from hippo_core.plant import Plant
from hippo_core.reference import InfinityReference
from hippo_core.sensing import GRAVITY, SENSING_PROFILES

TS, NS = 0.01, 10_000_000
VIS = SENSING_PROFILES["vision"]


def closed_loop(seed, n, mismatch, lag):
    """The suite's sensed loop (model-based estimator, robust process): truths, estimates, samples."""
    model_lag = 0.025 if lag else 0.0
    design = design_for_sensing(make_design("robust", model_motor_lag=model_lag), VIS, TS, process="robust")
    ctrl = Controller("concave_passive", sample_period=TS, design=design)
    vehicle = load_vehicle()
    plant = Plant(TS, vehicle=mismatched(vehicle, mismatch, seed) if mismatch else vehicle, sensing=VIS, seed=seed,
                  disturbance_scale=1.0, motor_lag=(lag, lag))
    est = Estimator(VIS, TS, model_motor_lag=(model_lag, model_lag), process=ESTIMATOR_PROCESS_PRESETS["robust"])
    ref = InfinityReference()
    cmd = np.zeros(4)
    xs, xh, samples = [], [], []
    for k in range(n):
        s = plant.sense(k * NS)
        samples.append(s[0].copy())
        est.step(k * NS, s, cmd)
        cmd = ctrl.step(k * NS, est.x, np.concatenate(ref.sample(k * TS))).torque
        xs.append(plant.x.copy())
        xh.append(est.x)
        plant.step(k * NS, cmd)
    return np.array(xs), np.array(xh), samples


def _f(x, gyro, acc):
    """ẋ of x = p, Θ, ν (body), b_g, b_a under the IMU: ν̇ = f − b_a − ω × ν + Rᵀ(0, 0, g)."""
    w, a = gyro - x[9:12], acc - x[12:15]
    R = rotation_matrix(x[3], x[4], x[5])
    out = np.zeros(15)
    out[0:3] = R @ x[6:9]
    out[3:6] = euler_rate_matrix(x[3], x[4]) @ w
    out[6:9] = a - np.cross(w, x[6:9]) + R.T @ np.array([0.0, 0.0, GRAVITY])
    return out


def _predict(x, P, gyro, acc, h):
    k1 = _f(x, gyro, acc)
    k2 = _f(x + h / 2 * k1, gyro, acc)
    k3 = _f(x + h / 2 * k2, gyro, acc)
    k4 = _f(x + h * k3, gyro, acc)
    A = np.zeros((15, 15))
    for j in range(15):
        d = 1e-6 * max(1.0, abs(x[j]))
        xp = x.copy()
        xp[j] += d
        A[:, j] = (_f(xp, gyro, acc) - k1) / d
    F = np.eye(15) + A * h + 0.5 * (A * h) @ (A * h)
    q = np.zeros(15)
    q[3:6] = (VIS.gyro_noise * h) ** 2
    q[6:9] = (VIS.accel_noise * h) ** 2
    q[9:12] = VIS.gyro_bias_walk ** 2 * h
    q[12:15] = VIS.accel_bias_walk ** 2 * h
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), F @ P @ F.T + np.diag(q)


def _update(x, P, H, y, r):
    K = P @ H.T @ np.linalg.inv(H @ P @ H.T + np.diag(r))
    IKH = np.eye(15) - K @ H
    return x + K @ y, IKH @ P @ IKH.T + (K * r) @ K.T


def strapdown(samples):
    x = np.zeros(15)
    P = np.diag([0.5] * 3 + [0.1, 0.1, 0.2] + [0.1] * 3 + [VIS.gyro_bias_initial] * 3
                + [VIS.accel_bias_initial] * 3) ** 2
    fixes = {int(r["fix_stamp_ns"]) // NS: r for r in samples if r["fix"]}
    out = []
    for k, r in enumerate(samples):
        if r["has_pressure"]:
            H = np.zeros((1, 15))
            H[0, 2] = 1.0
            z = (r["pressure"] - VIS.p_atm) / VIS.rho_g
            x, P = _update(x, P, H, np.array([z - x[2]]), np.array([(VIS.pressure_noise / VIS.rho_g) ** 2]))
        if k in fixes:
            fix = fixes[k]
            H = np.zeros((4, 15))
            H[0, 0] = H[1, 1] = H[2, 2] = H[3, 5] = 1.0
            yaw = (fix["fix_attitude"][2] - x[5] + math.pi) % (2 * math.pi) - math.pi
            r_fix = np.array([VIS.fix_sigma_position ** 2] * 3 + [math.radians(VIS.fix_sigma_angle) ** 2])
            x, P = _update(x, P, H, np.r_[fix["fix_position"] - x[0:3], yaw], r_fix)
        out.append(x.copy())
        x, P = _predict(x, P, r["gyro"].copy(), r["accel"].copy(), TS)   # the tick's IMU held over the tick
    return np.array(out)


def main():
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 6000
    mismatch = float(sys.argv[3]) if len(sys.argv) > 3 else 0.2
    lag = float(sys.argv[4]) if len(sys.argv) > 4 else 0.05
    xs, xh, samples = closed_loop(seed, n, mismatch, lag)
    xsd = strapdown(samples)
    m = slice(2000, n)

    def rms(a, b):
        return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))

    print(f"seed {seed} F {mismatch:g} lag {lag:g}: model-based position {rms(xh[m, 0:3], xs[m, 0:3]) * 100:.2f} cm, "
          f"velocity {rms(xh[m, 6:9], xs[m, 6:9]) * 100:.2f} cm/s | strapdown position "
          f"{rms(xsd[m, 0:3], xs[m, 0:3]) * 100:.2f} cm, velocity {rms(xsd[m, 6:9], xs[m, 6:9]) * 100:.2f} cm/s")


if __name__ == "__main__":
    main()

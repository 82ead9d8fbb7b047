"""Random feasible missions for the robustness campaign's ``missions`` preset (issue 22).

How and why they are drawn: docs/trajectories.md §6. A draw is a function of (family, seed) alone, so
every law and every water of one seed fly the same mission; the current is a function of the seed.
"""
from __future__ import annotations

import functools
import math
from typing import Dict, Tuple

import numpy as np

from hippo_core.trajectories import build_trajectory, waypoints_trajectory

FAMILIES = ("circle", "helix", "lawnmower", "waypoints")
WATERS = ("still", "current", "walk")
BOX = ((0.0, 10.0), (-2.5, 2.5), (0.0, 2.0))   # m, map_ned: north, east, down (the vehicle starts at the origin)
FEASIBLE = 0.8          # of the vehicle's peak speed, its lateral limit a_max(V) and its pitch torque in climbs
                        # and dives (docs/trajectories.md §4)
FEASIBLE_VERTICAL = FEASIBLE   # of the vertical limit: the same 80 % (a measurement may hold the draws tighter)
FEASIBLE_COMBINED = FEASIBLE   # of the turning climb's combined limit (the motors at once, docs/trajectories.md §4)
MAX_ATTEMPTS = 200
CURRENT_SPEED = 0.2     # m/s, the issue's
WALK = "0.1,0.05"       # Gauss–Markov about the mean: μ = 0.1 1/s, σ = 0.05 m/s per component (as §5)
SPEED = (0.3, 1.3)      # m/s, range of the drawn speed: up to 80 % of the vehicle's 1.62 m/s
_FAMILY_STREAM = {f: i + 1 for i, f in enumerate(FAMILIES)}
_CURRENT_STREAM = 101


def _u(rng, lo, hi) -> float:
    return round(float(rng.uniform(lo, hi)), 4)


def _params(family: str, rng) -> Tuple[dict, tuple]:
    """One candidate: (trajectory params, waypoints) of the family, sized to the box."""
    speed = _u(rng, *SPEED)
    direction = float(rng.choice((-1.0, 1.0)))
    if family == "circle":
        return {"radius": _u(rng, 1.0, 2.5), "speed": speed, "direction": direction, "depth": _u(rng, 0.0, 2.0)}, ()
    if family == "helix":
        radius = _u(rng, 1.0, 2.5)
        z_rate = _u(rng, 0.005, 0.019)         # m/s down: under 2 m in 100 s
        return {"radius": radius, "speed": speed, "direction": direction, "depth": 0.0,
                "pitch": round(z_rate * 2 * math.pi * radius / speed, 4)}, ()
    if family == "lawnmower":
        legs = int(rng.integers(3, 7))
        r = _u(rng, 0.5, min(1.25, 2.5 / (legs - 1)))
        return {"legs": float(legs), "leg": _u(rng, 4.0, 8.0), "turn_radius": r,
                "spacing": _u(rng, 2 * r, max(2 * r, 5.0 / (legs - 1))), "speed": speed, "side": direction,
                "depth": _u(rng, 0.0, 2.0)}, ()
    if family == "waypoints":
        n = int(rng.integers(3, 7))            # points besides the origin; the list is closed (repeats)
        pts = [(0.0, 0.0, 0.0)]
        while len(pts) <= n:
            p = tuple(_u(rng, lo, hi) for lo, hi in BOX)
            if math.dist(p, pts[-1]) >= 1.5:   # no knots bunched into a knot of the spline
                pts.append(p)
        pts.append((0.0, 0.0, 0.0))
        return {"speed": speed, "accel": _u(rng, 0.2, 0.6)}, tuple(pts)
    raise ValueError(f"unknown mission family '{family}'; families: {', '.join(FAMILIES)}")


def _args(params: dict) -> tuple:
    return tuple(f"{k}={v:g}" for k, v in params.items())


def draw_mission(family: str, seed: int) -> Dict:
    """The mission of (family, seed) (a fresh dict; see ``_draw``)."""
    return dict(_draw(family, int(seed)))


@functools.lru_cache(maxsize=None)
def _draw(family: str, seed: int) -> Dict:
    """The mission of (family, seed): candidates drawn from the seed's own stream until the library's
    feasibility report puts it within ``FEASIBLE`` of the vehicle's speed, lateral and vertical limits
    and of the combined limit of the motors at once (a turning climb). Returns the Scenario fields (trajectory, trajectory_params, waypoints) and its description."""
    rng = np.random.default_rng([int(seed), _FAMILY_STREAM.get(family, 0)])
    for attempt in range(1, MAX_ATTEMPTS + 1):
        params, pts = _params(family, rng)
        try:
            tr = (waypoints_trajectory(pts, _args(params)) if pts else build_trajectory(family, _args(params)))
        except ValueError:                      # e.g. an accel bound beyond the lateral limit at that speed
            continue
        f = tr.feasibility(combined=False)       # the cheap checks first; the motors at once (costly) after
        if max(f.speed_fraction, f.lateral_fraction) > FEASIBLE or f.vertical_fraction > FEASIBLE_VERTICAL:
            continue
        f = tr.feasibility()
        if f.combined_fraction <= FEASIBLE_COMBINED:
            return {"family": family, "seed": int(seed), "attempts": attempt, "trajectory": family,
                    "trajectory_params": _args(params), "waypoints": pts,
                    "speed_fraction": round(f.speed_fraction, 4), "lateral_fraction": round(f.lateral_fraction, 4),
                    "vertical_fraction": round(f.vertical_fraction, 4), "peak_climb_deg": round(f.peak_climb, 2),
                    "combined_fraction": round(f.combined_fraction, 4),
                    "peak_speed": round(f.peak_speed, 4)}
    raise RuntimeError(f"no feasible '{family}' mission in {MAX_ATTEMPTS} draws of seed {seed}")


def draw_current(water: str, seed: int) -> Tuple[str, str]:
    """(current, current_walk) of the water for a seed: still; 0.2 m/s toward a random heading; or a
    Gauss–Markov walk about that mean (the heading is the seed's, the same for both waters)."""
    if water == "still":
        return "", ""
    heading = round(float(np.random.default_rng([int(seed), _CURRENT_STREAM]).uniform(0.0, 360.0)), 2)
    current = f"{CURRENT_SPEED:g},{heading:g}"
    if water == "current":
        return current, ""
    if water == "walk":
        return current, WALK
    raise ValueError(f"unknown water '{water}'; waters: {', '.join(WATERS)}")

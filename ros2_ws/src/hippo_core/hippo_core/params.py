"""Vehicle parameters: YAML with units and provenance → validated dataclass → packed kernel array.

The default file ``data/hippocampus.yaml`` is the paper's parameter set (model-spec §3, §4); ``data/hippo3.yaml``
the lab's simulation model (docs/hippocampus.md §11).
The numeric kernels take the packed float64 array of :meth:`VehicleParams.packed`; its layout is
given by the ``P_*`` index constants below.
"""
from __future__ import annotations

import dataclasses
import math
import os
from typing import Any, Mapping, Sequence

import numpy as np

DEFAULT_VEHICLE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "hippocampus.yaml")

# layout of the packed parameter array used by the kernels
P_M = 0          # 0..5  total inertia diag M = diag(m - X_udot, ..., I_z - N_rdot)        [kg, kg m^2]
P_D = 6          # 6..11 quadratic damping magnitudes |X_u|u||, ..., |N_r|r||            [kg/m, kg m^2]
P_W = 12         # restoring moment z_g g m                                              [N m]
P_HA = 13        # rotor arm h_a                                                         [m]
P_CD = 14        # rotor drag-torque coefficient C_d                                     [-]
P_TMAX = 15      # motor limit T̄                                                        [motor units]
P_VC = 16        # 16..18 the water's current v_c (NED) acting over the tick: 0 but in the plant's own P,
                 # where plant_step writes it (docs/currents.md)                        [m/s]
P_DL = 19        # 19..24 linear damping magnitudes |X_u|, ..., |N_r| (0 for the paper's vehicle) [kg/s, kg m^2/s]
P_SIZE = 25


class ParameterError(ValueError):
    """A parameter file or value is invalid; the message says which entry and why."""


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Physical parameters of the vehicle (SI units), model-spec §3–§4."""

    mass: float
    inertia: tuple          # (I_x, I_y, I_z)
    added_mass_linear: tuple    # (X_udot, Y_vdot, Z_wdot), negative by convention
    added_mass_angular: tuple   # (K_pdot, M_qdot, N_rdot)
    damping_linear: tuple       # (X_u|u|, Y_v|v|, Z_w|w|), negative by convention
    damping_angular: tuple      # (K_p|p|, M_q|q|, N_r|r|)
    z_g: float
    gravity: float
    rotor_arm: float
    drag_coefficient: float
    motor_limit: float
    name: str = "vehicle"
    linear_damping_linear: tuple = (0.0, 0.0, 0.0)    # (X_u, Y_v, Z_w), negative by convention [kg/s]
    linear_damping_angular: tuple = (0.0, 0.0, 0.0)   # (K_p, M_q, N_r) [kg m^2/s]

    @property
    def M(self) -> np.ndarray:
        """Diagonal of the total inertia M = M_RB + M_A (spec §3), shape (6,)."""
        lin = [self.mass - a for a in self.added_mass_linear]
        ang = [i - a for i, a in zip(self.inertia, self.added_mass_angular)]
        return np.array(lin + ang, dtype=float)

    @property
    def restoring_moment(self) -> float:
        """W = z_g g m [N m] of g(η) = [0, 0, 0, W cosθ sinφ, W sinθ, 0] (spec §3)."""
        return self.z_g * self.gravity * self.mass

    def packed(self) -> np.ndarray:
        """The float64 array the kernels read (layout: the ``P_*`` constants)."""
        p = np.zeros(P_SIZE)
        p[P_M:P_M + 6] = self.M
        p[P_D:P_D + 6] = np.abs(np.array(list(self.damping_linear) + list(self.damping_angular), dtype=float))
        p[P_W] = self.restoring_moment
        p[P_HA] = self.rotor_arm
        p[P_CD] = self.drag_coefficient
        p[P_TMAX] = self.motor_limit
        p[P_DL:P_DL + 6] = np.abs(np.array(list(self.linear_damping_linear) + list(self.linear_damping_angular), dtype=float))
        return p

    def replace(self, **changes) -> "VehicleParams":
        out = dataclasses.replace(self, **changes)
        out.validate()
        return out

    def validate(self) -> None:
        """Raise :class:`ParameterError` naming the entry when a value is physically impossible."""
        def positive(name: str, value: float) -> None:
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParameterError(f"vehicle parameter '{name}' must be a positive finite number, got {value!r}")

        positive("mass", self.mass)
        for axis, value in zip("xyz", self.inertia):
            positive(f"inertia[{axis}]", value)
        if len(self.inertia) != 3:
            raise ParameterError(f"vehicle parameter 'inertia' needs 3 values (I_x, I_y, I_z), got {len(self.inertia)}")
        for name, seq in (("added_mass_linear", self.added_mass_linear), ("added_mass_angular", self.added_mass_angular),
                          ("damping_quadratic_linear", self.damping_linear),
                          ("damping_quadratic_angular", self.damping_angular),
                          ("damping_linear_linear", self.linear_damping_linear),
                          ("damping_linear_angular", self.linear_damping_angular)):
            if len(seq) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in seq):
                raise ParameterError(f"vehicle parameter '{name}' needs 3 finite numbers, got {list(seq)!r}")
        if np.any(self.M <= 0):
            raise ParameterError(f"total inertia M = M_RB + M_A must be positive, got diag {self.M.tolist()} "
                                 "(added-mass entries are negative by convention: M = m - X_udot)")
        for name in ("z_g", "gravity"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"vehicle parameter '{name}' must be a non-negative finite number, got {v!r}")
        positive("rotor_arm", self.rotor_arm)
        positive("drag_coefficient", self.drag_coefficient)
        positive("motor_limit", self.motor_limit)


def _value(section: Mapping[str, Any], key: str, where: str):
    if key not in section:
        raise ParameterError(f"{where}: missing entry '{key}'")
    entry = section[key]
    if isinstance(entry, Mapping):
        if "value" not in entry:
            raise ParameterError(f"{where}: entry '{key}' has no 'value'")
        entry = entry["value"]
    return entry


def _num(v, key: str, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(f"{where}: entry '{key}' must be a number, got {v!r}")
    return float(v)


def _vec3(v, key: str, where: str) -> tuple:
    if not isinstance(v, Sequence) or isinstance(v, str) or len(v) != 3:
        raise ParameterError(f"{where}: entry '{key}' must be a list of 3 numbers, got {v!r}")
    return tuple(_num(x, key, where) for x in v)


def vehicle_from_dict(doc: Mapping[str, Any], where: str = "vehicle parameters") -> VehicleParams:
    """Build and validate :class:`VehicleParams` from the YAML document structure."""
    if not isinstance(doc, Mapping) or "vehicle" not in doc or "actuators" not in doc:
        raise ParameterError(f"{where}: expected top-level sections 'vehicle' and 'actuators'")
    veh, act = doc["vehicle"], doc["actuators"]
    vp = VehicleParams(
        name=str(veh.get("name", "vehicle")),
        mass=_num(_value(veh, "mass", where), "mass", where),
        inertia=_vec3(_value(veh, "inertia", where), "inertia", where),
        added_mass_linear=_vec3(_value(veh, "added_mass_linear", where), "added_mass_linear", where),
        added_mass_angular=_vec3(_value(veh, "added_mass_angular", where), "added_mass_angular", where),
        damping_linear=_vec3(_value(veh, "damping_quadratic_linear", where), "damping_quadratic_linear", where),
        damping_angular=_vec3(_value(veh, "damping_quadratic_angular", where), "damping_quadratic_angular", where),
        z_g=_num(_value(veh, "z_g", where), "z_g", where),
        gravity=_num(_value(veh, "gravity", where), "gravity", where),
        rotor_arm=_num(_value(act, "rotor_arm", where), "rotor_arm", where),
        drag_coefficient=_num(_value(act, "drag_coefficient", where), "drag_coefficient", where),
        motor_limit=_num(_value(act, "motor_limit", where), "motor_limit", where),
        # damping linear in the speed (Fossen's D_l): optional, none in the paper's set
        linear_damping_linear=_vec3(_value(veh, "damping_linear_linear", where), "damping_linear_linear", where)
        if "damping_linear_linear" in veh else (0.0, 0.0, 0.0),
        linear_damping_angular=_vec3(_value(veh, "damping_linear_angular", where), "damping_linear_angular", where)
        if "damping_linear_angular" in veh else (0.0, 0.0, 0.0),
    )
    try:
        vp.validate()
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    return vp


_YAML_CACHE: dict = {}


def read_yaml(path: str, what: str, error=ValueError):
    """The YAML document of ``path``; ``error`` (a ValueError subclass) with a message naming the
    file as the ``what`` it is when it cannot be read or is not YAML. Shared by the vehicle and gain files.

    Parsed with libyaml's C loader where PyYAML has it (the pure-Python loader otherwise; both build
    the same document), and kept per process under the file's identity (path, inode, size,
    modification time in ns): a campaign's every job reads the same two files, whose parsing was
    16 % of a 100 s sampled run. A changed file is parsed again; each caller gets its own deep copy.
    """
    import copy

    import yaml

    try:
        st = os.stat(path)
        key = (os.path.abspath(path), st.st_ino, st.st_size, st.st_mtime_ns)
        doc = _YAML_CACHE.get(key, _YAML_CACHE)
        if doc is _YAML_CACHE:
            with open(path, "r", encoding="utf-8") as fh:
                doc = yaml.load(fh, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
            if len(_YAML_CACHE) > 64:
                _YAML_CACHE.clear()
            _YAML_CACHE[key] = doc
        return copy.deepcopy(doc)
    except OSError as exc:
        raise error(f"cannot read {what} '{path}': {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise error(f"{what} '{path}' is not valid YAML: {exc}") from None


VEHICLE_NAMES = ("hippocampus", "hippo3")   # the bundled files data/<name>.yaml


def vehicle_path(spec: str | None) -> str:
    """The file of a vehicle setting: '' or None the paper's, a bundled name (``VEHICLE_NAMES``: hippocampus,
    hippo3, the lab's simulation model) its file in data/, anything else a path."""
    if not spec:
        return DEFAULT_VEHICLE_FILE
    if spec in VEHICLE_NAMES:
        return os.path.join(os.path.dirname(DEFAULT_VEHICLE_FILE), spec + ".yaml")
    return spec


def load_vehicle(path: str | None = None) -> VehicleParams:
    """Load the vehicle parameter YAML (default: the paper's HippoCampus set; a bundled name: ``vehicle_path``)."""
    path = vehicle_path(path)
    doc = read_yaml(path, "vehicle parameter file", ParameterError)
    return vehicle_from_dict(doc, where=f"vehicle parameter file '{path}'")


def vehicle_file_problem(path: str):
    """Why ``path`` is not a usable vehicle file (None when it is, or when it is '' = the default):
    the validator of the nodes' ``vehicle_file`` parameters."""
    if not path:
        return None
    try:
        load_vehicle(path)
    except ParameterError as exc:
        return str(exc)
    return None


def mismatched(vehicle: VehicleParams, fraction: float, seed: int) -> VehicleParams:
    """A plant that is not the model: the vehicle with seeded random factors (issue 10), drawn with
    numpy's PCG64 in this order: mass, inertia (3), added mass (6) ×U(1−F, 1+F); quadratic damping (6)
    ×U(1−1.5F, 1+1.5F); restoring moment z_g g m ×U(1−F, 1+F) (through z_g, after the mass factor).
    ``fraction`` F in [0, 0.6); F = 0 returns the vehicle unchanged. The same (F, seed) gives the same
    plant on every machine (PCG64's stream and ``Generator.uniform`` are stable across numpy versions)."""
    F = float(fraction)
    if not (math.isfinite(F) and 0.0 <= F < 0.6):
        raise ParameterError(f"model mismatch fraction must be in [0, 0.6), got {fraction!r}")
    if F == 0.0:
        return vehicle
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    u = lambda n, w: rng.uniform(1.0 - w, 1.0 + w, n)          # noqa: E731
    mass = vehicle.mass * u(1, F)[0]
    inertia = tuple(np.array(vehicle.inertia) * u(3, F))
    added = u(6, F)
    lin = tuple(np.array(vehicle.added_mass_linear) * added[:3])
    ang = tuple(np.array(vehicle.added_mass_angular) * added[3:])
    damp = u(6, 1.5 * F)
    dlin = tuple(np.array(vehicle.damping_linear) * damp[:3])
    dang = tuple(np.array(vehicle.damping_angular) * damp[3:])
    llin = tuple(float(v) for v in np.array(vehicle.linear_damping_linear) * damp[:3])
    lang = tuple(float(v) for v in np.array(vehicle.linear_damping_angular) * damp[3:])
    w = u(1, F)[0]
    z_g = vehicle.z_g * w * vehicle.mass / mass                  # W = z_g g m scales by w
    return vehicle.replace(name=f"{vehicle.name} (mismatch F={F:g}, seed {int(seed)})", mass=float(mass),
                           inertia=tuple(float(v) for v in inertia), added_mass_linear=tuple(float(v) for v in lin),
                           added_mass_angular=tuple(float(v) for v in ang), damping_linear=tuple(float(v) for v in dlin),
                           damping_angular=tuple(float(v) for v in dang), z_g=float(z_g),
                           linear_damping_linear=llin, linear_damping_angular=lang)

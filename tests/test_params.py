"""Parameter files: the defaults load, bad files fail with a reason that names the entry."""

import numpy as np
import pytest
import yaml

from hippo_core.gains import GainError, gain_table, load_gains
from hippo_core.params import (DEFAULT_VEHICLE_FILE, P_D, P_DL, ParameterError, load_vehicle, mismatched,
                               vehicle_from_dict, vehicle_path)


@pytest.fixture
def doc():
    with open(DEFAULT_VEHICLE_FILE) as fh:
        return yaml.safe_load(fh)


def test_default_vehicle_is_the_papers(vehicle):
    assert vehicle.mass == 1.43 and vehicle.inertia == (0.00241, 0.01072, 0.01072)
    assert vehicle.motor_limit == 3.0


@pytest.mark.parametrize("name", ["hippocampus", "hippo3"])
def test_every_vehicle_entry_has_unit_and_source(name):
    with open(vehicle_path(name)) as fh:
        doc = yaml.safe_load(fh)
    for section in ("vehicle", "actuators"):
        for key, entry in doc[section].items():
            if key == "name":
                continue
            assert {"value", "unit", "source"} <= set(entry), f"{section}.{key} lacks unit or source"


def test_missing_mass_is_named(doc):
    del doc["vehicle"]["mass"]
    with pytest.raises(ParameterError, match="missing entry 'mass'"):
        vehicle_from_dict(doc)


@pytest.mark.parametrize("key,value,match", [
    ("mass", -1.0, "'mass' must be a positive"),
    ("mass", 0.0, "'mass' must be a positive"),
    ("inertia", [0.00241, -0.01, 0.01072], r"inertia\[y\]"),
    ("inertia", [0.00241, 0.01072], "list of 3 numbers"),
    ("mass", "heavy", "must be a number"),
])
def test_bad_mass_or_inertia_rejected(doc, key, value, match):
    doc["vehicle"][key]["value"] = value
    with pytest.raises(ParameterError, match=match):
        vehicle_from_dict(doc)


def test_bad_file_reports_path(tmp_path):
    p = tmp_path / "v.yaml"
    p.write_text("vehicle: [unclosed\n")
    with pytest.raises(ParameterError, match="not valid YAML"):
        load_vehicle(str(p))
    with pytest.raises(ParameterError, match="cannot read"):
        load_vehicle(str(tmp_path / "absent.yaml"))


def test_yaml_cache_rereads_a_changed_file_and_hands_out_copies(tmp_path):
    """read_yaml keeps parsed files per process: an edited file (even one of the same size within
    the same second) is read again, and a caller that mutates its document changes no other's."""
    import os

    from hippo_core.params import read_yaml

    p = tmp_path / "v.yaml"
    p.write_text("a: {value: 1}\n")
    first = read_yaml(str(p), "test file")
    first["a"]["value"] = 99
    assert read_yaml(str(p), "test file") == {"a": {"value": 1}}
    st = os.stat(p)
    p.write_text("a: {value: 2}\n")                       # same size
    os.utime(p, ns=(st.st_atime_ns, st.st_mtime_ns + 1))  # a 1 ns newer modification time
    assert read_yaml(str(p), "test file") == {"a": {"value": 2}}


def test_c_and_python_yaml_loaders_agree_on_the_shipped_files():
    """The cache parses with libyaml's loader where PyYAML has it: it must build the documents the
    pure-Python safe loader builds, for every parameter file the project ships."""
    import glob
    import os

    import hippo_core

    files = glob.glob(os.path.join(os.path.dirname(hippo_core.__file__), "data", "*.yaml"))
    assert len(files) >= 2
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    for f in files:
        with open(f) as fh:
            text = fh.read()
        assert yaml.load(text, Loader=loader) == yaml.safe_load(text), f


def test_default_gains_load_as_tables():
    g = load_gains()
    assert set(g) == {"pd", "passive", "concave_passive", "concave_pd", "hippocampus", "hippocampus_tuned"}
    assert g["passive"].shape == (8, 4) and g["pd"].shape == (11, 4) and g["hippocampus"].shape == (9, 4)
    assert np.allclose(g["passive"][:, 1], [8, 10, 0.01, 5, 8, 0.001, 0.1, 0.1])
    # the C-Passive Q4 pitch row (0.001V4 + 0.2)/(0.01V4 + 0.02) of spec §9
    assert np.allclose(g["concave_passive"][6], [0.1, 10, 0.01, 0.02])


@pytest.mark.parametrize("spec,match", [
    ({"Q1": -8, "Q2": 10, "Q3": [0.01, 5, 8], "Q4": [0.001, 0.1, 0.1]}, r"'Q1' = -8.0 is out of range \(valid: k > 0\)"),
    ({"Q2": 10, "Q3": [0.01, 5, 8], "Q4": [0.001, 0.1, 0.1]}, "missing gain 'Q1'"),
    ({"Q1": 8, "Q2": 10, "Q3": [0.01, 5], "Q4": [0.001, 0.1, 0.1]}, "'Q3' needs 3 value"),
    ({"Q1": 8, "Q2": float("nan"), "Q3": [0.01, 5, 8], "Q4": [0.001, 0.1, 0.1]}, "finite"),
])
def test_bad_passive_gains_rejected(spec, match):
    with pytest.raises(GainError, match=match):
        gain_table("passive", spec)


def test_concave_gain_with_kmax_below_kmin_rejected():
    spec = {"Q1": {"k_min": 50, "k_max": 8, "beta": 1, "eta": 0.01}, "Q2": 10, "Q3": [0.01, 5, 8],
            "Q4": [0.001, 0.1, 0.1]}
    with pytest.raises(GainError, match="k_max = 8.0 < k_min = 50.0"):
        gain_table("concave_passive", spec)


def test_unknown_law_names_valid_ones():
    with pytest.raises(GainError, match="unknown control law 'lqr'; valid laws: pd, passive, concave_passive, concave_pd, hippocampus, hippocampus_tuned"):
        gain_table("lqr", {})


def test_hippo3_loads_by_name_with_its_linear_damping():
    """The bundled hippo3 file (docs/hippocampus.md §11) is found by its name everywhere a vehicle file is
    taken; its damping is linear only, the paper's quadratic only, and each reaches its own slots of P."""
    v3, paper = load_vehicle("hippo3"), load_vehicle()
    assert load_vehicle(vehicle_path("hippo3")) == v3 and load_vehicle("hippocampus") == paper
    P3, Pp = v3.packed(), paper.packed()
    assert np.all(P3[P_D:P_D + 6] == 0.0) and np.all(P3[P_DL:P_DL + 6] > 0.0)
    assert np.all(Pp[P_DL:P_DL + 6] == 0.0) and np.all(Pp[P_D:P_D + 6] > 0.0)
    np.testing.assert_array_equal(P3[P_DL:P_DL + 3], np.abs(v3.linear_damping_linear))


def test_mismatch_scales_the_linear_damping_with_the_quadratic():
    """One draw of factors for both damping parts: the paper's draws stay as they were, and hippo3's
    linear damping is perturbed within ×U(1−1.5F, 1+1.5F)."""
    v3 = load_vehicle("hippo3")
    m = mismatched(v3, 0.2, 3)
    r = np.array(m.linear_damping_linear + m.linear_damping_angular) / np.array(
        v3.linear_damping_linear + v3.linear_damping_angular)
    assert np.all((r >= 0.7) & (r <= 1.3)) and np.ptp(r) > 0.0
    paper = load_vehicle()
    mp = mismatched(paper.replace(linear_damping_linear=(-1.0, -1.0, -1.0)), 0.2, 3)
    assert mp.damping_linear == mismatched(paper, 0.2, 3).damping_linear


def test_linear_damping_entries_are_checked(doc):
    doc["vehicle"]["damping_linear_linear"] = {"value": [1.0, "x", 2.0], "unit": "kg/s", "source": "t"}
    with pytest.raises(ParameterError, match="damping_linear_linear"):
        vehicle_from_dict(doc)

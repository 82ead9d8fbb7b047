"""Shared fixtures. The suite needs the hippo environment: run it through scripts/test.sh."""
import os

import pytest
from hypothesis import settings

try:
    import hippo_core  # noqa: F401
    import hippo_experiments  # noqa: F401
    from hippo_ros.common import use_dds_profile
except ImportError as exc:  # pragma: no cover
    raise pytest.UsageError(f"the hippo workspace is not importable ({exc}); run scripts/test.sh, "
                            "or source scripts/env.sh after scripts/setup.sh") from None

# numba compiles (or loads from its cache) a kernel at its first call: no per-example deadline
# CI draws the same examples every run (reproducible); locally hypothesis explores new ones
settings.register_profile("hippo", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "hippo")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The test processes take the suite's Fast DDS profile as its node processes do (hippo_ros.common.
# use_dds_profile; a profile of one's own, set before, is kept): besides the writers' heartbeats, the
# rigs whose contexts (participants) outlive their nodes (test_determinism's five, kept for the module)
# need its announcements: a node made into a participant with no node left matched the others only at
# the participant's next announcement, every 3 s by default (0.25 s in it); one that kept a node matches
# at once either way (bench/discovery.py, docs/reliability.md §5).
use_dds_profile()


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def vehicle():
    from hippo_core.params import load_vehicle

    return load_vehicle()


@pytest.fixture(scope="session")
def P(vehicle):
    return vehicle.packed()


@pytest.fixture
def suite_factory():
    """Make in-process suites (tests/ros_harness.Suite); each is closed after the test."""
    from ros_harness import Suite

    made = []

    def make(**kw):
        s = Suite(**kw)
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()


@pytest.fixture(scope="session")
def viewer_tools():
    """node and the Chromium binary of the viewer (hippo_viewer.view.check_tools); the viewer tests skip,
    saying why, where scripts/setup_viewer.sh was not run, and fail under CI, whose .ci/run runs it."""
    from hippo_viewer.view import ToolError, check_tools, viewer_dir

    try:
        return check_tools(viewer_dir())
    except ToolError as exc:
        if os.environ.get("CI"):
            pytest.fail(f"the viewer is not set up, though .ci/run sets it up: {exc}")
        pytest.skip(f"the viewer is not set up ({exc})")


# ---- tiers (markers registered in pytest.ini) -------------------------------------------------------
TIERS = ("unit", "closed_loop", "ros", "launch", "viewer")
# The tier of every test of a module, unless the test carries a tier marker itself (test_laws.py and
# test_model.py mark their simulation tests closed_loop one by one; the rest of them is unit).
MODULE_TIERS = {
    "test_launch.py": "launch", "test_bag.py": "launch", "test_rosbags.py": "launch",
    "test_ros_inprocess.py": "ros", "test_controller_node.py": "ros", "test_faults.py": "ros",
    "test_recording_pace.py": "launch", "test_readme.py": "launch", "test_reality.py": "ros", "test_visualization.py": "ros",
    "test_closed_loop.py": "closed_loop", "test_robust_design.py": "closed_loop", "test_sweep.py": "closed_loop", "test_robustness.py": "closed_loop", "test_cli.py": "closed_loop",
    "test_laws.py": "unit", "test_model.py": "unit",
    "test_actuators.py": "unit", "test_geometry.py": "unit", "test_params.py": "unit", "test_reference.py": "unit",
    "test_frames.py": "unit", "test_any_source.py": "ros", "test_determinism.py": "ros", "test_time_guard.py": "unit", "test_time_jumps.py": "ros",
    "test_lazy_publishers.py": "ros", "test_dds_profile.py": "unit", "test_cdr.py": "unit", "test_sensing.py": "unit", "test_sensing_ros.py": "ros",
    "test_estimator_current.py": "closed_loop",
    "test_viewer.py": "viewer", "test_live.py": "launch", "test_trajectories.py": "unit", "test_missions.py": "closed_loop", "test_currents.py": "unit",
    "test_hippocampus.py": "unit", "test_thrusters.py": "unit", "test_stack_interface.py": "ros",
}


# Tests that share a module-scoped fixture (a recorded run, a Dask cluster, the paper-mode runs): with
# pytest-xdist (scripts/test.sh runs -n 2 --dist loadgroup) they go to one worker as a group, so the
# fixture is made once; every other test, those of the same module included, is handed out on its own.
def _module_fixtures(item):
    """The names of the module-scoped fixtures ``item`` uses (its own or through other fixtures)."""
    info = getattr(item, "_fixtureinfo", None)        # (pytest's, as xdist's own grouping plugins read it)
    if info is None:
        return set()
    return {name for name, defs in info.name2fixturedefs.items() if defs and defs[-1].scope == "module"}


def pytest_collection_modifyitems(config, items):
    untiered = set()
    xdist = config.pluginmanager.hasplugin("xdist")     # (not with -p no:xdist: its marker is unknown then)
    for item in items:
        if xdist and _module_fixtures(item):
            item.add_marker(pytest.mark.xdist_group(name=item.path.stem))
        if any(item.get_closest_marker(t) for t in TIERS):
            continue
        tier = MODULE_TIERS.get(item.path.name)
        if tier is None:
            untiered.add(item.path.name)
        else:
            item.add_marker(getattr(pytest.mark, tier))
    for name in sorted(untiered):  # such tests still run in the full suite, but in no -m tier selection
        config.issue_config_time_warning(pytest.PytestWarning(
            f"{name} has tests without a tier marker: add the module to MODULE_TIERS in tests/conftest.py "
            f"or mark its tests with one of {', '.join(TIERS)}"), stacklevel=2)

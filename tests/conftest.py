"""Shared fixtures. The suite needs the hippo environment: run it through scripts/test.sh."""
import os

import pytest
from hypothesis import settings

try:
    import hippo_core  # noqa: F401
    import hippo_experiments  # noqa: F401
except ImportError as exc:  # pragma: no cover
    raise pytest.UsageError(f"the hippo workspace is not importable ({exc}); run scripts/test.sh, "
                            "or source scripts/env.sh after scripts/setup.sh") from None

# numba compiles (or loads from its cache) a kernel at its first call: no per-example deadline
# CI draws the same examples every run (reproducible); locally hypothesis explores new ones
settings.register_profile("hippo", deadline=None)
settings.register_profile("ci", deadline=None, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "hippo")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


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

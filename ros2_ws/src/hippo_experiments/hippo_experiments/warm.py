"""Compile the kernels into numba's cache once, so the first run (or test) does not: ``python -m
hippo_experiments.warm [paper|sampled|all]``.

numba compiles a kernel at its first call and caches it (``hippo_core._jit``: one cache per source
digest). The paper loop and the sampled loop each inline the laws, the model and the plant, about
30 s of compilation each on the 2-core machine; the controller and plant steps the nodes call come
with the sampled loop's. scripts/setup.sh runs ``paper`` and ``sampled`` in two processes side by
side after a build whose sources changed, so a fresh clone's test processes load the cache instead
of compiling the same kernels at once.
"""
from __future__ import annotations

import sys
import time


def paper() -> None:
    from hippo_experiments.headless import Scenario, run

    run(Scenario(law="concave_passive", mode="paper", duration=0.01))


def sampled() -> None:
    import numpy as np

    from hippo_core.controller import Controller
    from hippo_core.design import make_design
    from hippo_core.plant import Plant
    from hippo_core.reference import InfinityReference
    from hippo_experiments.headless import Scenario, run

    run(Scenario(law="concave_passive", mode="sampled", duration=0.05))
    c = Controller("concave_passive", sample_period=0.01, design=make_design("robust"), predict_ticks=1)
    c.step(0, np.zeros(12), np.zeros(9))
    p = Plant(0.01, noise="tank", motor_lag=(0.02, 0.02), delay_ticks=1)
    p.step(0, np.zeros(4))
    p.measure(0)
    InfinityReference().sample(0.0)


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    what = args[0] if args else "all"
    if what not in ("paper", "sampled", "all"):
        print(f"hippo_experiments.warm: give paper, sampled or all, got '{what}'", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    if what in ("paper", "all"):
        paper()
    if what in ("sampled", "all"):
        sampled()
    print(f"[warm] {what} kernels ready in {time.monotonic() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

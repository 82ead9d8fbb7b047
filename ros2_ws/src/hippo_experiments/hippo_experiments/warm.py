"""Compile the kernels into numba's cache once, so the first run (or test) does not: ``python -m
hippo_experiments.warm [paper|sampled|sensing|all ...]``.

numba compiles a kernel at its first call and caches it (``hippo_core._jit``: one cache per source
digest). The paper loop and the sampled loop each inline the laws, the model and the plant, about
30 s of compilation each on the 2-core machine; the controller and plant steps the nodes call come
with the sampled loop's (the 24-state sensing estimator's too: its state records type the loop's
unused arguments). ``sensing`` adds the loop and the estimator with the current state (``vision_current``,
docs/sensing.md §2.1): a record of 27 states is another numba type, so another compilation of the whole
loop (about 35 s). scripts/setup.sh runs ``paper`` then ``sensing`` beside ``sampled`` (two processes)
after a build whose sources changed, so a fresh clone's test processes load the cache instead of
compiling the same kernels at once, one worker beside the other.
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


def sensing() -> None:
    from hippo_core.design import make_design
    from hippo_experiments.headless import Scenario, fly_sensed, run

    sc = Scenario(law="concave_passive", mode="sampled", duration=0.03, odom_noise="tank",
                  design=make_design("robust"), sensing="vision_current", current="0.2,135")
    run(sc)
    for _ in fly_sensed(sc):        # the classes the nodes step (their kernels: the loop's, loaded)
        pass


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    names = args or ["all"]
    kinds = {"paper": paper, "sampled": sampled, "sensing": sensing}
    bad = [n for n in names if n not in (*kinds, "all")]
    if bad:
        print(f"hippo_experiments.warm: give paper, sampled, sensing or all, got '{bad[0]}'", file=sys.stderr)
        return 2
    for name in names:
        t0 = time.monotonic()
        for kind in (kinds if name == "all" else [name]):
            kinds[kind]()
        print(f"[warm] {name} kernels ready in {time.monotonic() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

# Sensing profile `vision_current`: the `vision` profile (10 Hz fixes of position and yaw, 100 ms late,
# σ 5 cm and 2°, IMU and depth, outages of 1 s every 20 s) with the estimator's world-frame current
# state v̂_c (issue 22; docs/sensing.md §2, "A current state"). Fly it where the water moves
# (`--current`, `--current-walk`). The sensors are vision's; only the estimator's model changes.
base: vision
name: vision_current
# The current state: v̂_c (NED, m/s), a random walk per component, v̂_c(0) = 0 with σ below.
# Walk σ, m/s per √s. Chosen by measurement (docs/sensing.md §2 and docs/trajectories.md §6; the
# missions preset, 5 draws, 100 s): 0.01 met 18 of 32 targets, 0.003 fewer (its walk-water medians
# 0.13-0.14 m against 0.07-0.10 m); on the paper curve in still water it costs the estimate
# 1.8 -> 2.3 cm RMS (0.003: 2.0 cm). For scale: the missions' Gauss-Markov water (μ 0.1 1/s,
# σ 0.05 m/s per component) has the white-noise intensity σ √(2μ) = 0.022 m/s per √s.
estimator_current_walk: 0.01
# Initial σ, m/s per component: the missions' 0.2 m/s mean plus their walk's 2 σ, rounded up.
estimator_current_initial: 0.3

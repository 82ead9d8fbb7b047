# Sensing profile of the HippoCampus lab's AprilTag localisation in its tank (issue 19's "beyond";
# docs/sensing.md §1). Fields: hippo_core.sensing.SensingProfile. Sources (HippoCampusRobotics
# repositories, read with `fetch`; the numbers only):
#   - hippo_core, mjpeg_cam config/ov9281.yaml: the OV9281 camera at 30 fps, every third frame published,
#     so 10 Hz of frames reach the AprilTag detection (36h11 tags);
#   - visual_localization, config/ekf_params.yaml: the vision EKF's measurement noise per tag, distance
#     σ 0.1 m and yaw σ 0.1 rad; config/tag_poses.yaml: 0.07 m tags on a 0.25 m x 0.3 m grid on the floor
#     (x 0.2-1.7 m, y 0.3-3.9 m, z -1.45 m);
#   - PX4 EKF2 defaults the pose is fused with: EVP_NOISE 0.1 m, EVA_NOISE 0.1 rad;
#   - hippo_simulation, fake_vision.cpp: 100 ms from the frame to the pose (the lab's own latency model);
#     depth_ekf_params.yaml: pressure σ 100 Pa.
# Not measured there, kept from `vision`: the IMU (uuv_simulator's IMU snippet) and the outages (a tag
# field of 1.5 m x 3.6 m is left by the paper's reference, which spans about 8 m x 16 m: a tank run
# would follow a smaller curve; the outages stand for frames without a tag in view).
base: vision
name: apriltag
fix: vision               # position and yaw (roll and pitch come from the IMU)
fix_rate: 10.0            # Hz
fix_delay: 0.1            # s
fix_sigma_position: 0.1   # m per axis
fix_sigma_angle: 5.73     # deg (0.1 rad)
pressure_rate: 100.0      # Hz
pressure_noise: 100.0     # Pa

# Sensing profile of the HippoCampus lab's AprilTag localisation in its tank (issue 19's "beyond";
# docs/sensing.md §1). Fields: hippo_core.sensing.SensingProfile. Sources (HippoCampusRobotics
# repositories, read with `fetch`; the numbers only):
#   - hippo_core, mjpeg_cam config/ov9281.yaml: the OV9281 camera at 30 fps, every third frame published,
#     so 10 Hz of frames reach the AprilTag detection (36h11 tags);
#   - visual_localization, config/ekf_params.yaml: the vision EKF's measurement noise per tag, distance
#     σ 0.1 m and yaw σ 0.1 rad;
#   - PX4 EKF2 defaults the pose is fused with: EVP_NOISE 0.1 m, EVA_NOISE 0.1 rad;
#   - hippo_simulation, fake_vision.cpp: 100 ms from the frame to the pose (the lab's own latency model);
#     depth_ekf_params.yaml: pressure σ 100 Pa.
# Not measured there, kept from `vision`: the IMU (uuv_simulator's IMU snippet).
base: vision
name: apriltag
fix: vision               # position and yaw (roll and pitch come from the IMU)
fix_rate: 10.0            # Hz
fix_delay: 0.1            # s
fix_sigma_position: 0.1   # m per axis
fix_sigma_angle: 5.73     # deg (0.1 rad)
pressure_rate: 100.0      # Hz
pressure_noise: 100.0     # Pa
# No random outages: a fix exists iff a tag of the field is in the camera's view (below).
outage_every: 0.0         # s
outage_length: 0.0        # s
# The tag field, visual_localization config/tag_poses.yaml (and scripts/generate_tag_poses.py: a 13 x 7
# grid, 0.25 m x 0.3 m apart, offset (0.2, 0.3, -1.45)): 91 tags of 0.07 m (36h11), map (ENU, the water
# surface at z = 0: hippo_simulation's barometer water_surface_offset 0) x 0.2-1.7 m (7 columns),
# y 0.3-3.9 m (13 rows), z -1.45 m, orientation qx = 1 (turned 180 deg about x: on the floor, face up).
# Placed in the suite's world frame (NED, the origin the vehicle's start): the field's centre (map x 0.95,
# y 2.1) under the origin, its long side (map y, 3.6 m) along east, the axis of the infinity curve's long
# extent (2 a_y); the start 0.7 m deep (the lab's tank lemniscate, hippo_core path_planning
# config/bernoulli_default.yaml: z -0.7), so the floor's tags lie 1.45 - 0.7 = 0.75 m below it.
tag_grid:
  first: [-0.75, -1.8, 0.75]   # m (north, east, down) of the first tag
  step: [0.25, 0.3]            # m, north (the map's x spacing) and east (the map's y spacing)
  count: [7, 13]
tag_normal: [0.0, 0.0, -1.0]   # the tags' faces look up
p_atm: 108325.0           # Pa: the pressure at the start's depth, 101325 + 1e4 Pa/m x 0.7 m (z = 0 there)
# The vertical camera: hippo_core hippo_common config/transformations_hippo_default.yaml (from the CAD,
# 2024-02): x 0.123 m, y 0, z -0.021 m in base_link (FLU), turned 90 deg about y (its camera link's x,
# the optical axis, points down), then the standard link -> optical frame turn (tf2_utils
# CameraLinkToCameraFrame). In FRD: (0.123, 0, 0.021) m; the optical frame (x right, y down in the image,
# z the axis) is the body frame turned 90 deg about z: image x along starboard, image y aft.
camera_position: [0.123, 0.0, 0.021]   # m, body FRD
camera_rpy: [0.0, 0.0, 90.0]           # deg, ZYX Euler angles of the optical frame in the body frame
# Field of view: hippo_simulation models/camera camera_params.xacro, the lab's simulated camera: 1280 x 800
# px (the OV9281's resolution), horizontal_fov 1.2 rad = 68.75 deg, square pixels (fx = fy = 640/tan 0.6 =
# 935 px), so the vertical fov 2 atan(tan(0.6) x 800/1280) = 46.3 deg.
camera_fov: [68.75, 46.3]              # deg, across the image's x and y
# Detection range: not measured in the lab (an assumption). At 2 m a 0.07 m tag spans 935 x 0.07 / 2 =
# 33 px, 16 px in the quad detector's image (visual_localization apriltag_config.yaml: decimate 2), two
# decimated px per cell of the tag's 8-cell black square. In the tank (the floor 0.75 m below the start,
# at most 1.45 m below any depth) it binds only near the surface at the image's corners.
tag_range: 2.0                         # m
# The reference to fly with this profile (docs/sensing.md §1, "A tank-sized reference"): the paper's
# infinity curve (a_x 4 m, a_y 8 m, P 60 s) scaled by 0.15 in space, its period kept, at one depth (the
# lab's tank lemniscate is flat: bernoulli_default.yaml, z -0.7 throughout). It spans ±1.2 m east and
# ±0.6 m north about the origin, inside the field's ±1.8 m and ±0.75 m (a tag stays in view along it;
# the lab's own lemniscate spans 2.5 m x 0.9 m); peak speed 0.18 m/s, tightest turn radius 0.25 m, peak acceleration 0.03 m/s².
reference:
  ax: 0.6        # m
  ay: 1.2        # m
  z_rate: 0.0    # m/s
  period: 60.0   # s

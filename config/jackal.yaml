# Jackal-like wheeled robot: IMU and wheel odometry only (no joints, no feet), a lower camera.
robot:
  name: jackal
  kind: wheeled
  footprint: [0.51, 0.43]
  base_frame: base_link
  odom_frame: odom
  world_frame: world

camera:
  topic: /camera/image_raw
  info_topic: /camera/camera_info
  frame: camera_optical
  width: 640
  height: 480
  rate: 10.0
  # Zed2-like, 640x480 crop
  fx: 350.0
  fy: 350.0
  cx: 320.0
  cy: 240.0
  position: [0.18, 0.0, 0.45]
  pitch_deg: 20.0
  yaw_deg: 0.0
  jpeg_quality: 90

bev:
  resolution: 128.0
  x_min: 0.0
  x_max: 4.0
  half_width: 2.0

patch:
  px: 64
  m: 0.5
  min_valid_fraction: 0.5

viewpoints:
  min_travel: 0.1
  max_frames: 20
  max_distance: 2.0

ipt:
  window: 2.0                   # s, history per spectrum
  max_latency: 0.2              # s, a stream whose newest sample is older is 'stale'
  max_gap_periods: 4.0          # a longer hole (in nominal periods) inside the window is a 'gap'
  publish_rate: 10.0            # Hz, IptNodelet output rate
  streams:
    imu: {topic: /imu/data, rate: 100.0, bins: 0}       # angular velocity x, y and linear acceleration z: 101 x 3

odometry:
  topic: /odom
  rate: 50.0

sim:
  max_speed: 2.0
  max_yaw_rate: 2.0
  max_accel: 1.5
  max_decel: 2.0
  max_yaw_accel: 4.0
  odom_scale_std: 0.01
  odom_yaw_bias_std: 0.02
  odom_noise: [0.01, 0.03]
  imu_noise: [0.05, 0.006]
  body_resonance: 14.0          # Hz, chassis on its tyres
  gait_frequency: [0.0, 0.0]    # wheeled: no gait
  lighting:
    exposure_std: 0.12
    white_balance_std: 0.03
    cloud_shadow: 0.35
    cloud_speed: 0.8
    sensor_noise: 2.5
    vignetting: 0.25
  scan:
    topic: /scan
    frame: laser
    rate: 10.0
    range_max: 8.0
    fov_deg: 270.0
    beams: 271

# Runtime (nodelets). Loaded into each nodelet's private namespace by launch/sterling.launch.
costmap:
  threads: 2                    # libtorch intra-op threads (Debian's libtorch starts with 1)
  min_valid_fraction: 0.5       # BEV cells with fewer seen pixels are unseen (-1)
  stride_px: 0                  # px between costed squares: 0 = tiling (0.5 m cells, one forward per patch); 16 = dense (0.125 m cells, the model's dense(), README "Dense costmap")
  novelty: false                # true: score novel terrain when the model carries a novelty bank (off: README "Unseen terrain" measures why)
  novel_cost: 1.0               # cost in [0, 1] of a novel cell: 1.0 = as bad as the worst tier
  frame: ""                     # costmap frame: "" = the BEV's own (robot/base_frame), or odom (placed by tf)

planner:
  use_terrain: true             # false: geometric planner only (the geometric-only baseline)
  num_arcs: 31
  max_curvature: 2.5            # 1/m
  max_free_path_length: 6.0     # m
  robot_length: 0.51           # m, footprint box
  robot_width: 0.43            # m
  obstacle_margin: 0.15         # m
  alpha: 0.5                    # J = alpha J_geom + (1 - alpha) J_terrain
  gamma: 0.8
  terrain_weight: 400.0         # m; calibrated once on the ground-truth demonstration on calib_a-c (README "Planner calibration")
  terrain_samples: 20           # N + 1 states along each arc (Eq. 2)
  terrain_spacing: 0.5          # m of arc between states: one 0.5 m patch
  terrain_to_goal: true         # states past an unobstructed arc's end follow the straight line to the goal (false: they stay at the end)
  footprint_step: 0.25          # m between footprint sample points; a state's cost is the footprint's mean (0: centre only)
  unseen_cost: 1.0
  max_speed: 1.0                # m/s
  max_accel: 0.5                # m/s^2
  max_decel: 0.5                # m/s^2
  dt: 0.05                      # s
  latency: 0.1                  # s
  goal_tolerance: 0.5           # m
  turn_in_place_angle: 1.309     # rad (75 deg, graph_navigation's field of view); a goal further off the heading is turned to in place; 3.1416 disables
  turn_in_place_speed: 0.1      # m/s; faster than this the robot brakes before turning in place
  speed_from_odometry: false    # false: control starts from the last command (graph_navigation; bounded by odometry + max_accel * odom_timeout); true: from the odometry's speed (its scale error caps the speed)
  odom_timeout: 0.5             # s, older odometry -> zero velocity
  costmap_timeout: 1.0          # s, older costmap -> zero velocity
  terrain_memory: 3.0           # s, costmaps kept (in odom) for the ground the camera no longer sees; 0 = newest only
  obstacle_memory: 1.0          # s, scan points kept (in odom); a silent scanner's obstacles are forgotten after this
  future_tolerance: 0.5         # s, inputs stamped further ahead of the clock are refused

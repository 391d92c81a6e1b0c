# Spot-like legged robot: sensors, featurization and simulation parameters. Shared by the
# simulator, the offline training commands and (later) the runtime nodelets.
robot:
  name: spot
  kind: legged                  # legged | wheeled
  footprint: [1.1, 0.5]         # m, length x width of the body (the simulator's collisions, the hike operator's check; the planner's box is planner/robot_length, robot_width)
  base_frame: base_link
  odom_frame: odom
  world_frame: world            # simulator ground truth only

camera:
  topic: /camera/image_raw      # JPEG sensor_msgs/CompressedImage on <topic>/compressed
  info_topic: /camera/camera_info
  frame: camera_optical
  width: 640                    # px
  height: 480                   # px
  rate: 10.0                    # Hz
  # Spot's Azure Kinect intrinsics (fx 984.8, fy 984.7, cx 1020.6, cy 780.6 at 2048x1536) scaled to 640x480
  fx: 307.75                    # px
  fy: 307.72                    # px
  cx: 318.94                    # px
  cy: 243.94                    # px
  position: [0.35, 0.0, 0.73]   # m, optical centre in base_link
  pitch_deg: 15.0               # deg, down from horizontal
  yaw_deg: 0.0                  # deg, left of forward
  jpeg_quality: 90              # 1-100

bev:
  resolution: 128.0             # px/m (authors' code: 150)
  x_min: 0.0                    # m
  x_max: 5.0                    # m
  half_width: 2.5               # m

patch:
  px: 64                        # px
  m: 0.5                        # m (authors' code: 0.4267 at 150 px/m)
  min_valid_fraction: 0.5

viewpoints:
  min_travel: 0.1               # m
  max_frames: 20
  max_distance: 2.0             # m

ipt:
  window: 2.0                   # s, history per spectrum
  max_latency: 0.2              # s, a stream whose newest sample is older is 'stale'
  max_gap_periods: 4.0          # a longer hole (in nominal periods) inside the window is a 'gap'
  publish_rate: 10.0            # Hz, IptNodelet output rate
  streams:
    imu:  {topic: /imu/data,    rate: 200.0, bins: 0}    # angular velocity x, y and linear acceleration z: 201 x 3
    legs: {topic: /joint_states, rate: 25.0, bins: 25}   # position, velocity, effort of 12 joints: 25 x 36
    feet: {topic: /foot_states,  rate: 25.0, bins: 25}   # per foot position xyz, penetration mean, std: 25 x 20

odometry:
  topic: /odom
  rate: 50.0                    # Hz

sim:
  max_speed: 1.6                # m/s
  max_yaw_rate: 1.5             # rad/s
  max_accel: 1.0                # m/s^2
  max_decel: 1.5                # m/s^2
  max_yaw_accel: 3.0            # rad/s^2
  odom_scale_std: 0.02          # per-run odometry scale error (std, fraction)
  odom_yaw_bias_std: 0.01       # rad/s, per-run gyro/odometry yaw-rate bias (std)
  odom_noise: [0.02, 0.02]      # m/s, rad/s white noise on the measured twist
  imu_noise: [0.03, 0.004]      # m/s^2, rad/s white noise
  body_resonance: 22.0          # Hz, the legs/body structural mode impacts ring at
  gait_frequency: [1.5, 0.5]    # Hz: trot frequency = a + b * speed
  lighting:
    exposure_std: 0.12          # std of the log scene brightness (slow clouds and auto-exposure lag)
    white_balance_std: 0.03     # per-channel gain std
    cloud_shadow: 0.35          # depth of moving cloud shadows (0 = none)
    cloud_speed: 0.8            # m/s drift of the cloud shadows
    sensor_noise: 2.5           # std of the additive pixel noise (0-255)
    vignetting: 0.25            # brightness loss in the image corners
  scan:
    topic: /scan
    frame: laser
    rate: 10.0                  # Hz
    range_max: 8.0              # m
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
  robot_length: 1.1           # m, footprint box
  robot_width: 0.5            # m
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

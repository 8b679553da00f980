# UR3 with a Yale OpenHand T42 gripper, as in the TELESIM study (SenseGlove + HTC Vive tracker).
# Figures from the TELESIM paper and its public code; every number here is a setting an experimenter may change.
schema_version: 1
name: ur3_t42
description: Universal Robots UR3 with a Yale OpenHand T42 two-finger gripper (TELESIM study)
model:
  urdf: example-robot-data:robots/ur_description/urdf/ur3_robot.urdf
  base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  attachments:
    - urdf: resources:t42/t42.urdf
      parent_link: tool0
      mount: {xyz: [0.0, 0.0, 0.105], rpy: [0.0, 1.57, -0.863]}
  # The UR meshes are COLLADA, whose colours PyBullet does not read: UR's light grey, blue caps.
  link_colours:
    "*": [0.80, 0.82, 0.84, 1.0]
    shoulder_link: [0.33, 0.55, 0.78, 1.0]
    wrist_1_link: [0.33, 0.55, 0.78, 1.0]
    wrist_3_link: [0.33, 0.55, 0.78, 1.0]
arm:
  base_link: base_link
  tcp_link: t42_tcp   # 0.12 m from the gripper base along its -x; +z is the approach axis
  tcp_offset: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  # Narrowed for the lab's safety; 2.15 rad/s was the original motion policy's cap.
  joints:
    - {name: shoulder_pan_joint, lower: -3.8, upper: 1.57, velocity: 2.15, acceleration: 8.0}
    - {name: shoulder_lift_joint, lower: -2.6, upper: -0.79, velocity: 2.15, acceleration: 8.0}
    - {name: elbow_joint, lower: -2.2, upper: 3.14159, velocity: 2.15, acceleration: 8.0}
    - {name: wrist_1_joint, lower: -1.92, upper: -0.44, velocity: 2.15, acceleration: 10.0}
    - {name: wrist_2_joint, lower: -2.618, upper: 2.618, velocity: 2.15, acceleration: 10.0}
    - {name: wrist_3_joint, lower: -4.1, upper: 4.1, velocity: 2.15, acceleration: 10.0}
  home: [-1.57, -1.57, -1.57, -1.57, 1.57, 2.35]
gripper:
  kind: t42
  # One command per finger in degrees (0 open ... 115 closed), as the firmware takes it; the
  # twin spreads a finger's angle over its proximal and distal joints like the tendon does.
  # Fully closed on nothing, the fingertips meet 1-2 mm apart (measured in the twin): closing
  # further would drive one finger through the other.
  joints:
    - {name: t42_left_proximal_joint, open: 0.0, closed: 0.24, finger: left}
    - {name: t42_left_distal_joint, open: 0.0, closed: 0.16, finger: left}
    - {name: t42_right_proximal_joint, open: 0.0, closed: 0.24, finger: right}
    - {name: t42_right_distal_joint, open: 0.0, closed: 0.16, finger: right}
  command_min: 0.0
  command_max: 115.0
  command_unit: deg
  force_limit_pct: 30.0
  offsets: {left: 20.0, right: 10.0}
  # How the twin's grasp slips (docs/assistance.md, "How a grasp slips"): the compliant,
  # underactuated fingers press weakly at the tips, most of the tendon's pull curling the finger.
  # The twin's figures, not measured: at the study's 30 % a 30 g cube pinched through its centre
  # is held up to ~6 m/s² of the hand's acceleration, below ~18 % not even against its weight.
  # A pinch off the centre twists the cube (grasp_slip.py): the soft cast pad conforms to the
  # cube's flat face over about its own size, ~2 × 3 cm, and friction spread evenly over that
  # patch resists a twist as if at the mean distance of its points from its centre: 9.7 mm.
  slip: true
  grip_force_n: 2.0
  grip_friction: 0.6
  grip_safety_factor: 1.5
  grip_pad_radius_m: 0.010
  # The fingertips close 43.5 mm down the approach from the TCP (measured in the twin, where the
  # pads meet a cube): the grasp planner puts that point over the cube's centre on a tilted approach.
  pinch_depth_m: 0.0435
  # The Dynamixels hold a position goal and wind the tendons through compliant flexures: past the
  # contact the squeeze grows with how far the goal lies past it, full 0.65 of the span past it
  # (fitted to Table I with the simulated novice's glove, docs/assistance.md "The novice,
  # calibrated"; not measured).
  squeeze: position
  squeeze_full_past: 0.65
safety:
  joint_margin: 0.05
  speed_scale: 1.0
  planes:
    - {name: table, point: [0.0, 0.0, -0.04], normal: [0.0, 0.0, 1.0], slow_band: 0.03}
    - {name: behind the base, point: [0.0, -0.15, 0.0], normal: [0.0, 1.0, 0.0], slow_band: 0.05}
  workspace: {min: [-0.55, -0.15, -0.04], max: [0.55, 0.65, 0.6]}
  collision_world: {include_table: true, obstacles: []}
# As TELESIM drove its UR3: ROS 2 ur_robot_driver's forward_position_controller, through
# rosbridge; or straight to the controller over RTDE (ur-rtde://HOST), e-series at 500 Hz.
outputs:
  ros:
    controller: forward_position
    command_topic: /forward_position_controller/commands
    joint_state_topic: /joint_states
  ur_rtde: {frequency_hz: 500, lookahead_time_s: 0.1, gain: 300}
controller_mapping:
  axes: [x, -z, y]
  rotation: [0.0, 0.0, 0.0, 1.0]
  origin: headset
  origin_offset: [0.0, 0.25, 0.0]
  scale: 1.0
input_filter: {enabled: true, min_cutoff: 2.0, beta: 20.0, d_cutoff: 1.0}  # tuned with `telesim-gui bench`
# The UR3's meshes look the same at 20 k triangles as at 40 k in the 640×480 view, and draw
# ~30 % faster on a CPU rasteriser (Baxter's keep the 40 k default: they show holes below it).
view: {triangle_budget: 20000}
task:
  table: {center: [0.0, 0.25, -0.08], size: [1.49, 0.8, 0.08]}
  cube_size: 0.05
  cube_mass: 0.03
  # Laid out by the twin's IK (`telesim_gui.core.onboarding.layout`): with the gripper pointing
  # straight down the UR3 + T42 reaches 0.514 m at cube height, so the front cube sits just past
  # that (the user must tilt the gripper), the side cubes and the target well inside it.
  cubes:
    - {name: front, xy: [0.0, 0.54]}
    - {name: left, xy: [-0.335, 0.28]}
    - {name: right, xy: [0.335, 0.28]}
  target:
    xy: [0.0, 0.31]
    margin: 0.02

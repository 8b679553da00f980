# Rethink Baxter, right arm by default (select the left one as `baxter:left`), with its electric
# parallel gripper, as in the TELESIM study (Valve Index controller; the trigger closes the gripper).
# Figures from the TELESIM paper and its public code; every number here is a setting an experimenter may change.
schema_version: 1
name: baxter
description: Rethink Robotics Baxter, right arm, electric parallel gripper (TELESIM study)
model:
  urdf: example-robot-data:robots/baxter_description/urdf/baxter.urdf
  base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  # Its MoveIt SRDF: link pairs that are adjacent covers or can never meet are not checked.
  srdf: example-robot-data:robots/baxter_description/srdf/baxter_manipulation.srdf
  # The idle arm rests in its home pose, out of the way (the driven arm's entries are ignored).
  rest_joints: {left_s0: 0.0, left_s1: -0.55, left_e0: 0.0, left_e1: 0.75, left_w0: 0.0, left_w1: 1.26, left_w2: 0.0,
                right_s0: 0.0, right_s1: -0.55, right_e0: 0.0, right_e1: 0.75, right_w0: 0.0, right_w1: 1.26, right_w2: 0.0}
  # The electric grippers' meshes are COLLADA, whose colours PyBullet does not read.
  link_colours:
    right_gripper_base_link: [0.25, 0.25, 0.27, 1.0]
    r_gripper_l_finger: [0.35, 0.35, 0.37, 1.0]
    r_gripper_r_finger: [0.35, 0.35, 0.37, 1.0]
    r_gripper_l_finger_tip: [0.12, 0.12, 0.12, 1.0]
    r_gripper_r_finger_tip: [0.12, 0.12, 0.12, 1.0]
    left_gripper_base_link: [0.25, 0.25, 0.27, 1.0]
    l_gripper_l_finger: [0.35, 0.35, 0.37, 1.0]
    l_gripper_r_finger: [0.35, 0.35, 0.37, 1.0]
    l_gripper_l_finger_tip: [0.12, 0.12, 0.12, 1.0]
    l_gripper_r_finger_tip: [0.12, 0.12, 0.12, 1.0]
arm:
  base_link: base
  tcp_link: right_gripper   # the fingertip centre; +z is the approach axis
  tcp_offset: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
  # 1.5 rad/s shoulder and elbow, 4.0 rad/s wrist are Baxter's limits; the original policy
  # capped every joint at 1.5 rad/s.
  joints:
    - {name: right_s0, lower: -1.7016, upper: 1.7016, velocity: 1.5, acceleration: 4.0}
    - {name: right_s1, lower: -2.147, upper: 1.047, velocity: 1.5, acceleration: 4.0}
    - {name: right_e0, lower: -3.0541, upper: 3.0541, velocity: 1.5, acceleration: 4.0}
    - {name: right_e1, lower: -0.05, upper: 2.618, velocity: 1.5, acceleration: 4.0}
    - {name: right_w0, lower: -3.059, upper: 3.059, velocity: 1.5, acceleration: 6.0}
    - {name: right_w1, lower: -1.5707, upper: 2.094, velocity: 1.5, acceleration: 6.0}
    - {name: right_w2, lower: -3.059, upper: 3.059, velocity: 1.5, acceleration: 6.0}
  home: [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0]
gripper:
  kind: baxter_electric
  # Each finger travels 20.8 mm; the right finger mirrors the left (a <mimic> PyBullet ignores).
  joints:
    - {name: r_gripper_l_finger_joint, open: 0.020833, closed: 0.0, finger: left}
    - {name: r_gripper_r_finger_joint, open: -0.020833, closed: 0.0, finger: right}
  command_min: 0.0
  command_max: 100.0
  command_unit: "%"
  force_limit_pct: 40.0
  velocity_pct: 50.0
  holding_force_pct: 30.0
  dead_zone_pct: 5.0
  # How the twin's grasp slips (docs/assistance.md, "How a grasp slips"): the parallel fingers
  # squeeze with the holding force (30 %, below the 40 % limit) of an assumed 35 N, the twin's
  # figure: a 30 g cube is held up to ~220 m/s²; in normal motion it slips only below a ~2 % limit.
  slip: true
  grip_force_n: 35.0
  grip_friction: 0.5
  grip_safety_factor: 1.5
  # The twist of an off-centre pinch (grasp_slip.py): rubber fingertip pads ~1.5 cm across, flat
  # on the cube's face (friction over a disc of radius R acts at 2/3 R: 5 mm). At 10.5 N a 30 g
  # cube pinched 2 cm off centre is still held to ~45 m/s²: it changes nothing in the study.
  grip_pad_radius_m: 0.005
safety:
  joint_margin: 0.05
  speed_scale: 1.0
  planes:
    - {name: table, point: [0.0, 0.0, -0.24], normal: [0.0, 0.0, 1.0], slow_band: 0.03}
  workspace: {min: [0.2, -1.2, -0.24], max: [1.2, 0.6, 0.6]}
  collision_world: {include_table: true, obstacles: []}
controller_mapping:
  axes: [-z, -x, y]
  rotation: [0.0, 0.0, 0.0, 1.0]
  origin: headset
  origin_offset: [0.0, 0.25, 0.0]
  scale: 1.0
input_filter: {enabled: true, min_cutoff: 2.0, beta: 20.0, d_cutoff: 1.0}  # tuned with `telesim-gui bench`
task:
  table: {center: [0.58, -0.04, -0.26], size: [0.44, 0.8, 0.04]}
  # Measured in the twin: the open fingers of this URDF's gripper are 46.2 mm apart, so a 5 cm
  # cube does not fit; 4 cm leaves 3 mm either side (`telesim-gui robot check baxter`).
  cube_size: 0.04
  cube_mass: 0.03
  # The right arm reaches the table's far left corner only with the gripper tilted: the front
  # cube sits at that limit; the side cubes are about 0.62 m from the shoulder, the target 0.5 m.
  cubes:
    - {name: front, xy: [0.76, 0.12]}
    - {name: left, xy: [0.39, 0.27]}
    - {name: right, xy: [0.68, -0.27]}
  target:
    xy: [0.50, -0.02]
    margin: 0.02
# Baxter runs ROS 1 (Indigo/Kinetic): joint positions go as baxter_core_msgs/JointCommand in
# POSITION_MODE, reached through rosbridge; the SDK publishes every joint on /robot/joint_states.
outputs:
  ros:
    controller: baxter_joint_command
    command_topic: /robot/limb/right/joint_command
    joint_state_topic: /robot/joint_states
    gripper_command_topic: /robot/end_effector/right_gripper/command
    gripper_state_topic: /robot/end_effector/right_gripper/state
# `baxter:left` drives the left arm: the same robot mirrored across its x-z plane.
variants:
  left:
    description: Rethink Robotics Baxter, left arm, electric parallel gripper
    arm:
      tcp_link: left_gripper
      joints:
        - {name: left_s0, lower: -1.7016, upper: 1.7016, velocity: 1.5, acceleration: 4.0}
        - {name: left_s1, lower: -2.147, upper: 1.047, velocity: 1.5, acceleration: 4.0}
        - {name: left_e0, lower: -3.0541, upper: 3.0541, velocity: 1.5, acceleration: 4.0}
        - {name: left_e1, lower: -0.05, upper: 2.618, velocity: 1.5, acceleration: 4.0}
        - {name: left_w0, lower: -3.059, upper: 3.059, velocity: 1.5, acceleration: 6.0}
        - {name: left_w1, lower: -1.5707, upper: 2.094, velocity: 1.5, acceleration: 6.0}
        - {name: left_w2, lower: -3.059, upper: 3.059, velocity: 1.5, acceleration: 6.0}
      home: [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0]
    gripper:
      joints:
        - {name: l_gripper_l_finger_joint, open: 0.020833, closed: 0.0, finger: left}
        - {name: l_gripper_r_finger_joint, open: -0.020833, closed: 0.0, finger: right}
    safety:
      workspace: {min: [0.2, -0.6, -0.24], max: [1.2, 1.2, 0.6]}
    outputs:
      ros:
        command_topic: /robot/limb/left/joint_command
        gripper_command_topic: /robot/end_effector/left_gripper/command
        gripper_state_topic: /robot/end_effector/left_gripper/state
    task:
      table: {center: [0.58, 0.04, -0.26], size: [0.44, 0.8, 0.04]}
      cubes:
        - {name: front, xy: [0.76, -0.12]}
        - {name: left, xy: [0.68, 0.27]}
        - {name: right, xy: [0.39, -0.27]}
      target:
        xy: [0.50, 0.02]
        margin: 0.02

# Unitree H1 (figures from MuJoCo Menagerie's unitree_h1, BSD-3-Clause; see CREDITS.md): every fact of it that the
# code uses, by name. The schema is envs.robot.spec.RobotSpec; docs/adding_a_robot.md says why each value is chosen.
name: h1
mjcf: h1.xml
keyframe: half_sitting  # the reset pose: nominal_pose on the legs, soles on the ground

# Actuated leg joints in action order: the right leg hip to ankle, then the left leg hip to ankle.
leg_joints: [right_hip_yaw, right_hip_roll, right_hip_pitch, right_knee, right_ankle,
             left_hip_yaw, left_hip_roll, left_hip_pitch, left_knee, left_ankle]
# JVRC-1's gains per joint class: on LearningHumanoidWalking's H1 gains (hips and knees 100, ankles 20) the policies
# stood crouched and stepped in place; on these they walk (docs/results/h1_gains_pilot_mixed)
kp: [200, 200, 200, 250, 80, 200, 200, 200, 250, 80]  # N m/rad
kd: [20, 20, 20, 25, 8, 20, 20, 20, 25, 8]  # N m s/rad
# LearningHumanoidWalking's H1 pose: hip pitch -0.2, knee 0.6, ankle -0.4 rad (the sole stays level)
nominal_pose_deg: [0, 0, -11.4591559, 34.3774677, -22.9183118, 0, 0, -11.4591559, 34.3774677, -22.9183118]
# Left-right (sagittal) mirror: yaw and roll axes lie in the mirror plane and flip; pitch axes keep their sign.
mirror_joints: [left_hip_yaw, left_hip_roll, left_hip_pitch, left_knee, left_ankle,
                right_hip_yaw, right_hip_roll, right_hip_pitch, right_knee, right_ankle]
mirror_signs: [-1, -1, 1, 1, 1, -1, -1, 1, 1, 1]
# Joints the full description has and our MJCF welds (at its zero pose): the body each moves, its axis, the angle.
locked_joints:
  torso: {body: torso_link, axis: [0, 0, 1], angle: 0.0}
  right_shoulder_pitch: {body: right_shoulder_pitch_link, axis: [0, 1, 0], angle: 0.0}
  right_shoulder_roll: {body: right_shoulder_roll_link, axis: [1, 0, 0], angle: 0.0}
  right_shoulder_yaw: {body: right_shoulder_yaw_link, axis: [0, 0, 1], angle: 0.0}
  right_elbow: {body: right_elbow_link, axis: [0, 1, 0], angle: 0.0}
  left_shoulder_pitch: {body: left_shoulder_pitch_link, axis: [0, 1, 0], angle: 0.0}
  left_shoulder_roll: {body: left_shoulder_roll_link, axis: [1, 0, 0], angle: 0.0}
  left_shoulder_yaw: {body: left_shoulder_yaw_link, axis: [0, 0, 1], angle: 0.0}
  left_elbow: {body: left_elbow_link, axis: [0, 1, 0], angle: 0.0}

# Bodies, sites and geoms, sides right then left.
pelvis: pelvis  # the body with the free joint; it and every body after it are the robot's links
imu_site: imu
head_site: head
sole_sites: [right_sole, left_sole]  # centre of the bottom of each foot
foot_geoms: [right_foot, left_foot]  # each foot's collision geom (randomized friction)
floor_geom: floor
sensors:
  imu_quat: imu_quat
  imu_gyro: imu_gyro
  sole_pos: [right_sole_pos, left_sole_pos]
  foot_vel: [right_ankle_vel, left_ankle_vel]
  foot_grf: [right_foot_grf, left_foot_grf]  # contact sensors: found, then the net force
  head_pos: head_pos
  leg_leg: leg_leg  # contact between the two legs' subtrees

# Geometry (m).
nominal_height: 1.0047  # pelvis root above the ground in the keyframe
standing_height: 1.0  # pelvis above the lower sole in the nominal pose (1.0047; LHW's H1 goal height is 1.0)
fall_height: 0.75  # JVRC-1's ratio: 0.75 of the standing height
stance_half_width: 0.203  # |y| of each sole centre standing: the hip-pitch joints' spacing (0.0875 + 0.11536)
steps:  # the built-in footstep plans (envs.config.FootstepConfig takes these unless set)
  step_length: 0.25  # H1's leg (hip pitch to sole, 0.87 m) is JVRC-1's (0.85 m): the same stride
  spread: 0.20  # walk at hip width: the standing feet must lie inside the planner's separation range
  backward_step_length: 0.15  # as JVRC-1
  lateral_step: 0.15  # no ankle roll: a 0.25 m sideways step would land the sole 16 degrees on its edge
foot_size: [0.205, 0.08]  # sole length and width (the box spanning the reference's three sole capsules)
plans:  # footstep plan sets made for these feet (scripts/make_plans.py --robot h1 --role ROLE)
  curved: plans/curved.npz
  heldout: plans/curved_heldout.npz
  arcs: plans/arcs.txt

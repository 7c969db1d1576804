# JVRC-1 (AIST's virtual humanoid, the HuMam paper's robot): every fact of it that the code uses, by name.
# The schema is envs.robot.spec.RobotSpec; docs/adding_a_robot.md says what each entry is for.
name: jvrc1
mjcf: jvrc1.xml
keyframe: half_sitting  # the reset pose: nominal_pose on the legs, soles on the ground

# Actuated leg joints in action order: the right leg hip to ankle, then the left leg hip to ankle.
leg_joints: [R_HIP_P, R_HIP_R, R_HIP_Y, R_KNEE, R_ANKLE_R, R_ANKLE_P,
             L_HIP_P, L_HIP_R, L_HIP_Y, L_KNEE, L_ANKLE_R, L_ANKLE_P]
kp: [200, 200, 200, 250, 80, 80, 200, 200, 200, 250, 80, 80]  # N m/rad
kd: [20, 20, 20, 25, 8, 8, 20, 20, 20, 25, 8, 8]  # N m s/rad
nominal_pose_deg: [-30, 0, 0, 50, 0, -24, -30, 0, 0, 50, 0, -24]  # half sitting: hip pitch, knee, ankle pitch
# Left-right (sagittal) mirror: the joint each leg joint is mirrored from, and the sign; roll and yaw axes lie
# in the mirror plane and flip, pitch axes (the knee too) are normal to it and keep their sign.
mirror_joints: [L_HIP_P, L_HIP_R, L_HIP_Y, L_KNEE, L_ANKLE_R, L_ANKLE_P,
                R_HIP_P, R_HIP_R, R_HIP_Y, R_KNEE, R_ANKLE_R, R_ANKLE_P]
mirror_signs: [1, -1, -1, 1, -1, 1, 1, -1, -1, 1, -1, 1]
# Joints a full description of the robot has and our MJCF welds: the body each moves, its axis, and the angle
# (rad) it is locked at (the model adapter's default; our MJCF holds the arms at these angles).
locked_joints:
  WAIST_Y: {body: WAIST_Y_S, axis: [0, 0, 1], angle: 0.0}
  WAIST_P: {body: WAIST_P_S, axis: [0, 1, 0], angle: 0.0}
  NECK_P: {body: NECK_P_S, axis: [0, 1, 0], angle: 0.0}
  R_SHOULDER_P: {body: R_SHOULDER_P_S, axis: [0, 1, 0], angle: -0.052}
  R_SHOULDER_R: {body: R_SHOULDER_R_S, axis: [1, 0, 0], angle: -0.17}
  R_ELBOW_P: {body: R_ELBOW_P_S, axis: [0, 1, 0], angle: -0.524}
  L_SHOULDER_P: {body: L_SHOULDER_P_S, axis: [0, 1, 0], angle: -0.052}
  L_SHOULDER_R: {body: L_SHOULDER_R_S, axis: [1, 0, 0], angle: 0.17}
  L_ELBOW_P: {body: L_ELBOW_P_S, axis: [0, 1, 0], angle: -0.524}

# Bodies, sites and geoms, sides right then left.
pelvis: PELVIS_S  # the body with the free joint; it and every body after it are the robot's links
imu_site: imu
head_site: head
sole_sites: [R_SOLE, L_SOLE]  # centre of the bottom of each foot
foot_geoms: [R_FOOT, L_FOOT]  # each foot's collision geom (randomized friction)
floor_geom: floor
sensors:
  imu_quat: imu_quat
  imu_gyro: imu_gyro
  sole_pos: [R_sole_pos, L_sole_pos]
  foot_vel: [R_ankle_vel, L_ankle_vel]
  foot_grf: [R_foot_grf, L_foot_grf]  # contact sensors: found, then the net force
  head_pos: head_pos
  leg_leg: leg_leg  # contact between the two legs' subtrees

# Geometry (m).
nominal_height: 0.81  # pelvis root above the ground in the keyframe
standing_height: 0.80  # pelvis above the lower sole in the nominal pose (the height reward's target)
fall_height: 0.60  # pelvis above the lower sole below which an episode ends
stance_half_width: 0.096  # |y| of each sole centre standing (the hip spacing)
steps:  # the built-in footstep plans (envs.config.FootstepConfig takes these unless set)
  step_length: 0.25  # forward, between consecutive footsteps (paper: 0.25)
  spread: 0.12  # lateral offset of each footstep from the walking line (paper: 0.12)
  backward_step_length: 0.15  # each foot then moves 0.3, more than the target radius
  lateral_step: 0.25  # sideways move of each foot per lateral step
foot_size: [0.20, 0.10]  # sole length and width, for the footstep planner
plans:  # footstep plan sets made for these feet (scripts/make_plans.py --robot jvrc1 --role ROLE)
  curved: ../../plans/curved_v1.npz  # the curved task's 1,000 planned paths (--num 1000 --seed 0)
  heldout: ../../plans/curved_heldout_seed1.npz  # unseen planned paths of the acceptance checks (--num 100 --seed 1)
  arcs: ../../plans/arcs_v1.txt  # analytic arcs and S-curves in the text format (--arcs)

<!--
  Unitree H1 humanoid, legs-only actuated, for humam-legged.

  Written for this project with primitive geometry. Masses, inertias, joint axes, ranges, armature, damping,
  body offsets and torque limits are the figures of MuJoCo Menagerie's H1 (unitree_h1, BSD-3-Clause, from
  Unitree Robotics' URDF); no file of it is used. See CREDITS.md in this folder.

  * 10 actuated leg joints (right_hip_yaw, right_hip_roll, right_hip_pitch, right_knee, right_ankle, then left),
    PD inside mj_step as position actuators with JVRC-1's gains per joint class (hips 200, knee 250, ankle 80 N m/rad,
    kd = kp / 10) and the motors' torque limits; docs/adding_a_robot.md says why not LearningHumanoidWalking's.
  * Torso and arms have no joints: they are welded at the description's zero pose (arms down, forearms forward)
    with their real masses (51.44 kg in total). fusestatic merges them into the pelvis at compile time.
  * Each foot is one box spanning the reference's three sole capsules (heel to toe bar, 0.205 x 0.08 m): the
    contact sensors and the randomized friction need one collision geom per foot.
  * Collision: foot boxes touch the world (bit 1) and the other leg; thigh and shank capsules touch only the other
    leg, so leg-on-leg contact can be detected (a termination); the upper body never collides.
  * Terrain must be attached to the world body: the foot contact sensors count contacts with body2="world".
-->
<mujoco model="h1">
  <compiler angle="radian" autolimits="true" fusestatic="true"/>

  <option timestep="0.001" integrator="Euler" solver="Newton" iterations="5" ls_iterations="10"
          cone="pyramidal" jacobian="dense"/>

  <size memory="2M"/>

  <statistic center="0 0 1.0" extent="2.0" meansize="0.1"/>

  <visual>
    <global offwidth="1280" offheight="720" azimuth="120" elevation="-15"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.85 0.9 0.95" rgb2="0.35 0.45 0.6" width="512"
             height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.72 0.74 0.76" rgb2="0.62 0.64 0.66" width="512"
             height="512" mark="edge" markrgb="0.5 0.5 0.5"/>
    <material name="floor" texture="grid" texrepeat="8 8" texuniform="true" reflectance="0.05"/>
    <material name="shell" rgba="0.16 0.17 0.19 1"/>
    <material name="joint" rgba="0.55 0.57 0.6 1"/>
    <material name="accent" rgba="0.85 0.45 0.12 1"/>
    <material name="sole" rgba="0.08 0.08 0.09 1"/>
    <material name="visor" rgba="0.9 0.9 0.92 1"/>
  </asset>

  <default>
    <joint limited="true" damping="1" armature="0.1"/>
    <position ctrllimited="false" forcelimited="true"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0" material="shell"/>
    </default>
    <!-- Right-leg collision: type bit 2, touches the left leg (bit 4). -->
    <default class="right_leg">
      <geom contype="2" conaffinity="4" group="3" density="0" rgba="0.9 0.3 0.3 0.4"/>
    </default>
    <!-- Left-leg collision: type bit 4, touches the right leg (bit 2). -->
    <default class="left_leg">
      <geom contype="4" conaffinity="2" group="3" density="0" rgba="0.3 0.3 0.9 0.4"/>
    </default>
    <!-- Feet also touch the world (bit 1). -->
    <default class="right_foot">
      <geom type="box" size="0.1025 0.04 0.01" pos="0.0525 0 -0.06" contype="2" conaffinity="5" condim="3"
            group="3" density="0" rgba="0.9 0.3 0.3 0.4"/>
    </default>
    <default class="left_foot">
      <geom type="box" size="0.1025 0.04 0.01" pos="0.0525 0 -0.06" contype="4" conaffinity="3" condim="3"
            group="3" density="0" rgba="0.3 0.3 0.9 0.4"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="2 -2 4" dir="-0.5 0.5 -1" directional="true" castshadow="true" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="1" condim="3"/>

    <body name="pelvis" pos="0 0 1.0047">
      <freejoint name="root"/>
      <inertial pos="-0.0002 4e-05 -0.04522" quat="0.498303 0.499454 -0.500496 0.501741" mass="5.39"
                diaginertia="0.0490211 0.0445821 0.00824619"/>
      <!-- The reference's IMU position on the torso; the torso is welded to the pelvis, so it is a pelvis site. -->
      <site name="imu" pos="-0.04452 -0.01891 0.27756" size="0.01"/>
      <camera name="track" mode="trackcom" pos="2.0 -3.2 0.3" xyaxes="0.852 0.524 0 -0.05 0.08 1"/>
      <geom class="visual" type="box" size="0.07 0.12 0.06" pos="0 0 -0.05" material="joint"/>

      <!-- Right leg -->
      <body name="right_hip_yaw_link" pos="0 -0.0875 -0.1742">
        <inertial pos="-0.04923 -0.0001 0.0072" quat="0.641667 0.233287 0.219193 0.69699" mass="2.244"
                  diaginertia="0.00304494 0.00296885 0.00189201"/>
        <joint name="right_hip_yaw" axis="0 0 1" range="-0.43 0.43"/>
        <geom class="visual" type="cylinder" size="0.05 0.035" pos="-0.03 0 0" zaxis="1 0 0" material="joint"/>
        <body name="right_hip_roll_link" pos="0.039468 0 0">
          <inertial pos="-0.0058 0.00319 -9e-05" quat="-0.0438242 0.70721 0.0729075 0.701867" mass="2.232"
                    diaginertia="0.00243264 0.00225325 0.00205492"/>
          <joint name="right_hip_roll" axis="1 0 0" range="-0.43 0.43"/>
          <geom class="visual" type="cylinder" size="0.05 0.03" pos="0 0.02 0" zaxis="0 1 0" material="joint"/>
          <body name="right_hip_pitch_link" pos="0 -0.11536 0">
            <inertial pos="0.00746 0.02346 -0.08193" quat="0.979828 -0.0513522 -0.0169854 0.192382" mass="4.152"
                      diaginertia="0.0829503 0.0821457 0.00510909"/>
            <joint name="right_hip_pitch" axis="0 1 0" range="-1.57 1.57"/>
            <geom class="visual" type="cylinder" size="0.055 0.035" pos="0 0.05 0" zaxis="0 1 0" material="joint"/>
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.03 0.02 0 -0.37"/>
            <geom class="right_leg" name="right_thigh" type="capsule" size="0.04" fromto="0 0 -0.06 0.02 0 -0.34"/>
            <body name="right_knee_link" pos="0 0 -0.4">
              <inertial pos="-0.00136 0.00512 -0.1384" quat="0.777852 -0.0416277 -0.034227 0.626132" mass="1.721"
                        diaginertia="0.0125237 0.0123104 0.0019428"/>
              <joint name="right_knee" axis="0 1 0" range="-0.26 2.05"/>
              <geom class="visual" type="sphere" size="0.05" pos="0 0 -0.02" material="joint"/>
              <geom class="visual" type="capsule" size="0.04" fromto="0.01 0 -0.06 0.01 0 -0.36" material="accent"/>
              <geom class="right_leg" name="right_shank" type="capsule" size="0.035" fromto="0.01 0 -0.08 0.01 0 -0.33"/>
              <body name="right_ankle_link" pos="0 0 -0.4">
                <inertial pos="0.06722 -0.00015 -0.04497" quat="0.432972 0.565782 0.503197 0.489101" mass="0.446"
                          diaginertia="0.00220848 0.00218961 0.000214202"/>
                <joint name="right_ankle" axis="0 1 0" range="-0.87 0.52"/>
                <geom class="visual" type="cylinder" size="0.03 0.035" zaxis="0 1 0" material="joint"/>
                <geom class="visual" type="box" size="0.1025 0.04 0.01" pos="0.0525 0 -0.06" material="sole"/>
                <geom class="right_foot" name="right_foot"/>
                <site name="right_sole" pos="0.0525 0 -0.07" size="0.01"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Left leg -->
      <body name="left_hip_yaw_link" pos="0 0.0875 -0.1742">
        <inertial pos="-0.04923 0.0001 0.0072" quat="0.69699 0.219193 0.233287 0.641667" mass="2.244"
                  diaginertia="0.00304494 0.00296885 0.00189201"/>
        <joint name="left_hip_yaw" axis="0 0 1" range="-0.43 0.43"/>
        <geom class="visual" type="cylinder" size="0.05 0.035" pos="-0.03 0 0" zaxis="1 0 0" material="joint"/>
        <body name="left_hip_roll_link" pos="0.039468 0 0">
          <inertial pos="-0.0058 -0.00319 -9e-05" quat="0.0438242 0.70721 -0.0729075 0.701867" mass="2.232"
                    diaginertia="0.00243264 0.00225325 0.00205492"/>
          <joint name="left_hip_roll" axis="1 0 0" range="-0.43 0.43"/>
          <geom class="visual" type="cylinder" size="0.05 0.03" pos="0 -0.02 0" zaxis="0 1 0" material="joint"/>
          <body name="left_hip_pitch_link" pos="0 0.11536 0">
            <inertial pos="0.00746 -0.02346 -0.08193" quat="0.979828 0.0513522 -0.0169854 -0.192382" mass="4.152"
                      diaginertia="0.0829503 0.0821457 0.00510909"/>
            <joint name="left_hip_pitch" axis="0 1 0" range="-1.57 1.57"/>
            <geom class="visual" type="cylinder" size="0.055 0.035" pos="0 -0.05 0" zaxis="0 1 0" material="joint"/>
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.03 0.02 0 -0.37"/>
            <geom class="left_leg" name="left_thigh" type="capsule" size="0.04" fromto="0 0 -0.06 0.02 0 -0.34"/>
            <body name="left_knee_link" pos="0 0 -0.4">
              <inertial pos="-0.00136 -0.00512 -0.1384" quat="0.626132 -0.034227 -0.0416277 0.777852" mass="1.721"
                        diaginertia="0.0125237 0.0123104 0.0019428"/>
              <joint name="left_knee" axis="0 1 0" range="-0.26 2.05"/>
              <geom class="visual" type="sphere" size="0.05" pos="0 0 -0.02" material="joint"/>
              <geom class="visual" type="capsule" size="0.04" fromto="0.01 0 -0.06 0.01 0 -0.36" material="accent"/>
              <geom class="left_leg" name="left_shank" type="capsule" size="0.035" fromto="0.01 0 -0.08 0.01 0 -0.33"/>
              <body name="left_ankle_link" pos="0 0 -0.4">
                <inertial pos="0.06722 0.00015 -0.04497" quat="0.489101 0.503197 0.565782 0.432972" mass="0.446"
                          diaginertia="0.00220848 0.00218961 0.000214202"/>
                <joint name="left_ankle" axis="0 1 0" range="-0.87 0.52"/>
                <geom class="visual" type="cylinder" size="0.03 0.035" zaxis="0 1 0" material="joint"/>
                <geom class="visual" type="box" size="0.1025 0.04 0.01" pos="0.0525 0 -0.06" material="sole"/>
                <geom class="left_foot" name="left_foot"/>
                <site name="left_sole" pos="0.0525 0 -0.07" size="0.01"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Upper body: no joints, welded at the zero pose with real masses. -->
      <body name="torso_link">
        <inertial pos="0.000489 0.002797 0.20484" quat="0.999989 -0.00130808 -0.00282289 -0.00349105" mass="17.789"
                  diaginertia="0.487315 0.409628 0.127837"/>
        <geom class="visual" type="box" size="0.08 0.11 0.2" pos="0 0 0.26"/>
        <geom class="visual" type="box" size="0.01 0.08 0.06" pos="0.08 0 0.3" material="accent"/>
        <geom class="visual" type="sphere" size="0.073" pos="0.045 0 0.68"/>
        <geom class="visual" type="box" size="0.02 0.05 0.025" pos="0.105 0 0.69" material="visor"/>
        <site name="head" pos="0.045 0 0.68" size="0.01"/>

        <!-- Right arm, the zero pose. -->
        <body name="right_shoulder_pitch_link" pos="0.0055 -0.15535 0.42999" quat="0.976296 -0.216438 0 0">
          <inertial pos="0.005045 -0.053657 -0.015715" quat="0.579236 0.814858 0.00936488 0.0201072" mass="1.033"
                    diaginertia="0.00129936 0.000987113 0.000858198"/>
          <geom class="visual" type="sphere" size="0.05" pos="0 -0.04 0" material="joint"/>
          <body name="right_shoulder_roll_link" pos="-0.0055 -0.0565 -0.0165" quat="0.976296 0.216438 0 0">
            <inertial pos="0.000679 -0.00115 -0.094076" quat="0.676384 0.0766656 0.00917179 0.732491" mass="0.793"
                      diaginertia="0.00170388 0.00158256 0.00100336"/>
            <body name="right_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 -0.002767 -0.16266" quat="0.708798 -0.0473362 -0.0331229 0.703042" mass="0.839"
                        diaginertia="0.00408038 0.00370367 0.000622687"/>
              <geom class="visual" type="capsule" size="0.035" fromto="0 0 0.12 0 0 -0.19"/>
              <body name="right_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 0.000144 -0.015776" quat="-0.0765232 0.720327 -0.0853116 0.684102" mass="0.669"
                          diaginertia="0.00601829 0.00600579 0.000408305"/>
                <geom class="visual" type="capsule" size="0.028" fromto="0 0 0 0.28 0 -0.015" material="joint"/>
              </body>
            </body>
          </body>
        </body>

        <!-- Left arm, the zero pose. -->
        <body name="left_shoulder_pitch_link" pos="0.0055 0.15535 0.42999" quat="0.976296 0.216438 0 0">
          <inertial pos="0.005045 0.053657 -0.015715" quat="0.814858 0.579236 -0.0201072 -0.00936488" mass="1.033"
                    diaginertia="0.00129936 0.000987113 0.000858198"/>
          <geom class="visual" type="sphere" size="0.05" pos="0 0.04 0" material="joint"/>
          <body name="left_shoulder_roll_link" pos="-0.0055 0.0565 -0.0165" quat="0.976296 -0.216438 0 0">
            <inertial pos="0.000679 0.00115 -0.094076" quat="0.732491 0.00917179 0.0766656 0.676384" mass="0.793"
                      diaginertia="0.00170388 0.00158256 0.00100336"/>
            <body name="left_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 0.002767 -0.16266" quat="0.703042 -0.0331229 -0.0473362 0.708798" mass="0.839"
                        diaginertia="0.00408038 0.00370367 0.000622687"/>
              <geom class="visual" type="capsule" size="0.035" fromto="0 0 0.12 0 0 -0.19"/>
              <body name="left_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 -0.000144 -0.015776" quat="0.0765232 0.720327 0.0853116 0.684102" mass="0.669"
                          diaginertia="0.00601829 0.00600579 0.000408305"/>
                <geom class="visual" type="capsule" size="0.028" fromto="0 0 0 0.28 0 -0.015" material="joint"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="right_hip_yaw" joint="right_hip_yaw" kp="200" kv="20" forcerange="-200 200"/>
    <position name="right_hip_roll" joint="right_hip_roll" kp="200" kv="20" forcerange="-200 200"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" kp="200" kv="20" forcerange="-200 200"/>
    <position name="right_knee" joint="right_knee" kp="250" kv="25" forcerange="-300 300"/>
    <position name="right_ankle" joint="right_ankle" kp="80" kv="8" forcerange="-40 40"/>
    <position name="left_hip_yaw" joint="left_hip_yaw" kp="200" kv="20" forcerange="-200 200"/>
    <position name="left_hip_roll" joint="left_hip_roll" kp="200" kv="20" forcerange="-200 200"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" kp="200" kv="20" forcerange="-200 200"/>
    <position name="left_knee" joint="left_knee" kp="250" kv="25" forcerange="-300 300"/>
    <position name="left_ankle" joint="left_ankle" kp="80" kv="8" forcerange="-40 40"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <framepos name="right_sole_pos" objtype="site" objname="right_sole"/>
    <framepos name="left_sole_pos" objtype="site" objname="left_sole"/>
    <framelinvel name="right_ankle_vel" objtype="xbody" objname="right_ankle_link"/>
    <framelinvel name="left_ankle_vel" objtype="xbody" objname="left_ankle_link"/>
    <framepos name="head_pos" objtype="site" objname="head"/>
    <!-- Net ground reaction force on each foot: every contact with a world-body geom (floor and terrain). -->
    <contact name="right_foot_grf" geom1="right_foot" body2="world" data="found force" reduce="netforce"/>
    <contact name="left_foot_grf" geom1="left_foot" body2="world" data="found force" reduce="netforce"/>
    <!-- Leg-on-leg contact (self-collision termination). -->
    <contact name="leg_leg" subtree1="right_hip_yaw_link" subtree2="left_hip_yaw_link" data="found" num="1"/>
  </sensor>

  <keyframe>
    <key name="half_sitting"
         qpos="0 0 1.0047 1 0 0 0
               0 0 -0.2 0.6 -0.4
               0 0 -0.2 0.6 -0.4"
         ctrl="0 0 -0.2 0.6 -0.4
               0 0 -0.2 0.6 -0.4"/>
  </keyframe>
</mujoco>

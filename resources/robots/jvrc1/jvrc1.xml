<!--
  JVRC-1 humanoid, legs-only actuated, for humam-legged.

  Written for this project with primitive geometry. Masses, inertias, joint axes, ranges, armature and body
  offsets are the figures of the public JVRC-1 description (BSD-2, AIST); no file of it is used.

  * 12 actuated leg joints (R_HIP_P, R_HIP_R, R_HIP_Y, R_KNEE, R_ANKLE_R, R_ANKLE_P, then left), PD inside mj_step as
    position actuators with the low LearningHumanoidWalking gains.
  * Waist, neck, arms and hands have no joints: they are welded to their parents with their real masses
    (62.4 kg in total); the arms hold the reference's fixed pose. fusestatic merges them into the pelvis at
    compile time, which leaves the dynamics unchanged and makes kinematics cheaper.
  * Collision: foot boxes touch the world (bit 1) and the other leg; thigh and shank capsules touch only the other
    leg, so leg-on-leg contact can be detected (a termination); the upper body never collides.
  * Terrain must be attached to the world body: the foot contact sensors count contacts with body2="world".
-->
<mujoco model="jvrc1">
  <compiler angle="radian" autolimits="true" fusestatic="true"/>

  <option timestep="0.001" integrator="Euler" solver="Newton" iterations="5" ls_iterations="10"
          cone="pyramidal" jacobian="dense"/>

  <size memory="2M"/>

  <statistic center="0 0 0.9" extent="1.8" meansize="0.1"/>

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
    <material name="shell" rgba="0.86 0.87 0.9 1"/>
    <material name="joint" rgba="0.22 0.24 0.28 1"/>
    <material name="accent" rgba="0.15 0.38 0.72 1"/>
    <material name="sole" rgba="0.12 0.12 0.14 1"/>
    <material name="visor" rgba="0.08 0.1 0.14 1"/>
  </asset>

  <default>
    <joint limited="true" damping="0.2"/>
    <position ctrllimited="false"/>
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
      <geom type="box" size="0.1 0.05 0.01" pos="0.029 0 -0.09778" contype="2" conaffinity="5" condim="3"
            group="3" density="0" rgba="0.9 0.3 0.3 0.4"/>
    </default>
    <default class="left_foot">
      <geom type="box" size="0.1 0.05 0.01" pos="0.029 0 -0.09778" contype="4" conaffinity="3" condim="3"
            group="3" density="0" rgba="0.3 0.3 0.9 0.4"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="2 -2 4" dir="-0.5 0.5 -1" directional="true" castshadow="true" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="1" condim="3"/>

    <body name="PELVIS_S" pos="0 0 0.81">
      <freejoint name="root"/>
      <inertial pos="-0.01 0 0.034" mass="10" diaginertia="0.0895833 0.0895833 0.1125"/>
      <site name="imu" size="0.01"/>
      <camera name="track" mode="trackcom" pos="1.7 -2.7 0.25" xyaxes="0.852 0.524 0 -0.05 0.08 1"/>
      <geom class="visual" type="box" size="0.09 0.13 0.07" pos="-0.01 0 0.03" material="joint"/>

      <!-- Right leg -->
      <body name="R_HIP_P_S" pos="0 -0.096 0">
        <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
        <joint name="R_HIP_P" axis="0 1 0" range="-2.0944 0.785398" armature="0.1925"/>
        <geom class="visual" type="cylinder" size="0.05 0.04" zaxis="0 1 0" material="joint"/>
        <body name="R_HIP_R_S">
          <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
          <joint name="R_HIP_R" axis="1 0 0" range="-0.785398 0.349066" armature="0.1813"/>
          <body name="R_HIP_Y_S">
            <inertial pos="0.01 0 -0.22" quat="0.707107 0 0 0.707107" mass="3"
                      diaginertia="0.034525 0.031925 0.00865"/>
            <joint name="R_HIP_Y" axis="0 0 1" range="-0.523599 0.785398" armature="0.1237"/>
            <geom class="visual" type="capsule" size="0.055" fromto="0 0 -0.05 -0.02 0 -0.36"/>
            <geom class="right_leg" name="R_THIGH" type="capsule" size="0.05" fromto="0 0 -0.08 -0.02 0 -0.33"/>
            <body name="R_KNEE_S" pos="-0.02 0 -0.389">
              <inertial pos="0.04 0 -0.16" quat="0.707107 0 0 0.707107" mass="3"
                        diaginertia="0.034525 0.031925 0.00865"/>
              <joint name="R_KNEE" axis="0 1 0" range="0 2.61799" armature="0.1305"/>
              <geom class="visual" type="cylinder" size="0.045 0.05" zaxis="0 1 0" material="joint"/>
              <geom class="visual" type="capsule" size="0.045" fromto="0.005 0 -0.04 0.04 0 -0.31"
                    material="accent"/>
              <geom class="right_leg" name="R_SHANK" type="capsule" size="0.045"
                    fromto="0.005 0 -0.05 0.035 0 -0.29"/>
              <body name="R_ANKLE_R_S" pos="0.04 0 -0.357">
                <inertial pos="0 0 0" mass="1" diaginertia="0.00064 0.00064 0.00064"/>
                <joint name="R_ANKLE_R" axis="1 0 0" range="-0.610865 0.785398" armature="0.0653"/>
                <body name="R_ANKLE_P_S">
                  <inertial pos="0.03 0 -0.07" quat="0 0.707107 0 0.707107" mass="1.5"
                            diaginertia="0.00621667 0.00561667 0.00141667"/>
                  <joint name="R_ANKLE_P" axis="0 1 0" range="-1.48353 0.959931" armature="0.1337"/>
                  <geom class="visual" type="cylinder" size="0.035 0.04" zaxis="0 1 0" material="joint"/>
                  <geom class="visual" type="box" size="0.05 0.04 0.03" pos="0.01 0 -0.06"/>
                  <geom class="visual" type="box" size="0.1 0.05 0.01" pos="0.029 0 -0.09778" material="sole"/>
                  <geom class="right_foot" name="R_FOOT"/>
                  <site name="R_SOLE" pos="0.029 0 -0.10778" size="0.01"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Left leg -->
      <body name="L_HIP_P_S" pos="0 0.096 0">
        <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
        <joint name="L_HIP_P" axis="0 1 0" range="-2.0944 0.785398" armature="0.1925"/>
        <geom class="visual" type="cylinder" size="0.05 0.04" zaxis="0 1 0" material="joint"/>
        <body name="L_HIP_R_S">
          <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
          <joint name="L_HIP_R" axis="1 0 0" range="-0.349066 0.785398" armature="0.1813"/>
          <body name="L_HIP_Y_S">
            <inertial pos="0.01 0 -0.22" quat="0.707107 0 0 0.707107" mass="3"
                      diaginertia="0.034525 0.031925 0.00865"/>
            <joint name="L_HIP_Y" axis="0 0 1" range="-0.785398 0.523599" armature="0.1237"/>
            <geom class="visual" type="capsule" size="0.055" fromto="0 0 -0.05 -0.02 0 -0.36"/>
            <geom class="left_leg" name="L_THIGH" type="capsule" size="0.05" fromto="0 0 -0.08 -0.02 0 -0.33"/>
            <body name="L_KNEE_S" pos="-0.02 0 -0.389">
              <inertial pos="0.04 0 -0.16" quat="0.707107 0 0 0.707107" mass="3"
                        diaginertia="0.034525 0.031925 0.00865"/>
              <joint name="L_KNEE" axis="0 1 0" range="0 2.61799" armature="0.1305"/>
              <geom class="visual" type="cylinder" size="0.045 0.05" zaxis="0 1 0" material="joint"/>
              <geom class="visual" type="capsule" size="0.045" fromto="0.005 0 -0.04 0.04 0 -0.31"
                    material="accent"/>
              <geom class="left_leg" name="L_SHANK" type="capsule" size="0.045"
                    fromto="0.005 0 -0.05 0.035 0 -0.29"/>
              <body name="L_ANKLE_R_S" pos="0.04 0 -0.357">
                <inertial pos="0 0 0" mass="1" diaginertia="0.00064 0.00064 0.00064"/>
                <joint name="L_ANKLE_R" axis="1 0 0" range="-0.785398 0.610865" armature="0.0653"/>
                <body name="L_ANKLE_P_S">
                  <inertial pos="0.03 0 -0.07" quat="0 0.707107 0 0.707107" mass="1.5"
                            diaginertia="0.00621667 0.00561667 0.00141667"/>
                  <joint name="L_ANKLE_P" axis="0 1 0" range="-1.48353 0.959931" armature="0.1337"/>
                  <geom class="visual" type="cylinder" size="0.035 0.04" zaxis="0 1 0" material="joint"/>
                  <geom class="visual" type="box" size="0.05 0.04 0.03" pos="0.01 0 -0.06"/>
                  <geom class="visual" type="box" size="0.1 0.05 0.01" pos="0.029 0 -0.09778" material="sole"/>
                  <geom class="left_foot" name="L_FOOT"/>
                  <site name="L_SOLE" pos="0.029 0 -0.10778" size="0.01"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- Upper body: no joints, welded with real masses. -->
      <body name="WAIST_Y_S" pos="0 0 0.192">
        <inertial pos="0 0 -0.07" quat="0.5 0.5 -0.5 0.5" mass="1" diaginertia="0.0032 0.00173333 0.00173333"/>
        <geom class="visual" type="cylinder" size="0.07 0.06" pos="0 0 -0.06" material="joint"/>
        <body name="WAIST_P_S">
          <inertial pos="0 0 0" mass="1" diaginertia="0.00245 0.002425 0.002425"/>
          <body name="WAIST_R_S">
            <inertial pos="0.02 0 0.24" quat="0.707107 0.707107 0 0" mass="10"
                      diaginertia="0.157083 0.136667 0.101083"/>
            <geom class="visual" type="box" size="0.12 0.16 0.17" pos="0.01 0 0.22"/>
            <geom class="visual" type="box" size="0.01 0.09 0.08" pos="0.13 0 0.27" material="accent"/>
            <body name="NECK_Y_S" pos="-0.003 0 0.453">
              <inertial pos="0 0 -0.05" mass="0.5" diaginertia="0.000729167 0.000729167 0.000625"/>
              <geom class="visual" type="cylinder" size="0.035 0.03" pos="0 0 -0.03" material="joint"/>
              <body name="NECK_R_S">
                <inertial pos="0 0 0" mass="0.5" diaginertia="0.0005 0.0005 0.0005"/>
                <body name="NECK_P_S">
                  <inertial pos="0.01 0 0.11" mass="2" diaginertia="0.00968 0.00968 0.00968"/>
                  <site name="head" size="0.01"/>
                  <geom class="visual" type="sphere" size="0.11" pos="0.01 0 0.11"/>
                  <geom class="visual" type="box" size="0.03 0.08 0.03" pos="0.095 0 0.12" material="visor"/>
                </body>
              </body>
            </body>

            <!-- Right arm, fixed pose. -->
            <body name="R_SHOULDER_P_S" pos="0 -0.24 0.33" euler="0 -0.052 0">
              <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
              <geom class="visual" type="sphere" size="0.06" material="joint"/>
              <body name="R_SHOULDER_R_S" euler="-0.17 0 0">
                <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
                <body name="R_SHOULDER_Y_S">
                  <inertial pos="-0.01 0 -0.19" quat="0.707107 0 0 0.707107" mass="2"
                            diaginertia="0.0146 0.01365 0.00635"/>
                  <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.04 0.004 0 -0.27"/>
                  <body name="R_ELBOW_P_S" pos="0.004 0 -0.305" euler="0 -0.524 0">
                    <inertial pos="-0.02 0 -0.1" mass="1" diaginertia="0.010675 0.010675 0.0027"/>
                    <geom class="visual" type="sphere" size="0.045" material="joint"/>
                    <geom class="visual" type="capsule" size="0.04" fromto="0 0 -0.03 -0.004 0 -0.2"
                          material="accent"/>
                    <body name="R_ELBOW_Y_S" pos="-0.004 0 -0.239">
                      <inertial pos="0 0 0" mass="1" diaginertia="0.00064 0.00064 0.00064"/>
                      <body name="R_WRIST_R_S">
                        <inertial pos="0 0 0" mass="0.5" diaginertia="0.00032 0.00032 0.00032"/>
                        <body name="R_WRIST_Y_S">
                          <inertial pos="0 0.01 -0.06" quat="0.707107 0 0 0.707107" mass="0.5"
                                    diaginertia="0.0007625 0.0004625 0.0004625"/>
                          <geom class="visual" type="box" size="0.035 0.025 0.06" pos="0 0 -0.07" material="joint"/>
                          <body name="R_UTHUMB_S" pos="0 0.023 -0.084">
                            <inertial pos="0 0 -0.015" mass="0.2" diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            <body name="R_LTHUMB_S" pos="0 0 -0.045">
                              <inertial pos="0 0 -0.015" mass="0.2"
                                        diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            </body>
                          </body>
                          <body name="R_UINDEX_S" pos="0.025 -0.006 -0.102">
                            <inertial pos="0 0 -0.015" mass="0.2" diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            <body name="R_LINDEX_S" pos="0 0 -0.045">
                              <inertial pos="0 0 -0.015" mass="0.2"
                                        diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            </body>
                          </body>
                          <body name="R_ULITTLE_S" pos="-0.025 -0.006 -0.102">
                            <inertial pos="0 0 -0.015" mass="0.2" diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            <body name="R_LLITTLE_S" pos="0 0 -0.045">
                              <inertial pos="0 0 -0.015" mass="0.2"
                                        diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>

            <!-- Left arm, fixed pose (mirror of the right). -->
            <body name="L_SHOULDER_P_S" pos="0 0.24 0.33" euler="0 -0.052 0">
              <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
              <geom class="visual" type="sphere" size="0.06" material="joint"/>
              <body name="L_SHOULDER_R_S" euler="0.17 0 0">
                <inertial pos="0 0 0" mass="1" diaginertia="0.00196 0.00196 0.00196"/>
                <body name="L_SHOULDER_Y_S">
                  <inertial pos="-0.01 0 -0.19" quat="0.707107 0 0 0.707107" mass="2"
                            diaginertia="0.0146 0.01365 0.00635"/>
                  <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.04 0.004 0 -0.27"/>
                  <body name="L_ELBOW_P_S" pos="0.004 0 -0.305" euler="0 -0.524 0">
                    <inertial pos="-0.02 0 -0.1" mass="1" diaginertia="0.010675 0.010675 0.0027"/>
                    <geom class="visual" type="sphere" size="0.045" material="joint"/>
                    <geom class="visual" type="capsule" size="0.04" fromto="0 0 -0.03 -0.004 0 -0.2"
                          material="accent"/>
                    <body name="L_ELBOW_Y_S" pos="-0.004 0 -0.239">
                      <inertial pos="0 0 0" mass="1" diaginertia="0.00064 0.00064 0.00064"/>
                      <body name="L_WRIST_R_S">
                        <inertial pos="0 0 0" mass="0.5" diaginertia="0.00032 0.00032 0.00032"/>
                        <body name="L_WRIST_Y_S">
                          <inertial pos="0 -0.01 -0.06" quat="0.707107 0 0 0.707107" mass="0.5"
                                    diaginertia="0.0007625 0.0004625 0.0004625"/>
                          <geom class="visual" type="box" size="0.035 0.025 0.06" pos="0 0 -0.07" material="joint"/>
                          <body name="L_UTHUMB_S" pos="0 -0.023 -0.084">
                            <inertial pos="0 0 -0.015" mass="0.2" diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            <body name="L_LTHUMB_S" pos="0 0 -0.045">
                              <inertial pos="0 0 -0.015" mass="0.2"
                                        diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            </body>
                          </body>
                          <body name="L_UINDEX_S" pos="0.025 0.006 -0.102">
                            <inertial pos="0 0 -0.015" mass="0.2" diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            <body name="L_LINDEX_S" pos="0 0 -0.045">
                              <inertial pos="0 0 -0.015" mass="0.2"
                                        diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            </body>
                          </body>
                          <body name="L_ULITTLE_S" pos="-0.025 0.006 -0.102">
                            <inertial pos="0 0 -0.015" mass="0.2" diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            <body name="L_LLITTLE_S" pos="0 0 -0.045">
                              <inertial pos="0 0 -0.015" mass="0.2"
                                        diaginertia="6.16667e-05 6.16667e-05 2.66667e-05"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="R_HIP_P" joint="R_HIP_P" kp="200" kv="20"/>
    <position name="R_HIP_R" joint="R_HIP_R" kp="200" kv="20"/>
    <position name="R_HIP_Y" joint="R_HIP_Y" kp="200" kv="20"/>
    <position name="R_KNEE" joint="R_KNEE" kp="250" kv="25"/>
    <position name="R_ANKLE_R" joint="R_ANKLE_R" kp="80" kv="8"/>
    <position name="R_ANKLE_P" joint="R_ANKLE_P" kp="80" kv="8"/>
    <position name="L_HIP_P" joint="L_HIP_P" kp="200" kv="20"/>
    <position name="L_HIP_R" joint="L_HIP_R" kp="200" kv="20"/>
    <position name="L_HIP_Y" joint="L_HIP_Y" kp="200" kv="20"/>
    <position name="L_KNEE" joint="L_KNEE" kp="250" kv="25"/>
    <position name="L_ANKLE_R" joint="L_ANKLE_R" kp="80" kv="8"/>
    <position name="L_ANKLE_P" joint="L_ANKLE_P" kp="80" kv="8"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <framepos name="R_sole_pos" objtype="site" objname="R_SOLE"/>
    <framepos name="L_sole_pos" objtype="site" objname="L_SOLE"/>
    <framelinvel name="R_ankle_vel" objtype="xbody" objname="R_ANKLE_P_S"/>
    <framelinvel name="L_ankle_vel" objtype="xbody" objname="L_ANKLE_P_S"/>
    <framepos name="head_pos" objtype="site" objname="head"/>
    <!-- Net ground reaction force on each foot: every contact with a world-body geom (floor and terrain). -->
    <contact name="R_foot_grf" geom1="R_FOOT" body2="world" data="found force" reduce="netforce"/>
    <contact name="L_foot_grf" geom1="L_FOOT" body2="world" data="found force" reduce="netforce"/>
    <!-- Leg-on-leg contact (self-collision termination). -->
    <contact name="leg_leg" subtree1="R_HIP_P_S" subtree2="L_HIP_P_S" data="found" num="1"/>
  </sensor>

  <keyframe>
    <key name="half_sitting"
         qpos="0 0 0.81 1 0 0 0
               -0.5235987756 0 0 0.8726646260 0 -0.4188790205
               -0.5235987756 0 0 0.8726646260 0 -0.4188790205"
         ctrl="-0.5235987756 0 0 0.8726646260 0 -0.4188790205
               -0.5235987756 0 0 0.8726646260 0 -0.4188790205"/>
  </keyframe>
</mujoco>

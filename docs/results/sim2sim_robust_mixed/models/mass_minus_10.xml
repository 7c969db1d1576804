<mujoco model="jvrc1">
  <compiler angle="radian"/>

  <option timestep="0.001" jacobian="dense" iterations="5" ls_iterations="10"/>

  <size memory="2M" nkey="1"/>

  <statistic meansize="0.1" extent="1.8" center="0 0 0.9"/>

  <visual>
    <global azimuth="120" elevation="-15" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <default>
    <joint damping="0.2" limited="true"/>
    <general ctrllimited="false" input="pos" biastype="affine" biasprm="0 -1"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0" material="shell"/>
    </default>
    <default class="right_leg">
      <geom contype="2" conaffinity="4" group="3" rgba="0.9 0.3 0.3 0.4" density="0"/>
    </default>
    <default class="left_leg">
      <geom contype="4" conaffinity="2" group="3" rgba="0.3 0.3 0.9 0.4" density="0"/>
    </default>
    <default class="right_foot">
      <geom size="0.1 0.05 0.01" type="box" contype="2" conaffinity="5" group="3" rgba="0.9 0.3 0.3 0.4" density="0"/>
    </default>
    <default class="left_foot">
      <geom size="0.1 0.05 0.01" type="box" contype="4" conaffinity="3" group="3" rgba="0.3 0.3 0.9 0.4" density="0"/>
    </default>
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="sky" builtin="gradient" rgb1="0.85 0.9 0.95" rgb2="0.35 0.45 0.6" width="512" height="3072"/>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" mark="edge" rgb1="0.72 0.74 0.76" rgb2="0.62 0.64 0.66" markrgb="0.5 0.5 0.5" width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="8 8" texuniform="true" reflectance="0.05"/>
    <material name="shell" rgba="0.86 0.87 0.9 1"/>
    <material name="joint" rgba="0.22 0.24 0.28 1"/>
    <material name="accent" rgba="0.15 0.38 0.72 1"/>
    <material name="sole" rgba="0.12 0.12 0.14 1"/>
    <material name="visor" rgba="0.08 0.1 0.14 1"/>
  </asset>

  <worldbody>
    <geom name="floor" size="0 0 0.05" type="plane" material="floor"/>
    <light name="sun" pos="2 -2 4" dir="-0.408248 0.408248 -0.816497" type="directional"/>
    <body name="PELVIS_S" pos="0 0 0.81">
      <inertial pos="0.0330387 0 0.256355" quat="0.997793 0 -0.0664027 0" mass="37.26" diaginertia="3.6981 2.49577 1.67925"/>
      <joint name="root" type="free" damping="0"/>
      <geom class="visual" size="0.09 0.13 0.07" pos="-0.01 0 0.03" type="box" material="joint"/>
      <site name="imu" size="0.01"/>
      <camera name="track" quat="0.711638 0.647664 0.183225 0.201323" pos="1.7 -2.7 0.25" mode="trackcom"/>
      <body name="R_HIP_P_S" pos="0 -0.096 0">
        <inertial pos="0 0 0" mass="0.9" diaginertia="0.001764 0.001764 0.001764"/>
        <joint name="R_HIP_P" range="-2.0944 0.785398" armature="0.1925" axis="0 1 0"/>
        <geom class="visual" size="0.05 0.04" quat="0.707107 -0.707107 0 0" type="cylinder" material="joint"/>
        <body name="R_HIP_R_S">
          <inertial pos="0 0 0" mass="0.9" diaginertia="0.001764 0.001764 0.001764"/>
          <joint name="R_HIP_R" range="-0.785398 0.349066" armature="0.1813" axis="1 0 0"/>
          <body name="R_HIP_Y_S">
            <inertial pos="0.01 0 -0.22" quat="0.707107 0 0 0.707107" mass="2.7" diaginertia="0.0310725 0.0287325 0.007785"/>
            <joint name="R_HIP_Y" range="-0.523599 0.785398" armature="0.1237"/>
            <geom class="visual" size="0.055 0.155322" pos="-0.01 0 -0.205" quat="0.999481 0 0.0322078 0" type="capsule"/>
            <geom name="R_THIGH" class="right_leg" size="0.05 0.125399" pos="-0.01 0 -0.205" quat="0.999204 0 0.0399044 0" type="capsule"/>
            <body name="R_KNEE_S" pos="-0.02 0 -0.389">
              <inertial pos="0.04 0 -0.16" quat="0.707107 0 0 0.707107" mass="2.7" diaginertia="0.0310725 0.0287325 0.007785"/>
              <joint name="R_KNEE" range="0 2.61799" armature="0.1305" axis="0 1 0"/>
              <geom class="visual" size="0.045 0.05" quat="0.707107 -0.707107 0 0" type="cylinder" material="joint"/>
              <geom class="visual" size="0.045 0.13613" pos="0.0225 0 -0.175" quat="0.997923 0 -0.0644108 0" type="capsule" material="accent"/>
              <geom name="R_SHANK" class="right_leg" size="0.045 0.120934" pos="0.02 0 -0.17" quat="0.998068 0 -0.0621374 0" type="capsule"/>
              <body name="R_ANKLE_R_S" pos="0.04 0 -0.357">
                <inertial pos="0 0 0" mass="0.9" diaginertia="0.000576 0.000576 0.000576"/>
                <joint name="R_ANKLE_R" range="-0.610865 0.785398" armature="0.0653" axis="1 0 0"/>
                <body name="R_ANKLE_P_S">
                  <inertial pos="0.03 0 -0.07" quat="0 0.707107 0 0.707107" mass="1.35" diaginertia="0.005595 0.005055 0.001275"/>
                  <joint name="R_ANKLE_P" range="-1.48353 0.959931" armature="0.1337" axis="0 1 0"/>
                  <geom class="visual" size="0.035 0.04" quat="0.707107 -0.707107 0 0" type="cylinder" material="joint"/>
                  <geom class="visual" size="0.05 0.04 0.03" pos="0.01 0 -0.06" type="box"/>
                  <geom class="visual" size="0.1 0.05 0.01" pos="0.029 0 -0.09778" type="box" material="sole"/>
                  <geom name="R_FOOT" class="right_foot" pos="0.029 0 -0.09778"/>
                  <site name="R_SOLE" size="0.01" pos="0.029 0 -0.10778"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="L_HIP_P_S" pos="0 0.096 0">
        <inertial pos="0 0 0" mass="0.9" diaginertia="0.001764 0.001764 0.001764"/>
        <joint name="L_HIP_P" range="-2.0944 0.785398" armature="0.1925" axis="0 1 0"/>
        <geom class="visual" size="0.05 0.04" quat="0.707107 -0.707107 0 0" type="cylinder" material="joint"/>
        <body name="L_HIP_R_S">
          <inertial pos="0 0 0" mass="0.9" diaginertia="0.001764 0.001764 0.001764"/>
          <joint name="L_HIP_R" range="-0.349066 0.785398" armature="0.1813" axis="1 0 0"/>
          <body name="L_HIP_Y_S">
            <inertial pos="0.01 0 -0.22" quat="0.707107 0 0 0.707107" mass="2.7" diaginertia="0.0310725 0.0287325 0.007785"/>
            <joint name="L_HIP_Y" range="-0.785398 0.523599" armature="0.1237"/>
            <geom class="visual" size="0.055 0.155322" pos="-0.01 0 -0.205" quat="0.999481 0 0.0322078 0" type="capsule"/>
            <geom name="L_THIGH" class="left_leg" size="0.05 0.125399" pos="-0.01 0 -0.205" quat="0.999204 0 0.0399044 0" type="capsule"/>
            <body name="L_KNEE_S" pos="-0.02 0 -0.389">
              <inertial pos="0.04 0 -0.16" quat="0.707107 0 0 0.707107" mass="2.7" diaginertia="0.0310725 0.0287325 0.007785"/>
              <joint name="L_KNEE" range="0 2.61799" armature="0.1305" axis="0 1 0"/>
              <geom class="visual" size="0.045 0.05" quat="0.707107 -0.707107 0 0" type="cylinder" material="joint"/>
              <geom class="visual" size="0.045 0.13613" pos="0.0225 0 -0.175" quat="0.997923 0 -0.0644108 0" type="capsule" material="accent"/>
              <geom name="L_SHANK" class="left_leg" size="0.045 0.120934" pos="0.02 0 -0.17" quat="0.998068 0 -0.0621374 0" type="capsule"/>
              <body name="L_ANKLE_R_S" pos="0.04 0 -0.357">
                <inertial pos="0 0 0" mass="0.9" diaginertia="0.000576 0.000576 0.000576"/>
                <joint name="L_ANKLE_R" range="-0.785398 0.610865" armature="0.0653" axis="1 0 0"/>
                <body name="L_ANKLE_P_S">
                  <inertial pos="0.03 0 -0.07" quat="0 0.707107 0 0.707107" mass="1.35" diaginertia="0.005595 0.005055 0.001275"/>
                  <joint name="L_ANKLE_P" range="-1.48353 0.959931" armature="0.1337" axis="0 1 0"/>
                  <geom class="visual" size="0.035 0.04" quat="0.707107 -0.707107 0 0" type="cylinder" material="joint"/>
                  <geom class="visual" size="0.05 0.04 0.03" pos="0.01 0 -0.06" type="box"/>
                  <geom class="visual" size="0.1 0.05 0.01" pos="0.029 0 -0.09778" type="box" material="sole"/>
                  <geom name="L_FOOT" class="left_foot" pos="0.029 0 -0.09778"/>
                  <site name="L_SOLE" size="0.01" pos="0.029 0 -0.10778"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <frame pos="0 0 0.192">
        <geom class="visual" size="0.07 0.06" pos="0 0 -0.06" type="cylinder" material="joint"/>
        <geom class="visual" size="0.12 0.16 0.17" pos="0.01 0 0.22" type="box"/>
        <geom class="visual" size="0.01 0.09 0.08" pos="0.13 0 0.27" type="box" material="accent"/>
        <frame pos="-0.003 0 0.453">
          <geom class="visual" size="0.035 0.03" pos="0 0 -0.03" type="cylinder" material="joint"/>
          <geom class="visual" size="0.11" pos="0.01 0 0.11"/>
          <geom class="visual" size="0.03 0.08 0.03" pos="0.095 0 0.12" type="box" material="visor"/>
          <site name="head" size="0.01"/>
        </frame>
        <frame pos="0 -0.24 0.33" quat="0.999662 0 -0.0259971 0">
          <geom class="visual" size="0.06" material="joint"/>
          <frame quat="0.99639 -0.0848977 0 0">
            <geom class="visual" size="0.05 0.115017" pos="0.002 0 -0.155" quat="0.999962 0 -0.00869467 0" type="capsule"/>
            <frame pos="0.004 0 -0.305" quat="0.965874 0 -0.259013 0">
              <geom class="visual" size="0.045" material="joint"/>
              <geom class="visual" size="0.04 0.0850235" pos="-0.002 0 -0.115" quat="0.999931 0 0.0117623 0" type="capsule" material="accent"/>
              <frame pos="-0.004 0 -0.239">
                <geom class="visual" size="0.035 0.025 0.06" pos="0 0 -0.07" type="box" material="joint"/>
                <frame pos="0 0.023 -0.084">
                  <frame pos="0 0 -0.045"/>
                </frame>
                <frame pos="0.025 -0.006 -0.102">
                  <frame pos="0 0 -0.045"/>
                </frame>
                <frame pos="-0.025 -0.006 -0.102">
                  <frame pos="0 0 -0.045"/>
                </frame>
              </frame>
            </frame>
          </frame>
        </frame>
        <frame pos="0 0.24 0.33" quat="0.999662 0 -0.0259971 0">
          <geom class="visual" size="0.06" material="joint"/>
          <frame quat="0.99639 0.0848977 0 0">
            <geom class="visual" size="0.05 0.115017" pos="0.002 0 -0.155" quat="0.999962 0 -0.00869467 0" type="capsule"/>
            <frame pos="0.004 0 -0.305" quat="0.965874 0 -0.259013 0">
              <geom class="visual" size="0.045" material="joint"/>
              <geom class="visual" size="0.04 0.0850235" pos="-0.002 0 -0.115" quat="0.999931 0 0.0117623 0" type="capsule" material="accent"/>
              <frame pos="-0.004 0 -0.239">
                <geom class="visual" size="0.035 0.025 0.06" pos="0 0 -0.07" type="box" material="joint"/>
                <frame pos="0 -0.023 -0.084">
                  <frame pos="0 0 -0.045"/>
                </frame>
                <frame pos="0.025 0.006 -0.102">
                  <frame pos="0 0 -0.045"/>
                </frame>
                <frame pos="-0.025 0.006 -0.102">
                  <frame pos="0 0 -0.045"/>
                </frame>
              </frame>
            </frame>
          </frame>
        </frame>
      </frame>
    </body>
  </worldbody>

  <actuator>
    <general name="R_HIP_P" joint="R_HIP_P" gainprm="200" biasprm="0 -200 -20"/>
    <general name="R_HIP_R" joint="R_HIP_R" gainprm="200" biasprm="0 -200 -20"/>
    <general name="R_HIP_Y" joint="R_HIP_Y" gainprm="200" biasprm="0 -200 -20"/>
    <general name="R_KNEE" joint="R_KNEE" gainprm="250" biasprm="0 -250 -25"/>
    <general name="R_ANKLE_R" joint="R_ANKLE_R" gainprm="80" biasprm="0 -80 -8"/>
    <general name="R_ANKLE_P" joint="R_ANKLE_P" gainprm="80" biasprm="0 -80 -8"/>
    <general name="L_HIP_P" joint="L_HIP_P" gainprm="200" biasprm="0 -200 -20"/>
    <general name="L_HIP_R" joint="L_HIP_R" gainprm="200" biasprm="0 -200 -20"/>
    <general name="L_HIP_Y" joint="L_HIP_Y" gainprm="200" biasprm="0 -200 -20"/>
    <general name="L_KNEE" joint="L_KNEE" gainprm="250" biasprm="0 -250 -25"/>
    <general name="L_ANKLE_R" joint="L_ANKLE_R" gainprm="80" biasprm="0 -80 -8"/>
    <general name="L_ANKLE_P" joint="L_ANKLE_P" gainprm="80" biasprm="0 -80 -8"/>
  </actuator>

  <sensor>
    <framequat objtype="site" objname="imu" name="imu_quat"/>
    <gyro site="imu" name="imu_gyro"/>
    <framepos objtype="site" objname="R_SOLE" name="R_sole_pos"/>
    <framepos objtype="site" objname="L_SOLE" name="L_sole_pos"/>
    <framelinvel objtype="xbody" objname="R_ANKLE_P_S" name="R_ankle_vel"/>
    <framelinvel objtype="xbody" objname="L_ANKLE_P_S" name="L_ankle_vel"/>
    <framepos objtype="site" objname="head" name="head_pos"/>
    <contact geom1="R_FOOT" body2="world" data="found force" reduce="netforce" name="R_foot_grf"/>
    <contact geom1="L_FOOT" body2="world" data="found force" reduce="netforce" name="L_foot_grf"/>
    <contact subtree1="R_HIP_P_S" subtree2="L_HIP_P_S" name="leg_leg"/>
  </sensor>

  <keyframe>
    <key name="half_sitting" qpos="0 0 0.81 1 0 0 0 -0.523599 0 0 0.872665 0 -0.418879 -0.523599 0 0 0.872665 0 -0.418879" ctrl="-0.523599 0 0 0.872665 0 -0.418879 -0.523599 0 0 0.872665 0 -0.418879"/>
  </keyframe>
</mujoco>

<!-- Planar Patrush-like quadruped (Kimura, Fukuoka et al.). See README.md in this folder.
     No floor here: the inside of a terrain file's worldbody element is pasted right after this file's worldbody opening tag. -->
<mujoco model="quadruped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81"/>
  <size memory="4M"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <default>
    <!-- terrain geoms keep the default contype=1 conaffinity=1; robot geoms use contype=2
         conaffinity=1, so the robot collides with the terrain only, never with itself. -->
    <geom contype="1" conaffinity="1" friction="1.2752 0.005 0.0001" solref="0.004 1" solimp="0.9 0.95 0.001"/>
    <default class="robot">
      <geom contype="2" conaffinity="1"/>
      <!-- hip: 0 = leg vertical, positive = leg swung forward (foot toward +x) -->
    <default class="hip">
      <joint type="hinge" axis="0 -1 0" range="-1.2 1.2" damping="0.3775" armature="0.01"/>
    </default>
    <!-- knee: 0 = straight, positive = flexed, the foot moves backward and up (all four legs) -->
    <default class="knee">
      <joint type="hinge" axis="0 1 0" range="-0.05 1.8" damping="0.02" armature="0.003"/>
    </default>
    <default class="limb">
      <geom type="capsule" contype="0" conaffinity="0" density="0" rgba="0.6 0.6 0.7 1"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.0184" density="0" rgba="0.15 0.15 0.15 1"/>
    </default>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <body name="torso" childclass="robot" pos="0 0 0.2811">
      <camera name="side" pos="0 -1.6 0.1" xyaxes="1 0 0 0 0 1" mode="trackcom"/>
      <joint name="root_x" type="slide" axis="1 0 0" damping="0"/>
      <joint name="root_z" type="slide" axis="0 0 1" damping="0"/>
      <joint name="root_pitch" type="hinge" axis="0 1 0" damping="0"/>
      <inertial pos="0 0 0" mass="3.7044" diaginertia="0.03 0.0417 0.06"/>
      <geom name="torso" type="box" size="0.18 0.10 0.03" density="0" rgba="0.8 0.5 0.2 1"/>
      <site name="torso" pos="0 0 0" size="0.01"/>
      <body name="LF_thigh" pos="0.15 0.12 0">
        <joint name="LF_hip" class="hip"/>
        <inertial pos="0 0 -0.065" mass="0.25" diaginertia="3.521e-04 3.521e-04 2e-5"/>
        <geom name="LF_thigh" class="limb" fromto="0 0 0 0 0 -0.13" size="0.015"/>
        <body name="LF_shank" pos="0 0 -0.13">
          <joint name="LF_knee" class="knee"/>
          <inertial pos="0 0 -0.065" mass="0.1" diaginertia="1.408e-04 1.408e-04 1e-5"/>
          <geom name="LF_shank" class="limb" fromto="0 0 0 0 0 -0.13" size="0.011"/>
          <body name="LF_foot" pos="0 0 -0.13">
            <inertial pos="0 0 0" mass="0.05" diaginertia="5e-6 5e-6 5e-6"/>
            <geom name="LF" class="foot"/>
            <site name="LF_touch" type="sphere" size="0.024" rgba="0 1 0 0.2"/>
            <site name="LF_force" type="sphere" size="0.004" rgba="1 0 0 1"/>
          </body>
        </body>
      </body>
      <body name="RF_thigh" pos="0.15 -0.12 0">
        <joint name="RF_hip" class="hip"/>
        <inertial pos="0 0 -0.065" mass="0.25" diaginertia="3.521e-04 3.521e-04 2e-5"/>
        <geom name="RF_thigh" class="limb" fromto="0 0 0 0 0 -0.13" size="0.015"/>
        <body name="RF_shank" pos="0 0 -0.13">
          <joint name="RF_knee" class="knee"/>
          <inertial pos="0 0 -0.065" mass="0.1" diaginertia="1.408e-04 1.408e-04 1e-5"/>
          <geom name="RF_shank" class="limb" fromto="0 0 0 0 0 -0.13" size="0.011"/>
          <body name="RF_foot" pos="0 0 -0.13">
            <inertial pos="0 0 0" mass="0.05" diaginertia="5e-6 5e-6 5e-6"/>
            <geom name="RF" class="foot"/>
            <site name="RF_touch" type="sphere" size="0.024" rgba="0 1 0 0.2"/>
            <site name="RF_force" type="sphere" size="0.004" rgba="1 0 0 1"/>
          </body>
        </body>
      </body>
      <body name="LH_thigh" pos="-0.15 0.12 0">
        <joint name="LH_hip" class="hip"/>
        <inertial pos="0 0 -0.065" mass="0.25" diaginertia="3.521e-04 3.521e-04 2e-5"/>
        <geom name="LH_thigh" class="limb" fromto="0 0 0 0 0 -0.13" size="0.015"/>
        <body name="LH_shank" pos="0 0 -0.13">
          <joint name="LH_knee" class="knee"/>
          <inertial pos="0 0 -0.065" mass="0.1" diaginertia="1.408e-04 1.408e-04 1e-5"/>
          <geom name="LH_shank" class="limb" fromto="0 0 0 0 0 -0.13" size="0.011"/>
          <body name="LH_foot" pos="0 0 -0.13">
            <inertial pos="0 0 0" mass="0.05" diaginertia="5e-6 5e-6 5e-6"/>
            <geom name="LH" class="foot"/>
            <site name="LH_touch" type="sphere" size="0.024" rgba="0 1 0 0.2"/>
            <site name="LH_force" type="sphere" size="0.004" rgba="1 0 0 1"/>
          </body>
        </body>
      </body>
      <body name="RH_thigh" pos="-0.15 -0.12 0">
        <joint name="RH_hip" class="hip"/>
        <inertial pos="0 0 -0.065" mass="0.25" diaginertia="3.521e-04 3.521e-04 2e-5"/>
        <geom name="RH_thigh" class="limb" fromto="0 0 0 0 0 -0.13" size="0.015"/>
        <body name="RH_shank" pos="0 0 -0.13">
          <joint name="RH_knee" class="knee"/>
          <inertial pos="0 0 -0.065" mass="0.1" diaginertia="1.408e-04 1.408e-04 1e-5"/>
          <geom name="RH_shank" class="limb" fromto="0 0 0 0 0 -0.13" size="0.011"/>
          <body name="RH_foot" pos="0 0 -0.13">
            <inertial pos="0 0 0" mass="0.05" diaginertia="5e-6 5e-6 5e-6"/>
            <geom name="RH" class="foot"/>
            <site name="RH_touch" type="sphere" size="0.024" rgba="0 1 0 0.2"/>
            <site name="RH_force" type="sphere" size="0.004" rgba="1 0 0 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="LF_hip" joint="LF_hip" gear="1" ctrllimited="true" ctrlrange="-5.0 5.0"/>
    <motor name="RF_hip" joint="RF_hip" gear="1" ctrllimited="true" ctrlrange="-5.0 5.0"/>
    <motor name="LH_hip" joint="LH_hip" gear="1" ctrllimited="true" ctrlrange="-5.0 5.0"/>
    <motor name="RH_hip" joint="RH_hip" gear="1" ctrllimited="true" ctrlrange="-5.0 5.0"/>
    <position name="LF_knee" joint="LF_knee" kp="5.0" kv="0.3" ctrllimited="true" ctrlrange="-0.05 1.8" forcelimited="true" forcerange="-6.0 6.0"/>
    <position name="RF_knee" joint="RF_knee" kp="5.0" kv="0.3" ctrllimited="true" ctrlrange="-0.05 1.8" forcelimited="true" forcerange="-6.0 6.0"/>
    <position name="LH_knee" joint="LH_knee" kp="5.0" kv="0.3" ctrllimited="true" ctrlrange="-0.05 1.8" forcelimited="true" forcerange="-6.0 6.0"/>
    <position name="RH_knee" joint="RH_knee" kp="5.0" kv="0.3" ctrllimited="true" ctrlrange="-0.05 1.8" forcelimited="true" forcerange="-6.0 6.0"/>
  </actuator>
  <sensor>
    <touch name="LF_touch" site="LF_touch"/>
    <touch name="RF_touch" site="RF_touch"/>
    <touch name="LH_touch" site="LH_touch"/>
    <touch name="RH_touch" site="RH_touch"/>
    <force name="LF_force" site="LF_force"/>
    <force name="RF_force" site="RF_force"/>
    <force name="LH_force" site="LH_force"/>
    <force name="RH_force" site="RH_force"/>
    <framequat name="torso_quat" objtype="body" objname="torso"/>
    <gyro name="torso_gyro" site="torso"/>
    <accelerometer name="torso_acc" site="torso"/>
    <jointpos name="LF_hip_pos" joint="LF_hip"/>
    <jointpos name="RF_hip_pos" joint="RF_hip"/>
    <jointpos name="LH_hip_pos" joint="LH_hip"/>
    <jointpos name="RH_hip_pos" joint="RH_hip"/>
    <jointvel name="LF_hip_vel" joint="LF_hip"/>
    <jointvel name="RF_hip_vel" joint="RF_hip"/>
    <jointvel name="LH_hip_vel" joint="LH_hip"/>
    <jointvel name="RH_hip_vel" joint="RH_hip"/>
    <jointpos name="LF_knee_pos" joint="LF_knee"/>
    <jointpos name="RF_knee_pos" joint="RF_knee"/>
    <jointpos name="LH_knee_pos" joint="LH_knee"/>
    <jointpos name="RH_knee_pos" joint="RH_knee"/>
  </sensor>
</mujoco>

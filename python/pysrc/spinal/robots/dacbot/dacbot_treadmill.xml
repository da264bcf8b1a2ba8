<!-- DACBOT-like planar biped on a boom (Di Canio et al., SAB 2016; RunBot lineage).
     Generated from the values documented in README.md in this folder.
     No floor here: the inside of a terrain file's worldbody is pasted right after this file's
     worldbody opening tag. Angle convention (README): paper hip angle = 90 + deg(hip_*),
     paper knee angle = 180 + deg(knee_*) (175 deg = straight in the gait profile, 180 = the knee stop). -->
<mujoco model="dacbot">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81"/>
  <size memory="4M"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <default>
    <geom contype="1" conaffinity="1" friction="0.91077 0.005 0.0001" solref="0.004 1" solimp="0.9 0.95 0.001"/>
    <default class="robot">
      <!-- robot geoms: contype=2 conaffinity=1 -> collide with terrain (1/1) and the belt (0/2), never with each other -->
      <geom contype="2" conaffinity="1"/>
      <default class="hip">
        <!-- axis -y: positive = thigh swings forward (paper hip angle up) -->
        <joint type="hinge" axis="0 -1 0" solreflimit="0.001 1" solimplimit="0.999 0.9999 0.0002" range="-0.4214 0.4214" damping="0.0" armature="0.0003" frictionloss="0.02278"/>
      </default>
      <default class="knee">
        <!-- axis -y: positive = extension; 0 = straight (mechanical stop), negative = flexed -->
        <joint type="hinge" axis="0 -1 0" solreflimit="0.001 1" solimplimit="0.999 0.9999 0.0002" range="-1.3963 0.0" damping="0.0" armature="0.0003" frictionloss="0.00611"/>
      </default>
      <default class="limb">
        <geom type="capsule" contype="0" conaffinity="0" density="0" rgba="0.6 0.6 0.7 1"/>
      </default>
      <default class="foot">
        <geom type="capsule" size="0.02" density="0" rgba="0.15 0.15 0.15 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- Treadmill belt: a long box whose top face is flush with z = 0, on a slide joint `belt`
         driven by the velocity actuator `belt` (its command is the belt speed in m/s; 0 = at rest,
         i.e. an ordinary floor). contype=0 conaffinity=2: it touches the robot's geoms (contype=2)
         and never the terrain (contype=conaffinity=1), so it slides freely over a terrain plane. -->
    <body name="belt" pos="0 0 -0.01">
      <joint name="belt" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <inertial pos="0 0 0" mass="20" diaginertia="1 1 1"/>
      <geom name="belt" type="box" size="25 0.15 0.01" contype="0" conaffinity="2" friction="0.91077 0.005 0.0001" rgba="0.2 0.2 0.25 1"/>
    </body>
    <body name="torso" childclass="robot" pos="0 0 0.2600">
      <camera name="side" pos="0 -1.0 0" xyaxes="1 0 0 0 0 1" mode="trackcom"/>
      <joint name="root_x" type="slide" axis="1 0 0" stiffness="60" damping="15" armature="0.4052"/>
      <joint name="root_z" type="slide" axis="0 0 1" damping="2.329" armature="0.4052"/>
      <!-- the boom holds the body's pitch loosely: a torsional spring/damper about y -->
      <joint name="root_pitch" type="hinge" axis="0 1 0" stiffness="1.615" springref="0.0" damping="0.13856" range="-0.6 0.6"/>
      <inertial pos="-0.0121 0 0.03" mass="0.378" diaginertia="6e-4 4e-4 6e-4"/>
      <geom name="torso" type="box" pos="0 0 0.03" size="0.04 0.07 0.03" density="0" rgba="0.8 0.5 0.2 1"/>
      <site name="torso" pos="0 0 0" size="0.01"/>
      <body name="thigh_l" pos="0 0.045 0">
        <joint name="hip_l" class="hip"/>
        <inertial pos="0 0 -0.0480" mass="0.061" diaginertia="7.4725e-05 7.4725e-05 3.0500e-06"/>
        <geom name="thigh_l" class="limb" fromto="0 0 0 0 0 -0.12" size="0.012"/>
        <body name="shank_l" pos="0 0 -0.12">
          <joint name="knee_l" class="knee"/>
          <inertial pos="0 0 -0.0650" mass="0.038" diaginertia="4.6e-05 4.6e-05 1.9e-06"/>
          <geom name="shank_l" class="limb" fromto="0 0 0 0 0 -0.12" size="0.010"/>
          <body name="foot_l" pos="0 0 -0.12">
            <joint name="ankle_l" type="hinge" axis="0 -1 0" range="-0.5 0.5" stiffness="0.9561" damping="0.0877" armature="0.00002" solreflimit="0.001 1"/>
            <inertial pos="0.0150 0 -0.014" mass="0.012" diaginertia="1e-6 6e-6 6e-6"/>
            <geom name="left" type="box" pos="0.0150 0 -0.015" size="0.0400 0.02 0.005" density="0" rgba="0.15 0.15 0.15 1"/>
            <site name="piezo_l" type="box" pos="0.0150 0 -0.015" size="0.0430 0.023 0.008" rgba="0 1 0 0.2"/>
          </body>
        </body>
      </body>
      <body name="thigh_r" pos="0 -0.045 0">
        <joint name="hip_r" class="hip"/>
        <inertial pos="0 0 -0.0480" mass="0.061" diaginertia="7.4725e-05 7.4725e-05 3.0500e-06"/>
        <geom name="thigh_r" class="limb" fromto="0 0 0 0 0 -0.12" size="0.012"/>
        <body name="shank_r" pos="0 0 -0.12">
          <joint name="knee_r" class="knee"/>
          <inertial pos="0 0 -0.0650" mass="0.038" diaginertia="4.6e-05 4.6e-05 1.9e-06"/>
          <geom name="shank_r" class="limb" fromto="0 0 0 0 0 -0.12" size="0.010"/>
          <body name="foot_r" pos="0 0 -0.12">
            <joint name="ankle_r" type="hinge" axis="0 -1 0" range="-0.5 0.5" stiffness="0.9561" damping="0.0877" armature="0.00002" solreflimit="0.001 1"/>
            <inertial pos="0.0150 0 -0.014" mass="0.012" diaginertia="1e-6 6e-6 6e-6"/>
            <geom name="right" type="box" pos="0.0150 0 -0.015" size="0.0400 0.02 0.005" density="0" rgba="0.15 0.15 0.15 1"/>
            <site name="piezo_r" type="box" pos="0.0150 0 -0.015" size="0.0430 0.023 0.008" rgba="0 1 0 0.2"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- DC motors driven by a voltage V (ctrl, volts): force = (kt G / R) V - (kt ke G^2 / R) qdot -->
    <general name="hip_l" joint="hip_l" gainprm="0.8392" biastype="affine" biasprm="0 0 -0.1648" ctrlrange="-12 12" forcerange="-0.86455 0.86455"/>
    <general name="hip_r" joint="hip_r" gainprm="0.8392" biastype="affine" biasprm="0 0 -0.1648" ctrlrange="-12 12" forcerange="-0.86455 0.86455"/>
    <general name="knee_l" joint="knee_l" gainprm="0.9236" biastype="affine" biasprm="0 0 -0.0278" ctrlrange="-12 12" forcerange="-0.96324 0.96324"/>
    <general name="knee_r" joint="knee_r" gainprm="0.9236" biastype="affine" biasprm="0 0 -0.0278" ctrlrange="-12 12" forcerange="-0.96324 0.96324"/>
    <!-- belt speed (m/s): force = kv (ctrl - belt velocity), kv = 2000 N s/m for a 20 kg belt -->
    <velocity name="belt" joint="belt" kv="2000" ctrlrange="-0.5 0.5" forcerange="-200 200"/>
  </actuator>
  <sensor>
    <!-- foot switches: normal force in the site volume, clipped at 1.0 N (cutoff), so the
         binding value = 4095 - (2047/1.0) F gives 4095 in the air and exactly 2048 once loaded by >= 1.0 N -->
    <touch name="piezo_l" site="piezo_l" cutoff="1.0"/>
    <touch name="piezo_r" site="piezo_r" cutoff="1.0"/>
    <framequat name="torso_quat" objtype="site" objname="torso"/>
  </sensor>
</mujoco>

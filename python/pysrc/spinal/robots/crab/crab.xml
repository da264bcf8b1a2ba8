<!-- Crab-like hexapod (Wang, Chen & Han, S1; docs/models.md section 2). See README.md in this folder.
     Geometry (torso frame, joint axes, link lengths, leg mounts, signs) is legs.toml, exactly.
     Torso frame: +x = walking direction (the crab walks sideways), +y = long axis, +z up.
     Odd legs (1, 3, 5) on the leading side (x > 0), even legs on the trailing side (x < 0),
     legs 1-2 front (y > 0), 3-4 middle, 5-6 rear. The even legs' bodies are turned 180 deg about z,
     so every leg's local x points away from the body. Joint zero = leg straight out, horizontal;
     coxa + = yaw about +z, femur + = lifts (axis local -y), tibia + = bends down (axis local +y).
     qpos0 = all joints 0 (legs straight out) with the torso at standing height: started from
     qpos0 the robot drops until the servos bring the legs to stance; keyframe "home" is the
     neutral stance (inverse kinematics of the legs.toml neutral points), feet just touching z = 0.
     No floor here: the inside of a terrain file's worldbody element is pasted right after this file's worldbody opening tag. -->
<mujoco model="crab">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81"/>
  <size memory="4M"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <default>
    <!-- terrain geoms keep the default contype=1 conaffinity=1; robot geoms use contype=2
         conaffinity=1, so the robot collides with the terrain only, never with itself. -->
    <geom contype="1" conaffinity="1" friction="1.2 0.005 0.0001" solref="0.004 1" solimp="0.5 0.95 0.001"/>
    <default class="robot">
      <geom contype="2" conaffinity="1"/>
      <!-- coxa: yaw about +z, 0 = leg straight out (along the leg's local x) -->
      <default class="coxa">
        <joint type="hinge" axis="0 0 1" range="-1 1" damping="0.90" armature="0.002"/>
      </default>
      <!-- femur: axis local -y, 0 = horizontal, positive lifts the knee -->
      <default class="femur">
        <joint type="hinge" axis="0 -1 0" range="-1 1.5" damping="0.90" armature="0.002"/>
      </default>
      <!-- tibia: axis local +y, 0 = in line with the femur, positive bends the foot down -->
      <default class="tibia">
        <joint type="hinge" axis="0 1 0" range="-0.3 2.6" damping="0.90" armature="0.002"/>
      </default>
      <default class="limb">
        <geom type="capsule" contype="0" conaffinity="0" density="0" rgba="0.6 0.6 0.7 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.012" density="0" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="touch">
        <site type="sphere" size="0.015" rgba="0 1 0 0.2"/>
      </default>
      <!-- Servos: Robotis Dynamixel XM430-W350 at 12 V in position mode (README "Actuators"):
           stall torque 4.1 N m, no-load speed 46 rpm (4.82 rad/s). The servo's P controller
           drives the motor's PWM, which saturates at 12.4 deg of error (position P gain 800:
           885 PWM units at 141.6 counts), so kp = 4.1 / 0.2172 rad = 18.9 N m/rad, forcerange =
           the stall torque, no D gain (the control table's default 0). The motor's back-EMF is
           the joints' damping: 4.1 / 4.82 = 0.85 N m s/rad (plus 0.05 of the gearbox), so at
           full PWM the joint cannot turn faster than the no-load speed. -->
      <default class="servo">
        <position kp="18.9" kv="0" forcelimited="true" forcerange="-4.1 4.1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <body name="torso" childclass="robot" pos="0 0 0.092">
      <camera name="track" pos="-0.3 -0.9 0.5" xyaxes="1 -0.3 0 0.15 0.5 0.85" mode="trackcom"/>
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1.4" diaginertia="0.0107917 0.00495833 0.0151667"/>
      <geom name="torso" type="box" size="0.1 0.15 0.025" density="0" rgba="0.8 0.35 0.2 1"/>
      <site name="torso" pos="0 0 0" size="0.01"/>
      <!-- leg1: side +1, mount [0.1, 0.11, 0.0], neutral foot [0.22, 0.16, -0.08] -->
      <body name="leg1_coxa" pos="0.1 0.11 0">
        <joint name="leg1_coxa" class="coxa"/>
        <inertial pos="0.02 0 0" mass="0.06" diaginertia="6.75e-06 1.1375e-05 1.1375e-05"/>
        <geom name="leg1_coxa" class="limb" fromto="0 0 0 0.04 0 0" size="0.012"/>
        <body name="leg1_femur" pos="0.04 0 0">
          <joint name="leg1_femur" class="femur"/>
          <inertial pos="0.04 0 0" mass="0.06" diaginertia="4.32e-06 3.416e-05 3.416e-05"/>
          <geom name="leg1_femur" class="limb" fromto="0 0 0 0.08 0 0" size="0.010"/>
          <body name="leg1_tibia" pos="0.08 0 0">
            <joint name="leg1_tibia" class="tibia"/>
            <inertial pos="0.05 0 0" mass="0.03" diaginertia="9.6e-07 2.548e-05 2.548e-05"/>
            <geom name="leg1_tibia" class="limb" fromto="0 0 0 0.1 0 0" size="0.007"/>
            <body name="leg1_foot" pos="0.1 0 0">
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="leg1" class="foot"/>
              <site name="leg1_touch" class="touch"/>
            </body>
          </body>
        </body>
      </body>
      <!-- leg2: side -1, mount [-0.1, 0.11, 0.0], neutral foot [-0.22, 0.16, -0.08] -->
      <body name="leg2_coxa" pos="-0.1 0.11 0" quat="0 0 0 1">
        <joint name="leg2_coxa" class="coxa"/>
        <inertial pos="0.02 0 0" mass="0.06" diaginertia="6.75e-06 1.1375e-05 1.1375e-05"/>
        <geom name="leg2_coxa" class="limb" fromto="0 0 0 0.04 0 0" size="0.012"/>
        <body name="leg2_femur" pos="0.04 0 0">
          <joint name="leg2_femur" class="femur"/>
          <inertial pos="0.04 0 0" mass="0.06" diaginertia="4.32e-06 3.416e-05 3.416e-05"/>
          <geom name="leg2_femur" class="limb" fromto="0 0 0 0.08 0 0" size="0.010"/>
          <body name="leg2_tibia" pos="0.08 0 0">
            <joint name="leg2_tibia" class="tibia"/>
            <inertial pos="0.05 0 0" mass="0.03" diaginertia="9.6e-07 2.548e-05 2.548e-05"/>
            <geom name="leg2_tibia" class="limb" fromto="0 0 0 0.1 0 0" size="0.007"/>
            <body name="leg2_foot" pos="0.1 0 0">
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="leg2" class="foot"/>
              <site name="leg2_touch" class="touch"/>
            </body>
          </body>
        </body>
      </body>
      <!-- leg3: side +1, mount [0.1, 0.0, 0.0], neutral foot [0.22, 0.0, -0.08] -->
      <body name="leg3_coxa" pos="0.1 0 0">
        <joint name="leg3_coxa" class="coxa"/>
        <inertial pos="0.02 0 0" mass="0.06" diaginertia="6.75e-06 1.1375e-05 1.1375e-05"/>
        <geom name="leg3_coxa" class="limb" fromto="0 0 0 0.04 0 0" size="0.012"/>
        <body name="leg3_femur" pos="0.04 0 0">
          <joint name="leg3_femur" class="femur"/>
          <inertial pos="0.04 0 0" mass="0.06" diaginertia="4.32e-06 3.416e-05 3.416e-05"/>
          <geom name="leg3_femur" class="limb" fromto="0 0 0 0.08 0 0" size="0.010"/>
          <body name="leg3_tibia" pos="0.08 0 0">
            <joint name="leg3_tibia" class="tibia"/>
            <inertial pos="0.05 0 0" mass="0.03" diaginertia="9.6e-07 2.548e-05 2.548e-05"/>
            <geom name="leg3_tibia" class="limb" fromto="0 0 0 0.1 0 0" size="0.007"/>
            <body name="leg3_foot" pos="0.1 0 0">
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="leg3" class="foot"/>
              <site name="leg3_touch" class="touch"/>
            </body>
          </body>
        </body>
      </body>
      <!-- leg4: side -1, mount [-0.1, 0.0, 0.0], neutral foot [-0.22, 0.0, -0.08] -->
      <body name="leg4_coxa" pos="-0.1 0 0" quat="0 0 0 1">
        <joint name="leg4_coxa" class="coxa"/>
        <inertial pos="0.02 0 0" mass="0.06" diaginertia="6.75e-06 1.1375e-05 1.1375e-05"/>
        <geom name="leg4_coxa" class="limb" fromto="0 0 0 0.04 0 0" size="0.012"/>
        <body name="leg4_femur" pos="0.04 0 0">
          <joint name="leg4_femur" class="femur"/>
          <inertial pos="0.04 0 0" mass="0.06" diaginertia="4.32e-06 3.416e-05 3.416e-05"/>
          <geom name="leg4_femur" class="limb" fromto="0 0 0 0.08 0 0" size="0.010"/>
          <body name="leg4_tibia" pos="0.08 0 0">
            <joint name="leg4_tibia" class="tibia"/>
            <inertial pos="0.05 0 0" mass="0.03" diaginertia="9.6e-07 2.548e-05 2.548e-05"/>
            <geom name="leg4_tibia" class="limb" fromto="0 0 0 0.1 0 0" size="0.007"/>
            <body name="leg4_foot" pos="0.1 0 0">
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="leg4" class="foot"/>
              <site name="leg4_touch" class="touch"/>
            </body>
          </body>
        </body>
      </body>
      <!-- leg5: side +1, mount [0.1, -0.11, 0.0], neutral foot [0.22, -0.16, -0.08] -->
      <body name="leg5_coxa" pos="0.1 -0.11 0">
        <joint name="leg5_coxa" class="coxa"/>
        <inertial pos="0.02 0 0" mass="0.06" diaginertia="6.75e-06 1.1375e-05 1.1375e-05"/>
        <geom name="leg5_coxa" class="limb" fromto="0 0 0 0.04 0 0" size="0.012"/>
        <body name="leg5_femur" pos="0.04 0 0">
          <joint name="leg5_femur" class="femur"/>
          <inertial pos="0.04 0 0" mass="0.06" diaginertia="4.32e-06 3.416e-05 3.416e-05"/>
          <geom name="leg5_femur" class="limb" fromto="0 0 0 0.08 0 0" size="0.010"/>
          <body name="leg5_tibia" pos="0.08 0 0">
            <joint name="leg5_tibia" class="tibia"/>
            <inertial pos="0.05 0 0" mass="0.03" diaginertia="9.6e-07 2.548e-05 2.548e-05"/>
            <geom name="leg5_tibia" class="limb" fromto="0 0 0 0.1 0 0" size="0.007"/>
            <body name="leg5_foot" pos="0.1 0 0">
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="leg5" class="foot"/>
              <site name="leg5_touch" class="touch"/>
            </body>
          </body>
        </body>
      </body>
      <!-- leg6: side -1, mount [-0.1, -0.11, 0.0], neutral foot [-0.22, -0.16, -0.08] -->
      <body name="leg6_coxa" pos="-0.1 -0.11 0" quat="0 0 0 1">
        <joint name="leg6_coxa" class="coxa"/>
        <inertial pos="0.02 0 0" mass="0.06" diaginertia="6.75e-06 1.1375e-05 1.1375e-05"/>
        <geom name="leg6_coxa" class="limb" fromto="0 0 0 0.04 0 0" size="0.012"/>
        <body name="leg6_femur" pos="0.04 0 0">
          <joint name="leg6_femur" class="femur"/>
          <inertial pos="0.04 0 0" mass="0.06" diaginertia="4.32e-06 3.416e-05 3.416e-05"/>
          <geom name="leg6_femur" class="limb" fromto="0 0 0 0.08 0 0" size="0.010"/>
          <body name="leg6_tibia" pos="0.08 0 0">
            <joint name="leg6_tibia" class="tibia"/>
            <inertial pos="0.05 0 0" mass="0.03" diaginertia="9.6e-07 2.548e-05 2.548e-05"/>
            <geom name="leg6_tibia" class="limb" fromto="0 0 0 0.1 0 0" size="0.007"/>
            <body name="leg6_foot" pos="0.1 0 0">
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="leg6" class="foot"/>
              <site name="leg6_touch" class="touch"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="leg1_coxa" class="servo" joint="leg1_coxa" ctrlrange="-1 1"/>
    <position name="leg1_femur" class="servo" joint="leg1_femur" ctrlrange="-1 1.5"/>
    <position name="leg1_tibia" class="servo" joint="leg1_tibia" ctrlrange="-0.3 2.6"/>
    <position name="leg2_coxa" class="servo" joint="leg2_coxa" ctrlrange="-1 1"/>
    <position name="leg2_femur" class="servo" joint="leg2_femur" ctrlrange="-1 1.5"/>
    <position name="leg2_tibia" class="servo" joint="leg2_tibia" ctrlrange="-0.3 2.6"/>
    <position name="leg3_coxa" class="servo" joint="leg3_coxa" ctrlrange="-1 1"/>
    <position name="leg3_femur" class="servo" joint="leg3_femur" ctrlrange="-1 1.5"/>
    <position name="leg3_tibia" class="servo" joint="leg3_tibia" ctrlrange="-0.3 2.6"/>
    <position name="leg4_coxa" class="servo" joint="leg4_coxa" ctrlrange="-1 1"/>
    <position name="leg4_femur" class="servo" joint="leg4_femur" ctrlrange="-1 1.5"/>
    <position name="leg4_tibia" class="servo" joint="leg4_tibia" ctrlrange="-0.3 2.6"/>
    <position name="leg5_coxa" class="servo" joint="leg5_coxa" ctrlrange="-1 1"/>
    <position name="leg5_femur" class="servo" joint="leg5_femur" ctrlrange="-1 1.5"/>
    <position name="leg5_tibia" class="servo" joint="leg5_tibia" ctrlrange="-0.3 2.6"/>
    <position name="leg6_coxa" class="servo" joint="leg6_coxa" ctrlrange="-1 1"/>
    <position name="leg6_femur" class="servo" joint="leg6_femur" ctrlrange="-1 1.5"/>
    <position name="leg6_tibia" class="servo" joint="leg6_tibia" ctrlrange="-0.3 2.6"/>
  </actuator>
  <keyframe>
    <!-- neutral stance: joint angles = inverse kinematics of the legs.toml neutral foot points;
         torso at standing height, the foot spheres just touch z = 0 -->
    <key name="home" qpos="0 0 0.092 1 0 0 0 0.394791120 0.242814695 1.689827206 -0.394791120 0.242814695 1.689827206 0.000000000 0.252266361 1.797739363 0.000000000 0.252266361 1.797739363 -0.394791120 0.242814695 1.689827206 0.394791120 0.242814695 1.689827206"
         ctrl="0.394791120 0.242814695 1.689827206 -0.394791120 0.242814695 1.689827206 0.000000000 0.252266361 1.797739363 0.000000000 0.252266361 1.797739363 -0.394791120 0.242814695 1.689827206 0.394791120 0.242814695 1.689827206"/>
  </keyframe>
  <sensor>
    <touch name="leg1_touch" site="leg1_touch"/>
    <touch name="leg2_touch" site="leg2_touch"/>
    <touch name="leg3_touch" site="leg3_touch"/>
    <touch name="leg4_touch" site="leg4_touch"/>
    <touch name="leg5_touch" site="leg5_touch"/>
    <touch name="leg6_touch" site="leg6_touch"/>
    <framequat name="torso_quat" objtype="site" objname="torso"/>
    <gyro name="torso_gyro" site="torso"/>
    <accelerometer name="torso_acc" site="torso"/>
    <jointpos name="leg1_coxa_pos" joint="leg1_coxa"/>
    <jointpos name="leg1_femur_pos" joint="leg1_femur"/>
    <jointpos name="leg1_tibia_pos" joint="leg1_tibia"/>
    <jointpos name="leg2_coxa_pos" joint="leg2_coxa"/>
    <jointpos name="leg2_femur_pos" joint="leg2_femur"/>
    <jointpos name="leg2_tibia_pos" joint="leg2_tibia"/>
    <jointpos name="leg3_coxa_pos" joint="leg3_coxa"/>
    <jointpos name="leg3_femur_pos" joint="leg3_femur"/>
    <jointpos name="leg3_tibia_pos" joint="leg3_tibia"/>
    <jointpos name="leg4_coxa_pos" joint="leg4_coxa"/>
    <jointpos name="leg4_femur_pos" joint="leg4_femur"/>
    <jointpos name="leg4_tibia_pos" joint="leg4_tibia"/>
    <jointpos name="leg5_coxa_pos" joint="leg5_coxa"/>
    <jointpos name="leg5_femur_pos" joint="leg5_femur"/>
    <jointpos name="leg5_tibia_pos" joint="leg5_tibia"/>
    <jointpos name="leg6_coxa_pos" joint="leg6_coxa"/>
    <jointpos name="leg6_femur_pos" joint="leg6_femur"/>
    <jointpos name="leg6_tibia_pos" joint="leg6_tibia"/>
  </sensor>
</mujoco>

<!-- AMOS-WD06-like hexapod (Manoonpong et al., S3; docs/models.md section 4). See README.md in this folder.
     Torso frame: +x = front (the walking direction), +y = left, +z up. Torso box 0.3 x 0.12 x 0.06 m.
     Legs R0, R1, R2 (right, y < 0, front -> hind) and L0, L1, L2 (left, y > 0); mounts at x = +0.12, 0, -0.12,
     |y| = 0.06, z = 0 (torso centre plane). Every body keeps the torso's orientation; the left and right
     legs differ in the signs of their joint axes only, so that every joint's positive direction means the same
     on both sides:
       TC  (thoraco-coxal, yaw, axis torso -+z)   + = the leg swings forward (foot toward +x)
       CTr (coxa-trochanteral, axis -+x in the coxa frame)  + = the leg lifts (femur up)
       FTi (femur-tibia, knee, axis +-x in the femur frame) + = the tibia flexes, the foot moves inward (under the body)
     Links: coxa 0.03 m, femur 0.07 m (both horizontal, outward), tibia 0.1 m straight down to the foot centre;
     foot sphere r 0.012. Joint zero = the standing pose (femur horizontal, tibia vertical, 90 deg knee), and
     the torso body starts at z = 0.112 with the feet just touching z = 0: qpos0 is a stance.
     Total mass 2.60 kg. No floor here: the inside of a terrain file's worldbody element is pasted right
     after this file's worldbody opening tag. -->
<mujoco model="amos">
  <compiler angle="radian" autolimits="true"/>
  <!-- elliptic friction cones with impratio 3: with the soft, chatter-free contact below (solimp 0.5 at zero
       penetration) pyramidal cones let loaded feet creep downhill, and the robot stalls at the foot of a slope -->
  <option timestep="0.0004" integrator="implicitfast" gravity="0 0 -9.81" cone="elliptic" impratio="3"/>
  <size memory="8M"/>
  <visual><global offwidth="1280" offheight="720"/></visual>
  <default>
    <!-- terrain geoms keep the default contype=1 conaffinity=1; robot geoms use contype=2
         conaffinity=1, so the robot collides with the terrain only, never with itself. solimp d_min 0.5
         (impedance at zero penetration) avoids touch chatter of lightly loaded feet, as for robots/crab. -->
    <geom contype="1" conaffinity="1" friction="1.2 0.005 0.0001" solref="0.004 1" solimp="0.5 0.95 0.001"/>
    <default class="robot">
      <geom contype="2" conaffinity="1"/>
      <default class="tc">
        <joint type="hinge" range="-0.8 0.8" damping="0.374" armature="0.002"/>
      </default>
      <default class="ctr">
        <joint type="hinge" range="-0.6 1.2" damping="0.374" armature="0.002"/>
      </default>
      <default class="fti">
        <joint type="hinge" range="-0.8 1.2" damping="0.374" armature="0.002"/>
      </default>
      <!-- coxa and femur capsules are visual only; the tibia collides with the terrain (a shin catches
           on a hole's rim or a wall) -->
      <default class="limb">
        <geom type="capsule" contype="0" conaffinity="0" density="0" rgba="0.6 0.6 0.7 1"/>
      </default>
      <default class="shin">
        <geom type="capsule" density="0" rgba="0.5 0.5 0.6 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.012" density="0" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="touch">
        <site type="sphere" size="0.015" rgba="0 1 0 0.2"/>
      </default>
      <!-- The sole: a small site under the foot centre, so that only contact from below counts
           (a foot pressed against a hole's wall or under a lip is no foothold). robot.toml
           binds the `X_touch` sensors, trap.toml the `X_sole` ones. -->
      <default class="sole">
        <site type="sphere" size="0.008" rgba="0 0 1 0.2"/>
      </default>
      <default class="ir">
        <site type="box" size="0.006 0.006 0.004" rgba="1 0.2 0.2 1"/>
      </default>
      <!-- The servos: an analog hobby servo of the Hitec HS-805BB class (S3: "all leg joints are driven
           by analog servomotors"; its datasheet at 6.0 V: stall torque 24.7 kg cm = 2.42 N m, no-load
           speed 0.14 s per 60 deg = 7.48 rad/s). Torque limit 2.42 N m; the speed limit is the motor's
           back-EMF as joint damping, 2.42 / 7.48 = 0.3235 N m s/rad, plus 0.05 of friction (the joint
           classes' 0.374), so at full torque the joint turns at 7.48 rad/s; kp 27.8 N m/rad = full torque
           at 5 deg of error, a hobby servo's proportional band (chosen). No deadband. `strength`
           (spinal trials) scales the torque limit. amos_ideal.xml keeps the stiff ideal servos. -->
      <default class="servo">
        <position kp="27.8" kv="0" forcelimited="true" forcerange="-2.42 2.42"/>
      </default>
      <!-- The tibia's spring (S3 Supplementary: "each tibia contains a spring compliant element
           to absorb impact force as well as to measure ground contact"): the foot slides up into the
           tibia along its axis, 5 mm of travel from its rest at the lower stop, 10000 N/m (0.85 mm under
           a tripod stance load of 8.5 N), 20 N s/m; chosen, S3 gives no values. -->
      <default class="spring">
        <joint type="slide" axis="0 0 1" range="0 0.005" stiffness="10000" damping="20" armature="0.0005"/>
      </default>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <body name="torso" childclass="robot" pos="0 0 0.112">
      <camera name="track" pos="-0.5 -0.9 0.5" xyaxes="0.87 -0.5 0 0.2 0.35 0.91" mode="trackcom"/>
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1.7" diaginertia="0.00255 0.01326 0.01479"/>
      <geom name="torso" type="box" size="0.15 0.06 0.03" density="0" rgba="0.25 0.45 0.75 1"/>
      <site name="torso" pos="0 0 0" size="0.01"/>
      <!-- the rangefinder ray is the site's +z axis (zaxis), from the site's centre -->
      <!-- rangefinders (MuJoCo rangefinder: distance in m along the ray, -1 when the ray hits nothing):
           ir_fl, ir_fr: forward and 30 deg outward, tilted 5 deg up, so that the floor is never seen while the
           body pitches nose-down by less than 5 deg, and the 15 deg incline of terrain/slope.xml shows only
           from 1.2 m or more; ir_rear: backward, tilted 15 deg up, so that it does not see the floor behind
           while the body climbs a slope (nose up) -->
      <site name="ir_fl" class="ir" pos="0.157 0.055 0.015" zaxis="0.862730 0.498097 0.087156"/>
      <site name="ir_fr" class="ir" pos="0.157 -0.055 0.015" zaxis="0.862730 -0.498097 0.087156"/>
      <site name="ir_rear" class="ir" pos="-0.157 0 0.015" zaxis="-0.965926 0 0.258819"/>
      <!-- R0: right, mount (0.12, -0.06, 0); foot at qpos0 (0.12, -0.16, -0.1) -->
      <body name="R0_coxa" pos="0.12 -0.06 0">
        <joint name="R0_tc" class="tc" axis="0 0 1"/>
        <inertial pos="0 -0.015 0" mass="0.05" diaginertia="5.55e-06 3.6e-06 5.55e-06"/>
        <geom name="R0_coxa" class="limb" fromto="0 0 0 0 -0.03 0" size="0.012"/>
        <body name="R0_femur" pos="0 -0.03 0">
          <joint name="R0_ctr" class="ctr" axis="-1 0 0"/>
          <inertial pos="0 -0.035 0" mass="0.06" diaginertia="2.6e-05 3e-06 2.6e-05"/>
          <geom name="R0_femur" class="limb" fromto="0 0 0 0 -0.07 0" size="0.010"/>
          <body name="R0_tibia" pos="0 -0.07 0">
            <joint name="R0_fti" class="fti" axis="1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.03" diaginertia="2.53675e-05 2.53675e-05 7.35e-07"/>
            <geom name="R0_tibia" class="shin" fromto="0 0 0 0 0 -0.1" size="0.007"/>
            <body name="R0_foot" pos="0 0 -0.1">
              <joint name="R0_spring" class="spring"/>
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="R0" class="foot"/>
              <site name="R0_touch" class="touch"/>
              <site name="R0_sole" class="sole" pos="0 0 -0.010"/>
            </body>
          </body>
        </body>
      </body>
      <!-- R1: right, mount (0, -0.06, 0); foot at qpos0 (0, -0.16, -0.1) -->
      <body name="R1_coxa" pos="0 -0.06 0">
        <joint name="R1_tc" class="tc" axis="0 0 1"/>
        <inertial pos="0 -0.015 0" mass="0.05" diaginertia="5.55e-06 3.6e-06 5.55e-06"/>
        <geom name="R1_coxa" class="limb" fromto="0 0 0 0 -0.03 0" size="0.012"/>
        <body name="R1_femur" pos="0 -0.03 0">
          <joint name="R1_ctr" class="ctr" axis="-1 0 0"/>
          <inertial pos="0 -0.035 0" mass="0.06" diaginertia="2.6e-05 3e-06 2.6e-05"/>
          <geom name="R1_femur" class="limb" fromto="0 0 0 0 -0.07 0" size="0.010"/>
          <body name="R1_tibia" pos="0 -0.07 0">
            <joint name="R1_fti" class="fti" axis="1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.03" diaginertia="2.53675e-05 2.53675e-05 7.35e-07"/>
            <geom name="R1_tibia" class="shin" fromto="0 0 0 0 0 -0.1" size="0.007"/>
            <body name="R1_foot" pos="0 0 -0.1">
              <joint name="R1_spring" class="spring"/>
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="R1" class="foot"/>
              <site name="R1_touch" class="touch"/>
              <site name="R1_sole" class="sole" pos="0 0 -0.010"/>
            </body>
          </body>
        </body>
      </body>
      <!-- R2: right, mount (-0.12, -0.06, 0); foot at qpos0 (-0.12, -0.16, -0.1) -->
      <body name="R2_coxa" pos="-0.12 -0.06 0">
        <joint name="R2_tc" class="tc" axis="0 0 1"/>
        <inertial pos="0 -0.015 0" mass="0.05" diaginertia="5.55e-06 3.6e-06 5.55e-06"/>
        <geom name="R2_coxa" class="limb" fromto="0 0 0 0 -0.03 0" size="0.012"/>
        <body name="R2_femur" pos="0 -0.03 0">
          <joint name="R2_ctr" class="ctr" axis="-1 0 0"/>
          <inertial pos="0 -0.035 0" mass="0.06" diaginertia="2.6e-05 3e-06 2.6e-05"/>
          <geom name="R2_femur" class="limb" fromto="0 0 0 0 -0.07 0" size="0.010"/>
          <body name="R2_tibia" pos="0 -0.07 0">
            <joint name="R2_fti" class="fti" axis="1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.03" diaginertia="2.53675e-05 2.53675e-05 7.35e-07"/>
            <geom name="R2_tibia" class="shin" fromto="0 0 0 0 0 -0.1" size="0.007"/>
            <body name="R2_foot" pos="0 0 -0.1">
              <joint name="R2_spring" class="spring"/>
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="R2" class="foot"/>
              <site name="R2_touch" class="touch"/>
              <site name="R2_sole" class="sole" pos="0 0 -0.010"/>
            </body>
          </body>
        </body>
      </body>
      <!-- L0: left, mount (0.12, 0.06, 0); foot at qpos0 (0.12, 0.16, -0.1) -->
      <body name="L0_coxa" pos="0.12 0.06 0">
        <joint name="L0_tc" class="tc" axis="0 0 -1"/>
        <inertial pos="0 0.015 0" mass="0.05" diaginertia="5.55e-06 3.6e-06 5.55e-06"/>
        <geom name="L0_coxa" class="limb" fromto="0 0 0 0 0.03 0" size="0.012"/>
        <body name="L0_femur" pos="0 0.03 0">
          <joint name="L0_ctr" class="ctr" axis="1 0 0"/>
          <inertial pos="0 0.035 0" mass="0.06" diaginertia="2.6e-05 3e-06 2.6e-05"/>
          <geom name="L0_femur" class="limb" fromto="0 0 0 0 0.07 0" size="0.010"/>
          <body name="L0_tibia" pos="0 0.07 0">
            <joint name="L0_fti" class="fti" axis="-1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.03" diaginertia="2.53675e-05 2.53675e-05 7.35e-07"/>
            <geom name="L0_tibia" class="shin" fromto="0 0 0 0 0 -0.1" size="0.007"/>
            <body name="L0_foot" pos="0 0 -0.1">
              <joint name="L0_spring" class="spring"/>
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="L0" class="foot"/>
              <site name="L0_touch" class="touch"/>
              <site name="L0_sole" class="sole" pos="0 0 -0.010"/>
            </body>
          </body>
        </body>
      </body>
      <!-- L1: left, mount (0, 0.06, 0); foot at qpos0 (0, 0.16, -0.1) -->
      <body name="L1_coxa" pos="0 0.06 0">
        <joint name="L1_tc" class="tc" axis="0 0 -1"/>
        <inertial pos="0 0.015 0" mass="0.05" diaginertia="5.55e-06 3.6e-06 5.55e-06"/>
        <geom name="L1_coxa" class="limb" fromto="0 0 0 0 0.03 0" size="0.012"/>
        <body name="L1_femur" pos="0 0.03 0">
          <joint name="L1_ctr" class="ctr" axis="1 0 0"/>
          <inertial pos="0 0.035 0" mass="0.06" diaginertia="2.6e-05 3e-06 2.6e-05"/>
          <geom name="L1_femur" class="limb" fromto="0 0 0 0 0.07 0" size="0.010"/>
          <body name="L1_tibia" pos="0 0.07 0">
            <joint name="L1_fti" class="fti" axis="-1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.03" diaginertia="2.53675e-05 2.53675e-05 7.35e-07"/>
            <geom name="L1_tibia" class="shin" fromto="0 0 0 0 0 -0.1" size="0.007"/>
            <body name="L1_foot" pos="0 0 -0.1">
              <joint name="L1_spring" class="spring"/>
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="L1" class="foot"/>
              <site name="L1_touch" class="touch"/>
              <site name="L1_sole" class="sole" pos="0 0 -0.010"/>
            </body>
          </body>
        </body>
      </body>
      <!-- L2: left, mount (-0.12, 0.06, 0); foot at qpos0 (-0.12, 0.16, -0.1) -->
      <body name="L2_coxa" pos="-0.12 0.06 0">
        <joint name="L2_tc" class="tc" axis="0 0 -1"/>
        <inertial pos="0 0.015 0" mass="0.05" diaginertia="5.55e-06 3.6e-06 5.55e-06"/>
        <geom name="L2_coxa" class="limb" fromto="0 0 0 0 0.03 0" size="0.012"/>
        <body name="L2_femur" pos="0 0.03 0">
          <joint name="L2_ctr" class="ctr" axis="1 0 0"/>
          <inertial pos="0 0.035 0" mass="0.06" diaginertia="2.6e-05 3e-06 2.6e-05"/>
          <geom name="L2_femur" class="limb" fromto="0 0 0 0 0.07 0" size="0.010"/>
          <body name="L2_tibia" pos="0 0.07 0">
            <joint name="L2_fti" class="fti" axis="-1 0 0"/>
            <inertial pos="0 0 -0.05" mass="0.03" diaginertia="2.53675e-05 2.53675e-05 7.35e-07"/>
            <geom name="L2_tibia" class="shin" fromto="0 0 0 0 0 -0.1" size="0.007"/>
            <body name="L2_foot" pos="0 0 -0.1">
              <joint name="L2_spring" class="spring"/>
              <inertial pos="0 0 0" mass="0.01" diaginertia="5.76e-07 5.76e-07 5.76e-07"/>
              <geom name="L2" class="foot"/>
              <site name="L2_touch" class="touch"/>
              <site name="L2_sole" class="sole" pos="0 0 -0.010"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="R0_tc" class="servo" joint="R0_tc" ctrlrange="-0.8 0.8"/>
    <position name="R0_ctr" class="servo" joint="R0_ctr" ctrlrange="-0.6 1.2"/>
    <position name="R0_fti" class="servo" joint="R0_fti" ctrlrange="-0.8 1.2"/>
    <position name="R1_tc" class="servo" joint="R1_tc" ctrlrange="-0.8 0.8"/>
    <position name="R1_ctr" class="servo" joint="R1_ctr" ctrlrange="-0.6 1.2"/>
    <position name="R1_fti" class="servo" joint="R1_fti" ctrlrange="-0.8 1.2"/>
    <position name="R2_tc" class="servo" joint="R2_tc" ctrlrange="-0.8 0.8"/>
    <position name="R2_ctr" class="servo" joint="R2_ctr" ctrlrange="-0.6 1.2"/>
    <position name="R2_fti" class="servo" joint="R2_fti" ctrlrange="-0.8 1.2"/>
    <position name="L0_tc" class="servo" joint="L0_tc" ctrlrange="-0.8 0.8"/>
    <position name="L0_ctr" class="servo" joint="L0_ctr" ctrlrange="-0.6 1.2"/>
    <position name="L0_fti" class="servo" joint="L0_fti" ctrlrange="-0.8 1.2"/>
    <position name="L1_tc" class="servo" joint="L1_tc" ctrlrange="-0.8 0.8"/>
    <position name="L1_ctr" class="servo" joint="L1_ctr" ctrlrange="-0.6 1.2"/>
    <position name="L1_fti" class="servo" joint="L1_fti" ctrlrange="-0.8 1.2"/>
    <position name="L2_tc" class="servo" joint="L2_tc" ctrlrange="-0.8 0.8"/>
    <position name="L2_ctr" class="servo" joint="L2_ctr" ctrlrange="-0.6 1.2"/>
    <position name="L2_fti" class="servo" joint="L2_fti" ctrlrange="-0.8 1.2"/>
  </actuator>
  <sensor>
    <touch name="R0_touch" site="R0_touch"/>
    <touch name="R1_touch" site="R1_touch"/>
    <touch name="R2_touch" site="R2_touch"/>
    <touch name="L0_touch" site="L0_touch"/>
    <touch name="L1_touch" site="L1_touch"/>
    <touch name="L2_touch" site="L2_touch"/>
    <touch name="R0_sole" site="R0_sole"/>
    <touch name="R1_sole" site="R1_sole"/>
    <touch name="R2_sole" site="R2_sole"/>
    <touch name="L0_sole" site="L0_sole"/>
    <touch name="L1_sole" site="L1_sole"/>
    <touch name="L2_sole" site="L2_sole"/>
    <framequat name="torso_quat" objtype="site" objname="torso"/>
    <gyro name="torso_gyro" site="torso"/>
    <accelerometer name="torso_acc" site="torso"/>
    <rangefinder name="ir_fl" site="ir_fl"/>
    <rangefinder name="ir_fr" site="ir_fr"/>
    <rangefinder name="ir_rear" site="ir_rear"/>
    <jointpos name="R0_tc_pos" joint="R0_tc"/>
    <jointpos name="R0_ctr_pos" joint="R0_ctr"/>
    <jointpos name="R0_fti_pos" joint="R0_fti"/>
    <jointpos name="R1_tc_pos" joint="R1_tc"/>
    <jointpos name="R1_ctr_pos" joint="R1_ctr"/>
    <jointpos name="R1_fti_pos" joint="R1_fti"/>
    <jointpos name="R2_tc_pos" joint="R2_tc"/>
    <jointpos name="R2_ctr_pos" joint="R2_ctr"/>
    <jointpos name="R2_fti_pos" joint="R2_fti"/>
    <jointpos name="L0_tc_pos" joint="L0_tc"/>
    <jointpos name="L0_ctr_pos" joint="L0_ctr"/>
    <jointpos name="L0_fti_pos" joint="L0_fti"/>
    <jointpos name="L1_tc_pos" joint="L1_tc"/>
    <jointpos name="L1_ctr_pos" joint="L1_ctr"/>
    <jointpos name="L1_fti_pos" joint="L1_fti"/>
    <jointpos name="L2_tc_pos" joint="L2_tc"/>
    <jointpos name="L2_ctr_pos" joint="L2_ctr"/>
    <jointpos name="L2_fti_pos" joint="L2_fti"/>
  </sensor>
</mujoco>

<mujoco>
  <!-- ground at z = 0 made of four boxes around one square hole, 6 x 6 cm and 9 cm deep,
       centred at (0.42, 0.23): x 0.390..0.450, y 0.200..0.260; its floor is the plane at z = -0.09.
       That is where the foot of leg L0 (front left) comes down at about 7.5 s of a p = 5 walk from the origin
       (circuits/robots/amos.circuit with the CTr post-processing, robot.toml; README.md): the robot yaws a little
       to the left while the chaos control settles, so L0's footholds drift from y = 0.16 to 0.23 m. To move the
       hole, move the four boxes: ground_back ends and ground_front starts at the hole's x edges, ground_right
       and ground_left fill the strip x0..x1 beside it. -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 -0.09" rgba="0.25 0.3 0.25 1"/>
    <geom name="ground_back" type="box" size="2.6950 5.0000 0.05" pos="-2.3050 0.0000 -0.05" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_front" type="box" size="2.2750 5.0000 0.05" pos="2.7250 0.0000 -0.05" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_right" type="box" size="0.0300 2.6000 0.05" pos="0.4200 -2.4000 -0.05" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_left" type="box" size="0.0300 2.3700 0.05" pos="0.4200 2.6300 -0.05" rgba="0.35 0.45 0.35 1"/>
  </worldbody>
</mujoco>

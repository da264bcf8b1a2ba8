<mujoco>
  <!-- ground at z = 0 with one rectangular hole x 0.42..0.5, y 0.12..0.2, 0.09 m deep (floor plane at z = -0.09); a lip 0.01 m thick over its front part x 0.47..0.5 (top at z = 0) -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 -0.09" rgba="0.25 0.3 0.25 1"/>
    <geom name="ground_back" type="box" size="2.7100 5.0000 0.0500" pos="-2.2900 0.0000 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_front" type="box" size="2.2500 5.0000 0.0500" pos="2.7500 0.0000 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_right" type="box" size="0.0400 2.5600 0.0500" pos="0.4600 -2.4400 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_left" type="box" size="0.0400 2.4000 0.0500" pos="0.4600 2.6000 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="lip" type="box" size="0.0150 0.0400 0.0050" pos="0.4850 0.1600 -0.0050" rgba="0.35 0.45 0.35 1"/>
  </worldbody>
</mujoco>

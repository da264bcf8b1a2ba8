<mujoco>
  <!-- ground at z = 0 made of two boxes with a pit across the path: the gap is 0.12 m wide
       (x 0.40..0.52 m) and its floor (the plane) is 2.5 cm lower, at z = -0.025. The robot walks
       along +x from x = 0; at the start its leading feet are at x = 0.19..0.25 m, so they reach
       the pit edge after about 0.15 m. The pit is wider than the 6 cm stride and narrower than
       the 0.20 m body. -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 -0.025" rgba="0.3 0.35 0.3 1"/>
    <geom name="ground_near" type="box" size="2.7 3 0.05" pos="-2.3 0 -0.05" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_far" type="box" size="5 3 0.05" pos="5.52 0 -0.05" rgba="0.35 0.45 0.35 1"/>
  </worldbody>
</mujoco>

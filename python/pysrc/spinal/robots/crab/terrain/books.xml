<mujoco>
  <!-- flat floor with three "books" (flat boxes of different thickness) scattered across the path.
       The robot walks along +x from x = 0; at the start its leading feet are at x = 0.19..0.25 m
       and its trailing feet at x = -0.25..-0.19 m, the three rows of feet at y = +0.16, 0, -0.16 m.
         book1: 2.0 cm thick, x 0.35..0.56, y  0.06..0.36 -> under the front row (legs 1, then 2)
         book2: 1.5 cm thick, x 0.62..0.80, y -0.34..-0.06 -> under the rear row (legs 5, then 6)
         book3: 2.5 cm thick, x 0.92..1.13, y -0.12..0.12 -> under the middle row (legs 3, then 4) -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
    <geom name="book1" type="box" size="0.105 0.15 0.01" pos="0.455 0.21 0.01" rgba="0.7 0.3 0.3 1"/>
    <geom name="book2" type="box" size="0.09 0.14 0.0075" pos="0.71 -0.2 0.0075" rgba="0.3 0.4 0.7 1"/>
    <geom name="book3" type="box" size="0.105 0.12 0.0125" pos="1.025 0 0.0125" rgba="0.7 0.6 0.2 1"/>
  </worldbody>
</mujoco>

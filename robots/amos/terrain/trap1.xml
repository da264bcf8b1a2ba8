<mujoco>
  <!-- trap1: a hole with a knee-height bar at its front edge (a NEGATIVE result for claim 8, kept for reference).
       Ground at z = 0 (four boxes) around a hole x 0.390..0.470, y 0.150..0.320, 9 cm deep (floor plane z = -0.09);
       bar (box) x 0.470..0.485, y 0.190..0.400, z 0.100..0.115, floating above the hole's front edge.
       Idea: L0's foot (p = 5 walk from the origin, touchdown at x 0.430 y 0.228 at 7.9 s) lands in the hole, and the bar
       catches its tibia (which does not count as touch) on the next swing, so the foot stays over the hole.
       Measured (spinal sim, 40 s): L0 foothold lost 9.8-11.2 s (chaos search on) / 9.5-10.7 s (chaos_search=0), then the
       torso's front-left corner reaches the bar (flagged "fell" at 11.1 / 12.3 s): the robot is held by its torso, not by
       the leg; torso x stays 0.32-0.37 m from 12 s to 40 s in both modes. Neither mode frees it; claim 8 NOT reproduced. -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 -0.0900" rgba="0.25 0.3 0.25 1"/>
    <geom name="ground_back" type="box" size="2.6950 5.0000 0.0500" pos="-2.3050 0.0000 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_front" type="box" size="2.2650 5.0000 0.0500" pos="2.7350 0.0000 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_right" type="box" size="0.0400 2.5750 0.0500" pos="0.4300 -2.4250 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="ground_left" type="box" size="0.0400 2.3400 0.0500" pos="0.4300 2.6600 -0.0500" rgba="0.35 0.45 0.35 1"/>
    <geom name="bar" type="box" size="0.0075 0.1050 0.0075" pos="0.4775 0.2950 0.1075" rgba="0.55 0.4 0.3 1"/>
  </worldbody>
</mujoco>

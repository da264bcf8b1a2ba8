<mujoco>
  <!-- flat with one obstacle 3 cm high and 10 cm deep (x from 0.9 to 1.0 m) -->
  <worldbody>
    <geom name="floor" type="plane" size="50 2 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
    <geom name="step" type="box" size="0.05 1 0.015" pos="0.95 0 0.015" rgba="0.7 0.3 0.3 1"/>
  </worldbody>
</mujoco>

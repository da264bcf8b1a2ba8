<mujoco>
  <!-- flat for 1 m, then a 12 deg up slope (starts at x = 1 m, 12.0 m long, rises 2.495 m, ends at x = 12.738 m), then flat -->
  <worldbody>
    <geom name="floor" type="plane" size="50 2 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
    <geom name="slope" type="box" size="6.0 1 0.05" pos="6.87928 0 1.19856" quat="0.994522 0 -0.104528 0" rgba="0.45 0.4 0.3 1"/>
    <geom name="top" type="box" size="2 1 0.05" pos="14.72777 0 2.44494" rgba="0.45 0.4 0.3 1"/>
  </worldbody>
</mujoco>

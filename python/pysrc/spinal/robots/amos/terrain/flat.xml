<mujoco>
  <!-- flat ground: the floor plane at z = 0 -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
  </worldbody>
</mujoco>

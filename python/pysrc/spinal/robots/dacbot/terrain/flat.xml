<mujoco>
  <!-- flat ground: an infinite plane at z = 0 (size only sets the drawn extent) -->
  <worldbody>
    <geom name="floor" type="plane" size="50 2 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
  </worldbody>
</mujoco>

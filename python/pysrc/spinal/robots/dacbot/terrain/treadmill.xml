<mujoco>
  <!-- treadmill: no collidable ground at all; the robot stands on its own belt (dacbot.xml,
       top face at z = 0). The plane below is drawn only (contype = conaffinity = 0), so nothing
       rubs against the moving belt. Command actuator/belt with the belt speed (m/s). -->
  <worldbody>
    <geom name="floor" type="plane" size="50 2 0.1" pos="0 0 -0.03" contype="0" conaffinity="0" rgba="0.35 0.45 0.35 1"/>
  </worldbody>
</mujoco>

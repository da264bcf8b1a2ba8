<mujoco>
  <!-- flat floor, then an incline rising along +x: from x = 0.4 m (z = 0) a 0.25 m long lead-in at 7.5 deg
       (it softens the concave corner, where the middle legs hang in the air while the front legs are already on
       the incline) up to x = 0.648 m, z = 0.033 m; then 2 m at 15 deg up to x = 2.580 m, z = 0.550 m,
       where a level plateau continues to x = 5 m. All 2 m wide (y -1..1). -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
    <geom name="ramp_lead" type="box" size="0.125 1 0.05" pos="0.53046 0 -0.03326" quat="0.997859 0 -0.065403 0" rgba="0.6 0.55 0.45 1"/>
    <geom name="ramp" type="box" size="1 1 0.05" pos="1.62673 0 0.24315" quat="0.991445 0 -0.130526 0" rgba="0.55 0.5 0.4 1"/>
    <geom name="plateau" type="box" size="1.2101 1 0.2751" pos="3.7899 0 0.2751" rgba="0.5 0.45 0.35 1"/>
  </worldbody>
</mujoco>

<mujoco>
  <!-- flat floor with a wall across the path: its near face at x = 1.2 m, 0.3 m tall, 3 m wide
       (y -1.5..1.5), 0.1 m thick. The robot starts at the origin facing +x; its front rangefinders
       (at x = 0.157, 0.126 m high when standing, rays 30 deg outward and 5 deg up) read 1.21 m at the start.
       The rays clear the wall's top only beyond 2 m. -->
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
    <geom name="wall" type="box" size="0.05 1.5 0.15" pos="1.25 0 0.15" rgba="0.7 0.6 0.5 1"/>
  </worldbody>
</mujoco>

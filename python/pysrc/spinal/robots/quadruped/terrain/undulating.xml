<mujoco>
  <!-- gentle bumps: cylinders of radius 1 m across the path, 1.5-2.5 cm high, about 0.4 m wide (edge slope <= 13 deg), every 0.6-0.8 m from x = 0.8 m -->
  <worldbody>
    <geom name="floor" type="plane" size="50 2 0.1" pos="0 0 0" rgba="0.35 0.45 0.35 1"/>
    <geom name="bump0" type="cylinder" size="1.0 1" pos="0.800 0 -0.9800" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump1" type="cylinder" size="1.0 1" pos="1.400 0 -0.9850" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump2" type="cylinder" size="1.0 1" pos="2.100 0 -0.9750" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump3" type="cylinder" size="1.0 1" pos="2.900 0 -0.9820" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump4" type="cylinder" size="1.0 1" pos="3.500 0 -0.9780" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump5" type="cylinder" size="1.0 1" pos="4.200 0 -0.9800" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump6" type="cylinder" size="1.0 1" pos="5.000 0 -0.9850" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump7" type="cylinder" size="1.0 1" pos="5.600 0 -0.9750" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump8" type="cylinder" size="1.0 1" pos="6.300 0 -0.9820" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump9" type="cylinder" size="1.0 1" pos="7.100 0 -0.9780" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump10" type="cylinder" size="1.0 1" pos="7.700 0 -0.9800" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump11" type="cylinder" size="1.0 1" pos="8.400 0 -0.9850" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump12" type="cylinder" size="1.0 1" pos="9.200 0 -0.9750" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump13" type="cylinder" size="1.0 1" pos="9.800 0 -0.9820" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump14" type="cylinder" size="1.0 1" pos="10.500 0 -0.9780" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump15" type="cylinder" size="1.0 1" pos="11.300 0 -0.9800" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump16" type="cylinder" size="1.0 1" pos="11.900 0 -0.9850" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump17" type="cylinder" size="1.0 1" pos="12.600 0 -0.9750" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump18" type="cylinder" size="1.0 1" pos="13.400 0 -0.9820" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
    <geom name="bump19" type="cylinder" size="1.0 1" pos="14.000 0 -0.9780" quat="0.707107 0.707107 0 0" rgba="0.4 0.5 0.35 1"/>
  </worldbody>
</mujoco>

<?xml version="1.0"?>
<robot name="puck">
  <link name="base">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="puck3.iv" scale="1 1 1"/></geometry>
    </collision>
  </link>
</robot>

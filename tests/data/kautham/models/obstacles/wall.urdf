<?xml version="1.0"?>
<robot name="wall">
  <link name="base">
    <collision>
      <geometry><mesh filename="wall.iv"/></geometry>
    </collision>
  </link>
</robot>

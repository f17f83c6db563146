<?xml version="1.0"?>
<robot name="tall_wall">
  <link name="base">
    <collision>
      <geometry><mesh filename="tall_wall.iv"/></geometry>
    </collision>
  </link>
</robot>

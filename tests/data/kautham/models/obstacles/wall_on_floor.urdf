<?xml version="1.0"?>
<robot name="wall_on_floor">
  <link name="base">
    <collision>
      <geometry><mesh filename="wall_on_floor.iv"/></geometry>
    </collision>
  </link>
</robot>

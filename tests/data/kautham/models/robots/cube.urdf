<?xml version="1.0"?>
<!-- Named puck so that the problems' controls (puck/X, puck/Y) drive it. -->
<robot name="puck">
  <link name="base">
    <collision>
      <geometry><mesh filename="cube.iv"/></geometry>
    </collision>
  </link>
</robot>

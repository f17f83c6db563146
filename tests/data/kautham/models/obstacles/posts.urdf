<?xml version="1.0"?>
<!-- Two links on a fixed joint: a cylinder post (URDF primitive) and a block read through assimp (PLY). -->
<robot name="posts">
  <link name="post">
    <collision>
      <origin xyz="0.2 0.8 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="block">
    <collision>
      <geometry><mesh filename="block.ply" scale="0.1 0.1 0.1"/></geometry>
    </collision>
  </link>
  <joint name="bolted" type="fixed">
    <parent link="post"/>
    <child link="block"/>
    <origin xyz="0.75 0.4 -0.05"/>
  </joint>
</robot>

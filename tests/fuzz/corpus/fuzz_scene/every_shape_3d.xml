<scene name="shapes" dim="3">
  <bounds min="-1 -1 0" max="1 1 2"/>
  <robot name="r">
    <box size="0.1 0.1 0.1" xyz="0 0 0.05" rpy="0 0 0.1"/>
    <sphere radius="0.02" xyz="0.05 0 0"/>
  </robot>
  <obstacle name="a" xyz="0.5 0.5 1" rpy="0.1 0.2 0.3">
    <cylinder radius="0.1" length="+0.5" xyz="0 0 -0.25"/>
    <sphere radius="1e-3"/>
  </obstacle>
  <obstacle name="plate" xyz="0 0 0.5">
    <mesh file="plate_with_hole.stl" scale="0.5" rpy="0 0 1.5707963"/>
  </obstacle>
  <query init="-0.5 -0.5 0.2" goal="0.5 -0.5 1.8"/>
  <planner max-depth="5" min-depth="1" obstacle-depth="4" samples-per-cell="16" delta-obstacle="0.5"
           delta-acceptance="0.9" hf-method="gauss-seidel" max-cells="100000"/>
</scene>

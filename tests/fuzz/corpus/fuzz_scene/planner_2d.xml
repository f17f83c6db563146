<?xml version="1.0"?>
<!-- every planner attribute in 2-D -->
<scene name="p" dim="2">
  <bounds min="0 0" max="2 1" z="0.25"/>
  <robot><cylinder radius="0.02" length="0.05"/></robot>
  <obstacle name="w" xyz="1 0.5 0.25"><box size="0.1 0.6 0.1"/></obstacle>
  <query init="0.1 0.1" goal="1.9 0.9"/>
  <planner max-depth="12" min-depth="0" obstacle-depth="1" samples-per-cell="4096" delta-obstacle="0"
           delta-acceptance="1" hf-method="log-gauss-seidel" max-cells="1e9"/>
</scene>

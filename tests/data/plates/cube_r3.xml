<!--
  cube_r3: a plate of four boxes (z 0.46..0.54) round a square hole, init below, goal above:
  a 0.06 m cube (R3) through a 0.08 m hole centred at (0.51, 0.49): 20 mm to spare.
  Not shipped: a passage a few millimetres wider than the robot in 3-D, as a new user might write
  one (docs/results.md, Generated plates).
-->
<scene name="cube_r3" space="R3">
  <bounds min="0 0 0" max="1 1 1"/>
  <robot name="r">
    <box size="0.06 0.06 0.06"/>
  </robot>
  <obstacle name="w"><box size="0.67 1.4 0.08" xyz="0.135 0.5 0.5"/></obstacle>
  <obstacle name="e"><box size="0.65 1.4 0.08" xyz="0.875 0.5 0.5"/></obstacle>
  <obstacle name="s"><box size="0.08 0.65 0.08" xyz="0.51 0.125 0.5"/></obstacle>
  <obstacle name="n"><box size="0.08 0.67 0.08" xyz="0.51 0.865 0.5"/></obstacle>
  <query init="0.3 0.35 0.2" goal="0.65 0.7 0.8"/>
  <planner max-depth="6"/>
</scene>

<!--
  peg_off: a plate of four boxes (z 0.46..0.54) round a square hole, init below, goal above:
  peg_se3's peg through a 0.1 m hole off the grid's symmetry, centred at (0.437, 0.523).
  Not shipped: a passage a few millimetres wider than the robot in 3-D, as a new user might write
  one (docs/results.md, Generated plates).
-->
<scene name="peg_off" space="SE3">
  <bounds min="0 0 0" max="1 1 1"/>
  <robot name="r">
    <box size="0.3 0.06 0.06"/>
  </robot>
  <obstacle name="w"><box size="0.587 1.4 0.08" xyz="0.0935 0.5 0.5"/></obstacle>
  <obstacle name="e"><box size="0.713 1.4 0.08" xyz="0.8435 0.5 0.5"/></obstacle>
  <obstacle name="s"><box size="0.1 0.673 0.08" xyz="0.437 0.1365 0.5"/></obstacle>
  <obstacle name="n"><box size="0.1 0.627 0.08" xyz="0.437 0.8865 0.5"/></obstacle>
  <query init="0.3 0.35 0.2 0 1.570796 0" goal="0.65 0.7 0.8 0 1.570796 0"/>
  <planner max-depth="6"/>
</scene>

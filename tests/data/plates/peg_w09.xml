<!--
  peg_w09: a plate of four boxes (z 0.46..0.54) round a square hole, init below, goal above:
  peg_se3's peg (0.3 x 0.06 x 0.06 m, upright) through a 0.09 m square hole: 30 mm to spare; depth 7.
  Not shipped: a passage a few millimetres wider than the robot in 3-D, as a new user might write
  one (docs/results.md, Generated plates).
-->
<scene name="peg_w09" space="SE3">
  <bounds min="0 0 0" max="1 1 1"/>
  <robot name="r">
    <box size="0.3 0.06 0.06"/>
  </robot>
  <obstacle name="w"><box size="0.655 1.4 0.08" xyz="0.1275 0.5 0.5"/></obstacle>
  <obstacle name="e"><box size="0.655 1.4 0.08" xyz="0.8725 0.5 0.5"/></obstacle>
  <obstacle name="s"><box size="0.09 0.655 0.08" xyz="0.5 0.1275 0.5"/></obstacle>
  <obstacle name="n"><box size="0.09 0.655 0.08" xyz="0.5 0.8725 0.5"/></obstacle>
  <query init="0.3 0.35 0.2 0 1.570796 0" goal="0.65 0.7 0.8 0 1.570796 0"/>
  <planner max-depth="7"/>
</scene>

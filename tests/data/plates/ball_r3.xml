<!--
  ball_r3: a plate of four boxes (z 0.46..0.54) round a square hole, init below, goal above:
  a sphere of radius 0.035 (R3) through a 0.085 m hole centred at (0.47, 0.53): 15 mm to spare; depth 7.
  Not shipped: a passage a few millimetres wider than the robot in 3-D, as a new user might write
  one (docs/results.md, Generated plates).
-->
<scene name="ball_r3" space="R3">
  <bounds min="0 0 0" max="1 1 1"/>
  <robot name="r">
    <sphere radius="0.035"/>
  </robot>
  <obstacle name="w"><box size="0.6275 1.4 0.08" xyz="0.11375 0.5 0.5"/></obstacle>
  <obstacle name="e"><box size="0.6875 1.4 0.08" xyz="0.85625 0.5 0.5"/></obstacle>
  <obstacle name="s"><box size="0.085 0.6875 0.08" xyz="0.47 0.14375 0.5"/></obstacle>
  <obstacle name="n"><box size="0.085 0.6275 0.08" xyz="0.47 0.88625 0.5"/></obstacle>
  <query init="0.3 0.35 0.2" goal="0.65 0.7 0.8"/>
  <planner max-depth="7"/>
</scene>

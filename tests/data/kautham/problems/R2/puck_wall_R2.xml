<?xml version="1.0"?>
<!-- Written for Ariadne's tests in Kautham's format: a puck goes round a wall's top end. -->
<Problem name="puck_wall_R2">
  <Robot robot="robots/puck.urdf" scale="1.0">
    <Limits name="X" min="0.0" max="1.0"/>
    <Limits name="Y" min="0.0" max="1.0"/>
    <Home TH="0.0" WZ="1.0" WY="0.0" WX="0.0" Z="0.02" Y="0.0" X="0.0"/>
  </Robot>
  <Obstacle obstacle="obstacles/wall.urdf" scale="1.0">
    <Home TH="0.0" WZ="1.0" WY="0.0" WX="0.0" Z="0.0" Y="0.0" X="0.0"/>
  </Obstacle>
  <Obstacle obstacle="obstacles/posts.urdf" scale="1.0">
    <Home TH="0.0" WZ="1.0" WY="0.0" WX="0.0" Z="0.0" Y="0.0" X="0.0"/>
  </Obstacle>
  <Controls robot="controls/puck_R2.cntr"/>
  <Planner>
    <Parameters>
      <Name>HFPlanner</Name>
      <Parameter name="_Discr. Steps 0">40</Parameter>
    </Parameters>
    <Queries>
      <Query>
        <Init>0.2 0.2</Init>
        <Goal>0.8 0.2</Goal>
      </Query>
    </Queries>
  </Planner>
</Problem>

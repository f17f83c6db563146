<?xml version="1.0"?>
<!-- Written for Ariadne's tests in Kautham's format: the same wall in R^3, the robot's model
     found only through --models (extra/robots). -->
<Problem name="puck_wall_R3">
  <Robot robot="robots/puck3.urdf">
    <Limits name="X" min="0.0" max="1.0"/>
    <Limits name="Y" min="0.0" max="1.0"/>
    <Limits name="Z" min="0.0" max="0.4"/>
  </Robot>
  <Obstacle obstacle="obstacles/wall.urdf"/>
  <Controls robot="controls/puck_R3.cntr"/>
  <Planner>
    <Queries>
      <Query>
        <Init>0.2 0.9 0.5</Init>
        <Goal>0.8 0.9 0.5</Goal>
      </Query>
    </Queries>
  </Planner>
</Problem>

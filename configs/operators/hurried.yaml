# A hurried operator: the default steering speed, no aversion to walls and a thin margin, so the
# route grazes corners. The contact tests use it to be sure the hand meets the walls.
margin: 0.1
wall_aversion: 0.0

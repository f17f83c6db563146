# A careful operator: steers at half the default speed (steering_tau 0.2 s instead of 0.1 s) and
# keeps off walls where the way allows (wall_aversion 1). Any field of OperatorParams may be set;
# docs/experiment.md lists them. Used by the split-system tests, where the run is in real time.
steering_tau: 0.2
wall_aversion: 1.0

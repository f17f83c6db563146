grid_2d: 1e300
grid_3d: .nan

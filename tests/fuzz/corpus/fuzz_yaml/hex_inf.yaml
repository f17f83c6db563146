grid_2d: 0x40
noise_tau: .inf

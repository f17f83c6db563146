grid_2d: 64.9
window_ahead: 4.0
max_sessions: +12

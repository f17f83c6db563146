window_ahead: 8
[1]: 2

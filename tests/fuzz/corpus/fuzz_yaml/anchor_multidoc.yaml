base: &b 0.2
steering_tau: *b
---
lead: 1

window_ahead: 8
resend_ms: 30
window_ahead: 4

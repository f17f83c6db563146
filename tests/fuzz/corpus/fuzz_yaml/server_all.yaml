# every server setting
window_ahead: 16
window_refresh: 4
resend_ms: 60.5
session_timeout_s: 10
max_sessions: 64
update_period_us: 4000

{window_ahead: 8, window_refresh: 2, resend_ms: 1e2}

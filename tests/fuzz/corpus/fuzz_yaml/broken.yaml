window_ahead: 8
  resend_ms: [

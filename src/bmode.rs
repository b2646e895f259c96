//! B-mode-like ultrasound images of a simulated probe (§6.2, beyond the text).

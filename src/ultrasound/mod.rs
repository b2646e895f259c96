//! Simulated 2D ultrasound measurements of a 3D model (§4.3.5).

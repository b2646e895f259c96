//! Nonlinear quasi-static finite elements for muscle and aponeurosis (§4.3.3), FEBio-compatible.

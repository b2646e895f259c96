//! Fascicle curvature (Equation 8, §6.2.1): a polynomial fit to a 3D fascicle and its Frenet-Serret
//! curvature.

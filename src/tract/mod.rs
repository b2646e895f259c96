//! Tractography: streamlines of the fibre field (§3.3.3, §4.3.2), integrated with an adaptive
//! Runge-Kutta scheme until they meet a labelled surface.

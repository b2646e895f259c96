//! The fibre field: a Laplace potential solved by P1 finite elements (the "Laplacian CFD" of
//! §3.3.3 and §4.3.2), and the fibre direction −∇φ/|∇φ|.

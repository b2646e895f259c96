"""Writes the meshio reference files of tests/own_muscle.rs (run: pip install meshio==5.3.5;
python3 make.py from this folder). meshio is the reference writer of the VTK XML layout here:

- pennate_slab.vtu: examples/data/pennate_slab.msh (Gmsh 4.1, 768 HEX8, physical surfaces
  deep_aponeurosis = 1 and superficial_aponeurosis = 2) converted by meshio with its defaults
  (inline binary, zlib-compressed, UInt32 headers);
- two_tets_u64.vtu: two tetrahedra and a labelled triangle, uncompressed inline binary with
  UInt64 headers, Float32 points and a point data 'displacement' (0, 0, 0.1 z);
- two_tets_51.vtk, two_tets_42.vtk: the same in float64 as ASCII legacy VTK, versions 5.1
  (meshio's default) and 4.2.
"""
import meshio
import numpy as np

slab = meshio.read("../../../examples/data/pennate_slab.msh")
meshio.write("pennate_slab.vtu", slab)

points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], dtype=np.float32)
cells = [("tetra", np.array([[0, 1, 2, 3], [1, 2, 3, 4]])), ("triangle", np.array([[0, 1, 2]]))]
two = meshio.Mesh(
    points,
    cells,
    point_data={"displacement": np.column_stack([0 * points[:, 0], 0 * points[:, 0], 0.1 * points[:, 2]])},
    cell_data={"gmsh:physical": [np.array([7, 7]), np.array([3])]},
)
meshio.write("two_tets_u64.vtu", two, compression=None, header_type="UInt64")
points64 = points.astype(np.float64)
legacy = meshio.Mesh(
    points64,
    cells,
    point_data={"displacement": np.column_stack([0 * points64[:, 0], 0 * points64[:, 0], 0.1 * points64[:, 2]])},
    cell_data={"gmsh:physical": [np.array([7, 7]), np.array([3])]},
)
meshio.vtk.write("two_tets_51.vtk", legacy, binary=False)
meshio.vtk.write("two_tets_42.vtk", legacy, binary=False, fmt_version="4.2")

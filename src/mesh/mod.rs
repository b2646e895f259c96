//! Meshes of the muscle solids: structured, mapped hexahedral grids and their tetrahedral split,
//! with region and boundary-face labels, volumes and point location.

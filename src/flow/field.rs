//! The fibre direction field `d = −∇φ/|∇φ|` of a solved potential (§3.3.3, §4.3.2: fibres run
//! down the potential, from origin, φ = 1, to insertion, φ = 0), made continuous for streamlines.
//!
//! P1 gradients are constant per tetrahedron ([`FibreField::element_directions`], the per-element
//! fibre map that finite-element models use). For tractography they are recovered at the nodes as
//! the volume-weighted mean of the gradients of the tetrahedra around each node,
//! `gₙ = Σₑ Vₑ ∇φₑ / Σₑ Vₑ`, normalised `dₙ = −gₙ/|gₙ|`, and interpolated linearly inside each
//! tetrahedron with its barycentric coordinates, `d(x) = N(Σᵢ λᵢ(x) dᵢ)` with `N` the
//! normalisation. Nodes on either side of a slit belong to different tetrahedra, so the recovered
//! field does not leak through flow guides. The potential itself is interpolated linearly.
//!
//! Optionally ([`FibreField::with_walls`]) the recovered directions at nodes on zero-flux faces
//! (every boundary face whose label is not a Dirichlet label: the slip walls and the slit walls)
//! are made tangent to those faces, as the slip condition `u·n = 0` demands of the continuous flow:
//! the area-weighted wall normals at the node are orthonormalised (a normal joins the basis when
//! more than 0.3 of it lies outside the span of those before, so a smoothly curved wall counts as
//! one plane and an edge between two walls as two), and their components are removed,
//! `dₙ ← N(dₙ − Σ_b (dₙ·b) b)`; where less than 0.2 of `dₙ` is left the node is a corner that the
//! flow turns around (the direction is singular there) and `dₙ = 0`. Then a streamline can approach a wall but not cross it between
//! nodes; P1 nodal averages otherwise keep an O(h) normal component there, and a streamline that
//! runs along a flow guide may run into it.

use nalgebra::Vector3;

use super::laplace::element_gradients;
use crate::mesh::{Location, PointLocator, RayExit, TetMesh};

/// Below this tangential remainder of a unit nodal direction a wall node is a corner.
const CORNER_REMAINDER: f64 = 0.2;

/// Removes from each nodal direction its components along the wall normals at the node.
fn make_tangent_to_walls(
    mesh: &TetMesh,
    dirichlet_labels: &[u32],
    directions: &mut [Vector3<f64>],
) {
    // Area-weighted normals (doubled area vectors) of the wall faces at each node, in face order.
    let mut normals: Vec<Vec<Vector3<f64>>> = vec![Vec::new(); mesh.nodes.len()];
    for face in mesh
        .faces
        .iter()
        .filter(|f| !dirichlet_labels.contains(&f.label))
    {
        let [a, b, c] = face.nodes.map(|n| mesh.nodes[n]);
        let area_vector = (b - a).cross(&(c - a));
        for &n in &face.nodes {
            normals[n].push(area_vector);
        }
    }
    for (n, wall) in normals.iter().enumerate() {
        let Some(mean) = wall.iter().sum::<Vector3<f64>>().try_normalize(0.0) else {
            continue;
        };
        let mut basis = vec![mean];
        for normal in wall.iter().filter_map(|v| v.try_normalize(0.0)) {
            if basis.len() == 3 {
                break;
            }
            let rest = basis.iter().fold(normal, |r, b| r - r.dot(b) * b);
            if rest.norm() > 0.3 {
                basis.push(rest.normalize());
            }
        }
        let d = basis.iter().fold(directions[n], |d, b| d - d.dot(b) * b);
        // Little left: a corner the flow turns around (singular there); its direction is left zero.
        directions[n] = if d.norm() >= CORNER_REMAINDER {
            d.normalize()
        } else {
            Vector3::zeros()
        };
    }
}

/// A continuous unit fibre field over a tetrahedral mesh (see the module documentation).
#[derive(Debug, Clone)]
pub struct FibreField {
    mesh: TetMesh,
    locator: PointLocator,
    phi: Vec<f64>,
    element_directions: Vec<Vector3<f64>>,
    node_directions: Vec<Vector3<f64>>,
}

impl FibreField {
    /// The field of potential `phi` (one value per node of `mesh`) on `mesh`, which it clones.
    ///
    /// # Panics
    /// If `phi.len() != mesh.nodes.len()` (a programming error: `phi` comes from
    /// [`super::solve_laplace`] on the same mesh).
    pub fn new(mesh: &TetMesh, phi: &[f64]) -> FibreField {
        Self::build(mesh, phi, None)
    }

    /// As [`FibreField::new`], with the nodal directions made tangent to every boundary face whose
    /// label is not in `dirichlet_labels` (see the module documentation).
    ///
    /// # Panics
    /// As [`FibreField::new`].
    pub fn with_walls(mesh: &TetMesh, phi: &[f64], dirichlet_labels: &[u32]) -> FibreField {
        Self::build(mesh, phi, Some(dirichlet_labels))
    }

    fn build(mesh: &TetMesh, phi: &[f64], dirichlet_labels: Option<&[u32]>) -> FibreField {
        assert_eq!(
            phi.len(),
            mesh.nodes.len(),
            "one potential value per mesh node expected"
        );
        let gradients = element_gradients(mesh, phi);
        let element_directions = gradients
            .iter()
            .map(|g| (-g).try_normalize(0.0).unwrap_or_else(Vector3::zeros))
            .collect();
        let mut sum = vec![Vector3::zeros(); mesh.nodes.len()];
        for (t, tet) in mesh.tets.iter().enumerate() {
            let weighted = mesh.tet_volume(t).abs() * gradients[t];
            for &n in tet {
                sum[n] += weighted;
            }
        }
        let mut node_directions: Vec<Vector3<f64>> = sum
            .iter()
            .map(|g| (-g).try_normalize(0.0).unwrap_or_else(Vector3::zeros))
            .collect();
        if let Some(labels) = dirichlet_labels {
            make_tangent_to_walls(mesh, labels, &mut node_directions);
        }
        FibreField {
            mesh: mesh.clone(),
            locator: PointLocator::new(mesh),
            phi: phi.to_vec(),
            element_directions,
            node_directions,
        }
    }

    /// Per-tetrahedron unit −∇φ (zero where ∇φ = 0).
    pub fn element_directions(&self) -> &[Vector3<f64>] {
        &self.element_directions
    }

    /// Recovered unit directions at the nodes.
    pub fn node_directions(&self) -> &[Vector3<f64>] {
        &self.node_directions
    }

    /// The mesh the field lives on.
    pub fn mesh(&self) -> &TetMesh {
        &self.mesh
    }

    /// Nodal potential values.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// The tetrahedron holding `p` and its barycentric coordinates.
    pub fn locate(&self, p: Vector3<f64>) -> Option<Location> {
        self.locator.locate(p)
    }

    /// As [`FibreField::locate`], walking from tetrahedron `hint` first (faster for nearby points).
    pub fn locate_from(&self, hint: usize, p: Vector3<f64>) -> Option<Location> {
        self.locator.locate_from(hint, p)
    }

    /// The first boundary face met along a ray from `start` in tetrahedron `tet`.
    pub fn ray_exit(
        &self,
        tet: usize,
        start: Vector3<f64>,
        direction: Vector3<f64>,
    ) -> Option<RayExit> {
        self.locator.ray_exit(tet, start, direction)
    }

    /// The unit fibre direction at a located point (`None` where the interpolant vanishes).
    pub fn direction_in(&self, location: &Location) -> Option<Vector3<f64>> {
        let tet = &self.mesh.tets[location.tet];
        let d: Vector3<f64> = (0..4)
            .map(|i| location.barycentric[i] * self.node_directions[tet[i]])
            .sum();
        d.try_normalize(0.0)
    }

    /// The potential at a located point.
    pub fn potential_in(&self, location: &Location) -> f64 {
        let tet = &self.mesh.tets[location.tet];
        (0..4)
            .map(|i| location.barycentric[i] * self.phi[tet[i]])
            .sum()
    }

    /// The unit fibre direction at `p` (`None` outside the mesh or where the field vanishes).
    pub fn direction_at(&self, p: Vector3<f64>) -> Option<Vector3<f64>> {
        self.locate(p).and_then(|l| self.direction_in(&l))
    }

    /// The interpolated potential at `p` (`None` outside the mesh).
    pub fn potential_at(&self, p: Vector3<f64>) -> Option<f64> {
        self.locate(p).map(|l| self.potential_in(&l))
    }
}

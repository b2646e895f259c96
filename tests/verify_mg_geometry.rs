//! Verification of the reconstructed MG solid (src/geometry/mg): Table 4.2 A dimensions met within
//! 2 %, volumes by independent methods, exact volumes of a cuboid special case, injectivity of the
//! map (aponeuroses included), rejection of bad inputs with the key named, and the labelled
//! boundary (closed, each label where it belongs).

use fascicle::geometry::mg::surface::{write_stl_ascii, write_stl_binary};
use fascicle::geometry::mg::{
    MgParams, MgSolid, PartDimensions, Region, Resolution, SurfaceLabel, APO_DEPTH,
};
use fascicle::inputs::Validate;
use nalgebra::Vector3;

/// The reconstruction of Table 4.2 A (the values to go into chapters/ch4_fe_ultrasound/inputs.toml).
const TABLE_4_2A: &str = r#"
length_mm = 314.24
max_width_mm = 85.63
mid_thickness_mm = 27.1
width_profile = [[0.0, 0.22], [0.1, 0.4], [0.25, 0.7], [0.4, 0.95], [0.55, 1.0], [0.7, 0.95], [0.85, 0.7], [1.0, 0.48]]
thickness_profile = [[0.0, 0.05], [0.1, 0.11], [0.25, 0.3], [0.4, 0.948], [0.5, 0.985], [0.6, 1.0], [0.75, 0.44], [0.9, 0.18], [1.0, 0.1]]
posterior_fraction = 0.3
posterior_exponent = 2.5
anterior_exponent = 2.0
edge_thickness_fraction = 0.15
pitch_deg = 6.05

[superficial_aponeurosis]
length_mm = 213.77
max_width_mm = 49.51
thickness_mm = 1.5
width_profile = [[0.0, 0.08], [0.3, 0.32], [0.7, 1.0], [0.9, 0.72], [1.0, 0.45]]

[deep_aponeurosis]
length_mm = 228.90
max_width_mm = 84.65
thickness_mm = 1.5
width_profile = [[0.0, 0.18], [0.25, 0.45], [0.5, 0.78], [0.755, 1.0], [0.9, 0.65], [1.0, 0.22]]
"#;

/// The example in `MgParams`'s documentation is this reconstruction.
#[test]
fn the_documented_example_is_the_reconstruction() {
    let source = include_str!("../src/geometry/mg/params.rs");
    let start = source.find("/// ```toml\n").expect("a TOML example") + 12;
    let end = start + source[start..].find("/// ```\n").expect("its end");
    let example: String = source[start..end]
        .lines()
        .map(|l| l.trim_start_matches("///").trim_start())
        .collect::<Vec<_>>()
        .join("\n");
    let documented: MgParams = toml::from_str(&example).expect("the example parses");
    assert_eq!(documented, params());
}

fn params() -> MgParams {
    fascicle::inputs::parse(std::path::Path::new("inputs.toml"), TABLE_4_2A).expect("valid inputs")
}

fn solid() -> MgSolid {
    MgSolid::new(&params()).expect("a valid solid")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn print_part(name: &str, q: &PartDimensions) {
    println!(
        "{name:12} length {:8.3} mm  max width {:7.3} mm  thickness {:6.3} mm ({:.3}..{:.3})  \
         volume {:9.1} mm³ (surface {:9.1})",
        q.length_mm,
        q.max_width_mm,
        q.thickness_mm,
        q.thickness_range_mm.0,
        q.thickness_range_mm.1,
        q.volume_mm3,
        q.volume_surface_mm3
    );
}

#[test]
fn table_4_2a_dimensions_are_met_within_two_percent() {
    let d = solid().dimensions();
    for (name, q) in [
        ("muscle", &d.muscle),
        ("superficial", &d.superficial),
        ("deep", &d.deep),
    ] {
        print_part(name, q);
    }
    // (measured, published) pairs, Table 4.2 A; volumes in mm³.
    let checks = [
        ("muscle length", d.muscle.length_mm, 314.24),
        ("muscle max width", d.muscle.max_width_mm, 85.63),
        ("muscle mid-length thickness", d.muscle.thickness_mm, 27.1),
        ("muscle volume", d.muscle.volume_mm3, 240_220.0),
        ("superficial length", d.superficial.length_mm, 213.77),
        ("superficial max width", d.superficial.max_width_mm, 49.51),
        ("superficial thickness", d.superficial.thickness_mm, 1.5),
        ("superficial volume", d.superficial.volume_mm3, 9_110.0),
        ("deep length", d.deep.length_mm, 228.90),
        ("deep max width", d.deep.max_width_mm, 84.65),
        ("deep thickness", d.deep.thickness_mm, 1.5),
        ("deep volume", d.deep.volume_mm3, 19_700.0),
    ];
    for (what, got, published) in checks {
        let e = rel(got, published);
        println!(
            "{what:28} {got:12.3} vs {published:10.2}: {:+.3} %",
            100.0 * (got - published) / published
        );
        assert!(
            e < 0.02,
            "{what}: {got} vs {published} ({:.2} %)",
            100.0 * e
        );
    }
    // "1.5 mm (uniform)": the same thickness over the whole footprint.
    for q in [&d.superficial, &d.deep] {
        assert!(
            (q.thickness_range_mm.0 - 1.5).abs() < 1e-6
                && (q.thickness_range_mm.1 - 1.5).abs() < 1e-6
        );
    }
}

#[test]
fn the_thirteen_millimetre_reading_scales_the_muscle_volume() {
    let p = params().with_mid_thickness(13.0);
    p.validate("geometry").expect("still valid");
    let thin = MgSolid::new(&p).unwrap().dimensions();
    let full = solid().dimensions();
    println!("thickness scaled to 13 mm (§4.3.2):");
    for (name, q) in [
        ("muscle", &thin.muscle),
        ("superficial", &thin.superficial),
        ("deep", &thin.deep),
    ] {
        print_part(name, q);
    }
    assert!((thin.muscle.thickness_mm - 13.0).abs() < 1e-9);
    // The section area is W T Ḡ: the muscle volume scales with the thickness exactly.
    assert!(rel(thin.muscle.volume_mm3, full.muscle.volume_mm3 * 13.0 / 27.1) < 1e-8);
    assert!(rel(thin.muscle.max_width_mm, full.muscle.max_width_mm) < 1e-12);
}

#[test]
fn volumes_by_quadrature_surface_and_section_agree() {
    let s = solid();
    for region in [Region::Muscle, Region::SuperficialApo, Region::DeepApo] {
        let q = s.volume_by_quadrature(region);
        let t = s.volume_by_surface(region, 60);
        assert!(rel(t, q) < 1e-4, "{region:?}: quadrature {q}, surface {t}");
    }
    // The muscle from its section areas, A(w) = W T Ḡ (composite Simpson, fine).
    let p = s.params();
    let (beta, e) = (p.posterior_fraction, p.edge_thickness_fraction);
    let (np, na) = (p.posterior_exponent, p.anterior_exponent);
    let g_bar = e + (1.0 - e) * (beta * np / (np + 1.0) + (1.0 - beta) * na / (na + 1.0));
    let n = 20_000;
    let mut sum = 0.0;
    for k in 0..=n {
        let w = k as f64 / n as f64;
        let c = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += c * s.width_at(w) * s.thickness_at(w);
    }
    let by_section = p.length_mm * g_bar * sum / (3.0 * n as f64);
    let q = s.volume_by_quadrature(Region::Muscle);
    assert!(
        rel(q, by_section) < 1e-8,
        "quadrature {q}, sections {by_section}"
    );
}

/// A cuboid: constant width and thickness, flat faces (`e = 1`): every volume is exact.
#[test]
fn a_cuboid_has_exact_dimensions() {
    let text = TABLE_4_2A
        .replace(
            "width_profile = [[0.0, 0.22], [0.1, 0.4], [0.25, 0.7], [0.4, 0.95], [0.55, 1.0], [0.7, 0.95], [0.85, 0.7], [1.0, 0.48]]",
            "width_profile = [[0.0, 1.0], [1.0, 1.0]]",
        )
        .replace(
            "thickness_profile = [[0.0, 0.05], [0.1, 0.11], [0.25, 0.3], [0.4, 0.948], [0.5, 0.985], [0.6, 1.0], [0.75, 0.44], [0.9, 0.18], [1.0, 0.1]]",
            "thickness_profile = [[0.0, 1.0], [1.0, 1.0]]",
        )
        .replace("edge_thickness_fraction = 0.15", "edge_thickness_fraction = 1.0")
        .replace(
            "width_profile = [[0.0, 0.08], [0.3, 0.32], [0.7, 1.0], [0.9, 0.72], [1.0, 0.45]]",
            "width_profile = [[0.0, 1.0], [1.0, 1.0]]",
        )
        .replace(
            "width_profile = [[0.0, 0.18], [0.25, 0.45], [0.5, 0.78], [0.755, 1.0], [0.9, 0.65], [1.0, 0.22]]",
            "width_profile = [[0.0, 1.0], [1.0, 1.0]]",
        );
    let p: MgParams = toml::from_str(&text).unwrap();
    let d = MgSolid::new(&p).unwrap().dimensions();
    let cases = [
        (d.muscle, 314.24, 85.63, 27.1),
        (d.superficial, 213.77, 49.51, 1.5),
        (d.deep, 228.90, 84.65, 1.5),
    ];
    for (q, length, width, thickness) in cases {
        assert!((q.length_mm - length).abs() < 1e-9, "{q:?}");
        assert!((q.max_width_mm - width).abs() < 1e-9, "{q:?}");
        assert!((q.thickness_mm - thickness).abs() < 1e-9, "{q:?}");
        let exact = length * width * thickness;
        assert!(
            rel(q.volume_mm3, exact) < 1e-9,
            "{} vs {exact}",
            q.volume_mm3
        );
        assert!(
            rel(q.volume_surface_mm3, exact) < 1e-9,
            "{} vs {exact}",
            q.volume_surface_mm3
        );
    }
    // The muscle is the box [−W/2, W/2] × [−(1−β)T, βT] × [−L/2, L/2].
    let m = d.muscle;
    assert!((m.bbox_min - Vector3::new(-42.815, -0.7 * 27.1, -157.12)).norm() < 1e-9);
    assert!((m.bbox_max - Vector3::new(42.815, 0.3 * 27.1, 157.12)).norm() < 1e-9);
}

#[test]
fn the_map_is_injective_including_the_aponeuroses() {
    for mid in [27.1, 13.0] {
        let s = MgSolid::new(&params().with_mid_thickness(mid)).unwrap();
        let grid = s.grid(Resolution {
            cell_mm: 3.0,
            thickness_cells: 8,
            aponeurosis_cells: 2,
        });
        let (d, at) = s.min_jacobian(&grid);
        assert!(d > 0.0, "mid thickness {mid}: det J = {d} at {at:?}");
        // And at a grid of points inside each aponeurosis, away from the cells.
        for region in [Region::SuperficialApo, Region::DeepApo] {
            let bx = s.region_box(region).unwrap();
            for i in 0..=20 {
                for k in 0..=40 {
                    for j in 0..=2 {
                        let t = Vector3::new(
                            0.001 + 0.998 * i as f64 / 20.0,
                            0.001 + 0.998 * j as f64 / 2.0,
                            0.001 + 0.998 * k as f64 / 40.0,
                        );
                        let p = bx.lo + (bx.hi - bx.lo).component_mul(&t);
                        let det = s.jacobian(p).determinant();
                        assert!(det > 0.0, "{region:?}: det J = {det} at {p:?}");
                    }
                }
            }
        }
    }
}

/// The corners of the admissible section parameters, thin and thick: still injective.
#[test]
fn the_map_stays_injective_across_the_admissible_sections() {
    for beta in [0.0, 1.0] {
        for n in [2.0, 16.0] {
            for e in [0.01, 1.0] {
                for mid in [5.0, 40.0] {
                    let mut p = params().with_mid_thickness(mid);
                    p.posterior_fraction = beta;
                    p.posterior_exponent = n;
                    p.anterior_exponent = 18.0 - n;
                    p.edge_thickness_fraction = e;
                    let s = MgSolid::new(&p).expect("admissible");
                    let grid = s.grid(Resolution {
                        cell_mm: 8.0,
                        thickness_cells: 3,
                        aponeurosis_cells: 1,
                    });
                    let (d, at) = s.min_jacobian(&grid);
                    assert!(
                        d > 0.0,
                        "β {beta}, n {n}, e {e}, T {mid}: det J = {d} at {at:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_solid_is_centred_and_the_layers_share_the_muscle_surface() {
    // In the muscle's own frame (before the pitch).
    let s = solid();
    for v in [0.0, 0.3, 1.0] {
        let p = s.local_map(Vector3::new(0.0, v, 0.5));
        assert!(p.x.abs() < 1e-12 && p.z.abs() < 1e-12, "{p:?}");
    }
    for &(u, w) in &[(0.1, 0.9), (-0.3, 0.5), (0.45, 0.7)] {
        // Continuous across v = 1 and v = 0; the layers lie outside the muscle.
        let inner = s.local_map(Vector3::new(u, 1.0, w));
        let outer = s.local_map(Vector3::new(u, 1.0 + 1e-9, w));
        assert!((inner - outer).norm() < 1e-6);
        let top = s.local_map(Vector3::new(u, 1.0 + APO_DEPTH, w));
        assert!(top.y > inner.y && ((top - inner).norm() - 1.5).abs() < 1e-9);
        let w = 1.0 - w;
        let inner = s.local_map(Vector3::new(u, 0.0, w));
        let bottom = s.local_map(Vector3::new(u, -APO_DEPTH, w));
        assert!(bottom.y < inner.y && ((bottom - inner).norm() - 1.5).abs() < 1e-9);
    }
    // Symmetric about x = 0.
    let a = s.local_map(Vector3::new(0.37, 0.4, 0.61));
    let b = s.local_map(Vector3::new(-0.37, 0.4, 0.61));
    assert!((a.x + b.x).abs() < 1e-12 && (a.y - b.y).abs() < 1e-12 && (a.z - b.z).abs() < 1e-12);
}

fn rejected(edit: impl Fn(&mut MgParams)) -> String {
    let mut p = params();
    edit(&mut p);
    let err = p.validate("geometry").expect_err("should be rejected");
    assert!(!err.expected.is_empty());
    err.key
}

#[test]
fn bad_parameters_are_rejected_with_the_key_named() {
    assert_eq!(
        rejected(|p| p.superficial_aponeurosis.length_mm = 400.0),
        "geometry.superficial_aponeurosis.length_mm"
    );
    assert_eq!(
        rejected(|p| p.deep_aponeurosis.thickness_mm = -1.5),
        "geometry.deep_aponeurosis.thickness_mm"
    );
    assert_eq!(
        rejected(|p| p.mid_thickness_mm = 0.0),
        "geometry.mid_thickness_mm"
    );
    assert_eq!(rejected(|p| p.length_mm = f64::NAN), "geometry.length_mm");
    assert_eq!(
        rejected(|p| p.width_profile[0][0] = 0.1),
        "geometry.width_profile"
    );
    assert_eq!(
        rejected(|p| p.thickness_profile[2][1] = -0.4),
        "geometry.thickness_profile"
    );
    assert_eq!(
        rejected(|p| p.thickness_profile.truncate(1)),
        "geometry.thickness_profile"
    );
    assert_eq!(
        rejected(|p| p.posterior_exponent = 1.0),
        "geometry.posterior_exponent"
    );
    assert_eq!(
        rejected(|p| p.posterior_fraction = 1.2),
        "geometry.posterior_fraction"
    );
    assert_eq!(
        rejected(|p| p.edge_thickness_fraction = 0.0),
        "geometry.edge_thickness_fraction"
    );
    assert_eq!(
        rejected(|p| p.deep_aponeurosis.max_width_mm = 90.0),
        "geometry.deep_aponeurosis.max_width_mm"
    );
    assert_eq!(
        rejected(|p| p.superficial_aponeurosis.width_profile[1][0] = 0.0),
        "geometry.superficial_aponeurosis.width_profile"
    );
    // MgSolid::new refuses what validate refuses.
    let mut p = params();
    p.max_width_mm = -3.0;
    assert_eq!(MgSolid::new(&p).unwrap_err().0.key, "max_width_mm");
    // Unknown and missing keys are named by the parser.
    let file = std::path::Path::new("inputs.toml");
    let typo = TABLE_4_2A.replace("mid_thickness_mm", "mid_thickness");
    let err = fascicle::inputs::parse::<MgParams>(file, &typo).unwrap_err();
    assert_eq!(err.key, "mid_thickness");
}

#[test]
fn the_labelled_boundary_is_closed_and_each_label_is_where_it_belongs() {
    // Unpitched, so that the ends lie at z = ±L/2.
    let mut p = params();
    p.pitch_deg = 0.0;
    let s = MgSolid::new(&p).unwrap();
    let res = Resolution {
        cell_mm: 4.0,
        thickness_cells: 6,
        aponeurosis_cells: 1,
    };
    let grid = s.grid(res);
    let faces = s.labelled_faces(&grid);
    let half = 0.5 * s.params().length_mm;
    // Interfaces: one face per footprint cell.
    let cells_in = |axis: usize, lo: f64, hi: f64| {
        grid[axis]
            .windows(2)
            .filter(|c| 0.5 * (c[0] + c[1]) > lo && 0.5 * (c[0] + c[1]) < hi)
            .count()
    };
    for (label, region) in [
        (SurfaceLabel::SuperficialInterface, Region::SuperficialApo),
        (SurfaceLabel::DeepInterface, Region::DeepApo),
    ] {
        let bx = s.region_box(region).unwrap();
        let expected = cells_in(0, bx.lo.x, bx.hi.x) * cells_in(2, bx.lo.z, bx.hi.z);
        let count = faces.iter().filter(|f| f.label == label).count();
        assert_eq!(count, expected, "{label:?}");
    }
    for f in &faces {
        let c = f.corners.iter().sum::<Vector3<f64>>() / 4.0;
        match f.label {
            SurfaceLabel::ProximalEnd => assert!(c.z > half - 0.5, "{c:?}"),
            SurfaceLabel::DistalEnd => assert!(c.z < -half + 0.5, "{c:?}"),
            SurfaceLabel::SuperficialInterface => assert!(c.y > 0.0),
            SurfaceLabel::DeepInterface => assert!(c.y < 0.0),
            SurfaceLabel::Skin => {}
        }
    }
    // Both ends are labelled on the muscle and on the aponeurosis that reaches them.
    let ends = |label: SurfaceLabel| {
        let mut regions: Vec<Region> = faces
            .iter()
            .filter(|f| f.label == label)
            .map(|f| {
                let c = f.cell;
                s.region_of(Vector3::new(
                    0.5 * (grid[0][c[0]] + grid[0][c[0] + 1]),
                    0.5 * (grid[1][c[1]] + grid[1][c[1] + 1]),
                    0.5 * (grid[2][c[2]] + grid[2][c[2] + 1]),
                ))
            })
            .collect();
        regions.sort();
        regions.dedup();
        regions
    };
    assert_eq!(
        ends(SurfaceLabel::ProximalEnd),
        vec![Region::Muscle, Region::SuperficialApo]
    );
    assert_eq!(
        ends(SurfaceLabel::DistalEnd),
        vec![Region::Muscle, Region::DeepApo]
    );
    // The outer faces close: their enclosed volume is the polyhedral volume of the solid, close to
    // the exact volume at this resolution.
    let outer: Vec<[Vector3<f64>; 3]> = faces
        .iter()
        .filter(|f| {
            !matches!(
                f.label,
                SurfaceLabel::SuperficialInterface | SurfaceLabel::DeepInterface
            )
        })
        .flat_map(|f| f.triangles())
        .collect();
    let enclosed = fascicle::geometry::mg::measure::signed_volume(&outer);
    let exact: f64 = [Region::Muscle, Region::SuperficialApo, Region::DeepApo]
        .iter()
        .map(|&r| s.volume_by_quadrature(r))
        .sum();
    assert!(
        rel(enclosed, exact) < 0.01,
        "enclosed {enclosed}, exact {exact}"
    );
    // The interface points are the footprint's grid nodes.
    let points = s.labelled_points(&grid, SurfaceLabel::SuperficialInterface);
    let bx = s.region_box(Region::SuperficialApo).unwrap();
    let nodes_in = |axis: usize, lo: f64, hi: f64| {
        grid[axis]
            .iter()
            .filter(|&&x| x >= lo - 1e-12 && x <= hi + 1e-12)
            .count()
    };
    assert_eq!(
        points.len(),
        nodes_in(0, bx.lo.x, bx.hi.x) * nodes_in(2, bx.lo.z, bx.hi.z)
    );
    // STL export.
    let mut binary = Vec::new();
    write_stl_binary(&mut binary, "mg", &outer).unwrap();
    assert_eq!(binary.len(), 84 + 50 * outer.len());
    let mut ascii = Vec::new();
    write_stl_ascii(&mut ascii, "mg", &outer).unwrap();
    let text = String::from_utf8(ascii).unwrap();
    assert!(text.starts_with("solid mg\n") && text.trim_end().ends_with("endsolid mg"));
    assert_eq!(text.matches("facet normal").count(), outer.len());
}

#[test]
fn the_mesh_has_the_solid_volume_and_its_labelled_faces() {
    let s = solid();
    let all = [Region::Muscle, Region::SuperficialApo, Region::DeepApo];
    let mut errors = Vec::new();
    for cell_mm in [6.0, 3.0] {
        let res = Resolution {
            cell_mm,
            thickness_cells: 6,
            aponeurosis_cells: 1,
        };
        let mesh = s.mesh(res, &all);
        let tets = mesh.labelled_tets(&s);
        assert!(
            tets.min_quality() > 0.0,
            "an inverted tetrahedron at {cell_mm} mm"
        );
        let mut worst: f64 = 0.0;
        for r in all {
            let exact = s.volume_by_quadrature(r);
            let by_mesh = mesh.region_volume(r);
            assert!((tets.region_volume(r.id()) - by_mesh).abs() < 1e-9 * exact);
            worst = worst.max(rel(by_mesh, exact));
        }
        println!(
            "{cell_mm} mm: {} hexahedra, {} nodes, worst volume error {:.3} %, min tet quality {:.3}",
            mesh.hex.hexes.len(),
            mesh.hex.nodes.len(),
            100.0 * worst,
            tets.min_quality()
        );
        assert!(worst < 0.05, "mesh volume off by {:.2} %", 100.0 * worst);
        errors.push(worst);
        // Every boundary face of the whole solid is skin or an end; the tetrahedral faces carry
        // the same areas as the grid's labelled faces.
        assert!(tets.faces.iter().all(|f| f.label != 0));
        let faces = s.labelled_faces(&mesh.grid);
        // The hexahedral faces: the same labels, areas and interfaces, with mesh node indices.
        let hex_faces = mesh.labelled_hex_faces(&s);
        for label in SurfaceLabel::ALL {
            let quads: Vec<_> = hex_faces.iter().filter(|f| f.label == label).collect();
            let from_grid = faces.iter().filter(|f| f.label == label).count();
            assert_eq!(quads.len(), from_grid, "{label:?}");
            let area: f64 = quads
                .iter()
                .map(|f| {
                    let [a, b, c, d] = f.nodes.map(|n| mesh.hex.nodes[n]);
                    0.5 * ((b - a).cross(&(c - a)).norm() + (c - a).cross(&(d - a)).norm())
                })
                .sum();
            if !matches!(
                label,
                SurfaceLabel::SuperficialInterface | SurfaceLabel::DeepInterface
            ) {
                assert!(rel(area, tets.surface_area(label.id())) < 1e-9, "{label:?}");
            }
        }
        // The FE node sets: the MTJ (distal) and fixed (proximal) nodes lie on w = 0 and w = 1.
        for f in &hex_faces {
            let w: Vec<f64> = f.nodes.iter().map(|&n| mesh.node_params[n].z).collect();
            match f.label {
                SurfaceLabel::DistalEnd => assert!(w.iter().all(|&w| w == 0.0)),
                SurfaceLabel::ProximalEnd => assert!(w.iter().all(|&w| w == 1.0)),
                _ => {}
            }
        }
        for label in [
            SurfaceLabel::Skin,
            SurfaceLabel::ProximalEnd,
            SurfaceLabel::DistalEnd,
        ] {
            let grid_area: f64 = faces
                .iter()
                .filter(|f| f.label == label)
                .flat_map(|f| f.triangles())
                .map(|[a, b, c]| 0.5 * (b - a).cross(&(c - a)).norm())
                .sum();
            let mesh_area = tets.surface_area(label.id());
            assert!(
                rel(mesh_area, grid_area) < 1e-9,
                "{label:?}: {mesh_area} vs {grid_area}"
            );
        }
    }
    // Piecewise-trilinear cells: the volume error falls as h² (measured: 2.8 %, 0.55 %, 0.14 % at
    // 6, 3, 1.5 mm).
    assert!(
        errors[1] < 0.01 && errors[0] / errors[1] > 3.0,
        "the mesh volume converges: {errors:?}"
    );
    // The muscle alone (the fibre-field domain): its interfaces become labelled boundary faces.
    let res = Resolution {
        cell_mm: 6.0,
        thickness_cells: 4,
        aponeurosis_cells: 1,
    };
    let muscle = s.mesh(res, &[Region::Muscle]);
    let tets = muscle.labelled_tets(&s);
    assert!(tets.region.iter().all(|&r| r == Region::Muscle.id()));
    let hex_faces = muscle.labelled_hex_faces(&s);
    let faces = s.labelled_faces(&muscle.grid);
    for label in SurfaceLabel::ALL {
        let grid_area: f64 = faces
            .iter()
            .filter(|f| f.label == label && f.region == Region::Muscle)
            .flat_map(|f| f.triangles())
            .map(|[a, b, c]| 0.5 * (b - a).cross(&(c - a)).norm())
            .sum();
        let mesh_area = tets.surface_area(label.id());
        assert!(
            grid_area > 0.0 && rel(mesh_area, grid_area) < 1e-9,
            "{label:?}"
        );
        let quads = hex_faces.iter().filter(|f| f.label == label).count();
        let cells = faces
            .iter()
            .filter(|f| f.label == label && f.region == Region::Muscle)
            .count();
        assert_eq!(quads, cells, "{label:?}");
    }
}

/// Least-squares line `y = a + b z` through the muscle face points within the probe's field of view
/// at the centroid (60 mm along z, 15 mm across x, §4.3.5): the angle to the probe's axis, degrees.
fn face_angle_at_centroid(s: &MgSolid, v: f64) -> f64 {
    let mut points = Vec::new();
    for i in 0..=40 {
        for k in 0..=400 {
            let p = s.map(Vector3::new(
                -0.4 + 0.8 * i as f64 / 40.0,
                v,
                0.3 + 0.4 * k as f64 / 400.0,
            ));
            if p.x.abs() <= 7.5 && p.z.abs() <= 30.0 {
                points.push((p.z, p.y));
            }
        }
    }
    let n = points.len() as f64;
    let (mz, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let sxy: f64 = points.iter().map(|p| (p.0 - mz) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mz) * (p.0 - mz)).sum();
    (sxy / sxx).atan().to_degrees()
}

/// §4.5: "neither aponeurosis was perfectly vertical (e.g. deep: 6.7° and superficial: 5.7° at
/// the centroid)": reconstructed by the pitch (their mean) and the thickness gradient at
/// mid-length (their difference).
#[test]
fn the_aponeuroses_are_inclined_to_the_probe_as_section_4_5_says() {
    let s = solid();
    let deep = face_angle_at_centroid(&s, 0.0);
    let superficial = face_angle_at_centroid(&s, 1.0);
    println!("deep {deep:.3}°, superficial {superficial:.3}°");
    assert!((deep + 6.7).abs() < 0.1, "deep {deep}");
    assert!((superficial + 5.7).abs() < 0.1, "superficial {superficial}");
    // Without the pitch only their difference remains (the thickness gradient).
    let mut p = params();
    p.pitch_deg = 0.0;
    let flat = MgSolid::new(&p).unwrap();
    let (d0, s0) = (
        face_angle_at_centroid(&flat, 0.0),
        face_angle_at_centroid(&flat, 1.0),
    );
    assert!(((s0 - d0) - (superficial - deep)).abs() < 0.05, "{d0} {s0}");
    // The pitch is a rotation: the measured dimensions do not change.
    let (a, b) = (s.dimensions(), flat.dimensions());
    for (x, y) in [
        (a.muscle, b.muscle),
        (a.superficial, b.superficial),
        (a.deep, b.deep),
    ] {
        assert!(
            (x.length_mm - y.length_mm).abs() < 1e-9
                && (x.max_width_mm - y.max_width_mm).abs() < 1e-9
        );
        assert!(
            rel(x.volume_mm3, y.volume_mm3) < 1e-9
                && (x.thickness_mm - y.thickness_mm).abs() < 1e-9
        );
    }
    let q = Vector3::new(0.3, 0.6, 0.8);
    assert!(((s.map(q) - flat.map(q)).norm() - 0.0).abs() > 1.0);
    assert!((s.map(q).norm() - flat.map(q).norm()).abs() < 1e-9);
}

/// The interface samples (src/geometry/mg/sampling.rs): their nodes are the labelled points, each
/// sample is a convex combination of its face's corners, the density is about 1/spacing² per
/// unit area on any mesh, and the aponeurosis lines fitted through them at [0, 0] and [15, 5]
/// barely move when the mesh is refined, unlike lines through the mesh's vertices.
#[test]
fn interface_samples_do_not_depend_on_the_mesh() {
    use fascicle::ultrasound::{
        fit_aponeurosis_line, reference_point, AponeurosisOptions, Probe, ProbeFrame, Side,
    };
    let s = solid();
    let resolution = |cell_mm, thickness_cells| Resolution {
        cell_mm,
        thickness_cells,
        aponeurosis_cells: 1,
    };
    let spacing = 0.5;
    let mut slopes = Vec::new();
    for res in [resolution(6.0, 6), resolution(3.0, 10)] {
        let mesh = s.mesh(
            res,
            &[Region::Muscle, Region::SuperficialApo, Region::DeepApo],
        );
        let reference = reference_point(&mesh.hex.nodes).expect("a reference point");
        let mut per_mesh = Vec::new();
        for label in [
            SurfaceLabel::SuperficialInterface,
            SurfaceLabel::DeepInterface,
        ] {
            let sampling = s.surface_sampling(&mesh.grid, label, spacing);
            assert_eq!(sampling.nodes, s.labelled_points(&mesh.grid, label));
            let samples = sampling.relaxed_points();
            assert_eq!(samples.len(), sampling.len());
            // Area of the faces (two triangles each) against the sample count.
            let area: f64 = s
                .labelled_faces(&mesh.grid)
                .iter()
                .filter(|f| f.label == label)
                .flat_map(|f| f.triangles())
                .map(|[a, b, c]| 0.5 * (b - a).cross(&(c - a)).norm())
                .sum();
            let density = samples.len() as f64 * spacing * spacing / area;
            assert!(
                (1.0..1.6).contains(&density),
                "{label:?}: density {density}"
            );
            let side = match label {
                SurfaceLabel::SuperficialInterface => Side::Superficial,
                _ => Side::Deep,
            };
            for offset in [[0.0, 0.0], [15.0, 5.0]] {
                let frame = ProbeFrame::new(&Probe::clark_franz(offset), reference).unwrap();
                let options = AponeurosisOptions::default();
                let fit = |points: &[Vector3<f64>]| {
                    fit_aponeurosis_line(&frame, points, side, None, &options)
                        .expect("a line")
                        .slope
                        .atan()
                        .to_degrees()
                };
                per_mesh.push((fit(&samples), fit(&sampling.nodes)));
            }
        }
        slopes.push(per_mesh);
    }
    for (coarse, fine) in slopes[0].iter().zip(&slopes[1]) {
        eprintln!(
            "line angle, samples: {:.3}° → {:.3}°; vertices: {:.3}° → {:.3}°",
            coarse.0, fine.0, coarse.1, fine.1
        );
        assert!(
            (coarse.0 - fine.0).abs() < 0.25,
            "sampled line moves {:.3}° with the mesh",
            coarse.0 - fine.0
        );
    }
}

//! Verification of `fascicle::ultrasound` on synthetic models with analytic answers.

use approx::assert_abs_diff_eq;
use fascicle::ultrasound::*;
use nalgebra::{Rotation3, Vector2, Vector3};

const TOL: f64 = 1e-10;

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// Vertices of the plane `y = y0 + slope·z` on a grid over x ∈ [-20, 20], z ∈ [-50, 50].
fn plane(y0: f64, slope: f64) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for i in 0..=40 {
        for k in 0..=100 {
            let (x, z) = (-20.0 + i as f64, -50.0 + k as f64);
            out.push(v(x, y0 + slope * z, z));
        }
    }
    out
}

/// `n + 1` evenly spaced points from `a` to `b`.
fn segment(a: Vector3<f64>, b: Vector3<f64>, n: usize) -> Vec<Vector3<f64>> {
    (0..=n)
        .map(|i| a + (b - a) * (i as f64 / n as f64))
        .collect()
}

/// Two parallel aponeurosis planes `y = s z` (deep) and `y = T + s z` (superficial), and straight
/// fascicles at angle `theta` to them in the y-z plane. Returns (deep, superficial, fascicles,
/// exact length between the planes).
struct Slab {
    deep: Vec<Vector3<f64>>,
    superficial: Vec<Vector3<f64>>,
    phi: f64,
    theta: f64,
    thickness: f64,
}

impl Slab {
    fn new(thickness: f64, plane_angle_deg: f64, theta_deg: f64) -> Slab {
        let phi = plane_angle_deg.to_radians();
        let s = phi.tan();
        Slab {
            deep: plane(0.0, s),
            superficial: plane(thickness, s),
            phi,
            theta: theta_deg.to_radians(),
            thickness,
        }
    }
    fn direction(&self) -> Vector3<f64> {
        v(
            0.0,
            (self.phi + self.theta).sin(),
            (self.phi + self.theta).cos(),
        )
    }
    /// Length between the planes along a fascicle: perpendicular gap / sin θ.
    fn length(&self) -> f64 {
        self.thickness * self.phi.cos() / self.theta.sin()
    }
    /// The point at parameter `t` (0 on the deep plane, 1 on the superficial) of the fascicle that
    /// starts on the deep plane at (x, ·, z0).
    fn point(&self, x: f64, z0: f64, t: f64) -> Vector3<f64> {
        v(x, self.phi.tan() * z0, z0) + self.direction() * (t * self.length())
    }
    fn fascicle(&self, x: f64, z0: f64, t0: f64, t1: f64) -> Vec<Vector3<f64>> {
        segment(self.point(x, z0, t0), self.point(x, z0, t1), 20)
    }
}

fn frame(offset: [f64; 2]) -> ProbeFrame {
    ProbeFrame::new(&Probe::clark_franz(offset), v(0.0, 0.0, 0.0)).unwrap()
}

fn lines_for(frame: &ProbeFrame, slab: &Slab) -> AponeurosisPair {
    fit_aponeuroses(
        frame,
        &slab.superficial,
        &slab.deep,
        &LinePicks::default(),
        &AponeurosisOptions::default(),
    )
    .unwrap()
}

fn on_line(p: Vector2<f64>, line: &AponeurosisLine) -> f64 {
    (p.y - line.depth_at(p.x)).abs()
}

#[test]
fn straight_fascicles_between_horizontal_planes_give_exact_length_and_angle() {
    let slab = Slab::new(15.0, 0.0, 25.0);
    let f = frame([0.0, 0.0]);
    let lines = lines_for(&f, &slab);
    // Horizontal planes: d = −y, exactly; an exact fit counts as R² = 1.
    assert_eq!(lines.superficial.rule, LineRule::Regression);
    assert_eq!(
        (lines.superficial.slope, lines.superficial.intercept),
        (0.0, -15.0)
    );
    assert_eq!((lines.deep.slope, lines.deep.intercept), (0.0, 0.0));
    let fascicles: Vec<_> = [-5.0, 0.0, 5.0]
        .iter()
        .map(|&x| slab.fascicle(x, -20.0, 0.0, 1.0))
        .collect();
    let m = measure_state(&f, &fascicles, &lines).unwrap();
    for fm in &m.fascicles {
        assert_abs_diff_eq!(fm.fraction_in_fov, 1.0, epsilon = TOL);
        assert_abs_diff_eq!(
            fm.length_3d_mm,
            15.0 / 25f64.to_radians().sin(),
            epsilon = TOL
        );
        // A straight fascicle in the image plane: the curved 2D length is the 3D length.
        assert_abs_diff_eq!(fm.curved.length_mm, fm.length_3d_mm, epsilon = TOL);
        let lin = fm.linearized.unwrap();
        assert_abs_diff_eq!(
            lin.length_mm,
            15.0 / 25f64.to_radians().sin(),
            epsilon = TOL
        );
        assert_abs_diff_eq!(lin.pennation_deep_rad, 25f64.to_radians(), epsilon = TOL);
        assert_abs_diff_eq!(
            lin.pennation_superficial_rad,
            25f64.to_radians(),
            epsilon = TOL
        );
        assert_eq!(
            (lin.deep_end, lin.superficial_end),
            (EndFit::Exact, EndFit::Exact)
        );
    }
}

#[test]
fn straight_fascicles_between_inclined_parallel_planes_give_exact_length_and_angle() {
    // Planes inclined 6.7° (the deep aponeurosis angle at the centroid, §6) and fascicles at 18°.
    let slab = Slab::new(12.0, 6.7, 18.0);
    let f = frame([2.0, -3.0]); // FOV: z in [-33, 27]; each fascicle runs 35 mm in z.
    let lines = lines_for(&f, &slab);
    for line in [&lines.superficial, &lines.deep] {
        assert_eq!(line.rule, LineRule::Regression);
        assert_abs_diff_eq!(line.r_squared, 1.0, epsilon = 1e-12);
        // d = −y = −s z, so the image slope is −tan 6.7°.
        assert_abs_diff_eq!(line.slope, -(6.7f64.to_radians().tan()), epsilon = 1e-12);
    }
    let fascicles = vec![
        slab.fascicle(0.0, -25.0, 0.0, 1.0),
        slab.fascicle(4.0, -10.0, 0.0, 1.0),
    ];
    let m = measure_state(&f, &fascicles, &lines).unwrap();
    for fm in &m.fascicles {
        let lin = fm.linearized.unwrap();
        assert_abs_diff_eq!(fm.fraction_in_fov, 1.0, epsilon = TOL);
        assert_abs_diff_eq!(lin.length_mm, slab.length(), epsilon = 1e-9);
        assert_abs_diff_eq!(lin.pennation_deep_rad, 18f64.to_radians(), epsilon = 1e-10);
        assert_abs_diff_eq!(
            lin.pennation_superficial_rad,
            18f64.to_radians(),
            epsilon = 1e-10
        );
    }
}

#[test]
fn extension_and_truncation_meet_the_lines_exactly() {
    let slab = Slab::new(18.0, 6.7, 22.0);
    let f = frame([0.0, 0.0]);
    let lines = lines_for(&f, &slab);
    let cases = [
        ((0.2, 0.7), (EndFit::Extended, EndFit::Extended)),
        ((-0.2, 1.3), (EndFit::Truncated, EndFit::Truncated)),
        ((0.1, 1.25), (EndFit::Extended, EndFit::Truncated)),
        ((-0.3, 0.6), (EndFit::Truncated, EndFit::Extended)),
    ];
    for ((t0, t1), (deep_end, superficial_end)) in cases {
        let fascicle = slab.fascicle(1.0, -15.0, t0, t1);
        let m = measure_state(&f, &[fascicle], &lines).unwrap();
        let lin = m.fascicles[0].linearized.unwrap();
        assert_eq!(
            (lin.deep_end, lin.superficial_end),
            (deep_end, superficial_end)
        );
        assert!(on_line(lin.deep_point, &lines.deep) < 1e-12);
        assert!(on_line(lin.superficial_point, &lines.superficial) < 1e-12);
        assert_abs_diff_eq!(lin.length_mm, slab.length(), epsilon = 1e-9);
        assert_abs_diff_eq!(
            (lin.superficial_point - lin.deep_point).norm(),
            lin.length_mm,
            epsilon = 1e-12
        );
        // The intersections are the true ends of the fascicle on the planes.
        let expected_deep = f.image_point(&slab.point(1.0, -15.0, 0.0));
        let expected_sup = f.image_point(&slab.point(1.0, -15.0, 1.0));
        assert!((lin.deep_point - expected_deep).norm() < 1e-9);
        assert!((lin.superficial_point - expected_sup).norm() < 1e-9);
    }
}

#[test]
fn a_fascicle_half_inside_the_fov_is_fifty_percent_present() {
    let f = frame([0.0, 0.0]); // FOV: |z| ≤ 30, |x| ≤ 7.5.
                               // Along the probe: z from 0 to 60, unevenly sampled so that z = 30 falls inside a segment.
    let zs = [0.0, 7.0, 14.0, 21.0, 28.0, 35.0, 42.0, 49.0, 56.0, 60.0];
    let along: Vec<_> = zs.iter().map(|&z| v(1.0, 3.0 + 0.1 * z, z)).collect();
    let clip = clip_to_fov(&f, 0, &along).unwrap();
    assert_abs_diff_eq!(clip.fraction_in_fov, 0.5, epsilon = TOL);
    assert_eq!(clip.pieces.len(), 1);
    let exit = clip.pieces[0].last().unwrap();
    assert_abs_diff_eq!(exit.z, 30.0, epsilon = 1e-12);
    assert_abs_diff_eq!(exit.y, 6.0, epsilon = 1e-12); // interpolated on the segment, not snapped
                                                       // Across the probe: x from 0 to 15.
    let across: Vec<_> = [0.0, 4.0, 8.0, 12.0, 15.0]
        .iter()
        .map(|&x| v(x, 2.0, 5.0))
        .collect();
    let clip = clip_to_fov(&f, 1, &across).unwrap();
    assert_abs_diff_eq!(clip.fraction_in_fov, 0.5, epsilon = TOL);
    // A fascicle that leaves and re-enters: x goes 0 → 10 → 0 → 10, each leg 10 mm, 2.5 mm of
    // each outside: three legs of 7.5 mm inside out of 30 mm → 75 %, in two pieces.
    let zigzag = vec![
        v(0.0, 0.0, 0.0),
        v(10.0, 0.0, 0.0),
        v(0.0, 0.0, 0.0),
        v(10.0, 0.0, 0.0),
    ];
    let clip = clip_to_fov(&f, 2, &zigzag).unwrap();
    assert_abs_diff_eq!(clip.fraction_in_fov, 0.75, epsilon = TOL);
    assert_eq!(clip.pieces.len(), 2);
    // Wholly outside.
    let outside = segment(v(20.0, 0.0, 0.0), v(20.0, 10.0, 5.0), 4);
    let clip = clip_to_fov(&f, 3, &outside).unwrap();
    assert_eq!((clip.fraction_in_fov, clip.pieces.len()), (0.0, 0));
    let lines = AponeurosisPair {
        superficial: fit_aponeurosis_line(
            &f,
            &[],
            Side::Superficial,
            Some(&[[-1.0, -10.0], [1.0, -10.0]]),
            &AponeurosisOptions::default(),
        )
        .unwrap(),
        deep: fit_aponeurosis_line(
            &f,
            &[],
            Side::Deep,
            Some(&[[-1.0, 0.0], [1.0, 0.0]]),
            &AponeurosisOptions::default(),
        )
        .unwrap(),
    };
    let m = measure_state(&f, &[outside], &lines).unwrap();
    assert_eq!(m.fascicles[0].linearized, Err(NotLinearized::NotInFov));
}

/// A model of inclined planes and curved (arc) fascicles, for the rotation test.
type Polyline = Vec<Vector3<f64>>;

fn curved_model() -> (Polyline, Polyline, Vec<Polyline>) {
    let slab = Slab::new(16.0, 5.0, 20.0);
    let mut fascicles = Vec::new();
    for (k, &(x, z0)) in [
        (-4.0, -30.0),
        (0.0, -20.0),
        (3.0, -5.0),
        (6.0, 10.0),
        (-2.0, 15.0),
    ]
    .iter()
    .enumerate()
    {
        let bend = 1.5 + 0.5 * k as f64;
        let points: Vec<_> = (0..=40)
            .map(|i| {
                let t = i as f64 / 40.0;
                // A sideways (x) and depthwise bow on the straight fascicle.
                slab.point(x, z0, t)
                    + v(
                        bend * (std::f64::consts::PI * t).sin(),
                        0.8 * (t * (1.0 - t)),
                        0.0,
                    )
            })
            .collect();
        fascicles.push(points);
    }
    (slab.superficial, slab.deep, fascicles)
}

#[test]
fn a_rotated_probe_over_an_equally_rotated_model_gives_the_unrotated_answers() {
    let (sup, deep, fascicles) = curved_model();
    let reference = v(1.0, 7.0, 2.0);
    let offset = [3.0, -4.0];
    let options = PairOptions::default();
    let pennation = vec![0.3; fascicles.len()];
    let measure =
        |probe: &Probe, sup: &[Vector3<f64>], deep: &[Vector3<f64>], fas: &[Vec<Vector3<f64>>]| {
            let state = StateGeometry {
                fascicles: fas,
                superficial_vertices: sup,
                deep_vertices: deep,
            };
            let pair = measure_pair(probe, reference, &state, &state, &options).unwrap();
            let table = summarize(
                &pair,
                Pennation3d {
                    relaxed: &pennation,
                    contracted: &pennation,
                },
                &Filters::default(),
            )
            .unwrap();
            (pair, table)
        };
    let straight = Probe::clark_franz(offset);
    let (p0, t0) = measure(&straight, &sup, &deep, &fascicles);
    // The unrotated image sees some fascicles in full, some in part.
    let fractions: Vec<f64> = p0
        .relaxed
        .fascicles
        .iter()
        .map(|f| f.fraction_in_fov)
        .collect();
    assert!(
        fractions.iter().any(|&x| x > 0.0 && x < 1.0),
        "{fractions:?}"
    );
    assert!(fractions.contains(&1.0), "{fractions:?}");

    let rotated = Probe {
        roll_deg: 12.0,
        pitch_deg: -7.0,
        yaw_deg: 25.0,
        ..straight
    };
    // R = R_y(yaw) R_x(pitch) R_z(roll), about the probe centre o = reference + (x, 0, z).
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), 25f64.to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), (-7f64).to_radians())
        * Rotation3::from_axis_angle(&Vector3::z_axis(), 12f64.to_radians());
    let o = reference + v(offset[0], 0.0, offset[1]);
    let rot = |p: &Vector3<f64>| o + r * (p - o);
    let sup_r: Vec<_> = sup.iter().map(rot).collect();
    let deep_r: Vec<_> = deep.iter().map(rot).collect();
    let fas_r: Vec<Vec<_>> = fascicles
        .iter()
        .map(|f| f.iter().map(rot).collect())
        .collect();
    let (p1, t1) = measure(&rotated, &sup_r, &deep_r, &fas_r);
    // Control: the rotated probe over the unrotated model sees something else.
    let (p2, _) = measure(&rotated, &sup, &deep, &fascicles);
    let moved: f64 = p0
        .relaxed
        .fascicles
        .iter()
        .zip(&p2.relaxed.fascicles)
        .map(|(a, b)| (a.fraction_in_fov - b.fraction_in_fov).abs())
        .sum();
    assert!(moved > 0.1, "{moved}");

    for (a, b) in [
        (&p0.relaxed.lines.superficial, &p1.relaxed.lines.superficial),
        (&p0.relaxed.lines.deep, &p1.relaxed.lines.deep),
    ] {
        assert_abs_diff_eq!(a.slope, b.slope, epsilon = 1e-9);
        assert_abs_diff_eq!(a.intercept, b.intercept, epsilon = 1e-9);
        assert_eq!(a.n_points, b.n_points);
    }
    for (a, b) in p0.relaxed.fascicles.iter().zip(&p1.relaxed.fascicles) {
        assert_abs_diff_eq!(a.fraction_in_fov, b.fraction_in_fov, epsilon = 1e-9);
        assert_abs_diff_eq!(a.curved.length_mm, b.curved.length_mm, epsilon = 1e-9);
        match (a.linearized, b.linearized) {
            (Ok(x), Ok(y)) => {
                assert_abs_diff_eq!(x.length_mm, y.length_mm, epsilon = 1e-9);
                assert_abs_diff_eq!(x.pennation_deep_rad, y.pennation_deep_rad, epsilon = 1e-9);
            }
            (x, y) => assert_eq!(x, y),
        }
    }
    assert_eq!(
        t0.linearized.relaxed.n_present,
        t1.linearized.relaxed.n_present
    );
    assert_abs_diff_eq!(
        t0.linearized.relaxed.all_length_mm.unwrap().mean,
        t1.linearized.relaxed.all_length_mm.unwrap().mean,
        epsilon = 1e-9
    );
}

#[test]
fn rotation_conventions_are_as_documented() {
    let at = |roll: f64, pitch: f64, yaw: f64| {
        let p = Probe {
            roll_deg: roll,
            pitch_deg: pitch,
            yaw_deg: yaw,
            ..Probe::clark_franz([0.0, 0.0])
        };
        ProbeFrame::new(&p, v(0.0, 0.0, 0.0)).unwrap()
    };
    let f = at(0.0, 0.0, 0.0);
    assert_eq!(
        (f.e_a, f.e_d, f.e_c),
        (Vector3::z(), -Vector3::y(), Vector3::x())
    );
    // Positive yaw turns the proximal end laterally.
    assert!((at(0.0, 0.0, 90.0).e_a - Vector3::x()).norm() < 1e-15);
    // Positive pitch sends the proximal end deeper (−y).
    assert!(at(0.0, 10.0, 0.0).e_a.y < 0.0);
    // Positive roll raises the lateral edge towards the skin (+y).
    assert!(at(10.0, 0.0, 0.0).e_c.y > 0.0);
}

/// Superficial aponeurosis as a sheet: an exact inner face (`y = 14 + 0.02 z`, muscle side) and a
/// noisy outer face about 1 mm above it.
fn noisy_sheet() -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for k in 0..=120 {
        let z = -30.0 + 0.5 * k as f64;
        for &x in &[-3.0, 0.0, 3.0] {
            out.push(v(x, 14.0 + 0.02 * z, z));
            // Deterministic "noise" in [0.6, 1.4] mm above the inner face.
            let noise = 1.0 + 0.4 * ((k as f64 * 2.39996 + x).sin());
            out.push(v(x, 14.0 + 0.02 * z + noise, z));
        }
    }
    out
}

#[test]
fn a_noisy_aponeurosis_falls_back_to_the_documented_rule_deterministically() {
    let f = frame([0.0, 0.0]);
    let sheet = noisy_sheet();
    let opts = AponeurosisOptions::default();
    let line = fit_aponeurosis_line(&f, &sheet, Side::Superficial, None, &opts).unwrap();
    assert!(
        line.regression_r_squared < 0.75,
        "R² = {}",
        line.regression_r_squared
    );
    assert_eq!(line.rule, LineRule::Fallback(FallbackRule::NearestMuscle));
    // Nearest the muscle = deepest (largest d) per column = the exact inner face d = −14 − 0.02 a.
    assert_abs_diff_eq!(line.slope, -0.02, epsilon = 1e-12);
    assert_abs_diff_eq!(line.intercept, -14.0, epsilon = 1e-12);
    assert_abs_diff_eq!(line.r_squared, 1.0, epsilon = 1e-12);
    assert_eq!(line.n_points, 30); // 60 mm in 2 mm columns
                                   // Same input, same bits; reversed input order, same line.
    assert_eq!(
        fit_aponeurosis_line(&f, &sheet, Side::Superficial, None, &opts).unwrap(),
        line
    );
    let reversed: Vec<_> = sheet.iter().rev().copied().collect();
    let again = fit_aponeurosis_line(&f, &reversed, Side::Superficial, None, &opts).unwrap();
    assert_abs_diff_eq!(again.slope, line.slope, epsilon = 1e-12);
    assert_abs_diff_eq!(again.intercept, line.intercept, epsilon = 1e-12);
    // The literal "most superficial" rule takes the outer (noisy) face instead.
    let literal = AponeurosisOptions {
        fallback: FallbackRule::MostSuperficial,
        ..opts
    };
    let outer = fit_aponeurosis_line(&f, &sheet, Side::Superficial, None, &literal).unwrap();
    assert_eq!(
        outer.rule,
        LineRule::Fallback(FallbackRule::MostSuperficial)
    );
    assert!(outer.intercept < -14.5);
    assert_eq!(
        fit_aponeurosis_line(&f, &sheet, Side::Superficial, None, &literal).unwrap(),
        outer
    );
    // With the threshold lowered to 0 the regression is accepted as is.
    let lax = AponeurosisOptions {
        min_r_squared: 0.0,
        ..opts
    };
    let reg = fit_aponeurosis_line(&f, &sheet, Side::Superficial, None, &lax).unwrap();
    assert_eq!(reg.rule, LineRule::Regression);
    assert_eq!(reg.r_squared, line.regression_r_squared);
}

#[test]
fn supplied_picks_are_used_as_given() {
    let slab = Slab::new(15.0, 0.0, 25.0);
    let f = frame([0.0, 0.0]);
    let picks = LinePicks {
        superficial: Some(vec![[-10.0, -14.0], [10.0, -16.0]]),
        deep: None,
    };
    let lines = fit_aponeuroses(
        &f,
        &slab.superficial,
        &slab.deep,
        &picks,
        &AponeurosisOptions::default(),
    )
    .unwrap();
    // The picks override an acceptable regression (R² = 1 here).
    assert_eq!(lines.superficial.rule, LineRule::Picks);
    assert_eq!(lines.superficial.n_points, 2);
    assert_abs_diff_eq!(lines.superficial.slope, -0.1, epsilon = 1e-15);
    assert_abs_diff_eq!(lines.superficial.intercept, -15.0, epsilon = 1e-15);
    assert_eq!(lines.deep.rule, LineRule::Regression);
    let bad = LinePicks {
        superficial: Some(vec![[1.0, -14.0]]),
        deep: None,
    };
    assert!(matches!(
        fit_aponeuroses(
            &f,
            &slab.superficial,
            &slab.deep,
            &bad,
            &AponeurosisOptions::default()
        ),
        Err(UltrasoundError::BadPicks {
            side: Side::Superficial,
            ..
        })
    ));
}

/// Three fascicles between horizontal planes 15 mm apart at 25°, each 35.49 mm long; the probe FOV
/// is |z| ≤ 30. Relaxed: A wholly inside, C half inside, B 3D-too-long (a 3D tail outside).
/// Contracted: A moved out to 50 % present, C moved wholly inside, B unchanged.
#[test]
fn filters_rows_and_tracking() {
    let slab = Slab::new(15.0, 0.0, 25.0);
    let len = slab.length();
    let run = len * 25f64.to_radians().cos(); // z extent of one fascicle
    let a_relaxed = slab.fascicle(0.0, -10.0, 0.0, 1.0);
    let a_contracted = slab.fascicle(0.0, 30.0 - 0.5 * run, 0.0, 1.0);
    let c_relaxed = slab.fascicle(2.0, 30.0 - 0.5 * run, 0.0, 1.0);
    let c_contracted = slab.fascicle(2.0, -20.0, 0.0, 1.0);
    let mut b = slab.fascicle(-2.0, -25.0, 0.0, 1.0);
    b.extend(
        segment(
            *b.last().unwrap(),
            *b.last().unwrap() + v(0.0, 0.0, 60.0),
            20,
        )
        .into_iter()
        .skip(1),
    );
    let relaxed = vec![a_relaxed, b.clone(), c_relaxed];
    let contracted = vec![a_contracted, b, c_contracted];
    let r_state = StateGeometry {
        fascicles: &relaxed,
        superficial_vertices: &slab.superficial,
        deep_vertices: &slab.deep,
    };
    let c_state = StateGeometry {
        fascicles: &contracted,
        superficial_vertices: &[],
        deep_vertices: &[],
    };
    let pair = measure_pair(
        &Probe::clark_franz([0.0, 0.0]),
        v(0.0, 0.0, 0.0),
        &r_state,
        &c_state,
        &PairOptions::default(),
    )
    .unwrap();
    // The relaxed lines are reused: the contracted state has no vertices at all here.
    assert_eq!(pair.contracted.lines, pair.relaxed.lines);
    let pa_relaxed = [0.40, 0.30, 0.45];
    let pa_contracted = [0.50, 0.30, 0.55];
    let table = summarize(
        &pair,
        Pennation3d {
            relaxed: &pa_relaxed,
            contracted: &pa_contracted,
        },
        &Filters::default(),
    )
    .unwrap();
    let rec = &table.relaxed_records;
    assert!(rec[1].length_3d_mm > 75.0 && !rec[1].passes_filters);
    assert_abs_diff_eq!(rec[0].fraction_in_fov, 1.0, epsilon = TOL);
    assert_abs_diff_eq!(rec[2].fraction_in_fov, 0.5, epsilon = 1e-9);
    assert_abs_diff_eq!(
        table.contracted_records[0].fraction_in_fov,
        0.5,
        epsilon = 1e-9
    );
    assert_abs_diff_eq!(
        table.contracted_records[2].fraction_in_fov,
        1.0,
        epsilon = TOL
    );

    let three_d = &table.three_d;
    assert_eq!(three_d.relaxed.n_present, 1);
    assert_eq!(three_d.relaxed.n_in_fov, 2);
    assert_eq!(three_d.relaxed.n_present_both, None);
    assert_eq!(three_d.contracted.n_present_both, Some(0));
    assert_abs_diff_eq!(
        three_d.relaxed.mean_fraction_in_fov.unwrap(),
        1.0,
        epsilon = TOL
    );
    assert_abs_diff_eq!(
        three_d.relaxed.pennation_rad.unwrap().mean,
        0.40,
        epsilon = 1e-15
    );
    assert_eq!(three_d.relaxed.pennation_rad.unwrap().sd, None);
    assert_abs_diff_eq!(
        three_d.relaxed.all_pennation_rad.unwrap().mean,
        0.425,
        epsilon = 1e-15
    );
    // Window tracking compares A relaxed with C contracted; fascicle tracking follows A.
    assert_abs_diff_eq!(
        three_d.window_change.pennation_rad.unwrap(),
        0.55 - 0.40,
        epsilon = 1e-15
    );
    assert_abs_diff_eq!(
        three_d.fascicle_change.pennation_rad.unwrap(),
        0.50 - 0.40,
        epsilon = 1e-15
    );
    assert_eq!(three_d.fascicle_change.n, 1);

    let lin = &table.linearized;
    assert_eq!((lin.relaxed.n_present, lin.contracted.n_present), (1, 1));
    // Every in-FOV part of these straight fascicles extends to the exact length and angle.
    let fl = lin.relaxed.all_length_mm.unwrap();
    assert_eq!(fl.n, 2);
    assert_abs_diff_eq!(fl.mean, len, epsilon = 1e-9);
    assert!(fl.sd.unwrap() < 1e-9);
    assert_abs_diff_eq!(
        lin.contracted.pennation_rad.unwrap().mean,
        25f64.to_radians(),
        epsilon = 1e-10
    );
    assert_abs_diff_eq!(lin.window_change.length_mm.unwrap(), 0.0, epsilon = 1e-9);
    assert_abs_diff_eq!(lin.fascicle_change.length_mm.unwrap(), 0.0, epsilon = 1e-9);
    assert_eq!(lin.fascicle_change.n, 1);
}

#[test]
fn refitting_the_contracted_aponeuroses_uses_the_contracted_vertices() {
    let relaxed = Slab::new(15.0, 0.0, 25.0);
    let contracted = Slab::new(17.0, 4.0, 30.0);
    let r_f = vec![relaxed.fascicle(0.0, -10.0, 0.0, 1.0)];
    let c_f = vec![contracted.fascicle(0.0, -10.0, 0.0, 1.0)];
    let r = StateGeometry {
        fascicles: &r_f,
        superficial_vertices: &relaxed.superficial,
        deep_vertices: &relaxed.deep,
    };
    let c = StateGeometry {
        fascicles: &c_f,
        superficial_vertices: &contracted.superficial,
        deep_vertices: &contracted.deep,
    };
    let probe = Probe::clark_franz([0.0, 0.0]);
    let opts = PairOptions {
        contracted_lines: ContractedLines::Refit,
        ..PairOptions::default()
    };
    let pair = measure_pair(&probe, v(0.0, 0.0, 0.0), &r, &c, &opts).unwrap();
    let lin = pair.contracted.fascicles[0].linearized.unwrap();
    assert_abs_diff_eq!(lin.length_mm, contracted.length(), epsilon = 1e-9);
    assert_abs_diff_eq!(lin.pennation_deep_rad, 30f64.to_radians(), epsilon = 1e-10);
    let reuse = measure_pair(&probe, v(0.0, 0.0, 0.0), &r, &c, &PairOptions::default()).unwrap();
    assert_eq!(reuse.contracted.lines, reuse.relaxed.lines);
    assert!(reuse.contracted.fascicles[0].linearized.unwrap().length_mm != lin.length_mm);
}

#[test]
fn three_d_pennation_helper() {
    let t = v(0.0, 30f64.to_radians().sin(), 30f64.to_radians().cos());
    assert_abs_diff_eq!(
        angle_to_plane(&t, &v(0.0, 2.0, 0.0)).unwrap(),
        30f64.to_radians(),
        epsilon = 1e-15
    );
    assert_abs_diff_eq!(
        angle_to_line_3d(&t, &v(0.0, 0.0, -1.0)).unwrap(),
        30f64.to_radians(),
        epsilon = 1e-15
    );
    let polyline = vec![v(0.0, 0.0, 0.0), v(0.0, 1.0, 1.0), v(0.0, 1.0, 3.0)];
    let last = end_tangent(&polyline, FascicleEnd::Last).unwrap();
    assert_eq!(last, v(0.0, 0.0, 1.0));
    let first = end_tangent(&polyline, FascicleEnd::First).unwrap();
    assert_abs_diff_eq!(
        angle_to_plane(&first, &Vector3::y()).unwrap(),
        45f64.to_radians(),
        epsilon = 1e-15
    );
    assert!(angle_to_plane(&t, &Vector3::zeros()).is_err());
    assert!(end_tangent(&polyline[..1], FascicleEnd::Last).is_err());
}

#[test]
fn bad_inputs_are_errors_that_name_the_problem() {
    let probe = Probe {
        width_mm: 0.0,
        ..Probe::clark_franz([0.0, 0.0])
    };
    let err = ProbeFrame::new(&probe, v(0.0, 0.0, 0.0)).unwrap_err();
    assert!(matches!(&err, UltrasoundError::InvalidProbe { field, .. } if field == "width_mm"));
    assert!(err.to_string().contains("width_mm"));
    let f = frame([0.0, 0.0]);
    assert!(matches!(
        clip_to_fov(&f, 7, &[v(0.0, 0.0, 0.0)]),
        Err(UltrasoundError::BadFascicle { id: 7, .. })
    ));
    let slab = Slab::new(15.0, 0.0, 25.0);
    let one = vec![slab.fascicle(0.0, 0.0, 0.0, 1.0)];
    let two = vec![one[0].clone(), one[0].clone()];
    let r = StateGeometry {
        fascicles: &one,
        superficial_vertices: &slab.superficial,
        deep_vertices: &slab.deep,
    };
    let c = StateGeometry {
        fascicles: &two,
        superficial_vertices: &[],
        deep_vertices: &[],
    };
    assert!(matches!(
        measure_pair(
            &Probe::clark_franz([0.0, 0.0]),
            v(0.0, 0.0, 0.0),
            &r,
            &c,
            &PairOptions::default()
        ),
        Err(UltrasoundError::StateMismatch {
            relaxed: 1,
            contracted: 2
        })
    ));
    // No aponeurosis vertices under the probe.
    let far = Probe::clark_franz([100.0, 0.0]);
    assert!(matches!(
        measure_pair(&far, v(0.0, 0.0, 0.0), &r, &r, &PairOptions::default()),
        Err(UltrasoundError::TooFewAponeurosisVertices { .. })
    ));
}

#[test]
fn probe_inputs_are_parsed_and_validated_and_the_reference_is_the_bounding_box_middle() {
    use std::path::Path;
    let file = Path::new("chapters/ch5/inputs.toml");
    let ok = "length_mm = 60.0\nwidth_mm = 15.0\noffset_mm = [15.0, 5.0]\nroll_deg = 0.0\npitch_deg = 0.0\nyaw_deg = 10.0\n";
    let probe: Probe = fascicle::inputs::parse(file, ok).unwrap();
    assert_eq!(
        probe,
        Probe {
            yaw_deg: 10.0,
            ..Probe::clark_franz([15.0, 5.0])
        }
    );
    let bad = ok.replace("width_mm = 15.0", "width_mm = -1.0");
    let err = fascicle::inputs::parse::<Probe>(file, &bad).unwrap_err();
    assert_eq!(err.key, "width_mm");
    let reference = reference_point(&[
        v(-10.0, 0.0, -100.0),
        v(30.0, 20.0, 140.0),
        v(0.0, 5.0, 0.0),
    ]);
    assert_eq!(reference, Some(v(10.0, 10.0, 20.0)));
    assert_eq!(reference_point(&[]), None);
}

mod clipping_property {
    use super::*;
    use proptest::prelude::*;

    /// Fraction in the FOV estimated by dense sampling of each segment (midpoint rule).
    fn sampled_fraction(f: &ProbeFrame, poly: &[Vector3<f64>]) -> f64 {
        let (mut inside, mut total) = (0.0, 0.0);
        for w in poly.windows(2) {
            let n = 4000;
            let len = (w[1] - w[0]).norm() / n as f64;
            for j in 0..n {
                let p = w[0] + (w[1] - w[0]) * ((j as f64 + 0.5) / n as f64);
                total += len;
                if f.contains(&p) {
                    inside += len;
                }
            }
        }
        inside / total
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 64,
            // A fixed seed keeps the test deterministic; nothing is persisted.
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
            failure_persistence: None,
            ..ProptestConfig::default()
        })]
        #[test]
        fn exact_clip_agrees_with_dense_sampling(
            coords in proptest::collection::vec((-20.0f64..20.0, -10.0f64..10.0, -50.0f64..50.0), 2..6),
            yaw in -40.0f64..40.0,
            pitch in -20.0f64..20.0,
        ) {
            let poly: Vec<_> = coords.iter().map(|&(x, y, z)| v(x, y, z)).collect();
            prop_assume!(polyline_length(&poly) > 1.0);
            let probe = Probe { yaw_deg: yaw, pitch_deg: pitch, ..Probe::clark_franz([1.0, -2.0]) };
            let f = ProbeFrame::new(&probe, v(0.0, 0.0, 0.0)).unwrap();
            let clip = clip_to_fov(&f, 0, &poly).unwrap();
            prop_assert!((0.0..=1.0).contains(&clip.fraction_in_fov));
            prop_assert!((clip.fraction_in_fov - sampled_fraction(&f, &poly)).abs() < 2e-3);
            // Every piece point is in the FOV (up to rounding on the boundary).
            for piece in &clip.pieces {
                for p in piece {
                    let q = f.to_probe(p);
                    prop_assert!(q.a.abs() <= 30.0 + 1e-9 && q.c.abs() <= 7.5 + 1e-9);
                }
            }
        }
    }
}

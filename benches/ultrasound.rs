//! Benchmark of the simulated ultrasound measurement (§4.3.5): a synthetic muscle slab with
//! 400 curved fascicles of 100 points each and two aponeurosis surfaces of ~12,000 vertices each,
//! measured (relaxed and contracted images, then the Table 4.3 rows) at one probe position and at
//! 100 probe positions (a 10 × 10 grid of offsets, x ∈ [−15, 15] mm, z ∈ [−30, 30] mm).

use fascicle::ultrasound::{
    measure_pair, summarize, Filters, PairOptions, Pennation3d, Probe, StateGeometry,
};
use nalgebra::Vector3;

struct Model {
    fascicles: Vec<Vec<Vector3<f64>>>,
    superficial: Vec<Vector3<f64>>,
    deep: Vec<Vector3<f64>>,
    pennation: Vec<f64>,
}

/// A slab 50 mm wide, 240 mm long, `thickness` mm thick, with fascicles at `angle_deg` to the
/// aponeuroses, bowed sideways and in depth.
fn model(thickness: f64, angle_deg: f64) -> Model {
    let plane = |y: f64| {
        let mut out = Vec::new();
        for i in 0..=50 {
            for k in 0..=240 {
                out.push(Vector3::new(-25.0 + i as f64, y, -120.0 + k as f64));
            }
        }
        out
    };
    let angle = angle_deg.to_radians();
    let length = thickness / angle.sin();
    let mut fascicles = Vec::with_capacity(400);
    for i in 0..20 {
        for k in 0..20 {
            let (x0, z0) = (-23.0 + 2.4 * i as f64, -110.0 + 10.0 * k as f64);
            let points = (0..100)
                .map(|j| {
                    let t = j as f64 / 99.0;
                    let bow = (std::f64::consts::PI * t).sin();
                    Vector3::new(
                        x0 + 2.0 * bow,
                        thickness * t + 0.3 * bow,
                        z0 + length * angle.cos() * t,
                    )
                })
                .collect();
            fascicles.push(points);
        }
    }
    Model {
        fascicles,
        superficial: plane(thickness),
        deep: plane(0.0),
        pennation: vec![angle; 400],
    }
}

fn measure_at(relaxed: &Model, contracted: &Model, offset: [f64; 2]) -> usize {
    let r = StateGeometry {
        fascicles: &relaxed.fascicles,
        superficial_vertices: &relaxed.superficial,
        deep_vertices: &relaxed.deep,
    };
    let c = StateGeometry {
        fascicles: &contracted.fascicles,
        superficial_vertices: &contracted.superficial,
        deep_vertices: &contracted.deep,
    };
    let pair = measure_pair(
        &Probe::clark_franz(offset),
        Vector3::new(0.0, 10.0, 0.0),
        &r,
        &c,
        &PairOptions::default(),
    )
    .expect("the synthetic model is valid");
    let table = summarize(
        &pair,
        Pennation3d {
            relaxed: &relaxed.pennation,
            contracted: &contracted.pennation,
        },
        &Filters::default(),
    )
    .expect("one angle per fascicle");
    table.linearized.relaxed.n_in_fov
}

fn models() -> (Model, Model) {
    (model(20.0, 20.0), model(20.0, 25.0))
}

#[divan::bench(sample_count = 20)]
fn one_probe_position(bencher: divan::Bencher) {
    let (relaxed, contracted) = models();
    bencher.bench(|| measure_at(&relaxed, &contracted, divan::black_box([0.0, 0.0])));
}

#[divan::bench(sample_count = 5)]
fn hundred_probe_positions(bencher: divan::Bencher) {
    let (relaxed, contracted) = models();
    let offsets: Vec<[f64; 2]> = (0..10)
        .flat_map(|i| {
            (0..10).map(move |k| [-15.0 + 30.0 * i as f64 / 9.0, -30.0 + 60.0 * k as f64 / 9.0])
        })
        .collect();
    bencher.bench(|| {
        offsets
            .iter()
            .map(|&o| measure_at(&relaxed, &contracted, divan::black_box(o)))
            .sum::<usize>()
    });
}

fn main() {
    divan::main();
}

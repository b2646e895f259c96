//! B-mode-like ultrasound images of a simulated probe (§6.2, beyond the text; issue 6).
//!
//! The simulated probe of §4.3.5 ([`crate::ultrasound`]) yields, per image, the in-FOV fascicle
//! pieces and the two aponeuroses in the image plane `(a, d)` (along the probe, depth; mm). This
//! module renders them in the style of a brightness-mode frame, so that a simulated measurement can
//! be shown next to the kind of image it stands for. It is an illustration, not an acoustic
//! simulation: there is no wave propagation, only a tissue echogenicity map times speckle.
//!
//! **Window.** Columns span `a ∈ [−L/2, L/2]` (the probe length `L`), rows span
//! `d ∈ [d_top, d_top + D]` where `d_top` is the transducer face (the skin). Pixel `(i, j)` has
//! centre `(a, d) = (−L/2 + (i + ½) h, d_top + (j + ½) h)` for the pixel size `h`; the image is
//! `round(L / h)` × `round(D / h)` pixels.
//!
//! **Echogenicity** `E(a, d)` (amplitude, arbitrary units) is the maximum of the layers:
//! - background by region: skin line (`z = d − d_top < skin_mm`), subcutaneous tissue down to the
//!   superficial aponeurosis, hypoechoic muscle below it;
//! - hyperechoic aponeurosis bands and thin bright perimysium lines along the 2D fascicles, each a
//!   Gaussian profile `E_line · exp(−(r / w)²)` of the distance `r` to the polyline, `w` the band's
//!   half-width.
//!
//! **Speckle.** Fully developed speckle: a complex Gaussian field `g = I + iQ` (I, Q independent
//! standard normals per pixel from a fixed-seed splitmix64 generator and the Box–Muller transform)
//! is smoothed by a separable box kernel `w` (the resolution cell; wider along `a` than in depth),
//! and its modulus is scaled to unit mean:
//!
//! ```text
//! S = |w * g| / (σ √(π/2)),   σ² = Σ w²,
//! ```
//!
//! so `S` is Rayleigh distributed with mean 1 and `std/mean = √(4/π − 1) ≈ 0.523`.
//!
//! **Attenuation and TGC.** Amplitude decays with depth below the face as `exp(−α z)`; with
//! time-gain compensation on, the gain `exp(+α z)` cancels it exactly (ideal TGC):
//!
//! ```text
//! A = E · S · exp(−α z) · (TGC ? exp(α z) : 1).
//! ```
//!
//! **Display.** `grey = 255 · min(1, A / A_sat)^γ` (power-law compression, γ = 0.5 by default),
//! rounded; the RGB raster repeats the grey value in each channel and is PNG-encoded with
//! [`crate::report::png::encode_rgb`]. Everything is sequential and seeded: the same scene, options and
//! seed give the same bytes.

use nalgebra::Vector2;

/// A rejected B-mode input: what is wrong and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BmodeError {
    #[error("option `{field}`: expected {expected}")]
    InvalidOption {
        field: &'static str,
        expected: &'static str,
    },
    #[error("{what}: {reason}")]
    BadPolyline { what: String, reason: &'static str },
    #[error("image of {width} × {height} pixels: expected at most {max} pixels")]
    TooLarge {
        width: usize,
        height: usize,
        max: usize,
    },
}

/// The imaged part of the plane `(a, d)`, mm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ImageWindow {
    /// Probe length `L`: columns span `a ∈ [−L/2, L/2]`.
    pub length_mm: f64,
    /// Depth of the transducer face (skin), `d_top`.
    pub top_mm: f64,
    /// Imaged depth `D` below the face.
    pub depth_mm: f64,
}

impl ImageWindow {
    /// The window of `probe` whose face lies `subcutaneous_mm` above the shallowest point of the
    /// superficial aponeurosis, `depth_mm` deep.
    pub fn above(
        probe: &crate::ultrasound::Probe,
        superficial: &[Vector2<f64>],
        subcutaneous_mm: f64,
        depth_mm: f64,
    ) -> ImageWindow {
        let shallowest = superficial
            .iter()
            .map(|p| p.y)
            .fold(f64::INFINITY, f64::min);
        ImageWindow {
            length_mm: probe.length_mm,
            top_mm: shallowest - subcutaneous_mm,
            depth_mm,
        }
    }
}

/// What is in the image: polylines in image coordinates `Vector2 { x: a, y: d }`, mm.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub window: ImageWindow,
    /// Superficial aponeurosis (at least 2 points spanning some `a`).
    pub superficial: Vec<Vector2<f64>>,
    /// Deep aponeurosis (at least 2 points spanning some `a`).
    pub deep: Vec<Vector2<f64>>,
    /// Fascicle pieces (each at least 2 points), e.g. the pieces of
    /// [`crate::ultrasound::Curved2d`].
    pub fascicles: Vec<Vec<Vector2<f64>>>,
}

impl Scene {
    /// The scene of one simulated probe image (§4.3.5 steps 2–3): the fitted aponeurosis lines
    /// and the "2D but curved" fascicles, under a window whose face lies `subcutaneous_mm` above
    /// the superficial line's shallowest point, `depth_mm` deep.
    pub fn from_probe_image(
        probe: &crate::ultrasound::Probe,
        lines: &crate::ultrasound::AponeurosisPair,
        curved: &[crate::ultrasound::Curved2d],
        subcutaneous_mm: f64,
        depth_mm: f64,
    ) -> Scene {
        let superficial = line_polyline(&lines.superficial, probe.length_mm);
        Scene {
            window: ImageWindow::above(probe, &superficial, subcutaneous_mm, depth_mm),
            deep: line_polyline(&lines.deep, probe.length_mm),
            superficial,
            fascicles: curved
                .iter()
                .flat_map(|c| c.pieces.iter().cloned())
                .collect(),
        }
    }
}

/// The two-point polyline of a straight aponeurosis line across the window (extended 1 mm beyond
/// each edge).
pub fn line_polyline(
    line: &crate::ultrasound::AponeurosisLine,
    length_mm: f64,
) -> Vec<Vector2<f64>> {
    let half = 0.5 * length_mm + 1.0;
    vec![
        Vector2::new(-half, line.depth_at(-half)),
        Vector2::new(half, line.depth_at(half)),
    ]
}

/// Echo levels (amplitude before speckle) and band half-widths.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Echo {
    pub skin: f64,
    pub subcutaneous: f64,
    pub muscle: f64,
    pub aponeurosis: f64,
    pub perimysium: f64,
    /// Thickness of the bright skin line, mm.
    pub skin_mm: f64,
    /// Half-width `w` of the aponeurosis band profile, mm.
    pub aponeurosis_halfwidth_mm: f64,
    /// Half-width `w` of a perimysium line profile, mm.
    pub perimysium_halfwidth_mm: f64,
}

impl Default for Echo {
    fn default() -> Echo {
        Echo {
            skin: 0.9,
            subcutaneous: 0.3,
            muscle: 0.12,
            aponeurosis: 1.0,
            perimysium: 0.5,
            skin_mm: 0.6,
            aponeurosis_halfwidth_mm: 0.6,
            perimysium_halfwidth_mm: 0.2,
        }
    }
}

/// Rendering options.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BmodeOptions {
    /// Pixel size `h`, mm.
    pub pixel_mm: f64,
    /// Speckle seed.
    pub seed: u64,
    /// Amplitude attenuation `α`, 1/mm (0 = none).
    pub attenuation_per_mm: f64,
    /// Ideal time-gain compensation.
    pub tgc: bool,
    /// Speckle cell (box kernel) size along `a` and in depth, mm.
    pub speckle_cell_mm: [f64; 2],
    /// Amplitude shown as white.
    pub saturation: f64,
    /// Display exponent `γ`.
    pub gamma: f64,
    pub echo: Echo,
}

impl Default for BmodeOptions {
    fn default() -> BmodeOptions {
        BmodeOptions {
            pixel_mm: 0.2,
            seed: 1,
            attenuation_per_mm: 0.02,
            tgc: false,
            speckle_cell_mm: [0.6, 0.2],
            saturation: 2.0,
            gamma: 0.5,
            echo: Echo::default(),
        }
    }
}

/// The pixel grid of an image: `width × height` pixels of `pixel_mm` over `window`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PixelGrid {
    pub width: usize,
    pub height: usize,
    pub pixel_mm: f64,
    pub window: ImageWindow,
}

impl PixelGrid {
    /// Centre `(a, d)` of pixel `(col, row)`, mm.
    pub fn centre(&self, col: usize, row: usize) -> Vector2<f64> {
        Vector2::new(
            -0.5 * self.window.length_mm + (col as f64 + 0.5) * self.pixel_mm,
            self.window.top_mm + (row as f64 + 0.5) * self.pixel_mm,
        )
    }

    /// Fractional column and row coordinates of image point `(a, d)` (pixel edges at integers).
    fn cell(&self, p: Vector2<f64>) -> (f64, f64) {
        (
            ((p.x + 0.5 * self.window.length_mm) / self.pixel_mm).floor(),
            ((p.y - self.window.top_mm) / self.pixel_mm).floor(),
        )
    }

    /// Pixel `(col, row)` containing image point `(a, d)`, if inside the image.
    pub fn pixel_of(&self, p: Vector2<f64>) -> Option<(usize, usize)> {
        let (col, row) = self.cell(p);
        (col >= 0.0 && row >= 0.0 && col < self.width as f64 && row < self.height as f64)
            .then_some((col as usize, row as usize))
    }
}

/// A float amplitude raster `A` (row-major, row 0 at the face).
#[derive(Debug, Clone, PartialEq)]
pub struct AmplitudeMap {
    pub grid: PixelGrid,
    pub amplitude: Vec<f64>,
}

/// A grey B-mode-like image (row-major, row 0 at the face).
#[derive(Debug, Clone, PartialEq)]
pub struct BmodeImage {
    pub grid: PixelGrid,
    pub grey: Vec<u8>,
}

/// Largest image rendered (guards against absurd pixel sizes).
pub const MAX_PIXELS: usize = 1 << 24;

impl BmodeImage {
    /// Grey value at pixel `(col, row)`.
    pub fn at(&self, col: usize, row: usize) -> u8 {
        self.grey[row * self.grid.width + col]
    }

    /// RGB raster (grey in each channel), `width × height × 3` bytes.
    pub fn to_rgb(&self) -> Vec<u8> {
        self.grey.iter().flat_map(|&g| [g, g, g]).collect()
    }

    /// PNG bytes of the image.
    pub fn to_png(&self) -> Vec<u8> {
        crate::report::png::encode_rgb(
            self.grid.width as u32,
            self.grid.height as u32,
            &self.to_rgb(),
        )
    }
}

/// splitmix64 (Steele, Lea & Flood 2014): a small, fixed, portable generator.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1] (53 bits).
    fn unit_open0(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Two independent standard normals (Box–Muller).
    fn normal_pair(&mut self) -> (f64, f64) {
        let r = (-2.0 * self.unit_open0().ln()).sqrt();
        let phi = 2.0 * std::f64::consts::PI * self.unit_open0();
        (r * phi.cos(), r * phi.sin())
    }
}

fn check_polyline(what: String, pts: &[Vector2<f64>]) -> Result<(), BmodeError> {
    if pts.len() < 2 {
        return Err(BmodeError::BadPolyline {
            what,
            reason: "expected at least 2 points",
        });
    }
    if !pts.iter().all(|p| p.x.is_finite() && p.y.is_finite()) {
        return Err(BmodeError::BadPolyline {
            what,
            reason: "expected finite coordinates (mm)",
        });
    }
    Ok(())
}

fn check_options(o: &BmodeOptions, w: &ImageWindow) -> Result<(usize, usize), BmodeError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let invalid = |field, expected| Err(BmodeError::InvalidOption { field, expected });
    if !positive(o.pixel_mm) {
        return invalid("pixel_mm", "a positive pixel size (mm)");
    }
    if !positive(w.length_mm) || !positive(w.depth_mm) || !w.top_mm.is_finite() {
        return invalid("window", "positive length and depth and a finite top (mm)");
    }
    if !(o.attenuation_per_mm.is_finite() && o.attenuation_per_mm >= 0.0) {
        return invalid("attenuation_per_mm", "a finite α ≥ 0 (1/mm)");
    }
    if !o.speckle_cell_mm.iter().all(|&c| c.is_finite() && c >= 0.0) {
        return invalid("speckle_cell_mm", "finite sizes ≥ 0 (mm)");
    }
    if !positive(o.saturation) || !positive(o.gamma) {
        return invalid("saturation/gamma", "positive values");
    }
    let e = &o.echo;
    let levels = [
        e.skin,
        e.subcutaneous,
        e.muscle,
        e.aponeurosis,
        e.perimysium,
    ];
    let valid = levels.iter().all(|&v| v.is_finite() && v >= 0.0)
        && e.skin_mm.is_finite()
        && e.skin_mm >= 0.0
        && positive(e.aponeurosis_halfwidth_mm)
        && positive(e.perimysium_halfwidth_mm);
    if !valid {
        return invalid("echo", "finite levels ≥ 0 and positive half-widths");
    }
    let width = (w.length_mm / o.pixel_mm).round();
    let height = (w.depth_mm / o.pixel_mm).round();
    if width < 1.0 || height < 1.0 || width * height > MAX_PIXELS as f64 {
        return Err(BmodeError::TooLarge {
            width: width as usize,
            height: height as usize,
            max: MAX_PIXELS,
        });
    }
    Ok((width as usize, height as usize))
}

/// Depth of a polyline at `a` (piecewise linear in `a`, extended with its end segments).
fn depth_along(pts: &[Vector2<f64>], a: f64) -> f64 {
    let mut sorted: Vec<Vector2<f64>> = pts.to_vec();
    sorted.sort_by(|p, q| p.x.total_cmp(&q.x));
    let seg = sorted
        .windows(2)
        .filter(|w| w[1].x > w[0].x)
        .find(|w| a <= w[1].x)
        .or_else(|| sorted.windows(2).rfind(|w| w[1].x > w[0].x));
    match seg {
        Some(w) => w[0].y + (w[1].y - w[0].y) * (a - w[0].x) / (w[1].x - w[0].x),
        // All points at one `a`: the mean depth.
        None => sorted.iter().map(|p| p.y).sum::<f64>() / sorted.len() as f64,
    }
}

/// Raises `layer` to the Gaussian band `level · exp(−(r/w)²)` around the polyline `pts`.
fn draw_band(grid: &PixelGrid, layer: &mut [f64], pts: &[Vector2<f64>], level: f64, w: f64) {
    let reach = Vector2::new(3.0 * w, 3.0 * w);
    for seg in pts.windows(2) {
        let (p, q) = (seg[0], seg[1]);
        let (c0, r0) = grid.cell(p.inf(&q) - reach);
        let (c1, r1) = grid.cell(p.sup(&q) + reach);
        let (c1, r1) = (
            c1.min(grid.width as f64 - 1.0),
            r1.min(grid.height as f64 - 1.0),
        );
        if c1 < 0.0 || r1 < 0.0 {
            continue;
        }
        let (c0, r0) = (c0.max(0.0) as usize, r0.max(0.0) as usize);
        let dir = q - p;
        let len2 = dir.norm_squared();
        for row in r0..=r1 as usize {
            for col in c0..=c1 as usize {
                let x = grid.centre(col, row);
                let s = if len2 > 0.0 {
                    ((x - p).dot(&dir) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let r = (x - (p + dir * s)).norm();
                let cell = &mut layer[row * grid.width + col];
                *cell = cell.max(level * (-(r / w).powi(2)).exp());
            }
        }
    }
}

/// Unit-mean Rayleigh speckle of `width × height` pixels (see the module text).
fn speckle(width: usize, height: usize, kernel: [usize; 2], seed: u64) -> Vec<f64> {
    let mut rng = SplitMix64(seed);
    let n = width * height;
    let mut re = Vec::with_capacity(n);
    let mut im = Vec::with_capacity(n);
    for _ in 0..n {
        let (a, b) = rng.normal_pair();
        re.push(a);
        im.push(b);
    }
    let [ka, kd] = kernel;
    let smooth = |f: &[f64]| -> Vec<f64> {
        // Box sums (unnormalised) along a, then along d, with wrap-around so every pixel sums the
        // same number of independent samples.
        let mut along = vec![0.0; n];
        for row in 0..height {
            for col in 0..width {
                let mut s = 0.0;
                for k in 0..ka {
                    s += f[row * width + (col + k) % width];
                }
                along[row * width + col] = s;
            }
        }
        let mut out = vec![0.0; n];
        for row in 0..height {
            for col in 0..width {
                let mut s = 0.0;
                for k in 0..kd {
                    s += along[((row + k) % height) * width + col];
                }
                out[row * width + col] = s;
            }
        }
        out
    };
    let (re, im) = (smooth(&re), smooth(&im));
    // Σ w² for a box of ka·kd unit weights.
    let sigma = ((ka * kd) as f64).sqrt();
    let mean = sigma * (0.5 * std::f64::consts::PI).sqrt();
    re.iter()
        .zip(&im)
        .map(|(a, b)| (a * a + b * b).sqrt() / mean)
        .collect()
}

/// Renders the amplitude `A` of the scene (before display compression).
pub fn render_amplitude(scene: &Scene, options: &BmodeOptions) -> Result<AmplitudeMap, BmodeError> {
    let (width, height) = check_options(options, &scene.window)?;
    check_polyline("superficial aponeurosis".into(), &scene.superficial)?;
    check_polyline("deep aponeurosis".into(), &scene.deep)?;
    for (i, f) in scene.fascicles.iter().enumerate() {
        check_polyline(format!("fascicle piece {i}"), f)?;
    }
    let e = options.echo;
    let grid = PixelGrid {
        width,
        height,
        pixel_mm: options.pixel_mm,
        window: scene.window,
    };
    // Background by region, column by column.
    let mut echo = vec![0.0; width * height];
    for col in 0..width {
        let a = grid.centre(col, 0).x;
        let superficial = depth_along(&scene.superficial, a);
        for row in 0..height {
            let d = grid.centre(col, row).y;
            echo[row * width + col] = if d - scene.window.top_mm < e.skin_mm {
                e.skin
            } else if d < superficial {
                e.subcutaneous
            } else {
                e.muscle
            };
        }
    }
    for piece in &scene.fascicles {
        draw_band(
            &grid,
            &mut echo,
            piece,
            e.perimysium,
            e.perimysium_halfwidth_mm,
        );
    }
    for line in [&scene.superficial, &scene.deep] {
        draw_band(
            &grid,
            &mut echo,
            line,
            e.aponeurosis,
            e.aponeurosis_halfwidth_mm,
        );
    }
    let cells = options
        .speckle_cell_mm
        .map(|c| ((c / options.pixel_mm).round() as usize).max(1));
    let spk = speckle(
        width,
        height,
        [cells[0].min(width), cells[1].min(height)],
        options.seed,
    );
    let alpha = options.attenuation_per_mm;
    let mut amplitude = vec![0.0; width * height];
    for row in 0..height {
        let z = grid.centre(0, row).y - scene.window.top_mm;
        // Ideal TGC: the gain exp(+α z) cancels the attenuation exp(−α z) exactly.
        let gain = if options.tgc { 1.0 } else { (-alpha * z).exp() };
        for col in 0..width {
            let i = row * width + col;
            amplitude[i] = echo[i] * spk[i] * gain;
        }
    }
    Ok(AmplitudeMap { grid, amplitude })
}

/// Renders the scene as a grey B-mode-like image (see the module text for the display map).
pub fn render(scene: &Scene, options: &BmodeOptions) -> Result<BmodeImage, BmodeError> {
    let map = render_amplitude(scene, options)?;
    let grey = map
        .amplitude
        .iter()
        .map(|&v| (255.0 * (v / options.saturation).min(1.0).powf(options.gamma)).round() as u8)
        .collect();
    Ok(BmodeImage {
        grid: map.grid,
        grey,
    })
}

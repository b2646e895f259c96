//! PNG encoding of an RGB raster (figures that suit a raster, such as simulated B-mode images),
//! with fixed compression settings so the bytes are the same on every run.

/// Encodes `rgb` (`width × height × 3` bytes, row-major) as PNG.
pub fn encode_rgb(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Default);
        let mut writer = encoder.write_header().expect("PNG header into memory");
        writer.write_image_data(rgb).expect("PNG data into memory");
    }
    out
}

//! A figure of a chapter: its SVG (and PNG where a raster suits), the plotted series as CSV beside
//! it (so the numbers behind a figure are pinned too), and the command and inputs that made it.

/// One figure, fully rendered in memory; the build writes it to `figures/`.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem, e.g. `ch3_fig3_2c_fiber_length_histogram`.
    pub id: String,
    pub title: String,
    pub caption: String,
    pub svg: String,
    pub png: Option<Vec<u8>>,
    /// The plotted series: a header line and one row per point.
    pub series_csv: String,
    pub command: String,
    pub inputs: Vec<String>,
}

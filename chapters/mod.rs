//! The chapters of the dissertation, each a thin script over the core (DESIGN.md, "Layout").

use crate::chapter::ChapterEntry;

pub mod ch3_ex_vivo;
pub mod ch4_fe_ultrasound;
pub mod ch5_error_study;
pub mod ch6_extensions;

static ALL: [ChapterEntry; 4] = [
    ch3_ex_vivo::ENTRY,
    ch4_fe_ultrasound::ENTRY,
    ch5_error_study::ENTRY,
    ch6_extensions::ENTRY,
];

/// Every chapter, in the dissertation's order.
pub fn all() -> &'static [ChapterEntry] {
    &ALL
}

//! The chapters of the dissertation, each a thin script over the core (DESIGN.md, "Layout").

use crate::chapter::ChapterEntry;

pub mod ch3_ex_vivo;
pub mod ch4_fe_ultrasound;
pub mod ch5_error_study;

static ALL: [ChapterEntry; 3] = [
    ch3_ex_vivo::ENTRY,
    ch4_fe_ultrasound::ENTRY,
    ch5_error_study::ENTRY,
];

/// Every chapter, in the dissertation's order.
pub fn all() -> &'static [ChapterEntry] {
    &ALL
}

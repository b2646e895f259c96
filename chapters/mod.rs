//! The chapters of the dissertation, each a thin script over the core (DESIGN.md, "Layout").

use crate::chapter::ChapterEntry;

pub mod ch3_ex_vivo;

static ALL: [ChapterEntry; 1] = [ch3_ex_vivo::ENTRY];

/// Every chapter, in the dissertation's order.
pub fn all() -> &'static [ChapterEntry] {
    &ALL
}

//! The report engine: named quantities, the dissertation's published numbers and their grades,
//! tables in the dissertation's rows and columns, figures, and the files a build writes
//! (the README, "The report").
//!
//! One registry of named quantities feeds the tables, the narrative, `results.json` and the golden
//! tests, so they cannot disagree.

pub mod figure;
pub mod golden;
pub mod grade;
pub mod inconsistencies;
pub mod output;
pub mod pages;
pub mod png;
pub mod published;
pub mod quantity;
pub mod render;
pub mod table;

pub use figure::Figure;
pub use grade::{Grade, GradeSummary};
pub use published::{Published, PublishedNumber, Role};
pub use quantity::{Quantity, Registry, Tolerance};
pub use table::{Cell, Table};

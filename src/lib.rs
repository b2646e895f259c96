//! fascicle: regenerates the computational results of the dissertation *Ex vivo- and in vivo-based
//! computational methods to model muscle structure and study 2D ultrasound measurements of 3D muscle
//! architecture* from first principles.
//!
//! The crate is one library (the shared core, `src/`) and the chapters (`chapters/`), compiled
//! into it, that call the core. Units inside the code: mm, MPa, radians; reports use degrees.
//! Axes: x mediolateral (+ lateral), y anteroposterior (+ posterior, superficial), z proximodistal
//! (+ proximal).

pub mod cache;
pub mod chapter;
pub mod fem;
pub mod flow;
pub mod formats;
pub mod geometry;
pub mod inputs;
pub mod mesh;
pub mod mg_model;
pub mod own_muscle;
pub mod pipeline;
pub mod plot;
pub mod quote;
pub mod report;
pub mod stats;
pub mod tract;
pub mod ultrasound;

#[path = "../chapters/mod.rs"]
pub mod chapters;
pub mod cli;
pub mod commands;

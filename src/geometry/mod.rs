//! Parametric geometry of the reconstructed muscles: smooth profiles (width and thickness along
//! the muscle) from which the chapters build their solids, since the photograph (chapter 3) and
//! the MR images (chapter 4) of the dissertation are not available.

pub mod mg;
pub mod profile;

pub use profile::{Profile, ProfileError};

//! # breakage: continuum breakage mechanics for crushable granular materials
//!
//! The breakage model of Einav (2007) with the coupling angle of Nguyen & Einav (2009), for
//! quartz sand and other crushable granular materials, with the grain size distribution
//! (GSD) tracked by the breakage variable `B`.
//!
//! Layers, each knowing only what it must:
//! - [`model`]: the physics, compression positive, Mandel tensors, no host conventions;
//! - [`gsd`]: grain size distributions, moments, grading index, characteristic sizes;
//! - [`abaqus`]: the one place that knows ABAQUS (signs, orderings, shear, plane stress,
//!   PROPS/STATEV layout);
//! - [`ffi`]: the `extern "C"` entry points (`umat_`, `breakage_umat`, the `breakage_*` C
//!   API), thin wrappers inside a panic boundary.

pub mod abaqus;
pub mod ffi;
pub mod gsd;
pub mod model;

/// Library version (the crate version).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

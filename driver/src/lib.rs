//! The breakage driver: the roller-mill explicit finite-element solver (`mill`, any VUMAT)
//! and a single-material-point driver for any ABAQUS UMAT (the built-in breakage material
//! by default), both driven by TOML scenes.

pub mod calibration;
pub mod charts;
pub mod convergence;
pub mod energy_size;
pub mod files;
pub mod fit;
pub mod library;
pub mod mill;
pub mod point;

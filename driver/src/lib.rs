//! The breakage driver: the roller-mill explicit finite-element solver (`mill/`, any VUMAT)
//! and the material-point driver for any ABAQUS UMAT (`point/`, the built-in breakage
//! material by default), both driven by TOML scenes, and what both use (calibration,
//! charts, the energy-size relations).

pub mod calibration;
pub mod charts;
pub mod energy_size;
pub mod files;
pub mod fit;
pub mod library;
pub mod mill;
pub mod point;
pub mod progress;

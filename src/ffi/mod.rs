//! The `extern "C"` entry points, and nothing else: each is a thin wrapper that turns
//! pointers into slices inside a panic boundary and calls the safe layers.
//!
//! | symbol | for |
//! |---|---|
//! | [`umat_`] | hosts that call an ABAQUS/Standard UMAT directly (CalculiX, MOOSE, drivers) |
//! | [`breakage_umat`] | the Fortran shim that ABAQUS compiles; returns a status and a message |
//! | `vumat_` | hosts that call an ABAQUS/Explicit VUMAT directly (double precision) |
//! | [`breakage_vumat_f64`], [`breakage_vumat_f32`] | the Fortran VUMAT shim, in either precision |
//! | `breakage_*` | the small C API: one material point, metadata, GSD helpers, version |

mod boundary;
mod capi;
mod umat;
mod vumat;

pub use boundary::BreakageStatus;
pub use capi::*;
pub use umat::breakage_umat;
#[cfg(feature = "direct-abi")]
pub use umat::umat_;
#[cfg(feature = "direct-abi")]
pub use vumat::vumat_;
pub use vumat::{breakage_vumat_f32, breakage_vumat_f64};

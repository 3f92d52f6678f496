//! # abaqus-host: calling ABAQUS user materials from Rust, written once
//!
//! The host side of the ABAQUS/Standard UMAT and ABAQUS/Explicit VUMAT calling conventions,
//! for any library that implements them (ours, a third-party Fortran material compiled by
//! gfortran, a C material):
//!
//! - [`UmatFn`] and [`VumatFn`]: the exact function types, every argument by reference,
//!   then the hidden length of CMNAME by value, as gfortran (8 and later) and Intel Fortran
//!   on x86_64 pass it (`size_t`). A callee that does not declare the length ignores it; one
//!   that declares `CHARACTER*(*) CMNAME` needs it.
//! - [`Library`]: a shared library opened at run time, with the loader's own reason when it
//!   cannot be (missing file, missing dependency, missing symbol).
//! - [`UmatCall`]: every argument of one UMAT call, preallocated, for a material point.
//! - [`VumatBlock`]: every array of one VUMAT call for a block of points, column-major
//!   `(nblock, ncomp)` as ABAQUS/Explicit lays them out, preallocated and resizable within
//!   its capacity without allocating, with the packaging call; in double precision or, as
//!   `VumatBlock<f32>` ([`Real`]), in single.
//! - [`call_vumat!`]: the 33-argument call of a block, plus whatever trailing arguments an
//!   entry point adds (a status entry's message buffer).
//!
//! This crate knows nothing of any particular material.

mod abi;
mod library;
mod umat;
mod vumat;

pub use abi::{cmname, UmatFn, VumatFn, CMNAME_LEN};
pub use library::Library;
pub use umat::UmatCall;
pub use vumat::{BlockShape, Real, VumatBlock};

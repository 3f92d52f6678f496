//! The one place that knows ABAQUS: tension-positive signs, component orderings,
//! engineering shear, the supported (NDI, NSHR) combinations, plane stress, and the
//! PROPS / STATEV layout. The model ([`crate::model`]) is compression positive and works on
//! Mandel vectors; everything here converts to and from it.

pub mod convert;
pub mod explicit;
pub mod layout;
pub mod standard;

pub use convert::{ExplicitLayout, Hypothesis};
pub use layout::{PROPS, STATEV};
pub use standard::{standard_update, Failure, StandardResult, Where};

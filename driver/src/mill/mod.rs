//! The roller-mill case, an application of the explicit solver (`explicit-fe`) that calls
//! the material through the VUMAT entry: the mill scene, what the mill adds to the solver
//! (gap-line crossings, freezing and conveying of the product), its reports and the studies.
//! This file only names the modules.

pub mod budget;
pub mod checkpoint;
pub mod fields;
pub mod figures;
pub mod material;
pub mod outcome;
pub mod outputs;
pub mod parameters;
pub mod plots;
pub mod report;
pub mod run;
pub mod sampling;
pub mod scene;
pub mod sensitivity;
pub mod series;
pub mod steady;
pub mod summary;
pub mod sweep;
pub mod vtk;
pub mod window;

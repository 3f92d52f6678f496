//! The roller-mill case: a 2D plane-strain explicit dynamic finite-element solver that calls
//! the material through the VUMAT entry, the mill scene, its reports and the studies.

pub mod mesh;
pub mod run;
pub mod scene;
pub mod solver;
pub mod vumat;
pub mod report;

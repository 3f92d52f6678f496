//! # explicit-fe: a small explicit dynamic finite-element solver for any VUMAT
//!
//! 2D plane strain, updated Lagrangian, 4-node quadrilaterals with one-point integration and
//! Flanagan–Belytschko or physical (assumed-strain) hourglass control, or fully integrated
//! (2 x 2 points, mean dilatation; [`Formulation`]), linear and quadratic bulk viscosity, central
//! differences with lumped mass, the Green–Naghdi corotational stress update through an
//! ABAQUS/Explicit VUMAT called in blocks in parallel, penalty contact with analytical rigid
//! surfaces (a turning roller with Coulomb friction, a wall), prescribed velocities,
//! follower pressure, gravity, mass scaling, element birth at an inflow boundary, and the energy account as ABAQUS/Explicit keeps
//! it. It knows no particular material (the VUMAT is called through `abaqus-host`) and no
//! particular application (what one adds comes through [`Hooks`]).
//!
//! The stable time step follows the material's response, as ABAQUS/Explicit does for a
//! VUMAT, and reads no state variable: the packaging call's elastic response gives the first
//! bulk and shear moduli (or the problem's moduli stand); after that each increment's
//! stiffness along its own direction, relative to that of the first moduli, scales the first
//! dilatational modulus, and each element keeps the stiffest it has shown. The penalty
//! springs of the nodes touching or about to touch a surface are added to the nodal
//! stiffness.
//!
//! | module | what |
//! |---|---|
//! | [`mesh`] | structured quad meshes |
//! | `elem` | the elements' own state between steps |
//! | [`remap`] | the ALE remap of cell quantities between two meshes, knowing no material |
//! | [`ale`] | the ALE settings of a problem and what its remaps counted |
//! | [`params`] | every numerical setting, with its unit and default |
//! | [`problem`] | the problem: mesh, material, loads, surfaces, constraints, hooks |
//! | [`element`] | the quadrilateral's kinematics: gradients, deformation gradient, rotation, lengths |
//! | [`hourglass`] | hourglass control of the one-point element |
//! | `full` | the fully integrated element (2 x 2 points, mean dilatation): its kinematics and forces |
//! | [`stable`] | the stable step and the material's effective modulus that sets it |
//! | `pass` | the element pass: kinematics, the VUMAT call, forces, per block in parallel |
//! | `nodal` | nodal forces by kind and their work |
//! | [`nonlocal`] | a state variable averaged over a radius into a field variable |
//! | [`material`] | the material: a [`VumatEntry`], PROPS, state, name |
//! | [`contact`] | rigid roller and wall |
//! | [`energy`] | the energy account |
//! | [`inflow`] | a continuous feed: column rows born again at the top |
//! | [`solver`] | the step: velocities, positions, the passes, freezing, births, the ALE step, the results |
//! | [`error`] | why a run stopped |
//! | [`team`] | the threads of the parallel passes, awake between passes |
//!
//! The modules form a chain without cycles: `solver` uses the passes, `pass` the element,
//! hourglass, stable-step, material and problem modules, and none of those uses `solver`.

pub mod ale;
pub mod contact;
pub(crate) mod elem;
pub mod element;
pub mod energy;
pub mod error;
mod full;
pub mod hourglass;
pub mod inflow;
pub mod material;
pub mod mesh;
mod nodal;
pub mod nonlocal;
pub mod params;
mod pass;
pub mod problem;
pub mod remap;
pub mod solver;
pub mod stable;
pub mod team;

pub use ale::{Ale, AleCount};
pub use contact::{Roller, Wall};
pub use energy::Energy;
pub use error::SolveError;
pub use inflow::ColumnInflow;
pub use material::{CallStatus, Contract, Material, Vumat, VumatEntry, MAX_INTEGRATED};
pub use mesh::Mesh;
pub use nonlocal::{Averaging, STIFFNESS_PROBE};
pub use params::{Formulation, HourglassForm, SolverKeys, SolverParams};
pub use pass::IMPLAUSIBLE_STRESS;
pub use problem::{Hooks, NoHooks, Problem, FREEZE_INTERVAL, VARIABLE_CAP, VARIABLE_MARGIN};
pub use solver::checkpoint::Saved;
pub use solver::start::{SavedSurfaces, StartReport};
pub use solver::{Solver, Timers};
pub use stable::MODULUS_CAP;

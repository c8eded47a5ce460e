//! Soft-sphere discrete element engine for dense granular flows.
//!
//! Stages of a step (see [`sim::Simulation::step`]): half kick and drift ([`sim`]), neighbour
//! search when needed ([`neighbour`]), contact forces ([`forces`] with the laws of [`contact`]
//! and the level-set walls of [`wall`]), second half kick, then the stability [`guard`].
//! Scenes ([`scene`]) say what a run needs and the run builds only that; [`insert`] places
//! particles; [`output`] writes VTK, CSV and checkpoints; [`run`] drives a whole run.
#![warn(missing_docs)]

pub mod bench_state;
pub mod build_positions;
pub mod checkpoint;
pub mod contact;
pub mod error;
pub mod forces;
pub mod frozen;
pub mod guard;
pub mod history;
pub mod insert;
pub mod lanes;
pub mod lanes8;
pub mod neighbour;
pub mod output;
pub mod packing;
mod pair_lanes;
mod pair_lanes8;
pub mod particles;
pub mod run;
pub mod scene;
pub mod sim;
pub mod traffic;
pub mod vec3;
pub mod wall;

pub use error::{DemError, Result};
pub use scene::Scene;
pub use sim::Simulation;

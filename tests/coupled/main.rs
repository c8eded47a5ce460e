//! The mechanics of a coupled run: the DEM side against a scripted fluid side, the in-process
//! library, `--steps`, the front-face record.

#[path = "../support/mod.rs"]
mod support;

mod dem_side;
mod front_record;
mod in_process;
mod steps;

//! Stiff and extreme cases: stiff springs and time steps past the limit, jets at 200 and
//! 400 m/s into a packed bed, cut cells down to a volume fraction of 1e-4.

// both support modules load tests/support/beads.rs, the one set of bead constants
#[allow(clippy::duplicate_mod)]
#[path = "../../dem/tests/common/mod.rs"]
mod dem_common;
#[path = "../support/mod.rs"]
mod support;

mod cut_cell_slivers;
mod dem_stiff;
mod jets;

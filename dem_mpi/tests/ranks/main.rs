//! The DEM on 2 MPI ranks against one: bad input, the LIGGGHTS pairs, resume, a contact
//! sliding across a subdomain face, the final state against one rank.

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod regression_pairs;
mod resume;
mod sliding_across_face;
mod snapshots;
mod two_ranks_vs_one;

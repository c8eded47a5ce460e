//! Error type of the coupling crate: every variant names the offending field, its value and
//! what was allowed, so a message read in a log is enough to find the cause.

use thiserror::Error;

/// Everything that can go wrong in the coupling crate.
#[derive(Debug, Error)]
pub enum CouplingError {
    /// A numeric parameter lies outside its allowed range.
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Name of the parameter (with its unit where it has one).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// Two lengths that must agree do not.
    #[error("{field}: length {got} does not match the expected {expected}")]
    LengthMismatch {
        /// Name of the slice or field.
        field: &'static str,
        /// The length given.
        got: usize,
        /// The length required.
        expected: usize,
    },
    /// A grid has no fluid cell at all, so nothing can be deposited or interpolated.
    #[error("coupling grid has no fluid cell (every fluid_fraction is 0)")]
    NoFluidCell,
    /// The particles' total volume exceeds what the fluid cells can hold at the maximum packing.
    #[error(
        "particle volume {solid_volume} m^3 exceeds the grid's capacity {capacity} m^3 \
         (max_solid_fraction times the fluid volume of all cells)"
    )]
    InsufficientCapacity {
        /// Total particle volume to deposit (m^3).
        solid_volume: f64,
        /// Total capacity of the fluid cells at the maximum packing (m^3).
        capacity: f64,
    },
    /// A cell's excess solid volume found no room within [`crate::redistribute::REDISTRIBUTION_REACH`]
    /// cells: the particles are packed above `max_solid_fraction` over a wide region.
    #[error(
        "the particle volume around coupling cell {cell:?} exceeds coupling.max_solid_fraction = \
         {max_solid_fraction} over a region wider than {reach} cells in every direction \
         ({overfull_cells} of {fluid_cells} fluid cells are over it): the particles are packed \
         more densely than the coupling allows (for example a touching hcp lattice, solid \
         fraction 0.74); start from a looser packing (a larger [[insert]] spacing) or raise \
         coupling.max_solid_fraction (allowed below 1)"
    )]
    OverpackedRegion {
        /// (i, j, k) of the cell whose excess could not be placed.
        cell: [usize; 3],
        /// The limit, dimensionless.
        max_solid_fraction: f64,
        /// Search reach, cells.
        reach: usize,
        /// Cells above the limit before the redistribution.
        overfull_cells: usize,
        /// Cells with fluid volume.
        fluid_cells: usize,
    },
    /// A value to be sent is NaN or infinite.
    #[error("message word {word} is {value}, not finite")]
    NonFinite {
        /// Index of the word in the message (header included).
        word: usize,
        /// The value.
        value: f64,
    },
    /// The other process broke the protocol or failed; the text says which side and where.
    #[error("{0}")]
    Protocol(String),
    /// The handshake found the two sides disagree (version, grid, fields or leader).
    #[error("handshake mismatch in {what}: this side ({this_side}) has {ours}, peer ({peer_side}) has {theirs}")]
    HandshakeMismatch {
        /// Which item differs ("protocol version", "grid counts", ...).
        what: &'static str,
        /// Name of this side ("dem" or "fluid").
        this_side: &'static str,
        /// This side's value, formatted.
        ours: String,
        /// Name of the peer side.
        peer_side: &'static str,
        /// The peer's value, formatted.
        theirs: String,
    },
    /// The peer did not answer within the timeout, or its node is dead.
    #[error(
        "peer '{peer}' is dead or not answering (waited {waited_s:.1} s); \
         last completed step: {last_step}"
    )]
    PeerLost {
        /// Name of the peer side.
        peer: &'static str,
        /// Seconds waited before giving up.
        waited_s: f64,
        /// Index of the last step both sides completed (`none` before the first step).
        last_step: String,
    },
    /// Not enough free space in /dev/shm for the channels' shared memory.
    #[error(
        "/dev/shm has {available} bytes free but the coupling channels need about {needed} bytes; \
         enlarge /dev/shm (e.g. `docker run --shm-size`, or `mount -o remount,size=... /dev/shm`) \
         or use a coarser grid"
    )]
    SharedMemoryTooSmall {
        /// Free bytes found in /dev/shm.
        available: u64,
        /// Bytes the channels will map.
        needed: u64,
    },
    /// An error reported by iceoryx2, with the operation that failed.
    #[error("iceoryx2 {operation} failed: {detail}")]
    Transport {
        /// What we were doing ("create node", "loan sample", ...).
        operation: &'static str,
        /// iceoryx2's error, formatted.
        detail: String,
    },
}

/// Result alias of the coupling crate.
pub type Result<T> = std::result::Result<T, CouplingError>;

//! The coupling's physics: deposition conserving volume, the drag laws against their published
//! forms, interpolation.

mod deposition_conservation;
mod drag_laws;
mod interpolation;

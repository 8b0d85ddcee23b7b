//! What lets a walk skip work: the macrocell grid of value ranges, activity, clearances and
//! majorants ([`macrocell`]), the finer value ranges of the range-skipping sinks
//! ([`bricks`]), its walk along a ray ([`intervals`]), the per-cell occupancy bits of the
//! fast path ([`occupancy`]) and the majorants the path tracer's tracking walks
//! ([`tracking_grid`]).

pub(super) mod bricks;
pub(super) mod intervals;
pub(super) mod macrocell;
pub(super) mod occupancy;
pub(super) mod tracking_grid;

//! What lets a walk skip work: the macrocell grid of value ranges, activity, clearances and
//! majorants ([`macrocell`]), the finer value ranges of the range-skipping sinks
//! ([`bricks`]), its walk along a ray ([`intervals`]), and the per-cell occupancy
//! bits of the fast path ([`occupancy`]).

pub(super) mod bricks;
pub(super) mod intervals;
pub(super) mod macrocell;
pub(super) mod occupancy;

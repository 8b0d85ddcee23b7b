//! Path tracing of scattering media: delta and ratio tracking over the macrocells' local
//! majorants (`tracking`) and the radiance of one path (`radiance`).

pub(super) mod radiance;
pub(super) mod tracking;

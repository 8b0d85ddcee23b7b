//! What a volume is as a material: its shading model, Phong coefficients, shadow method and
//! scattering parameters ([`shading`]), and the phase function of a scattering medium
//! ([`phase`]).

pub(super) mod phase;
pub(super) mod shading;

//! What a volume is as a material: the [`material`] a volume carries (shading model, clip
//! planes, termination, absorption), the parameter types of its models ([`shading`]), and the
//! phase function of a scattering medium ([`phase`]).

pub(super) mod material;
pub(super) mod mode;
pub(super) mod phase;
pub(super) mod shading;

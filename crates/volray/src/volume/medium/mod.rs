//! What a volume is as a material: the [`material`] a volume carries (shading model, clip
//! planes, termination, absorption), what is cut away besides the clip planes ([`cut`]: a crop
//! box and a clip sphere), the parameter types of its models ([`shading`]), and the phase
//! function of a scattering medium ([`phase`]).

pub(super) mod cut;
pub(super) mod iso_normal;
pub(super) mod material;
pub(super) mod mode;
pub(super) mod phase;
pub(super) mod reach;
pub(super) mod shading;

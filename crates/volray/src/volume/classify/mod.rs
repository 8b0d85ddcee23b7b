//! Classification: the transfer function from value to colour and attenuation, rescaled to a
//! per-step opacity ([`transfer`]), its dense table for the fast path ([`transfer_table`]), and
//! the built-in presets ([`presets`]), the gradient opacity curve ([`gradient_opacity`]) and
//! the pre-integrated segment table ([`preintegrated`]).

pub(super) mod gradient_opacity;
pub(super) mod preintegrated;
pub(super) mod presets;
pub(super) mod transfer;
pub(super) mod transfer_table;

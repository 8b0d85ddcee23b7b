//! Ray casting: the Whitted-style tracer (`trace`), the composite sink and the march it drives
//! (`composite`, `march`, with the packet compositing of `packet_composite`), sample shading
//! (`sample_shading`, and `ray_lights` for the headlight), light grids for self-shadowing
//! (`light_grid`), and the other modes' sinks: projections (`projection`), isosurfaces
//! (`isosurface`), the caps of cut faces (`cap`) and the spans where volumes overlap
//! (`blend`).

pub(super) mod blend;
pub(super) mod cap;
pub(super) mod composite;
pub(super) mod isosurface;
pub(super) mod light_grid;
pub(super) mod march;
pub(super) mod packet_composite;
pub(super) mod projection;
pub(super) mod ray_lights;
pub(super) mod sample_shading;
pub(super) mod trace;

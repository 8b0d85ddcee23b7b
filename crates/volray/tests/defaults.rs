//! One set of defaults: a volume built in code and one read from a scene file that leaves the
//! keys out get the same shading, termination, Phong coefficients and shadow method.

mod common;

use common::{repo, scratch};
use volray::color::Rgb;
use volray::io::load_scene;
use volray::math::{Aabb, Vec3};
use volray::volume::{
    ControlPoint, DEFAULT_TERMINATION, Grid, Lattice, StepSize, TransferFunction, Volume,
    VolumeShading, VoxelData,
};

#[test]
fn code_and_scene_files_share_the_volume_defaults() {
    let dir = scratch("defaults");
    let data = repo().join("examples/data/headsq_quarter_64x64x93_int16_le.raw");
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        format!(
            "[image]\nwidth = 8\nheight = 8\n\n[camera]\nkind = \"perspective\"\n\
             eye = [0, 0, 5]\nlookat = [0, 0, 0]\n\n[[volume]]\ndata = {:?}\n\
             dims = [64, 64, 93]\ntype = \"i16\"\ncolormap = \"ct-bone\"\n",
            data.to_str().unwrap()
        ),
    )
    .unwrap();
    let loaded = load_scene(&scene).unwrap().scene;
    std::fs::remove_dir_all(&dir).unwrap();
    let from_file = &loaded.volumes()[0];

    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap();
    let tf = TransferFunction::new(vec![ControlPoint {
        value: 0.0,
        color: Rgb::ONE,
        attenuation: 1.0,
    }])
    .unwrap();
    let data = VoxelData::U8(Grid::new([2, 2, 2], vec![0; 8]).unwrap());
    let in_code = Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0).unwrap();

    assert_eq!(in_code.material().shading(), VolumeShading::Phong);
    assert_eq!(in_code.material().termination(), DEFAULT_TERMINATION);
    assert_eq!(from_file.material(), in_code.material());
}

#[test]
fn the_scene_builder_and_scene_files_share_the_scene_defaults() {
    let dir = scratch("scene-defaults");
    let file = dir.join("scene.toml");
    std::fs::write(
        &file,
        "[image]\nwidth = 8\nheight = 6\n\n[camera]\nkind = \"perspective\"\n\
         eye = [0, 0, 5]\nlookat = [0, 0, 0]\n",
    )
    .unwrap();
    let from_file = load_scene(&file).unwrap().scene;
    std::fs::remove_dir_all(&dir).unwrap();
    let in_code = volray::scene::Scene::builder(*from_file.camera(), 8, 6)
        .build()
        .unwrap();
    assert_eq!(in_code.background(), from_file.background());
    assert_eq!(in_code.ambient(), from_file.ambient());
    assert_eq!(in_code.max_depth(), from_file.max_depth());
    assert_eq!(in_code.integrator(), from_file.integrator());
    assert_eq!(
        format!("{:?}", in_code.environment()),
        format!("{:?}", from_file.environment())
    );
}

//! Volumes held in memory and colormaps written inline: a scene built from memory renders as
//! the same scene read from files, and lent voxel memory is never written.

mod common;
use common::scratch;

use std::path::Path;
use std::sync::Arc;
use volray::io::npy::write_npy;
use volray::io::scene_build::{SceneInputs, scene_from_text_with};
use volray::io::{LoadedVolume, scene_from_text};
use volray::render::{RenderOptions, render};
use volray::volume::{Grid, VoxelBuffer, VoxelData};

#[derive(Debug)]
struct Lent(Vec<u16>);

impl VoxelBuffer<u16> for Lent {
    fn voxels(&self) -> &[u16] {
        &self.0
    }
}

fn ramp() -> Vec<u16> {
    (0..12 * 10 * 8).map(|i| ((i * 37) % 1000) as u16).collect()
}

fn scene_text(data: &str, colormap: &str) -> String {
    format!(
        "[image]\nwidth = 24\nheight = 20\n[camera]\nkind = \"perspective\"\n\
         eye = [2.0, -2.5, 1.5]\nlookat = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\n\
         [[light]]\nkind = \"headlight\"\n\
         [[volume]]\ndata = \"{data}\"\ncolormap = {colormap}\nshading = \"phong\"\n\
         center = [0.0, 0.0, 0.0]\nsize = 2.0\n"
    )
}

const POINTS: &str =
    "[[0.0, 0.0, 0.0, 0.0, 0.0], [500.0, 1.0, 0.5, 0.2, 2.0], [999.0, 1.0, 1.0, 1.0, 6.0]]";

#[test]
fn a_volume_in_memory_renders_as_the_same_voxels_read_from_a_file() {
    let dir = scratch("inputs");
    let grid = Grid::new([12, 10, 8], ramp()).unwrap();
    write_npy(&dir.join("ramp.npy"), &VoxelData::U16(grid)).unwrap();
    let colormap = dir.join("ramp.colormap.txt");
    std::fs::write(&colormap, "0 0 0 0 0\n500 1 0.5 0.2 2\n999 1 1 1 6\n").unwrap();
    let scene_path = dir.join("scene.toml");
    let from_file = scene_from_text(
        &scene_path,
        &scene_text("ramp.npy", "\"ramp.colormap.txt\""),
    )
    .unwrap();

    let lent = Arc::new(Lent(ramp()));
    let mut inputs = SceneInputs::new();
    let shared = Grid::shared([12, 10, 8], lent.clone()).unwrap();
    inputs.insert("ramp.npy", LoadedVolume::bare(VoxelData::U16(shared)));
    let text = scene_text("ramp.npy", POINTS);
    let from_memory = scene_from_text_with(&scene_path, &text, &inputs).unwrap();
    assert!(from_memory.data_files.is_empty(), "nothing was read");

    let options = RenderOptions {
        threads: 1,
        ..RenderOptions::default()
    };
    let (a, _) = render(&from_file.scene, options, &|_, _| {}).unwrap();
    let (b, _) = render(&from_memory.scene, options, &|_, _| {}).unwrap();
    assert_eq!(a.pixels(), b.pixels());
    assert!(
        a.pixels().iter().any(|p| p.max_element() > 0.05),
        "the volume shows"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_flip_of_lent_voxels_copies_them_and_leaves_the_lender_unchanged() {
    let lent = Arc::new(Lent(ramp()));
    let mut inputs = SceneInputs::new();
    let shared = Grid::shared([12, 10, 8], lent.clone()).unwrap();
    assert!(shared.is_shared());
    inputs.insert("ramp.npy", LoadedVolume::bare(VoxelData::U16(shared)));
    let text = scene_text("ramp.npy", POINTS) + "flip = [true, false, false]\n";
    let loaded = scene_from_text_with(Path::new("memory.toml"), &text, &inputs).unwrap();
    let data = loaded.scene.volumes()[0].data();
    assert_eq!(data.at(0, 0, 0), f32::from(lent.0[11]));
    assert_eq!(lent.0, ramp(), "the lent memory is never written");
}

#[test]
fn a_volume_in_memory_refuses_the_keys_of_a_raw_file() {
    let mut inputs = SceneInputs::new();
    let grid = Grid::new([12, 10, 8], ramp()).unwrap();
    inputs.insert("ramp.npy", LoadedVolume::bare(VoxelData::U16(grid)));
    let text = scene_text("ramp.npy", POINTS) + "dims = [12, 10, 8]\n";
    let err = scene_from_text_with(Path::new("memory.toml"), &text, &inputs).unwrap_err();
    assert!(err.to_string().contains("volume[0].dims"), "{err}");
}

#[test]
fn bad_inline_colormap_points_name_the_key() {
    let mut inputs = SceneInputs::new();
    let grid = Grid::new([12, 10, 8], ramp()).unwrap();
    inputs.insert("ramp.npy", LoadedVolume::bare(VoxelData::U16(grid)));
    for (points, says) in [
        (
            "[[10.0, 1.0, 1.0, 1.0, 1.0], [5.0, 1.0, 1.0, 1.0, 1.0]]",
            "increase",
        ),
        ("[[0.0, 1.0, -1.0, 1.0, 1.0]]", "negative"),
        ("[]", "at least one"),
    ] {
        let text = scene_text("ramp.npy", points);
        let err = scene_from_text_with(Path::new("memory.toml"), &text, &inputs).unwrap_err();
        let message = err.to_string();
        assert!(message.contains("volume[0].colormap"), "{message}");
        assert!(message.contains(says), "{points}: {message}");
    }
    let text = scene_text("ramp.npy", "[[0.0, 1.0, 1.0]]");
    let err = scene_from_text_with(Path::new("memory.toml"), &text, &inputs).unwrap_err();
    assert!(err.to_string().contains("memory.toml"), "{err}");
}

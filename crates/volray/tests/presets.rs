//! Transfer functions users already have, named in scene files: 3D Slicer's presets
//! (`slicer:NAME`) and ParaView's colour maps (`paraview:NAME` with an `opacity` ramp).

mod common;
use common::scratch;

use volray::io::presets::slicer::{attenuation, shipped_presets};
use volray::io::scene_from_text;
use volray::volume::VolumeShading;

/// A scene of one 8x8x8 u8 ramp volume (written beside it) with the given volume keys.
fn scene(name: &str, keys: &str) -> volray::Result<volray::io::scene_build::LoadedScene> {
    let dir = scratch(name);
    let voxels: Vec<u8> = (0..512).map(|i| (i % 8 * 30) as u8).collect();
    std::fs::write(dir.join("ramp.raw"), voxels).unwrap();
    let text = format!(
        "[image]\nwidth = 8\nheight = 8\n[camera]\nkind = \"perspective\"\neye = [0, -4, 0]\nlookat = [0, 0, 0]\nup = [0, 0, 1]\n[[volume]]\ndata = \"ramp.raw\"\n\
         dims = [8, 8, 8]\ntype = \"u8\"\n{keys}\n"
    );
    let result = scene_from_text(&dir.join("scene.toml"), &text);
    std::fs::remove_dir_all(&dir).unwrap();
    result
}

#[test]
fn a_slicer_preset_brings_its_opacity_colour_and_shading() {
    // 8 voxels of spacing 1 in a box of size 2: one world unit is 3.5 file units (mm).
    let loaded = scene("bone", "colormap = \"slicer:CT-Bone\"\nsize = 2.0").unwrap();
    let v = &loaded.scene.volumes()[0];
    let bone = shipped_presets()
        .0
        .into_iter()
        .find(|p| p.name == "CT-Bone")
        .unwrap();
    let phong = v.material().phong();
    assert_eq!(v.material().shading(), VolumeShading::Phong);
    assert_eq!(
        (
            phong.ambient,
            phong.diffuse,
            phong.specular,
            phong.shininess
        ),
        (
            bone.ambient,
            bone.diffuse,
            bone.specular,
            bone.specular_power
        )
    );
    // The opacity per millimetre, as attenuation per world unit of 3.5 mm.
    let (x, a) = bone.scalar_opacity[2];
    let (_, mu) = v.transfer().lookup(x);
    assert!((mu - attenuation(a, 1.0) * 3.5).abs() < 1e-3 * mu, "{mu}");
    // Keys given win over the preset's.
    let keyed = scene(
        "keyed",
        "colormap = \"slicer:CT-Bone\"\nshading = \"emission\"\nambient = 0.5",
    )
    .unwrap();
    assert_eq!(
        keyed.scene.volumes()[0].material().shading(),
        VolumeShading::Emission
    );
    assert_eq!(keyed.scene.volumes()[0].material().phong().ambient, 0.5);
    // CT-X-ray is not shaded in Slicer: emission here.
    let xray = scene("xray", "colormap = \"slicer:CT-X-ray\"").unwrap();
    assert_eq!(
        xray.scene.volumes()[0].material().shading(),
        VolumeShading::Emission
    );
    // uCT-Skull's gradient opacity is reported, not silently dropped.
    let skull = scene("skull", "colormap = \"slicer:uCT-Skull\"").unwrap();
    assert!(
        skull
            .warnings
            .iter()
            .any(|w| w.contains("gradient opacity of Slicer preset uCT-Skull")),
        "{:?}",
        skull.warnings
    );
}

#[test]
fn a_paraview_map_spans_the_data_range_with_the_opacity_ramp() {
    let loaded = scene(
        "viridis",
        "colormap = \"paraview:Viridis (matplotlib)\"\nopacity = [[30, 0], [210, 3]]",
    )
    .unwrap();
    let tf = loaded.scene.volumes()[0].transfer();
    let ((low, a0), (high, a1)) = (tf.lookup(0.0), tf.lookup(210.0));
    assert_eq!((a0, a1), (0.0, 3.0));
    assert!((tf.lookup(120.0).1 - 1.5).abs() < 1e-5);
    // Viridis runs from dark purple to yellow.
    assert!(
        low.z > low.x && high.x > high.z && high.y > high.z,
        "{low} {high}"
    );
}

#[test]
fn unknown_names_and_misplaced_keys_name_the_key() {
    for (keys, expect) in [
        (
            "colormap = \"slicer:CT-Nothing\"",
            "volume[0].colormap: no Slicer preset `CT-Nothing`; the presets are CT-AAA",
        ),
        (
            "colormap = \"paraview:Nothing\"",
            "volume[0].colormap: no ParaView colour map `Nothing`",
        ),
        (
            "colormap = \"grey\"\nopacity = [[0, 1]]",
            "volume[0].opacity: does not apply to a colormap other than paraview:",
        ),
        (
            "colormap = \"slicer:CT-Bone\"\nopacity = [[0, 1]]",
            "volume[0].opacity: does not apply to a Slicer preset",
        ),
        (
            "colormap = \"paraview:Jet\"\nrange = [3, 1]",
            "volume[0].range: expected [low, high] with low < high",
        ),
        (
            "colormap = \"paraview:Jet\"\nopacity = [[5, 1], [5, 2]]",
            "volume[0].opacity: expected [[value, attenuation], ...] with increasing values",
        ),
    ] {
        let Err(e) = scene("bad", keys) else {
            panic!("{keys}: accepted");
        };
        let e = e.to_string();
        assert!(e.contains(expect), "{keys}: {e}");
    }
}

#[test]
fn a_classification_spread_again_over_the_whole_range_names_the_scene_and_the_key() {
    use volray::io::scene_build::FittedTransfer;
    let mut loaded = scene("respread", "colormap = \"paraview:Jet\"").unwrap();
    // The build over the ramp's values 0 .. 210 spread the map over them.
    let fitted = loaded.value_ranges[0].fitted.clone();
    assert!(
        matches!(fitted, Some(FittedTransfer::ParaView { .. })),
        "{fitted:?}"
    );
    assert_eq!(loaded.value_ranges[0].values, Some((0.0, 210.0)));
    let file = std::path::Path::new("whole.toml");
    loaded.classify_over(file, &[Some((0.0, 420.0))]).unwrap();
    let tf = loaded.scene.volumes()[0].transfer();
    assert_eq!(
        tf.lookup(420.0),
        fitted.unwrap().over((0.0, 420.0)).unwrap().lookup(420.0)
    );
    // A recipe that cannot be spread is refused with the volume's key in the scene file.
    loaded.value_ranges[0].fitted = Some(FittedTransfer::ParaView {
        name: "Nothing".into(),
        opacity: None,
    });
    let e = loaded
        .classify_over(file, &[Some((0.0, 630.0))])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("whole.toml") && e.contains("volume[0].colormap"),
        "{e}"
    );
    assert!(e.contains("no ParaView colour map `Nothing`"), "{e}");
}

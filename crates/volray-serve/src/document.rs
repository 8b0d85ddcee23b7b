//! The scene being viewed: its TOML table (file paths made absolute, so a saved copy renders
//! from anywhere), its volumes read once and shared, and the scene text of each view the page
//! asks for. Every frame is built from such a text, the same text "save scene" hands out, so
//! the saved file renders the final frame exactly.

use crate::protocol::{
    CameraState, ClipAxis, Hello, Limits, Mode, Shading, Shadows, ViewRequest, VolumeInfo,
};
use anyhow::{Context, Result, anyhow};
use std::path::{Path, PathBuf};
use toml::{Table, Value};
use volray::io::scene_build::{
    DEFAULT_CELL_STEP, DEFAULT_FOV, LoadedScene, SceneInputs, apply_view, parse_scene,
    scene_from_text_with,
};
use volray::scene::Scene;
use volray::volume::{VolumeShading, VolumeStats};

/// The coarsest draft: a quarter of the width and height.
pub const MAX_DRAFT_DIVISOR: u32 = 4;

/// Histogram bins sent to the page.
const HISTOGRAM_BINS: usize = 256;

/// How a view is rendered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quality {
    /// While the user moves: the width and height divided by the divisor (2 to
    /// [`MAX_DRAFT_DIVISOR`]), twice the step, one path per pixel.
    Draft(u32),
    /// The scene as saved.
    Final,
}

/// The scene text of a view, and the part of it that decides what must be built (all but the
/// camera and the image size, which a built scene takes in place).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneText {
    /// What a built scene must have been built from to show this view after
    /// [`Document::apply_view`].
    pub key: String,
    /// The whole scene file.
    pub text: String,
}

/// The scene the server shows.
#[derive(Debug)]
pub struct Document {
    path: PathBuf,
    base: Table,
    inputs: SceneInputs,
    presets: Vec<String>,
    /// The first volume's world box, where clip positions are measured.
    bounds: Option<[[f32; 3]; 2]>,
}

impl Document {
    /// Reads the scene `text` as if read from `path`, with its volumes; errors as
    /// `volray render` would for the same file. Returns the document, what the page learns
    /// on connecting, and the scene's warnings.
    pub fn open(path: &Path, text: &str) -> Result<(Self, Hello, Vec<String>)> {
        parse_scene(path, text)?;
        let path = std::path::absolute(path)
            .with_context(|| format!("{}: cannot find its folder", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("/")).to_path_buf();
        let mut base: Table =
            toml::from_str(text).map_err(|e| anyhow!("{}: {}", path.display(), e.message()))?;
        let presets = volray::io::presets::names();
        absolute_paths(&mut base, &dir, &presets);
        let text = toml::to_string(&base)?;
        let inputs = SceneInputs::read(&path, &text)?;
        let loaded = scene_from_text_with(&path, &text, &inputs)?;
        let bounds = loaded.scene.volumes().first().map(|v| {
            let b = v.bounds();
            [b.min.to_array(), b.max.to_array()]
        });
        let document = Document {
            path,
            base,
            inputs,
            presets,
            bounds,
        };
        let hello = document.hello(&loaded);
        Ok((document, hello, loaded.warnings))
    }

    /// The scene file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Builds a scene text of this document (from [`Document::text`]).
    pub fn build(&self, text: &str) -> volray::Result<LoadedScene> {
        scene_from_text_with(&self.path, text, &self.inputs)
    }

    /// Gives `scene`, built from a text of the same key, the camera and size of `text`.
    pub fn apply_view(&self, scene: &mut Scene, text: &str) -> volray::Result<()> {
        apply_view(scene, &self.path, text)
    }

    /// The scene text of `view` at `quality`; errors name the setting the scene cannot take.
    pub fn text(&self, view: &ViewRequest, quality: Quality) -> Result<SceneText, String> {
        let mut t = self.base.clone();
        let (mut width, mut height) = (view.width, view.height);
        if let Quality::Draft(divisor) = quality {
            let d = divisor.clamp(2, MAX_DRAFT_DIVISOR);
            (width, height) = (width.div_ceil(d), height.div_ceil(d));
        }
        let image = table(&mut t, "image");
        image.insert("width".into(), Value::Integer(width.into()));
        image.insert("height".into(), Value::Integer(height.into()));
        self.set_volume(&mut t, view)?;
        if matches!(quality, Quality::Draft(_)) {
            double_steps(&mut t);
        }
        let mut keyed = t.clone();
        keyed.remove("camera");
        if let Some(Value::Table(image)) = keyed.get_mut("image") {
            image.remove("width");
            image.remove("height");
        }
        set_camera(table(&mut t, "camera"), &view.camera);
        Ok(SceneText {
            key: toml::to_string(&keyed).map_err(|e| e.to_string())?,
            text: toml::to_string(&t).map_err(|e| e.to_string())?,
        })
    }

    /// The first volume's table with the view's settings.
    fn set_volume(&self, t: &mut Table, view: &ViewRequest) -> Result<(), String> {
        let state = &view.volume;
        let Some(v) = first_volume(t) else {
            return Ok(());
        };
        if let Some(points) = &state.colormap {
            let rows = points
                .iter()
                .map(|p| Value::Array(p.iter().map(|&x| Value::Float(x.into())).collect()))
                .collect();
            v.insert("colormap".into(), Value::Array(rows));
            // The points are the whole transfer function: a preset's ramp and range no longer
            // apply.
            v.remove("opacity");
            v.remove("range");
        }
        if let Some(mode) = state.mode {
            v.insert("mode".into(), Value::String(mode_name(mode).into()));
        }
        if let Some(shading) = state.shading {
            v.insert(
                "shading".into(),
                Value::String(shading_name(shading).into()),
            );
        }
        if let Some(step) = state.step {
            v.remove("world_step");
            v.insert("cell_step".into(), Value::Float(step.into()));
        }
        match state.shadows {
            None => {}
            Some(Shadows::Default) => {
                v.remove("shadows");
            }
            Some(Shadows::Exact) => {
                v.insert("shadows".into(), Value::String("exact".into()));
            }
            Some(Shadows::Grid) => {
                v.insert("shadows".into(), Value::String("grid".into()));
            }
        }
        if let Some(clip) = state.clip {
            let axis = match clip.axis {
                ClipAxis::None => {
                    v.remove("clip");
                    return Ok(());
                }
                ClipAxis::X => 0,
                ClipAxis::Y => 1,
                ClipAxis::Z => 2,
            };
            let [lo, hi] = self
                .bounds
                .ok_or("volume.clip: the first volume has no box")?;
            let at = lo[axis] + clip.position * (hi[axis] - lo[axis]);
            // Samples with n . p > d are cut: the normal +axis keeps the low side.
            let sign = if clip.flip { -1.0 } else { 1.0 };
            let mut plane = [0.0f32; 4];
            plane[axis] = sign;
            plane[3] = sign * at;
            let plane = Value::Array(plane.iter().map(|&x| Value::Float(x.into())).collect());
            v.insert("clip".into(), Value::Array(vec![plane]));
        }
        Ok(())
    }

    /// The control points of preset `name` for the first volume, as the scene would resolve
    /// `colormap = name` (with the scene's ramp and range for a ParaView colour table, which
    /// has no opacity of its own). Only the shipped names are taken: a page never names a file.
    pub fn preset(&self, name: &str) -> Result<Vec<[f32; 5]>, String> {
        if !self.presets.iter().any(|p| p == name) {
            return Err(format!("preset {name:?}: not one of volray's presets"));
        }
        let mut t = self.base.clone();
        let v = first_volume(&mut t).ok_or("the scene has no volume")?;
        v.insert("colormap".into(), Value::String(name.into()));
        if !name.starts_with("paraview:") {
            v.remove("opacity");
            v.remove("range");
        }
        let text = toml::to_string(&t).map_err(|e| e.to_string())?;
        let loaded = self.build(&text).map_err(|e| e.to_string())?;
        Ok(control_points(&loaded.scene))
    }

    fn hello(&self, loaded: &LoadedScene) -> Hello {
        let image = self.base.get("image").and_then(Value::as_table);
        let size = |k: &str| {
            image
                .and_then(|i| i.get(k))
                .and_then(Value::as_integer)
                .map_or(512, |x| x as u32)
        };
        let camera = self.base.get("camera").and_then(Value::as_table);
        let vec3 = |k: &str, default: [f32; 3]| {
            camera
                .and_then(|c| c.get(k))
                .and_then(as_vec3)
                .unwrap_or(default)
        };
        let number = |k: &str| {
            camera
                .and_then(|c| c.get(k))
                .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                .map(|x| x as f32)
        };
        let perspective = camera
            .and_then(|c| c.get("kind"))
            .and_then(Value::as_str)
            .is_none_or(|k| k == "perspective");
        let camera = CameraState {
            eye: vec3("eye", [0.0, 0.0, 3.0]),
            lookat: vec3("lookat", [0.0; 3]),
            up: vec3("up", [0.0, 1.0, 0.0]),
            fov: perspective.then(|| number("fov").unwrap_or(DEFAULT_FOV)),
            height: if perspective { None } else { number("height") },
        };
        Hello {
            scene: self
                .path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            width: size("width"),
            height: size("height"),
            camera,
            volume: self.volume_info(loaded),
            presets: self.presets.clone(),
            limits: Limits::current(),
        }
    }

    fn volume_info(&self, loaded: &LoadedScene) -> Option<VolumeInfo> {
        let volume = loaded.scene.volumes().first()?;
        let desc = self
            .base
            .get("volume")
            .and_then(Value::as_array)
            .and_then(|v| v.first())
            .and_then(Value::as_table);
        let key = |k: &str| desc.and_then(|d| d.get(k));
        let stats = VolumeStats::of(volume.data(), HISTOGRAM_BINS);
        let (lo, hi) = stats.range.unwrap_or((0.0, 1.0));
        let step = match (key("cell_step"), key("world_step")) {
            (Some(v), _) => v.as_float().map(|x| x as f32),
            (None, Some(_)) => None,
            (None, None) => Some(DEFAULT_CELL_STEP),
        };
        Some(VolumeInfo {
            colormap: control_points(&loaded.scene),
            mode: key("mode")
                .and_then(Value::as_str)
                .unwrap_or("composite")
                .into(),
            shading: shading_of(volume.material().shading()).into(),
            step,
            bounds: self.bounds.unwrap_or([[0.0; 3], [1.0; 3]]),
            range: [lo, hi],
            histogram: stats.histogram,
        })
    }
}

/// The first volume's transfer function as `[value, r, g, b, attenuation]` rows.
fn control_points(scene: &Scene) -> Vec<[f32; 5]> {
    scene.volumes().first().map_or_else(Vec::new, |v| {
        v.transfer()
            .points()
            .iter()
            .map(|p| [p.value, p.color.x, p.color.y, p.color.z, p.attenuation])
            .collect()
    })
}

/// The first `[[volume]]` table of a scene, if it has one.
fn first_volume(t: &mut Table) -> Option<&mut Table> {
    t.get_mut("volume")?
        .as_array_mut()?
        .first_mut()?
        .as_table_mut()
}

/// The sub-table `key` of `t`, made when missing.
fn table<'t>(t: &'t mut Table, key: &str) -> &'t mut Table {
    let entry = t.entry(key).or_insert_with(|| Value::Table(Table::new()));
    if !entry.is_table() {
        *entry = Value::Table(Table::new());
    }
    entry.as_table_mut().expect("made a table above")
}

fn set_camera(camera: &mut Table, state: &CameraState) {
    let vec3 = |v: [f32; 3]| Value::Array(v.iter().map(|&x| Value::Float(x.into())).collect());
    camera.insert("eye".into(), vec3(state.eye));
    camera.insert("lookat".into(), vec3(state.lookat));
    camera.insert("up".into(), vec3(state.up));
    if let Some(fov) = state.fov {
        camera.insert("fov".into(), Value::Float(fov.into()));
    }
    if let Some(height) = state.height {
        camera.insert("height".into(), Value::Float(height.into()));
    }
}

fn as_vec3(v: &Value) -> Option<[f32; 3]> {
    let a = v.as_array()?;
    let x = |i: usize| {
        a.get(i)
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
            .map(|x| x as f32)
    };
    (a.len() == 3).then_some([x(0)?, x(1)?, x(2)?])
}

/// Twice every volume's step, as a draft renders.
fn double_steps(t: &mut Table) {
    let Some(Value::Array(volumes)) = t.get_mut("volume") else {
        return;
    };
    for v in volumes.iter_mut().filter_map(Value::as_table_mut) {
        let float = |v: &Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        if let Some(world) = v.get("world_step").and_then(float) {
            v.insert("world_step".into(), Value::Float(2.0 * world));
        } else {
            let cell = v
                .get("cell_step")
                .and_then(float)
                .unwrap_or(f64::from(DEFAULT_CELL_STEP));
            v.insert("cell_step".into(), Value::Float(2.0 * cell));
        }
    }
}

/// Makes the files a scene names absolute (volume data, colormap files, meshes), so a copy of
/// the scene saved elsewhere reads the same files.
fn absolute_paths(t: &mut Table, dir: &Path, presets: &[String]) {
    let absolute = |v: &mut Value| {
        if let Value::String(s) = v {
            let joined = dir.join(&*s);
            *s = std::fs::canonicalize(&joined)
                .unwrap_or(joined)
                .to_string_lossy()
                .into_owned();
        }
    };
    if let Some(Value::Array(volumes)) = t.get_mut("volume") {
        for v in volumes.iter_mut().filter_map(Value::as_table_mut) {
            if let Some(data) = v.get_mut("data") {
                absolute(data);
            }
            if let Some(colormap) = v.get_mut("colormap")
                && colormap
                    .as_str()
                    .is_some_and(|name| !presets.iter().any(|p| p == name))
            {
                absolute(colormap);
            }
        }
    }
    if let Some(Value::Array(objects)) = t.get_mut("object") {
        for o in objects.iter_mut().filter_map(Value::as_table_mut) {
            if let Some(file) = o.get_mut("file") {
                absolute(file);
            }
        }
    }
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Composite => "composite",
        Mode::Mip => "mip",
        Mode::Minip => "minip",
        Mode::Average => "average",
    }
}

fn shading_name(shading: Shading) -> &'static str {
    match shading {
        Shading::Emission => "emission",
        Shading::Lambert => "lambert",
        Shading::Phong => "phong",
        Shading::PhongShadowed => "phong-shadowed",
        Shading::Scatter => "scatter",
    }
}

fn shading_of(shading: VolumeShading) -> &'static str {
    match shading {
        VolumeShading::Emission => "emission",
        VolumeShading::Lambert => "lambert",
        VolumeShading::Phong => "phong",
        VolumeShading::PhongShadowed => "phong-shadowed",
        VolumeShading::Scatter => "scatter",
        _ => "phong",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{ClipAxis, ClipState, VolumeState};
    use volray::image::Image;
    use volray::integrator::LightGridCache;
    use volray::render::{Cancel, RenderOptions, render_into};

    fn head() -> (Document, Hello) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/head.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let (doc, hello, _) = Document::open(&path, &text).unwrap();
        (doc, hello)
    }

    fn view(hello: &Hello) -> ViewRequest {
        ViewRequest {
            seq: 1,
            interactive: false,
            width: 40,
            height: 30,
            camera: hello.camera,
            volume: VolumeState::default(),
        }
    }

    fn render(scene: &Scene) -> Image {
        let mut image = Image::with_channels(scene.width(), scene.height(), scene.channels());
        render_into(
            scene,
            RenderOptions::default(),
            &mut LightGridCache::new(),
            &mut image,
            &|_, _| {},
            &mut |_, _| Ok(()),
            &Cancel::new(),
        )
        .unwrap();
        image
    }

    #[test]
    fn the_hello_describes_the_scene_and_its_volume() {
        let (_, hello) = head();
        assert_eq!((hello.width, hello.height), (512, 512));
        assert_eq!(hello.camera.fov, Some(36.0));
        let v = hello.volume.as_ref().unwrap();
        assert_eq!((v.shading.as_str(), v.step), ("phong-shadowed", Some(0.25)));
        assert_eq!(v.histogram.len(), HISTOGRAM_BINS);
        assert!(v.range[0] < v.range[1] && v.colormap.len() >= 2);
        assert!(hello.presets.iter().any(|p| p == "ct-bone-hu"));
    }

    #[test]
    fn a_saved_text_reads_its_files_from_anywhere_and_renders_as_the_held_volumes_do() {
        let (doc, hello) = head();
        let mut v = view(&hello);
        v.volume.step = Some(0.5);
        let text = doc.text(&v, Quality::Final).unwrap().text;
        // Built from the volumes held in memory, and as `volray render` of a saved copy in
        // another folder builds it: from its absolute file names.
        let held = doc.build(&text).unwrap();
        let elsewhere = std::env::temp_dir().join("volray-serve-saved.toml");
        let read = volray::io::scene_from_text(&elsewhere, &text).unwrap();
        assert_eq!(render(&held.scene).pixels(), render(&read.scene).pixels());
    }

    #[test]
    fn a_camera_move_keeps_the_key_and_a_setting_changes_it() {
        let (doc, hello) = head();
        let v = view(&hello);
        let first = doc.text(&v, Quality::Final).unwrap();
        let mut moved = v.clone();
        moved.camera.eye = [3.0, -3.0, 2.0];
        moved.width = 64;
        let second = doc.text(&moved, Quality::Final).unwrap();
        assert_eq!(first.key, second.key);
        assert_ne!(first.text, second.text);
        // The built scene moved in place equals the one built from the moved text.
        let mut kept = doc.build(&first.text).unwrap().scene;
        doc.apply_view(&mut kept, &second.text).unwrap();
        let built = doc.build(&second.text).unwrap().scene;
        assert_eq!(render(&kept).pixels(), render(&built).pixels());
        let mut edited = v.clone();
        edited.volume.colormap = Some(vec![[0.0, 1.0, 1.0, 1.0, 0.0], [500.0, 1.0, 0.5, 0.2, 4.0]]);
        assert_ne!(doc.text(&edited, Quality::Final).unwrap().key, first.key);
    }

    #[test]
    fn a_draft_is_smaller_with_twice_the_step() {
        let (doc, hello) = head();
        let v = view(&hello);
        let draft = doc
            .build(&doc.text(&v, Quality::Draft(2)).unwrap().text)
            .unwrap();
        let full = doc
            .build(&doc.text(&v, Quality::Final).unwrap().text)
            .unwrap();
        assert_eq!((draft.scene.width(), draft.scene.height()), (20, 15));
        let step = |s: &LoadedScene| s.scene.volumes()[0].world_step();
        assert!((step(&draft) - 2.0 * step(&full)).abs() < 1e-6 * step(&full));
        let coarse = doc.text(&v, Quality::Draft(99)).unwrap().text;
        assert_eq!(
            doc.build(&coarse).unwrap().scene.width(),
            10,
            "at most a quarter"
        );
    }

    #[test]
    fn a_clip_plane_cuts_at_its_fraction_of_the_box() {
        let (doc, hello) = head();
        let [lo, hi] = hello.volume.as_ref().unwrap().bounds;
        let mut v = view(&hello);
        v.volume.clip = Some(ClipState {
            axis: ClipAxis::X,
            position: 0.25,
            flip: true,
        });
        let text = doc.text(&v, Quality::Final).unwrap().text;
        let table: Table = toml::from_str(&text).unwrap();
        let clip = table["volume"][0]["clip"][0].as_array().unwrap();
        let at = lo[0] + 0.25 * (hi[0] - lo[0]);
        let plane: Vec<f64> = clip.iter().map(|x| x.as_float().unwrap()).collect();
        assert_eq!(plane[..3], [-1.0, 0.0, 0.0]);
        assert!((plane[3] + f64::from(at)).abs() < 1e-6);
        v.volume.clip = Some(ClipState {
            axis: ClipAxis::None,
            position: 0.0,
            flip: false,
        });
        let text = doc.text(&v, Quality::Final).unwrap().text;
        assert!(!text.contains("clip"));
    }

    #[test]
    fn presets_are_only_shipped_names() {
        let (doc, _) = head();
        let points = doc.preset("ct-bone-hu").unwrap();
        assert!(points.len() >= 2);
        for name in [
            "../../etc/passwd",
            "/etc/passwd",
            "head.toml",
            "data/headsq_quarter_64x64x93_int16_le.raw",
        ] {
            assert!(
                doc.preset(name).unwrap_err().contains("not one of"),
                "{name}"
            );
        }
    }

    #[test]
    fn a_setting_the_scene_cannot_take_is_an_error_naming_its_key() {
        let (doc, hello) = head();
        let mut v = view(&hello);
        v.volume.mode = Some(Mode::Mip);
        v.volume.shading = Some(Shading::Scatter);
        let text = doc.text(&v, Quality::Final).unwrap().text;
        let e = doc.build(&text).unwrap_err().to_string();
        assert!(e.contains("volume[0]"), "{e}");
    }
}

//! What the page and the server say to each other over the WebSocket, as typed messages with
//! strict parsing (unknown keys refused, like scene files) and the limits on what a page may
//! ask for, checked before anything is built.
//!
//! The page sends JSON text messages ([`ClientMessage`]); the server answers with JSON text
//! ([`ServerMessage`]) and with binary frames: a little-endian `u32` length, that many bytes of
//! a JSON [`FrameHeader`], then the encoded image (JPEG or PNG).

use serde::{Deserialize, Serialize};

/// The longest side of an image a page may ask for, in pixels.
pub const MAX_SIDE: u32 = 4096;
/// The most pixels of an image a page may ask for (4096 x 2048, a 4K display and more).
pub const MAX_PIXELS: u64 = 4096 * 2048;
/// The most colormap control points a page may send.
pub const MAX_POINTS: usize = 256;
/// The smallest and largest sample step a page may ask for, in cells.
pub const STEP_RANGE: (f32, f32) = (0.05, 8.0);
/// The largest message a page may send, in bytes.
pub const MAX_MESSAGE_BYTES: usize = 64 * 1024;
/// The largest coordinate of a camera a page may send (as scene files allow).
const MAX_COORDINATE: f32 = volray::io::scene_build::MAX_COORDINATE;

/// A message from the page.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ClientMessage {
    /// Render this view (and, unless interactive, refine it to full quality).
    View(ViewRequest),
    /// The control points of a named preset for the scene's first volume.
    Preset(PresetRequest),
    /// The scene file of this view, as `volray render` would turn it into the final frame.
    Save(ViewRequest),
}

/// A view to render: the image size, the camera and the volume's settings. A setting left out
/// keeps what the scene file says.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ViewRequest {
    /// The page's number for this view, echoed in its frames.
    pub seq: u64,
    /// True while the user drags: only the reduced-quality frame is rendered.
    #[serde(default)]
    pub interactive: bool,
    /// Full-quality image width, pixels.
    pub width: u32,
    /// Full-quality image height, pixels.
    pub height: u32,
    /// The camera.
    pub camera: CameraState,
    /// The first volume's settings.
    #[serde(default)]
    pub volume: VolumeState,
}

/// A camera as the page moves it.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraState {
    /// Eye position.
    pub eye: [f32; 3],
    /// The point looked at (orbits turn about it).
    pub lookat: [f32; 3],
    /// Up direction.
    pub up: [f32; 3],
    /// Vertical field of view in degrees (perspective cameras).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fov: Option<f32>,
    /// Height of the view in world units (orthographic cameras).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f32>,
}

/// The settings of the scene's first volume the page controls; `None` keeps the scene's.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VolumeState {
    /// Control points `[value, r, g, b, attenuation]`, replacing the scene's colormap.
    pub colormap: Option<Vec<[f32; 5]>>,
    /// How samples combine.
    pub mode: Option<Mode>,
    /// The shading model (`scatter`: path traced).
    pub shading: Option<Shading>,
    /// The sample step in cells.
    pub step: Option<f32>,
    /// Volume shadows on the volume's own samples.
    pub shadows: Option<Shadows>,
    /// One clip plane across an axis of the volume's box (or none).
    pub clip: Option<ClipState>,
}

/// The volume modes the page offers (a volume's `mode` key).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Front-to-back compositing.
    Composite,
    /// Maximum intensity projection.
    Mip,
    /// Minimum intensity projection.
    Minip,
    /// Mean intensity.
    Average,
}

/// The shading models (a volume's `shading` key).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Shading {
    /// Colour as emitted, unlit.
    Emission,
    /// Diffuse gradient shading.
    Lambert,
    /// Phong gradient shading.
    Phong,
    /// Phong with volume shadows towards each light.
    PhongShadowed,
    /// Single and multiple scattering, path traced.
    Scatter,
}

/// How shadow rays are answered (a volume's `shadows` key; `none` removes it).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Shadows {
    /// As the scene says without the key (exact shadow rays where shading asks for them).
    Default,
    /// Exact shadow rays.
    Exact,
    /// A precomputed light grid.
    Grid,
}

/// A clip plane across one axis of the volume's world box.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ClipState {
    /// The axis the plane is normal to, or none for no clip plane.
    pub axis: ClipAxis,
    /// Where the plane crosses the box along the axis, 0 (its low face) to 1 (its high face).
    pub position: f32,
    /// Keep the high side rather than the low one.
    #[serde(default)]
    pub flip: bool,
}

/// The axis of a clip plane.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ClipAxis {
    /// No clip plane.
    None,
    /// Normal to x.
    X,
    /// Normal to y.
    Y,
    /// Normal to z.
    Z,
}

/// A request for a preset's control points.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PresetRequest {
    /// The preset's name, as a scene's `colormap` key takes it.
    pub name: String,
}

/// A message to the page.
#[derive(Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ServerMessage {
    /// Sent once on connecting: what the page needs to draw its controls.
    Hello(Box<Hello>),
    /// A preset's control points.
    Preset {
        /// The preset asked for.
        name: String,
        /// Its control points for the scene's first volume.
        colormap: Vec<[f32; 5]>,
    },
    /// The scene file of a view.
    Scene {
        /// The view's number.
        seq: u64,
        /// The TOML text.
        text: String,
    },
    /// Something the page asked for could not be done; the connection stays open.
    Error {
        /// The view's number, when the error concerns one.
        seq: Option<u64>,
        /// What went wrong, naming the key.
        message: String,
    },
}

/// What the page learns on connecting.
#[derive(Debug, Serialize)]
pub struct Hello {
    /// The scene file's name.
    pub scene: String,
    /// Full-quality image size the scene asks for.
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// The scene's camera.
    pub camera: CameraState,
    /// The first volume, when the scene has one.
    pub volume: Option<VolumeInfo>,
    /// Preset names the colormap menu offers.
    pub presets: Vec<String>,
    /// The limits the server enforces.
    pub limits: Limits,
}

/// The first volume as the page shows it.
#[derive(Debug, Serialize)]
pub struct VolumeInfo {
    /// Its control points, as the scene's colormap resolves.
    pub colormap: Vec<[f32; 5]>,
    /// Its mode (the page offers composite and the projections).
    pub mode: String,
    /// Its shading model.
    pub shading: String,
    /// Its sample step in cells, when the scene gives it in cells (or by default).
    pub step: Option<f32>,
    /// Its world box.
    pub bounds: [[f32; 3]; 2],
    /// The smallest and largest finite value.
    pub range: [f32; 2],
    /// Voxel counts in equal bins over `range`.
    pub histogram: Vec<u64>,
}

/// The limits of [`ViewRequest`]s.
#[derive(Debug, Serialize)]
pub struct Limits {
    /// [`MAX_SIDE`].
    pub max_side: u32,
    /// [`MAX_PIXELS`].
    pub max_pixels: u64,
    /// [`MAX_POINTS`].
    pub max_points: usize,
    /// [`STEP_RANGE`].
    pub step: [f32; 2],
}

impl Limits {
    /// The server's limits.
    pub fn current() -> Self {
        Limits {
            max_side: MAX_SIDE,
            max_pixels: MAX_PIXELS,
            max_points: MAX_POINTS,
            step: [STEP_RANGE.0, STEP_RANGE.1],
        }
    }
}

/// The header of a binary frame.
#[derive(Debug, Serialize)]
pub struct FrameHeader {
    /// The view's number.
    pub seq: u64,
    /// `draft` (reduced, while moving), `pass` (a path tracer's partial image) or `final`.
    pub quality: &'static str,
    /// `jpeg` or `png`.
    pub format: &'static str,
    /// Pixels.
    pub width: u32,
    /// Pixels.
    pub height: u32,
    /// Milliseconds the render took.
    pub render_ms: f64,
    /// Milliseconds the encoding took.
    pub encode_ms: f64,
    /// Volume samples taken.
    pub samples: u64,
    /// Samples per pixel so far (path tracing; 1 when ray cast).
    pub spp: u32,
}

impl ClientMessage {
    /// Parses and checks a message: malformed JSON, an unknown type or key, or a value past
    /// the limits is an error naming what is wrong.
    pub fn parse(text: &str) -> Result<Self, String> {
        if text.len() > MAX_MESSAGE_BYTES {
            return Err(format!(
                "a message of {} bytes: at most {MAX_MESSAGE_BYTES}",
                text.len()
            ));
        }
        let message: ClientMessage =
            serde_json::from_str(text).map_err(|e| format!("malformed message: {e}"))?;
        match &message {
            ClientMessage::View(v) | ClientMessage::Save(v) => v.check()?,
            ClientMessage::Preset(p) => {
                if p.name.is_empty() || p.name.len() > 200 {
                    return Err("preset: a name of 1 to 200 characters".into());
                }
            }
        }
        Ok(message)
    }
}

impl ViewRequest {
    /// Checks the request against the limits.
    pub fn check(&self) -> Result<(), String> {
        let (w, h) = (self.width, self.height);
        if w == 0
            || h == 0
            || w > MAX_SIDE
            || h > MAX_SIDE
            || u64::from(w) * u64::from(h) > MAX_PIXELS
        {
            return Err(format!(
                "width, height: {w}x{h}; each side 1 to {MAX_SIDE}, at most {MAX_PIXELS} pixels"
            ));
        }
        let c = &self.camera;
        for (key, v) in [
            ("camera.eye", c.eye),
            ("camera.lookat", c.lookat),
            ("camera.up", c.up),
        ] {
            if v.iter().any(|x| !x.is_finite() || x.abs() > MAX_COORDINATE) {
                return Err(format!(
                    "{key}: {v:?} is not a finite point within ±{MAX_COORDINATE}"
                ));
            }
        }
        if let Some(fov) = c.fov
            && !(fov > 0.0 && fov < 180.0)
        {
            return Err(format!("camera.fov: {fov}; between 0 and 180 degrees"));
        }
        if let Some(height) = c.height
            && !(height.is_finite() && height > 0.0 && height <= MAX_COORDINATE)
        {
            return Err(format!("camera.height: {height}; a positive length"));
        }
        self.volume.check()
    }
}

impl VolumeState {
    fn check(&self) -> Result<(), String> {
        if let Some(points) = &self.colormap {
            if points.is_empty() || points.len() > MAX_POINTS {
                return Err(format!(
                    "volume.colormap: {} points; 1 to {MAX_POINTS}",
                    points.len()
                ));
            }
            if points.iter().flatten().any(|x| !x.is_finite()) {
                return Err("volume.colormap: every value must be a finite number".into());
            }
        }
        if let Some(step) = self.step
            && !(step >= STEP_RANGE.0 && step <= STEP_RANGE.1)
        {
            return Err(format!(
                "volume.step: {step} cells; {} to {}",
                STEP_RANGE.0, STEP_RANGE.1
            ));
        }
        if let Some(clip) = self.clip
            && !(0.0..=1.0).contains(&clip.position)
        {
            return Err(format!("volume.clip.position: {}; 0 to 1", clip.position));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VIEW: &str = r#"{"type": "view", "seq": 1, "width": 64, "height": 48,
        "camera": {"eye": [0, 0, 3], "lookat": [0, 0, 0], "up": [0, 1, 0], "fov": 30}}"#;

    #[test]
    fn a_view_parses_with_the_scene_settings_kept() {
        let ClientMessage::View(v) = ClientMessage::parse(VIEW).unwrap() else {
            panic!("not a view")
        };
        assert_eq!((v.width, v.height, v.interactive), (64, 48, false));
        assert_eq!(v.volume, VolumeState::default());
    }

    #[test]
    fn unknown_keys_and_types_are_refused() {
        let extra = VIEW.replace("\"seq\": 1", "\"seq\": 1, \"path\": \"/etc/passwd\"");
        assert!(
            ClientMessage::parse(&extra)
                .unwrap_err()
                .contains("unknown field")
        );
        let camera = VIEW.replace("\"fov\": 30", "\"fov\": 30, \"file\": 1");
        assert!(
            ClientMessage::parse(&camera)
                .unwrap_err()
                .contains("unknown field")
        );
        let kind = VIEW.replace("\"view\"", "\"read\"");
        assert!(
            ClientMessage::parse(&kind)
                .unwrap_err()
                .contains("unknown variant")
        );
        assert!(ClientMessage::parse("{").is_err());
    }

    #[test]
    fn images_past_the_limits_are_refused() {
        let huge = VIEW.replace(
            "\"width\": 64, \"height\": 48",
            "\"width\": 100000, \"height\": 100000",
        );
        assert!(
            ClientMessage::parse(&huge)
                .unwrap_err()
                .contains("width, height")
        );
        let empty = VIEW.replace("\"width\": 64", "\"width\": 0");
        assert!(ClientMessage::parse(&empty).is_err());
        let wide = VIEW.replace(
            "\"width\": 64, \"height\": 48",
            "\"width\": 4096, \"height\": 4096",
        );
        assert!(
            ClientMessage::parse(&wide).is_err(),
            "over the pixel budget"
        );
    }

    #[test]
    fn settings_past_their_ranges_are_refused() {
        let with = |volume: &str| {
            VIEW.replace(
                "\"fov\": 30}",
                &format!("\"fov\": 30}}, \"volume\": {volume}"),
            )
        };
        assert!(ClientMessage::parse(&with(r#"{"step": 0.5}"#)).is_ok());
        assert!(ClientMessage::parse(&with(r#"{"step": 0.001}"#)).is_err());
        assert!(ClientMessage::parse(&with(r#"{"colormap": []}"#)).is_err());
        assert!(ClientMessage::parse(&with(r#"{"mode": "isosurface"}"#)).is_err());
        assert!(ClientMessage::parse(&with(r#"{"clip": {"axis": "x", "position": 2}}"#)).is_err());
        let eye = VIEW.replace("[0, 0, 3]", "[0, 0, 1e30]");
        assert!(ClientMessage::parse(&eye).is_err());
    }

    #[test]
    fn oversized_messages_are_refused_before_parsing() {
        let long = format!(
            "{{\"type\": \"preset\", \"name\": \"{}\"}}",
            "a".repeat(MAX_MESSAGE_BYTES)
        );
        assert!(ClientMessage::parse(&long).unwrap_err().contains("bytes"));
    }
}

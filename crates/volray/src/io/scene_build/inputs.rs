//! Volumes a program holds in memory, which a scene's `data` keys name as if they were files.

use crate::error::Result;
use crate::io::volume_file::LoadedVolume;
use std::collections::HashMap;
use std::path::Path;

/// Volumes in memory, each under the name a scene's `data` key gives it. A `data` name found
/// here is taken from memory, not read; every other name is a file as usual. A front end that
/// writes the scene out saves each volume under its name beside the scene file (as `.npy`,
/// say), so the file renders the same as the scene built from memory.
///
/// ```
/// use std::path::Path;
/// use volray::io::scene_build::{SceneInputs, scene_from_text_with};
/// use volray::io::LoadedVolume;
/// use volray::volume::{Grid, VoxelData};
///
/// let mut inputs = SceneInputs::new();
/// let voxels = VoxelData::U8(Grid::new([2, 2, 2], vec![0, 50, 100, 150, 200, 250, 0, 9])?);
/// inputs.insert("ramp.npy", LoadedVolume::bare(voxels));
/// let text = "[image]\nwidth = 8\nheight = 8\n[camera]\nkind = \"perspective\"\n\
///             eye = [0.0, 0.0, 3.0]\nlookat = [0.0, 0.0, 0.0]\n\
///             [[volume]]\ndata = \"ramp.npy\"\ncolormap = [[0.0, 1.0, 1.0, 1.0, 0.0], [250.0, 1.0, 1.0, 1.0, 5.0]]\n";
/// let loaded = scene_from_text_with(Path::new("notebook.toml"), text, &inputs)?;
/// assert_eq!(loaded.scene.volumes()[0].data().at(1, 1, 0), 150.0);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct SceneInputs {
    volumes: HashMap<String, Held>,
}

/// A volume in memory, and whether it was read from its file with the scene's own reader keys
/// ([`SceneInputs::read`]), which the scene may then keep, or handed over by a program, where
/// reader keys would describe nothing.
#[derive(Clone, Debug)]
struct Held {
    volume: LoadedVolume,
    read_with_keys: bool,
}

impl SceneInputs {
    /// No volumes: every `data` name is a file.
    #[must_use]
    pub fn new() -> Self {
        SceneInputs::default()
    }

    /// Reads every volume file the scene `text` (as if read from `path`) names, once, with the
    /// reader keys its tables give, its voxels shared ([`VoxelData::into_shared`]): scenes built
    /// from variants of the text (another camera, colormap or step) with these inputs then read
    /// no file and copy no voxels. For a program that rebuilds one scene many times, such as an
    /// interactive viewer. Errors as building the scene would for its files.
    ///
    /// [`VoxelData::into_shared`]: crate::volume::VoxelData::into_shared
    pub fn read(path: &Path, text: &str) -> Result<Self> {
        let file = super::parse_scene(path, text)?;
        let builder = super::Builder {
            path,
            dir: path.parent().unwrap_or(Path::new("")),
            inputs: &SceneInputs::new(),
            options: &super::BuildOptions::default(),
        };
        let mut inputs = SceneInputs::new();
        for (i, v) in file.volume.iter().enumerate() {
            let Some(name) = &v.data else { continue };
            if inputs.volumes.contains_key(name) {
                continue;
            }
            let mut volume = builder.read_data(i, v, name, 0)?;
            volume.data = volume.data.into_shared();
            inputs.volumes.insert(
                name.clone(),
                Held {
                    volume,
                    read_with_keys: true,
                },
            );
        }
        Ok(inputs)
    }

    /// Puts `volume` under `name`, replacing a volume of that name.
    pub fn insert(&mut self, name: impl Into<String>, volume: LoadedVolume) {
        self.volumes.insert(
            name.into(),
            Held {
                volume,
                read_with_keys: false,
            },
        );
    }

    /// The volume named `name`, if one is held.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&LoadedVolume> {
        self.volumes.get(name).map(|h| &h.volume)
    }

    /// The volume named `name` and whether it was read with the scene's reader keys.
    pub(super) fn held(&self, name: &str) -> Option<(&LoadedVolume, bool)> {
        self.volumes
            .get(name)
            .map(|h| (&h.volume, h.read_with_keys))
    }
}

//! Volumes a program holds in memory, which a scene's `data` keys name as if they were files.

use crate::io::volume_file::LoadedVolume;
use std::collections::HashMap;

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
    volumes: HashMap<String, LoadedVolume>,
}

impl SceneInputs {
    /// No volumes: every `data` name is a file.
    #[must_use]
    pub fn new() -> Self {
        SceneInputs::default()
    }

    /// Puts `volume` under `name`, replacing a volume of that name.
    pub fn insert(&mut self, name: impl Into<String>, volume: LoadedVolume) {
        self.volumes.insert(name.into(), volume);
    }

    /// The volume named `name`, if one is held.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&LoadedVolume> {
        self.volumes.get(name)
    }
}

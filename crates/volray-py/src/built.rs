//! A scene built once and rendered many times: the GIL released while rendering, Ctrl-C and
//! progress reported from the calling thread.

use crate::errors::{bad_argument, to_py};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Mutex, TryLockError};
use std::time::Duration;
use volray::image::Image;
use volray::integrator::LightGridCache;
use volray::io::scene_build::LoadedScene;
use volray::render::{Cancel, RenderOptions, render_into};

/// How often the calling thread wakes during a render to look for Ctrl-C and report progress.
const POLL: Duration = Duration::from_millis(50);

/// A scene ready to render, with the light grids kept between its renders.
#[pyclass(frozen, module = "volray._native")]
pub struct Built {
    inner: Mutex<Inner>,
    /// Seconds the library's `render_into` took in the last render, as f64 bits (outside the
    /// lock, so reading it never waits for a render).
    last_seconds: AtomicU64,
    warnings: Vec<String>,
}

struct Inner {
    loaded: LoadedScene,
    cache: LightGridCache,
}

impl Built {
    pub fn new(mut loaded: LoadedScene) -> Self {
        let warnings = std::mem::take(&mut loaded.warnings);
        Built {
            inner: Mutex::new(Inner {
                loaded,
                cache: LightGridCache::new(),
            }),
            last_seconds: AtomicU64::new(0),
            warnings,
        }
    }
}

#[pymethods]
impl Built {
    /// What the scene asks for that will not show as its author likely meant.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// Seconds the library spent rendering in the last render (without the time this module
    /// spends around it), for measuring the cost of the Python call.
    #[getter]
    fn last_render_seconds(&self) -> f64 {
        f64::from_bits(self.last_seconds.load(Ordering::Relaxed))
    }

    /// Renders at `width` x `height` into a new `(height, width, 4)` float32 array of linear
    /// RGBA, releasing the GIL meanwhile; `orbit` turns the camera about its up direction by
    /// that many degrees for this render, as `volray render --orbit` does.
    #[pyo3(signature = (width, height, spp=None, threads=None, progress=None, orbit=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        spp: Option<u32>,
        threads: Option<usize>,
        progress: Option<Bound<'py, PyAny>>,
        orbit: f32,
    ) -> PyResult<Bound<'py, PyAny>> {
        if width == 0 || height == 0 {
            return Err(bad_argument(
                py,
                "width",
                "width and height must be at least 1",
            ));
        }
        if spp == Some(0) {
            return Err(bad_argument(py, "spp", "must be at least 1"));
        }
        if threads == Some(0) {
            return Err(bad_argument(
                py,
                "threads",
                "must be at least 1 (None: every core)",
            ));
        }
        let mut guard = lock_detached(py, &self.inner)?;
        let Inner { loaded, cache } = &mut *guard;
        let scene = &mut loaded.scene;
        volray::io::memory::check_image_size(width, height).map_err(|e| to_py(py, e))?;
        scene.set_size(width, height).map_err(|e| to_py(py, e))?;
        if let Some(spp) = spp {
            match scene.path_settings_mut() {
                Some(path) => path.spp = spp,
                None => scene.set_spp(spp).map_err(|e| to_py(py, e))?,
            }
        }
        let base = *scene.camera();
        if orbit != 0.0 {
            scene.set_camera(base.orbited(orbit));
        }
        let options = RenderOptions {
            threads: threads.unwrap_or(0),
            ..RenderOptions::default()
        };
        let mut image = Image::with_channels(width, height, scene.channels());
        let result = run(py, scene, options, cache, &mut image, progress.as_ref());
        scene.set_camera(base);
        self.last_seconds
            .store(result?.to_bits(), Ordering::Relaxed);
        image_to_numpy(py, &image)
    }
}

/// Locks `inner`, waiting with the GIL released: a render of the same scene in another Python
/// thread holds the lock while it needs the GIL now and then, so waiting with the GIL held
/// would deadlock the two.
fn lock_detached<'a>(
    py: Python<'_>,
    inner: &'a Mutex<Inner>,
) -> PyResult<std::sync::MutexGuard<'a, Inner>> {
    loop {
        match inner.try_lock() {
            Ok(guard) => return Ok(guard),
            Err(TryLockError::WouldBlock) => {
                py.detach(|| std::thread::sleep(Duration::from_millis(1)))
            }
            Err(TryLockError::Poisoned(_)) => {
                return Err(bad_argument(
                    py,
                    "scene",
                    "a render of it failed inside; build it anew",
                ));
            }
        }
    }
}

/// Renders on a worker thread while the calling thread, the GIL released, wakes every
/// [`POLL`] to report progress and look for a pending signal (Ctrl-C), which cancels the
/// render: the bands in flight finish and the signal's exception is raised.
fn run(
    py: Python<'_>,
    scene: &volray::scene::Scene,
    options: RenderOptions,
    cache: &mut LightGridCache,
    image: &mut Image,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<f64> {
    let cancel = Cancel::new();
    // Bands done and bands in all, packed as two u32 halves so one load reads both.
    let done = AtomicU64::new(0);
    let (tx, rx) = mpsc::channel::<()>();
    // `detach` needs what it borrows to be `Sync`; only this thread ever locks it.
    let rx = Mutex::new(rx);
    let report = |d: usize, t: usize| {
        done.store(
            ((d as u64) << 32) | (t as u64 & 0xffff_ffff),
            Ordering::Relaxed,
        );
    };
    std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let start = std::time::Instant::now();
            let result = render_into(
                scene,
                options,
                cache,
                image,
                &report,
                &mut |_, _| Ok(()),
                &cancel,
            );
            let seconds = start.elapsed().as_secs_f64();
            let _ = tx.send(());
            result.map(|_| seconds)
        });
        let mut reported = 0u64;
        let mut failure: Option<PyErr> = None;
        loop {
            let finished = py.detach(|| {
                rx.lock()
                    .map(|r| r.recv_timeout(POLL).is_ok())
                    .unwrap_or(true)
            });
            if failure.is_none() {
                let now = done.load(Ordering::Relaxed);
                if let Some(callback) = progress
                    && now != reported
                    && !finished
                {
                    reported = now;
                    let (d, t) = ((now >> 32) as f64, (now & 0xffff_ffff) as f64);
                    if let Err(e) = callback.call1((d / t.max(1.0),)) {
                        failure = Some(e);
                    }
                }
                if failure.is_none()
                    && let Err(e) = py.check_signals()
                {
                    failure = Some(e);
                }
                if failure.is_some() {
                    cancel.cancel();
                }
            }
            if finished {
                break;
            }
        }
        let result = py.detach(|| worker.join());
        if let Some(e) = failure {
            return Err(e);
        }
        match result {
            Ok(Ok(seconds)) => {
                if let Some(callback) = progress {
                    callback.call1((1.0f64,))?;
                }
                Ok(seconds)
            }
            Ok(Err(e)) => Err(to_py(py, e)),
            Err(_) => Err(bad_argument(
                py,
                "render",
                "the render stopped on an internal error",
            )),
        }
    })
}

/// `(height, width, 4)` float32: linear RGB (premultiplied when the film keeps alpha) and the
/// coverage, 1 where the film keeps none.
fn image_to_numpy<'py>(py: Python<'py>, image: &Image) -> PyResult<Bound<'py, PyAny>> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let mut out = Vec::with_capacity(w * h * 4);
    let alpha = image.alpha();
    for (i, c) in image.pixels().iter().enumerate() {
        out.extend_from_slice(&[c.x, c.y, c.z, alpha.map_or(1.0, |a| a[i])]);
    }
    Ok(PyArray1::from_vec(py, out).reshape([h, w, 4])?.into_any())
}

//! One page's renders: a worker thread that takes the newest view the page asked for, renders
//! its draft and, unless the user is still moving, its final frame, and hands the encoded
//! frames to the connection. A newer view cancels the render in flight through the library's
//! [`Cancel`], so no queue of stale frames builds up; closing the page cancels it too.

use crate::document::{Document, MAX_DRAFT_DIVISOR, Quality, SceneText};
use crate::frame::{Encoding, Header, encode_frame};
use crate::protocol::{ServerMessage, ViewRequest};
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use volray::image::Image;
use volray::integrator::LightGridCache;
use volray::io::scene_build::LoadedScene;
use volray::render::{Cancel, RenderOptions, RenderStats, render_into};

/// The time a draft frame should take, render and encoding (a drag then updates some 20
/// times a second).
const DRAFT_BUDGET: Duration = Duration::from_millis(45);

/// The least time between two partial frames of a path tracer's passes.
const PASS_INTERVAL: Duration = Duration::from_millis(200);

/// What the worker sends towards the page.
#[derive(Debug)]
pub enum Outgoing {
    /// A JSON message.
    Text(String),
    /// A binary frame.
    Frame(Vec<u8>),
}

/// A request the worker answers in order (presets, saves), unlike views, of which only the
/// newest counts.
#[derive(Debug)]
pub enum Task {
    /// A preset's control points.
    Preset(String),
    /// The scene text of a view.
    Save(ViewRequest),
}

#[derive(Default)]
struct Pending {
    view: Option<ViewRequest>,
    tasks: VecDeque<Task>,
    cancel: Cancel,
    /// A final frame (or its passes) is rendering: a newer view cancels it. A draft in flight
    /// is let finish (it is short, and cancelling drafts at the rate a drag sends views would
    /// let none finish); the newest view waiting then follows it.
    refining: bool,
    closed: bool,
}

/// The connection's handle on its worker.
pub struct Session {
    shared: Arc<(Mutex<Pending>, Condvar)>,
}

/// What a worker renders with.
#[derive(Clone, Debug)]
pub struct WorkerOptions {
    /// Threads per render (0: one per logical CPU).
    pub threads: usize,
    /// The server's counters, which the worker keeps up to date.
    pub counters: Arc<Counters>,
}

/// What the server's workers are doing, for `/status`.
#[derive(Debug, Default)]
pub struct Counters {
    /// Renders running now.
    pub rendering: AtomicU64,
    /// Renders started.
    pub started: AtomicU64,
    /// Renders stopped by a newer view or a closed page.
    pub cancelled: AtomicU64,
    /// Frames sent.
    pub frames: AtomicU64,
}

/// Counts a render as running for as long as it lives.
struct Running<'a>(&'a Counters);

impl<'a> Running<'a> {
    fn start(counters: &'a Counters) -> Self {
        counters.started.fetch_add(1, Ordering::Relaxed);
        counters.rendering.fetch_add(1, Ordering::Relaxed);
        Running(counters)
    }
}

impl Drop for Running<'_> {
    fn drop(&mut self) {
        self.0.rendering.fetch_sub(1, Ordering::Relaxed);
    }
}

impl Session {
    /// Starts the worker of one page.
    pub fn start(
        document: Arc<Document>,
        out: mpsc::Sender<Outgoing>,
        options: WorkerOptions,
    ) -> std::io::Result<Self> {
        let shared = Arc::new((Mutex::new(Pending::default()), Condvar::new()));
        let worker = Worker {
            document,
            out,
            options,
            shared: shared.clone(),
            draft: Built::default(),
            full: Built::default(),
            draft_divisor: 2,
        };
        std::thread::Builder::new()
            .name("volray-view".into())
            .spawn(move || worker.run())?;
        Ok(Session { shared })
    }

    /// The page's newest view: the render in flight, if any, is cancelled.
    pub fn view(&self, view: ViewRequest) {
        let mut p = lock(&self.shared.0);
        if p.refining {
            p.cancel.cancel();
        }
        p.view = Some(view);
        self.shared.1.notify_one();
    }

    /// A task answered after the render in flight (which it does not cancel).
    pub fn task(&self, task: Task) {
        lock(&self.shared.0).tasks.push_back(task);
        self.shared.1.notify_one();
    }
}

impl Drop for Session {
    /// The page went away: its render stops and its worker ends.
    fn drop(&mut self) {
        let mut p = lock(&self.shared.0);
        p.closed = true;
        p.cancel.cancel();
        self.shared.1.notify_one();
    }
}

/// A lock that survives a panicked holder (the state is a few plain fields, never half-written).
fn lock(m: &Mutex<Pending>) -> MutexGuard<'_, Pending> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A built scene kept between frames, with the key of the text it was built from.
#[derive(Default)]
struct Built {
    key: Option<String>,
    loaded: Option<LoadedScene>,
    cache: LightGridCache,
}

enum Work {
    View(ViewRequest, Cancel),
    Task(Task),
}

struct Worker {
    document: Arc<Document>,
    out: mpsc::Sender<Outgoing>,
    options: WorkerOptions,
    shared: Arc<(Mutex<Pending>, Condvar)>,
    draft: Built,
    full: Built,
    /// The divisor of the draft's width and height, adapted to how long drafts take.
    draft_divisor: u32,
}

/// Why a view stopped before its last frame.
enum Stop {
    /// A newer view or the page's closing cancelled it.
    Cancelled,
    /// The connection is gone.
    Closed,
}

impl Worker {
    fn run(mut self) {
        while let Some(work) = self.next() {
            let result = match work {
                Work::Task(task) => self.task(task),
                Work::View(view, cancel) => self.view(&view, &cancel),
            };
            if let Err(Stop::Closed) = result {
                return;
            }
        }
    }

    /// Waits for the next work: tasks first, then the newest view (with a fresh cancel flag).
    fn next(&self) -> Option<Work> {
        let (m, cv) = &*self.shared;
        let mut p = lock(m);
        loop {
            if p.closed {
                return None;
            }
            if let Some(task) = p.tasks.pop_front() {
                return Some(Work::Task(task));
            }
            if let Some(view) = p.view.take() {
                p.cancel = Cancel::new();
                return Some(Work::View(view, p.cancel.clone()));
            }
            p = cv.wait(p).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn error(&self, seq: Option<u64>, message: String) -> Result<(), Stop> {
        send_message(&self.out, &ServerMessage::Error { seq, message })
    }

    fn task(&mut self, task: Task) -> Result<(), Stop> {
        match task {
            Task::Preset(name) => match self.document.preset(&name) {
                Ok(colormap) => send_message(&self.out, &ServerMessage::Preset { name, colormap }),
                Err(e) => self.error(None, e),
            },
            Task::Save(view) => match self.document.text(&view, Quality::Final) {
                Ok(t) => send_message(
                    &self.out,
                    &ServerMessage::Scene {
                        seq: view.seq,
                        text: saved_text(&t.text),
                    },
                ),
                Err(e) => self.error(Some(view.seq), e),
            },
        }
    }

    /// The draft frame of `view`, then (unless interactive) its final frame or passes.
    fn view(&mut self, view: &ViewRequest, cancel: &Cancel) -> Result<(), Stop> {
        let took = self.frame(view, Quality::Draft(self.draft_divisor), cancel)?;
        self.adapt_draft(took);
        if view.interactive || !self.start_refining() {
            return Ok(());
        }
        let result = self.frame(view, Quality::Final, cancel);
        lock(&self.shared.0).refining = false;
        result.map(|_| ())
    }

    /// Coarser drafts when one took longer than [`DRAFT_BUDGET`] to render and encode, finer
    /// ones again when one took under a third of it: a drag stays fluid on a slow machine or a
    /// heavy scene. Building the scene anew (a changed setting) is not counted: a smaller
    /// image would not shorten it.
    fn adapt_draft(&mut self, took: Duration) {
        if took > DRAFT_BUDGET {
            self.draft_divisor = (self.draft_divisor + 1).min(MAX_DRAFT_DIVISOR);
        } else if took < DRAFT_BUDGET / 3 {
            self.draft_divisor = (self.draft_divisor - 1).max(2);
        }
    }

    /// Marks the final frame as started, unless a newer view already waits (then the final
    /// frame of this one would be stale before it began).
    fn start_refining(&self) -> bool {
        let mut p = lock(&self.shared.0);
        if p.view.is_some() || p.closed {
            return false;
        }
        p.refining = true;
        true
    }

    /// Renders and sends one frame of `view`; returns the time its render and encoding took.
    fn frame(
        &mut self,
        view: &ViewRequest,
        quality: Quality,
        cancel: &Cancel,
    ) -> Result<Duration, Stop> {
        if cancel.is_cancelled() {
            return Err(Stop::Cancelled);
        }
        let out = self.out.clone();
        let fail = |message: String| {
            let reply = ServerMessage::Error {
                seq: Some(view.seq),
                message,
            };
            send_message(&out, &reply)?;
            Err(Stop::Cancelled)
        };
        let text = match self.document.text(view, quality) {
            Ok(t) => t,
            Err(e) => return fail(e),
        };
        let built = match quality {
            Quality::Draft(_) => &mut self.draft,
            Quality::Final => &mut self.full,
        };
        let (loaded, cache) = match built.prepare(&self.document, &text) {
            Ok(parts) => parts,
            Err(e) => return fail(e.to_string()),
        };
        if matches!(quality, Quality::Draft(_))
            && let Some(path) = loaded.scene.path_settings_mut()
        {
            path.spp = 1;
        }
        let srgb = loaded.srgb;
        let scene = &loaded.scene;
        let spp = scene.path_settings().map_or(1, |p| p.spp);
        let options = RenderOptions {
            threads: self.options.threads,
            ..RenderOptions::default()
        };
        let mut image = Image::with_channels(scene.width(), scene.height(), scene.channels());
        let start = Instant::now();
        let mut last_sent = Instant::now();
        let seq = view.seq;
        let mut closed = false;
        let mut on_pass = |partial: &Image, done: u32| {
            // Partial images of a path tracer's passes, a few a second; the last pass is the
            // final frame, sent below.
            if quality == Quality::Final && done < spp && last_sent.elapsed() >= PASS_INTERVAL {
                last_sent = Instant::now();
                let h = header(seq, "pass", start, &RenderStats::default(), done);
                let frame = encode_frame(partial, srgb, Encoding::Jpeg, h);
                if out.blocking_send(Outgoing::Frame(frame)).is_err() {
                    closed = true;
                    return Err(volray::Error::Cancelled);
                }
            }
            Ok(())
        };
        let running = Running::start(&self.options.counters);
        let result = render_into(
            scene,
            options,
            cache,
            &mut image,
            &|_, _| {},
            &mut on_pass,
            cancel,
        );
        drop(running);
        let counters = &self.options.counters;
        if closed {
            counters.cancelled.fetch_add(1, Ordering::Relaxed);
            return Err(Stop::Closed);
        }
        let stats = match result {
            Ok(stats) => stats,
            Err(volray::Error::Cancelled) => {
                counters.cancelled.fetch_add(1, Ordering::Relaxed);
                return Err(Stop::Cancelled);
            }
            Err(e) => return fail(e.to_string()),
        };
        let (kind, encoding) = match quality {
            Quality::Draft(_) => ("draft", Encoding::Jpeg),
            Quality::Final => ("final", Encoding::Png),
        };
        let frame = encode_frame(
            &image,
            srgb,
            encoding,
            header(seq, kind, start, &stats, spp),
        );
        let took = start.elapsed();
        counters.frames.fetch_add(1, Ordering::Relaxed);
        out.blocking_send(Outgoing::Frame(frame))
            .map_err(|_| Stop::Closed)?;
        Ok(took)
    }
}

fn send_message(out: &mpsc::Sender<Outgoing>, message: &ServerMessage) -> Result<(), Stop> {
    let text = serde_json::to_string(message).unwrap_or_else(|e| {
        format!(r#"{{"type":"error","seq":null,"message":"unencodable reply: {e}"}}"#)
    });
    out.blocking_send(Outgoing::Text(text))
        .map_err(|_| Stop::Closed)
}

/// The header of a frame rendered since `start`.
fn header(
    seq: u64,
    quality: &'static str,
    start: Instant,
    stats: &RenderStats,
    spp: u32,
) -> Header {
    Header {
        seq,
        quality,
        render_ms: start.elapsed().as_secs_f64() * 1e3,
        samples: stats.rays.volume_samples,
        spp,
    }
}

impl Built {
    /// Makes `loaded` the scene of `text`: the kept one moved to the new camera when its key is
    /// the same, else built anew.
    fn prepare(
        &mut self,
        document: &Document,
        text: &SceneText,
    ) -> volray::Result<(&mut LoadedScene, &mut LightGridCache)> {
        if self.key.as_deref() != Some(text.key.as_str()) || self.loaded.is_none() {
            self.key = None;
            self.loaded = None;
            self.loaded = Some(document.build(&text.text)?);
            self.key = Some(text.key.clone());
        } else if let Some(loaded) = &mut self.loaded {
            document.apply_view(&mut loaded.scene, &text.text)?;
        }
        let loaded = self.loaded.as_mut().expect("built above");
        Ok((loaded, &mut self.cache))
    }
}

/// The scene text as the page saves it, with a first line saying where it came from.
fn saved_text(text: &str) -> String {
    format!("# Saved by `volray serve`: render with `volray render THIS_FILE`.\n{text}")
}

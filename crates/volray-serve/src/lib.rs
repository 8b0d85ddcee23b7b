//! `volray serve`: an interactive viewer in the browser over volray's CPU renderer.
//!
//! One scene, read once; one page, shipped inside the binary; one WebSocket per open tab, each
//! with its own render worker ([`session`]). The page sends views (camera, size, the first
//! volume's settings, [`protocol`]); the worker renders a draft (half size, twice the step)
//! and then the final frame, cancelling whatever a newer view makes stale. Every frame is
//! rendered from a scene text ([`document`]), the one "save scene" returns, so `volray render`
//! of a saved file gives the final frame's pixels.

pub mod access;
pub mod assets;
pub mod document;
pub mod frame;
pub mod protocol;
pub mod session;

use access::{Access, COOKIE};
use anyhow::{Context, Result};
use axum::Router;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path as UrlPath, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use document::Document;
use protocol::{ClientMessage, MAX_MESSAGE_BYTES};
use session::{Counters, Outgoing, Session, Task, WorkerOptions};
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use tokio::sync::mpsc;

/// The pages open at once, beyond which a new WebSocket is refused (503): each holds its own
/// built scenes and render worker.
pub const DEFAULT_MAX_PAGES: usize = 16;

/// What to serve and where.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The scene file's path (files it names are found beside it; errors name it).
    pub scene_path: PathBuf,
    /// The scene file's text.
    pub scene_text: String,
    /// The address to bind.
    pub host: IpAddr,
    /// The port (0: any free one).
    pub port: u16,
    /// Threads per render (0: one per logical CPU).
    pub threads: usize,
    /// Pages open at once.
    pub max_pages: usize,
}

/// Where the server listens, for the front end to print.
#[derive(Clone, Debug)]
pub struct Ready {
    /// The bound address.
    pub addr: SocketAddr,
    /// The address to open, with the token when one is required.
    pub url: String,
    /// The scene's warnings, for the front end to print.
    pub warnings: Vec<String>,
}

#[derive(Clone)]
struct App {
    document: Arc<Document>,
    hello: Arc<str>,
    access: Arc<Access>,
    pages: Arc<AtomicUsize>,
    max_pages: usize,
    threads: usize,
    counters: Arc<Counters>,
}

/// Reads the scene, binds, calls `ready` and serves until the process ends. Errors before
/// serving (a scene that does not build, a port in use) are returned.
pub fn serve(options: ServeOptions, ready: impl FnOnce(&Ready)) -> Result<()> {
    let (document, hello, warnings) = Document::open(&options.scene_path, &options.scene_text)?;
    let hello = serde_json::to_string(&protocol::ServerMessage::Hello(Box::new(hello)))?;
    let loopback = options.host.is_loopback();
    let access = Access {
        token: if loopback {
            None
        } else {
            Some(Access::new_token()?)
        },
        loopback,
    };
    let app = App {
        document: Arc::new(document),
        hello: hello.into(),
        access: Arc::new(access),
        pages: Arc::new(AtomicUsize::new(0)),
        max_pages: options.max_pages.max(1),
        threads: options.threads,
        counters: Arc::default(),
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the server's runtime")?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind((options.host, options.port))
            .await
            .map_err(|e| {
                anyhow::anyhow!("cannot listen on {}:{}: {e}", options.host, options.port)
            })?;
        let addr = listener.local_addr()?;
        let shown = match addr {
            SocketAddr::V6(a) => format!("[{}]:{}", a.ip(), a.port()),
            SocketAddr::V4(a) => a.to_string(),
        };
        let url = match &app.access.token {
            Some(t) => format!("http://{shown}/?token={t}"),
            None => format!("http://{shown}/"),
        };
        ready(&Ready {
            addr,
            url,
            warnings,
        });
        axum::serve(listener, router(app)).await?;
        Ok(())
    })
}

fn router(app: App) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/assets/{name}", get(asset))
        .route("/ws", get(websocket))
        .route("/status", get(status))
        .fallback(not_found)
        .layer(middleware::from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

/// The access rules before any route, and headers every answer carries.
async fn guard(State(app): State<App>, request: Request, next: Next) -> Response {
    let websocket = request.uri().path() == "/ws";
    if let Err(refusal) = app
        .access
        .check(request.headers(), request.uri().query(), websocket)
    {
        return (StatusCode::FORBIDDEN, refusal.message()).into_response();
    }
    let mut response = next.run(request).await;
    let h = response.headers_mut();
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; frame-ancestors 'none'",
        ),
    );
    response
}

async fn index(State(app): State<App>) -> Response {
    let mut response = (
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        assets::INDEX,
    )
        .into_response();
    if let Some(token) = &app.access.token
        && let Ok(cookie) = HeaderValue::from_str(&format!(
            "{COOKIE}={token}; HttpOnly; SameSite=Strict; Path=/"
        ))
    {
        response.headers_mut().insert(header::SET_COOKIE, cookie);
    }
    response
}

async fn asset(UrlPath(name): UrlPath<String>) -> Response {
    match assets::find(&name) {
        Some(a) => ([(header::CONTENT_TYPE, a.content_type)], a.body).into_response(),
        None => not_found().await,
    }
}

/// What the server is doing, as JSON: pages open, renders running, started and cancelled,
/// frames sent, and the process's resident memory (Linux), for monitoring a long session.
async fn status(State(app): State<App>) -> Response {
    let c = &app.counters;
    let load = |a: &std::sync::atomic::AtomicU64| a.load(Ordering::Relaxed);
    let body = serde_json::json!({
        "pages": app.pages.load(Ordering::SeqCst),
        "rendering": load(&c.rendering),
        "renders": load(&c.started),
        "cancelled": load(&c.cancelled),
        "frames": load(&c.frames),
        "rss_bytes": resident_bytes(),
    });
    (
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

/// The process's resident set size from `/proc/self/status`, where there is one.
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

async fn not_found() -> Response {
    (StatusCode::NOT_FOUND, "not found").into_response()
}

/// Counts an open page for as long as it lives.
struct Open(Arc<AtomicUsize>);

impl Drop for Open {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

async fn websocket(State(app): State<App>, upgrade: WebSocketUpgrade) -> Response {
    let (open, count) = Open::enter(app.pages.clone());
    if count > app.max_pages {
        return (
            StatusCode::SERVICE_UNAVAILABLE,
            format!("{} pages are open: close one", app.max_pages),
        )
            .into_response();
    }
    upgrade
        .max_message_size(MAX_MESSAGE_BYTES)
        .max_frame_size(MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| page(socket, app, open))
}

impl Open {
    /// Counts one more page; returns it with the count including it.
    fn enter(counter: Arc<AtomicUsize>) -> (Self, usize) {
        let count = counter.fetch_add(1, Ordering::SeqCst) + 1;
        (Open(counter), count)
    }
}

/// One page's connection: the hello, then its messages to its worker and the worker's frames
/// back, until either side closes. A message that does not parse closes this connection with
/// the reason (policy violation); the server goes on serving the others.
async fn page(mut socket: WebSocket, app: App, _open: Open) {
    if socket
        .send(Message::Text(app.hello.as_ref().into()))
        .await
        .is_err()
    {
        return;
    }
    let (tx, mut rx) = mpsc::channel::<Outgoing>(4);
    let options = WorkerOptions {
        threads: app.threads,
        counters: app.counters.clone(),
    };
    let Ok(session) = Session::start(app.document.clone(), tx, options) else {
        let _ = socket
            .send(close("the server cannot start a render worker"))
            .await;
        return;
    };
    loop {
        tokio::select! {
            incoming = socket.recv() => {
                let text = match incoming {
                    Some(Ok(Message::Text(text))) => text,
                    Some(Ok(Message::Binary(_))) => {
                        let _ = socket.send(close("binary messages are not understood")).await;
                        break;
                    }
                    Some(Ok(Message::Ping(_) | Message::Pong(_))) => continue,
                    Some(Ok(Message::Close(_))) | Some(Err(_)) | None => break,
                };
                match ClientMessage::parse(text.as_str()) {
                    Ok(ClientMessage::View(view)) => session.view(view),
                    Ok(ClientMessage::Preset(p)) => session.task(Task::Preset(p.name)),
                    Ok(ClientMessage::Save(view)) => session.task(Task::Save(view)),
                    Err(reason) => {
                        let error = protocol::ServerMessage::Error { seq: None, message: reason.clone() };
                        if let Ok(text) = serde_json::to_string(&error) {
                            let _ = socket.send(Message::Text(text.into())).await;
                        }
                        let _ = socket.send(close(&reason)).await;
                        break;
                    }
                }
            }
            outgoing = rx.recv() => {
                let message = match outgoing {
                    Some(Outgoing::Text(text)) => Message::Text(text.into()),
                    Some(Outgoing::Frame(bytes)) => Message::Binary(bytes.into()),
                    None => break,
                };
                if socket.send(message).await.is_err() {
                    break;
                }
            }
        }
    }
    // Dropping the session cancels its render and ends its worker.
    drop(session);
}

/// A close frame for a policy violation; the reason is cut to what a close frame holds.
fn close(reason: &str) -> Message {
    let mut end = reason.len().min(120);
    while !reason.is_char_boundary(end) {
        end -= 1;
    }
    Message::Close(Some(CloseFrame {
        code: 1008,
        reason: reason[..end].into(),
    }))
}

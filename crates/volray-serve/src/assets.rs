//! The page's files, compiled into the binary: the server answers only these names, looked up
//! in a fixed table, so no request can reach the file system.

/// An embedded file.
pub struct Asset {
    /// Its name under `/assets/`.
    pub name: &'static str,
    /// Its MIME type.
    pub content_type: &'static str,
    /// Its bytes.
    pub body: &'static str,
}

/// The page itself, served at `/`.
pub const INDEX: &str = include_str!("../web/index.html");

/// The files the page loads.
pub const ASSETS: &[Asset] = &[
    Asset {
        name: "app.js",
        content_type: "text/javascript; charset=utf-8",
        body: include_str!("../web/app.js"),
    },
    Asset {
        name: "camera.js",
        content_type: "text/javascript; charset=utf-8",
        body: include_str!("../web/camera.js"),
    },
    Asset {
        name: "transfer.js",
        content_type: "text/javascript; charset=utf-8",
        body: include_str!("../web/transfer.js"),
    },
    Asset {
        name: "style.css",
        content_type: "text/css; charset=utf-8",
        body: include_str!("../web/style.css"),
    },
];

/// The asset called `name`, if there is one.
pub fn find(name: &str) -> Option<&'static Asset> {
    ASSETS.iter().find(|a| a.name == name)
}

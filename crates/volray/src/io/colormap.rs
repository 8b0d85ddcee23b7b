//! Colormap (transfer function) text files.
//!
//! One control point per line: `value r g b attenuation` (value in the data's units, linear RGB,
//! attenuation per world unit). `#` starts a comment; blank lines are ignored. Values must
//! increase strictly. Errors name the file and the line.

use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::volume::{ControlPoint, TransferFunction};
use std::path::Path;

/// Reads a colormap file.
pub fn read_colormap(path: &Path) -> Result<TransferFunction> {
    let text = crate::io::text::read_text(path, "colormap file")?;
    parse_colormap(path, &text)
}

/// Parses colormap text; `path` only names the source in errors.
pub fn parse_colormap(path: &Path, text: &str) -> Result<TransferFunction> {
    let err = |line: usize, message: String| Error::Parse {
        path: path.into(),
        line,
        message,
    };
    let mut points = Vec::new();
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let numbers: Vec<f32> = content
            .split_whitespace()
            .map(|t| {
                t.parse::<f32>()
                    .map_err(|_| err(i + 1, format!("`{t}` is not a number")))
            })
            .collect::<Result<_>>()?;
        let [value, r, g, b, attenuation] = numbers[..] else {
            return Err(err(
                i + 1,
                format!(
                    "expected 5 numbers `value r g b attenuation`, got {}",
                    numbers.len()
                ),
            ));
        };
        points.push(ControlPoint {
            value,
            color: Rgb::new(r, g, b),
            attenuation,
        });
        lines.push(i + 1);
    }
    TransferFunction::new(points).map_err(|e| match e.index() {
        Some(k) => err(lines[k], e.to_string()),
        None => err(1, format!("{e}: the file has none")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_locates_errors() {
        let p = Path::new("tf.txt");
        let tf = parse_colormap(p, "# header\n0 0 0 0 0\n\n100 1 0.5 0 8.5 # bone\n").unwrap();
        assert_eq!(tf.points().len(), 2);
        assert_eq!(tf.points()[1].attenuation, 8.5);
        let e = parse_colormap(p, "0 0 0 0 0\n# c\n10 1 1 1 1\n5 1 1 1 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("tf.txt:4:") && e.contains("increase"), "{e}");
        let e = parse_colormap(p, "0 0 0 0\n").unwrap_err().to_string();
        assert!(e.starts_with("tf.txt:1:") && e.contains("5 numbers"), "{e}");
        let e = parse_colormap(p, "0 0 x 0 0\n").unwrap_err().to_string();
        assert!(e.contains("`x`"), "{e}");
        assert!(parse_colormap(p, "# only comments\n").is_err());
    }
}

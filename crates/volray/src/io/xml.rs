//! The small part of XML that VTK files and 3D Slicer's presets use: a start tag's name and
//! attributes. Documents are scanned by their readers, which bound every tag's length.

/// A start tag's name and attributes.
pub(crate) struct Tag {
    /// The element name.
    pub name: String,
    /// The attributes, in the tag's order, values unescaped.
    pub attributes: Vec<(String, String)>,
}

impl Tag {
    /// The value of attribute `key`.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// Parses `Name a="1" b='2'` (a trailing `/` allowed).
pub(crate) fn parse_tag(text: &str) -> Option<Tag> {
    let text = text.strip_suffix('/').unwrap_or(text).trim();
    let name_end = text.find(|c: char| c.is_whitespace()).unwrap_or(text.len());
    let (name, mut rest) = text.split_at(name_end);
    let mut attributes = Vec::new();
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            break;
        }
        let eq = rest.find('=')?;
        let key = rest[..eq].trim().to_string();
        rest = rest[eq + 1..].trim_start();
        let q = rest.chars().next().filter(|&c| c == '"' || c == '\'')?;
        let end = rest[1..].find(q)? + 1;
        attributes.push((key, unescape(&rest[1..end])));
        rest = &rest[end + 1..];
    }
    Some(Tag {
        name: name.to_string(),
        attributes,
    })
}

/// The five predefined XML entities, decoded.
fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_in_either_quote_with_entities() {
        let t = parse_tag("DataArray Name=\"a &amp; b\" format='ascii' /").unwrap();
        assert_eq!(t.name, "DataArray");
        assert_eq!(
            (t.get("Name"), t.get("format"), t.get("x")),
            (Some("a & b"), Some("ascii"), None)
        );
        assert!(parse_tag("VTKFile type=ImageData").is_none());
        assert!(parse_tag("VTKFile type=\"open").is_none());
    }
}

#![no_main]
//! Density expressions of procedural volumes: parsed, then baked into a small grid (every
//! function, operator and constant is evaluated at 4^3 points).
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::working(4 << 20);
    let Ok(expr) = std::str::from_utf8(data) else {
        return;
    };
    let quoted = toml_string(expr);
    let text = format!(
        "[image]\nwidth = 4\nheight = 4\n[camera]\nkind = \"perspective\"\n\
         eye = [0.0, 0.0, 3.0]\nlookat = [0.0, 0.0, 0.0]\n\
         [[volume]]\ndensity = {quoted}\nresolution = [4, 4, 4]\ncolormap = \"grey\"\n"
    );
    let _ = volray::io::scene_from_text(std::path::Path::new("/fuzz/none/scene.toml"), &text);
});

/// `s` as a TOML basic string, escaping what TOML requires.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                out.push_str(&format!("\\u{:04x}", c as u32))
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

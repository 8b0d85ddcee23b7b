#![no_main]
//! Colormap files (value, r, g, b, attenuation rows), then a lookup at a few values.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(tf) = volray::io::colormap::parse_colormap(std::path::Path::new("/fuzz/c.txt"), text)
    {
        for v in [f32::NEG_INFINITY, -1e30, 0.0, 0.5, 1e30, f32::NAN] {
            let _ = tf.lookup(v);
        }
        let _ = tf.visible_range();
    }
});

//! Rendering into the caller's image, and stopping a render in flight.

mod common;

use common::repo;
use std::sync::atomic::{AtomicUsize, Ordering};
use volray::image::Image;
use volray::integrator::LightGridCache;
use volray::io::load_scene;
use volray::render::{Cancel, RenderOptions, render, render_into};

fn head(size: u32) -> volray::scene::Scene {
    let mut scene = load_scene(&repo().join("examples/head.toml"))
        .unwrap()
        .scene;
    scene.set_size(size, size).unwrap();
    scene
}

#[test]
fn render_into_gives_the_same_image_as_render() {
    let scene = head(40);
    let options = RenderOptions::default();
    let (want, want_stats) = render(&scene, options, &|_, _| {}).unwrap();
    // A reused buffer holding an earlier frame: every pixel is written again.
    let mut image = Image::new(40, 40);
    image.pixels_mut().fill(volray::color::Rgb::splat(7.0));
    let mut cache = LightGridCache::new();
    let stats = render_into(
        &scene,
        options,
        &mut cache,
        &mut image,
        &|_, _| {},
        &mut |_, _| Ok(()),
        &Cancel::new(),
    )
    .unwrap();
    assert_eq!(image.pixels(), want.pixels());
    assert_eq!(stats, want_stats);
}

#[test]
fn an_image_of_another_size_is_refused() {
    let scene = head(40);
    let mut image = Image::new(40, 41);
    let err = render_into(
        &scene,
        RenderOptions::default(),
        &mut LightGridCache::new(),
        &mut image,
        &|_, _| {},
        &mut |_, _| Ok(()),
        &Cancel::new(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("40x41"), "{err}");
}

/// Cancelled from its own progress callback after the first band, a one-thread render stops
/// there, for ray casting and for the path tracer.
#[test]
fn a_cancelled_render_stops_after_the_bands_in_progress() {
    let path_traced = {
        let mut s = load_scene(&repo().join("examples/cloud.toml"))
            .unwrap()
            .scene;
        s.set_size(64, 64).unwrap();
        s
    };
    for scene in [head(64), path_traced] {
        let cancel = Cancel::new();
        let bands = AtomicUsize::new(0);
        let progress = |_: usize, _: usize| {
            bands.fetch_add(1, Ordering::Relaxed);
            cancel.cancel();
        };
        let mut image = Image::new(64, 64);
        let options = RenderOptions {
            threads: 1,
            ..RenderOptions::default()
        };
        let result = render_into(
            &scene,
            options,
            &mut LightGridCache::new(),
            &mut image,
            &progress,
            &mut |_, _| Ok(()),
            &cancel,
        );
        assert!(
            matches!(result, Err(volray::Error::Cancelled)),
            "{result:?}"
        );
        // 64 rows are 4 bands (of more passes for the path tracer); one was rendered.
        assert_eq!(bands.load(Ordering::Relaxed), 1);
    }
}

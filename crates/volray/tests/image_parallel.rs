//! Image-parallel rendering over ranks (every rank holds the whole scene and renders a share of
//! the bands of rows) gives the bytes one process renders, for any scene and for what sort-last
//! rendering does not split: several volumes, pre-integration, the other volume modes, path
//! tracing and a depth channel; for 1, 2, 3 and 8 ranks (threads of this process).

mod common;
use common::repo;
use volray::image::{Channels, Image};
use volray::io::load_scene;
use volray::render::image_parallel::render_shared_local;
use volray::render::{RenderOptions, render};
use volray::scene::Scene;
use volray::volume::VolumeMode;

fn options() -> RenderOptions {
    RenderOptions {
        threads: 2,
        ..RenderOptions::default()
    }
}

/// The shipped example `name` at `size` pixels a side.
fn example(name: &str, size: u32) -> Scene {
    let mut scene = load_scene(&repo().join("examples").join(name))
        .unwrap()
        .scene;
    scene.set_size(size, size).unwrap();
    scene
}

/// Every rank count's image holds exactly one process's values, and that image is not black.
fn assert_shares_match(name: &str, scene: &Scene) {
    let (one, _) = render(scene, options(), &|_, _| {}).unwrap();
    let brightest = one
        .pixels()
        .iter()
        .map(|p| p.max_element())
        .fold(0.0, f32::max);
    assert!(brightest > 0.1, "{name}: the image is nearly black");
    for ranks in [1, 2, 3, 8] {
        let (shared, reports) = render_shared_local(scene, ranks, options()).unwrap();
        assert_eq!(reports.len(), ranks);
        assert_same(name, ranks, &one, &shared);
        let received: u64 = reports.iter().map(|r| r.traffic.bytes_received).sum();
        let sent: u64 = reports.iter().map(|r| r.traffic.bytes_sent).sum();
        assert_eq!(sent, received, "{name}, {ranks} ranks: every share arrives");
        let rays: u64 = reports.iter().map(|r| r.stats.rays.rays).sum();
        assert!(rays > 0, "{name}, {ranks} ranks: rays were traced");
    }
}

fn assert_same(name: &str, ranks: usize, one: &Image, shared: &Image) {
    assert_eq!(
        one.pixels(),
        shared.pixels(),
        "{name}, {ranks} ranks: colour"
    );
    assert_eq!(one.alpha(), shared.alpha(), "{name}, {ranks} ranks: alpha");
    assert_eq!(
        one.depth()
            .map(|d| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>()),
        shared
            .depth()
            .map(|d| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>()),
        "{name}, {ranks} ranks: depth"
    );
}

#[test]
fn shipped_examples_beyond_the_split_shared_by_bands_equal_one_process() {
    // Two overlapping volumes; 16 jittered samples per pixel; pre-integrated shells.
    for name in [
        "head-overlay.toml",
        "eroded-cube-jitter.toml",
        "shells-preintegrated.toml",
    ] {
        assert_shares_match(name, &example(name, 72));
    }
}

#[test]
fn path_traced_cloud_shared_by_bands_equals_one_process() {
    let mut scene = example("cloud-puff.toml", 40);
    scene.path_settings_mut().unwrap().spp = 4;
    assert_shares_match("cloud-puff", &scene);
}

#[test]
fn other_volume_modes_and_channels_shared_by_bands_equal_one_process() {
    for mode in [VolumeMode::Mip, VolumeMode::Average] {
        let mut scene = example("head.toml", 56);
        scene.set_channels(Channels {
            alpha: true,
            depth: true,
        });
        scene.volumes_mut()[0].material_mut().set_mode(mode);
        assert_shares_match(&format!("{mode:?}"), &scene);
    }
}

#[test]
fn a_share_beyond_the_rank_count_is_refused() {
    let scene = example("head.toml", 8);
    assert!(render_shared_local(&scene, 0, options()).is_err());
}

#[test]
fn progressive_passes_gathered_from_shares_equal_one_process_passes() {
    use volray::integrator::LightGridCache;
    use volray::render::image_parallel::render_share;
    use volray::render::render_progressive;
    use volray::render::sort_last::{Comm, LocalComm};
    let mut scene = example("cloud-puff.toml", 24);
    scene.path_settings_mut().unwrap().spp = 5;
    let mut one = Vec::new();
    let (last, _) = render_progressive(
        &scene,
        options(),
        &mut LightGridCache::new(),
        &|_, _| {},
        &mut |image, spp| {
            one.push((spp, image.pixels().to_vec()));
            Ok(())
        },
    )
    .unwrap();
    // Passes of 1, 1, 2 and 1 samples: previews after the first three.
    assert_eq!(one.iter().map(|p| p.0).collect::<Vec<_>>(), [1, 2, 4]);
    let scene = &scene;
    let shared: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = LocalComm::group(3)
            .into_iter()
            .map(|comm| {
                scope.spawn(move || {
                    let mut seen = Vec::new();
                    let mut keep = |image: &Image, spp: u32| {
                        seen.push((spp, image.pixels().to_vec()));
                        Ok(())
                    };
                    let cache = &mut LightGridCache::new();
                    let (image, _) =
                        render_share(&comm, scene, options(), cache, Some(&mut keep)).unwrap();
                    (comm.rank(), image, seen)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (rank, image, seen) in shared {
        if rank == 0 {
            assert_eq!(seen, one, "rank 0 sees one process's passes");
            assert_eq!(image.unwrap().pixels(), last.pixels());
        } else {
            assert!(
                image.is_none() && seen.is_empty(),
                "rank {rank} shows nothing"
            );
        }
    }
}

//! The offscreen renderer: golden images on lavapipe, determinism, errors instead of panics,
//! and the CPU parts (naga checks of the WGSL, uniform layout, font, PNG/APNG, diff).
//!
//! Golden images live in `tests/golden/NAME.png`. `ATOMS_BENCH_BLESS=1` writes them instead
//! of comparing; look at them before committing. A failed comparison writes the frame that
//! was produced and a difference image to `target/golden-failures/`.

use std::path::{Path, PathBuf};

use atoms_bench::render::{
    self, format_speed, glyph, legend_lines, mesh_front_face, shader_sources, wrap, write_apng,
    Camera, ColorBy, FrameOptions, FrameUniforms, Image, RenderError, RenderMode, Renderer,
};
use atoms_bench::scene::{self, Physics, Response};
use atoms_bench::sim::{SimOptions, Simulation};
use wgpu::naga;

use crate::{gpu, gpu_lock};

mod cpu;

/// Largest difference of one channel (of 255) that still counts as the same pixel: lavapipe
/// and GPU drivers round shading and sRGB encoding differently by a few steps.
pub const CHANNEL_TOLERANCE: u8 = 8;

/// Pixels (of 320 x 240 = 76 800) that may differ beyond the tolerance: rasterisation rules
/// and MSAA sample placement move single edge pixels, not whole atoms (one atom is hundreds
/// of pixels here).
pub const MAX_DIFFERING_PIXELS: usize = 150;

/// Setting this to 1 writes the golden images instead of comparing with them.
pub const BLESS_ENV: &str = "ATOMS_BENCH_BLESS";

/// Small frames keep the tests fast on a CPU rasteriser and the repository small.
const W: u32 = 320;
const H: u32 = 240;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("golden")
}

fn failure_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("golden-failures")
}

/// Compares `image` with `tests/golden/NAME.png`, or writes it there in bless mode.
fn check_golden(name: &str, image: &Image) {
    let golden = golden_dir().join(format!("{name}.png"));
    if std::env::var(BLESS_ENV).is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(golden_dir()).unwrap();
        image.write_png(&golden).unwrap();
        eprintln!(
            "BLESSED golden image {} ({BLESS_ENV}=1): look at it before committing",
            golden.display()
        );
        return;
    }
    let expected = Image::read_png(&golden).unwrap_or_else(|e| {
        panic!(
            "golden image {} is missing or unreadable ({e}); write it with {BLESS_ENV}=1",
            golden.display()
        )
    });
    let (differing, diff) = image.diff(&expected, CHANNEL_TOLERANCE);
    eprintln!("golden {name}: {differing} pixels beyond {CHANNEL_TOLERANCE}/255 (allowed {MAX_DIFFERING_PIXELS})");
    if differing > MAX_DIFFERING_PIXELS {
        let dir = failure_dir();
        std::fs::create_dir_all(&dir).unwrap();
        let got = dir.join(format!("{name}.png"));
        let diff_path = dir.join(format!("{name}.diff.png"));
        image.write_png(&got).unwrap();
        diff.write_png(&diff_path).unwrap();
        panic!(
            "frame {name} differs from {} in {differing} pixels (allowed {MAX_DIFFERING_PIXELS} beyond {CHANNEL_TOLERANCE}/255 \
             per channel); produced frame: {}, difference (red = differs): {}; if the change is intended, re-bless with {BLESS_ENV}=1",
            golden.display(),
            got.display(),
            diff_path.display()
        );
    }
}

/// Loads `spec`, lets `physics` adjust its physics (elastic responses are not implemented,
/// so scenes that declare one get `none` or `freeze`), runs `steps` steps and renders.
fn render_scene(
    spec: &str,
    steps: u32,
    mode: RenderMode,
    color_by: ColorBy,
    physics: impl FnOnce(&mut Physics),
) -> Option<Image> {
    let ctx = gpu()?;
    let _g = gpu_lock();
    let mut scene = scene::load(spec, 1).unwrap();
    let mut p = scene.physics;
    physics(&mut p);
    scene.set_physics(p);
    let mut sim = Simulation::new(ctx, &scene, SimOptions::default()).unwrap();
    sim.run(steps).unwrap();
    let opts = FrameOptions {
        width: W,
        height: H,
        camera: Camera::default(),
        mode,
        color_by,
        legend: legend_lines(&scene.name, scene.n_atoms(), sim.step, &sim.kernels),
    };
    let mut renderer = Renderer::new(ctx, W, H).unwrap();
    Some(
        renderer
            .render(ctx, &sim.state, scene.min_ext, scene.max_ext, &opts)
            .unwrap(),
    )
}

/// Renders `spec` after `steps` steps and compares the frame with `tests/golden/NAME.png`
/// (nothing to compare without an adapter: `gpu()` decides whether that is allowed).
fn golden(
    name: &str,
    spec: &str,
    steps: u32,
    mode: RenderMode,
    color_by: ColorBy,
    physics: impl FnOnce(&mut Physics),
) {
    if let Some(img) = render_scene(spec, steps, mode, color_by, physics) {
        check_golden(name, &img);
    }
}

fn no_response(p: &mut Physics) {
    p.response = Response::None;
}

#[test]
fn golden_bounce_step_0() {
    golden(
        "bounce_step0",
        "bounce",
        0,
        RenderMode::Spheres,
        ColorBy::Speed,
        no_response,
    );
}

/// At step 40 without a response the two atoms of `bounce` sit exactly on top of each other
/// (a z-fight, not a picture); with the freeze response they stop where they touch, side by
/// side, and colour by state shows both frozen.
#[test]
fn golden_bounce_step_40() {
    let freeze = |p: &mut Physics| p.response = Response::Freeze;
    golden(
        "bounce_step40",
        "bounce",
        40,
        RenderMode::Spheres,
        ColorBy::State,
        freeze,
    );
}

#[test]
fn golden_collide_step_30() {
    golden(
        "collide_step30",
        "collide",
        30,
        RenderMode::Spheres,
        ColorBy::Speed,
        no_response,
    );
}

/// Colour by state: with the freeze response the two atoms of `collide` stop where they meet,
/// and are drawn grey-blue instead of orange.
#[test]
fn golden_collide_freeze_by_state() {
    let freeze = |p: &mut Physics| p.response = Response::Freeze;
    golden(
        "collide_freeze_state",
        "collide",
        40,
        RenderMode::Spheres,
        ColorBy::State,
        freeze,
    );
}

#[test]
fn golden_default_first_frame() {
    golden(
        "default_step0",
        "default",
        0,
        RenderMode::Spheres,
        ColorBy::Speed,
        no_response,
    );
}

#[test]
fn golden_gas_points() {
    // The mesh is not needed in point mode; leaving it out also tests that point mode
    // does not touch it.
    let no_mesh = |p: &mut Physics| {
        p.response = Response::None;
        p.move_vertices = false;
    };
    golden(
        "gas20000_points",
        "gas:n=20000",
        0,
        RenderMode::Points,
        ColorBy::Speed,
        no_mesh,
    );
}

/// The default scene with its response off, so that frames show the atoms where they move.
fn default_without_response() -> scene::Scene {
    let mut scene = scene::load("default", 1).unwrap();
    let mut p = scene.physics;
    p.response = Response::None;
    scene.set_physics(p);
    scene
}

#[test]
fn rendering_the_same_state_twice_gives_identical_bytes() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let scene = default_without_response();
    let mut sim = Simulation::new(ctx, &scene, SimOptions::default()).unwrap();
    sim.run(5).unwrap();
    let mut renderer = Renderer::new(ctx, W, H).unwrap();
    for mode in [RenderMode::Spheres, RenderMode::Points] {
        let opts = FrameOptions {
            width: W,
            height: H,
            mode,
            legend: vec!["twice".into()],
            ..Default::default()
        };
        let a = renderer
            .render(ctx, &sim.state, scene.min_ext, scene.max_ext, &opts)
            .unwrap();
        let b = renderer
            .render(ctx, &sim.state, scene.min_ext, scene.max_ext, &opts)
            .unwrap();
        assert_eq!(a.rgba.len(), (4 * W * H) as usize);
        assert!(a == b, "{mode:?}: two renders of one state differ");
    }
}

/// The impostors and the mesh draw the same spheres: the frames agree except at silhouette
/// edges (the mesh is a 14-sided polygon) and in shading detail.
#[test]
fn point_mode_and_sphere_mode_agree() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let scene = default_without_response();
    let sim = Simulation::new(ctx, &scene, SimOptions::default()).unwrap();
    let mut renderer = Renderer::new(ctx, W, H).unwrap();
    let opts = |mode| FrameOptions {
        width: W,
        height: H,
        mode,
        ..Default::default()
    };
    let spheres = renderer
        .render(
            ctx,
            &sim.state,
            scene.min_ext,
            scene.max_ext,
            &opts(RenderMode::Spheres),
        )
        .unwrap();
    let points = renderer
        .render(
            ctx,
            &sim.state,
            scene.min_ext,
            scene.max_ext,
            &opts(RenderMode::Points),
        )
        .unwrap();
    let (differing, _) = spheres.diff(&points, 48);
    let share = differing as f64 / (W * H) as f64;
    eprintln!(
        "spheres vs points: {differing} pixels ({:.2} %) differ by more than 48/255",
        100.0 * share
    );
    assert!(
        share < 0.03,
        "{differing} pixels differ between sphere and point mode"
    );
}

#[test]
fn resizing_between_frames_works() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let scene = scene::load("bounce", 1).unwrap();
    let mut s = scene.clone();
    let mut p = s.physics;
    p.response = Response::None;
    s.set_physics(p);
    let sim = Simulation::new(ctx, &s, SimOptions::default()).unwrap();
    let mut renderer = Renderer::new(ctx, 64, 64).unwrap();
    // 100 pixels is not a multiple of 64 (256 bytes per row): the copy needs row padding.
    let opts = FrameOptions {
        width: 100,
        height: 37,
        ..Default::default()
    };
    let img = renderer
        .render(ctx, &sim.state, s.min_ext, s.max_ext, &opts)
        .unwrap();
    assert_eq!(
        (img.width, img.height, img.rgba.len()),
        (100, 37, 100 * 37 * 4)
    );
    assert_eq!(renderer.size(), (100, 37));
}

#[test]
fn bad_options_and_missing_mesh_are_errors_not_panics() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut scene = scene::load("bounce", 1).unwrap();
    let mut p = scene.physics;
    p.response = Response::None;
    p.move_vertices = false;
    scene.set_physics(p);
    let sim = Simulation::new(ctx, &scene, SimOptions::default()).unwrap();
    assert!(matches!(
        Renderer::new(ctx, 0, 10),
        Err(RenderError::BadOption { .. })
    ));
    assert!(matches!(
        Renderer::new(ctx, 100_000, 10),
        Err(RenderError::BadOption { .. })
    ));
    let mut renderer = Renderer::new(ctx, 32, 32).unwrap();
    let base = FrameOptions {
        width: 32,
        height: 32,
        mode: RenderMode::Points,
        ..Default::default()
    };
    let bad = [
        FrameOptions {
            camera: Camera {
                zoom: 0.0,
                ..Camera::default()
            },
            ..base.clone()
        },
        FrameOptions {
            camera: Camera {
                elevation_deg: 95.0,
                ..Camera::default()
            },
            ..base.clone()
        },
        FrameOptions {
            camera: Camera {
                azimuth_deg: f32::NAN,
                ..Camera::default()
            },
            ..base.clone()
        },
        FrameOptions {
            width: 0,
            ..base.clone()
        },
    ];
    for opts in &bad {
        let err = renderer
            .render(ctx, &sim.state, scene.min_ext, scene.max_ext, opts)
            .unwrap_err();
        assert!(err.is_input(), "{err}");
        eprintln!("refused as expected: {err}");
    }
    let err = renderer
        .render(ctx, &sim.state, [1.0, 0.0, 0.0], [0.0, 1.0, 1.0], &base)
        .unwrap_err();
    assert!(err.is_input(), "inverted box: {err}");
    // This state has no sphere mesh: sphere mode says so, and the automatic choice avoids it.
    let spheres = FrameOptions {
        mode: RenderMode::Spheres,
        ..base.clone()
    };
    let err = renderer
        .render(ctx, &sim.state, scene.min_ext, scene.max_ext, &spheres)
        .unwrap_err();
    assert!(matches!(err, RenderError::NoMesh { n_atoms: 2 }), "{err}");
    assert!(err.to_string().contains("point mode"), "{err}");
    assert_eq!(RenderMode::auto_for(&sim.state), RenderMode::Points);
    // After the errors the renderer still works.
    renderer
        .render(ctx, &sim.state, scene.min_ext, scene.max_ext, &base)
        .unwrap();
}

/// The scale target: a million atoms in point mode. Ignored by default (a CPU
/// rasteriser takes a while); run it with `cargo test --test it million -- --ignored`. With
/// `ATOMS_BENCH_FRAME_OUT=DIR` it writes the frame there.
#[test]
#[ignore]
fn million_atoms_in_point_mode() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let t0 = std::time::Instant::now();
    let mut scene = scene::load("gas:n=1000000", 1).unwrap();
    let mut p = scene.physics;
    p.response = Response::None;
    p.move_vertices = false;
    scene.set_physics(p);
    let mut sim = Simulation::new(ctx, &scene, SimOptions::default()).unwrap();
    sim.run(10).unwrap();
    let t_setup = t0.elapsed();
    let opts = FrameOptions {
        width: 1280,
        height: 960,
        mode: RenderMode::Points,
        legend: legend_lines(&scene.name, scene.n_atoms(), sim.step, &sim.kernels),
        ..Default::default()
    };
    let mut renderer = Renderer::new(ctx, opts.width, opts.height).unwrap();
    let mut times = Vec::new();
    let mut img = None;
    for _ in 0..3 {
        let t = std::time::Instant::now();
        img = Some(
            renderer
                .render(ctx, &sim.state, scene.min_ext, scene.max_ext, &opts)
                .unwrap(),
        );
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let img = img.unwrap();
    eprintln!(
        "{}: {} atoms, point mode {}x{}, {} samples: setup {:.2} s, frames {:?} ms (render + readback + legend)",
        ctx.record.name,
        scene.n_atoms(),
        img.width,
        img.height,
        renderer.samples(),
        t_setup.as_secs_f64(),
        times.iter().map(|t| (t * 10.0).round() / 10.0).collect::<Vec<_>>()
    );
    if let Some(dir) = std::env::var_os("ATOMS_BENCH_FRAME_OUT") {
        let path = Path::new(&dir).join("gas1m_points.png");
        img.write_png(&path).unwrap();
        eprintln!("wrote {}", path.display());
    }
    // The frame is not empty: the middle of the image, inside the box, is all atoms.
    let (cx, cy) = (img.width / 2, img.height / 2);
    let mut background = 0;
    for y in cy - 50..cy + 50 {
        for x in cx - 50..cx + 50 {
            if img
                .pixel(x, y)
                .is_some_and(|p| p[..3] == render::BACKGROUND_SRGB)
            {
                background += 1;
            }
        }
    }
    assert_eq!(
        background, 0,
        "background pixels in the middle of a million-atom frame"
    );
}

#[test]
fn auto_mode_switches_to_points_above_the_threshold() {
    assert_eq!(RenderMode::auto(1), RenderMode::Spheres);
    assert_eq!(
        RenderMode::auto(render::AUTO_SPHERES_MAX_ATOMS),
        RenderMode::Spheres
    );
    assert_eq!(
        RenderMode::auto(render::AUTO_SPHERES_MAX_ATOMS + 1),
        RenderMode::Points
    );
}

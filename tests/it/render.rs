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

fn no_response(p: &mut Physics) {
    p.response = Response::None;
}

#[test]
fn golden_bounce_step_0() {
    let Some(img) = render_scene(
        "bounce",
        0,
        RenderMode::Spheres,
        ColorBy::Speed,
        no_response,
    ) else {
        return;
    };
    check_golden("bounce_step0", &img);
}

/// At step 40 without a response the two atoms of `bounce` sit exactly on top of each other
/// (a z-fight, not a picture); with the freeze response they stop where they touch, side by
/// side, and colour by state shows both frozen.
#[test]
fn golden_bounce_step_40() {
    let freeze = |p: &mut Physics| p.response = Response::Freeze;
    let Some(img) = render_scene("bounce", 40, RenderMode::Spheres, ColorBy::State, freeze) else {
        return;
    };
    check_golden("bounce_step40", &img);
}

#[test]
fn golden_collide_step_30() {
    let Some(img) = render_scene(
        "collide",
        30,
        RenderMode::Spheres,
        ColorBy::Speed,
        no_response,
    ) else {
        return;
    };
    check_golden("collide_step30", &img);
}

/// Colour by state: with the freeze response the two atoms of `collide` stop where they meet,
/// and are drawn grey-blue instead of orange.
#[test]
fn golden_collide_freeze_by_state() {
    let freeze = |p: &mut Physics| p.response = Response::Freeze;
    let Some(img) = render_scene("collide", 40, RenderMode::Spheres, ColorBy::State, freeze) else {
        return;
    };
    check_golden("collide_freeze_state", &img);
}

#[test]
fn golden_default_first_frame() {
    let Some(img) = render_scene(
        "default",
        0,
        RenderMode::Spheres,
        ColorBy::Speed,
        no_response,
    ) else {
        return;
    };
    check_golden("default_step0", &img);
}

#[test]
fn golden_gas_points() {
    // The mesh is not needed in point mode; leaving it out also tests that point mode
    // does not touch it.
    let no_mesh = |p: &mut Physics| {
        p.response = Response::None;
        p.move_vertices = false;
    };
    let Some(img) = render_scene(
        "gas:n=20000",
        0,
        RenderMode::Points,
        ColorBy::Speed,
        no_mesh,
    ) else {
        return;
    };
    check_golden("gas20000_points", &img);
}

#[test]
fn rendering_the_same_state_twice_gives_identical_bytes() {
    let Some(ctx) = gpu() else { return };
    let _g = gpu_lock();
    let mut scene = scene::load("default", 1).unwrap();
    let mut p = scene.physics;
    p.response = Response::None;
    scene.set_physics(p);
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
    let mut scene = scene::load("default", 1).unwrap();
    let mut p = scene.physics;
    p.response = Response::None;
    scene.set_physics(p);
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

#[test]
fn render_shaders_parse_and_validate() {
    for (name, src) in shader_sources() {
        let module = crate::validate_wgsl(name, &src);
        assert!(
            module.entry_points.len() >= 2,
            "{name} has a vertex and a fragment entry point"
        );
    }
}

#[test]
fn frame_uniforms_layout_matches_wgsl() {
    let (name, src) = &shader_sources()[0];
    let module = crate::parse_wgsl(name, src);
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("Frame"))
        .expect("struct Frame in render_common.wgsl");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("Frame is not a struct")
    };
    let size = std::mem::size_of::<FrameUniforms>();
    assert_eq!(*span as usize, size, "size of Frame");
    assert_eq!(layouter[handle].size as usize, size);
    macro_rules! offsets {
        ($($f:ident),*) => { [$((stringify!($f), std::mem::offset_of!(FrameUniforms, $f))),*] };
    }
    let host = offsets!(
        view_proj,
        view,
        proj,
        eye,
        light_world,
        light_view,
        min_ext,
        max_ext,
        floor_rect,
        floor_info,
        speed_map,
        viewport,
        counts,
        frozen_color,
        moving_color,
        line_color,
        floor_a,
        floor_b,
        ramp
    );
    assert_eq!(members.len(), host.len(), "member count");
    for (m, (name, offset)) in members.iter().zip(host) {
        assert_eq!(m.name.as_deref(), Some(name));
        assert_eq!(m.offset as usize, offset, "offset of {name}");
    }
}

/// `mesh::triangle_indices` is documented as counter-clockwise seen from outside, but lists
/// every triangle clockwise; the renderer derives the winding, and this pins it down.
#[test]
fn mesh_triangles_have_one_winding() {
    assert_eq!(
        mesh_front_face(),
        Some(wgpu::FrontFace::Cw),
        "triangle winding of mesh::triangle_indices"
    );
}

#[test]
fn font_covers_legend_text() {
    let text = "bounce gas:n=20000 N=108 step 40 kernels: collision-v3+freeze walls only speed 0.05 - 1.2e-3 \
                frozen moving ABCDEFGHIJKLMNOPQRSTUVWXYZ abcdefghijklmnopqrstuvwxyz 0123456789 ,;()[]_!?#%*<>/'\"|@";
    for c in text.chars() {
        assert!(glyph(c).is_some(), "no glyph for {c:?}");
    }
    assert!(glyph('\u{e9}').is_none());
}

#[test]
fn legend_helpers() {
    assert_eq!(format_speed(0.0), "0");
    assert_eq!(format_speed(0.05), "0.05");
    assert_eq!(format_speed(0.123456), "0.123");
    assert_eq!(format_speed(12.34), "12.3");
    assert_eq!(format_speed(1234.0), "1234");
    assert_eq!(format_speed(2.5e-5), "2.50e-5");
    assert_eq!(
        wrap("kernels: collision-v3+freeze", 12),
        vec!["kernels:", "collision-v3", "+freeze"]
    );
    assert_eq!(wrap("short", 12), vec!["short"]);
    use atoms_bench::kernels::KernelId as K;
    let plan = [
        K::CollisionV3,
        K::Freeze,
        K::Border,
        K::UpdatePosition,
        K::MoveVertices,
    ];
    assert_eq!(render::kernel_summary(&plan), "collision-v3+freeze");
    assert_eq!(
        render::kernel_summary(&[K::Border, K::UpdatePosition]),
        "walls only"
    );
    assert_eq!(
        render::kernel_summary(&[K::Gravity, K::Freeze, K::Freeze, K::Border]),
        "gravity+freeze x2"
    );
    assert_eq!(wrap("", 5), vec![""]);
    for piece in wrap("abcdefghijklmnopqrstuvwxyz", 7) {
        assert!(piece.chars().count() <= 7, "{piece}");
    }
}

#[test]
fn png_round_trip_diff_and_apng() {
    let dir = std::env::temp_dir().join(format!("atoms-render-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut a = Image::filled(7, 5, [10, 20, 30, 255]);
    a.blend_rect(1, 1, 2, 2, [200, 100, 50, 255]);
    let path = dir.join("a.png");
    a.write_png(&path).unwrap();
    assert_eq!(Image::read_png(&path).unwrap(), a);

    let mut b = a.clone();
    b.rgba[0] += 8; // within a tolerance of 8
    b.rgba[4 * 6 + 1] += 9; // beyond it
    let (n, diff) = a.diff(&b, 8);
    assert_eq!(n, 1);
    assert_eq!(diff.pixel(6, 0), Some([255, 0, 0, 255]));
    assert_ne!(diff.pixel(0, 0), Some([255, 0, 0, 255]));
    let (n, _) = a.diff(&Image::filled(3, 3, [0; 4]), 255);
    assert_eq!(n, 35, "different sizes differ everywhere");

    let frames = vec![a.clone(), b.clone(), a.clone()];
    let anim = dir.join("anim.png");
    write_apng(&frames, 80, &anim).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&anim).unwrap()));
    let reader = decoder.read_info().unwrap();
    let actl = reader.info().animation_control.expect("acTL chunk");
    assert_eq!(actl.num_frames, 3);
    assert!(write_apng(&[], 80, &anim).is_err());
    assert!(write_apng(&[a.clone(), Image::filled(2, 2, [0; 4])], 80, &anim).is_err());
    let broken = Image {
        width: 4,
        height: 4,
        rgba: vec![0; 3],
    };
    assert!(broken.write_png(&dir.join("broken.png")).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

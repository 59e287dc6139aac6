//! The renderer's CPU parts: naga checks of its WGSL, the uniform layout, the mesh winding,
//! the font and legend, PNG/APNG and the image diff.

use super::*;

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

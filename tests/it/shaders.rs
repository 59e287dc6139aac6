//! Shader compile tests and the host/GPU struct layout, checked with naga (no GPU needed).

use atoms_bench::gpu::shader::MODULES;
use atoms_bench::gpu::GpuParams;
use atoms_bench::grid::kernels::GridKernel;
use atoms_bench::kernels::KernelId;
use wgpu::naga;

fn parse(kernel: KernelId) -> naga::Module {
    crate::parse_wgsl(kernel.name(), &kernel.shader().source())
}

/// Every kernel of both registries, the grid and Verlet passes included.
#[test]
fn every_kernel_shader_parses_and_validates() {
    let kernels = KernelId::ALL.iter().map(|k| (k.name(), k.shader()));
    let passes = GridKernel::ALL.iter().map(|k| (k.name(), k.shader()));
    for (name, shader) in kernels.chain(passes) {
        let module = crate::validate_wgsl(name, &shader.source());
        assert!(
            module.entry_points.iter().any(|e| e.name == "main"),
            "{name} has no main"
        );
    }
}

/// Every row's bindings give an explicit layout: each slot is declared once in its WGSL, typed
/// as the shader declares it; a row naming a slot its shader lacks is refused, naming it.
#[test]
fn every_row_gives_an_explicit_layout() {
    use atoms_bench::gpu::shader::layout_entries;
    let kernels = KernelId::ALL
        .iter()
        .map(|k| (k.name(), k.shader(), k.bindings()));
    let passes = GridKernel::ALL
        .iter()
        .map(|k| (k.name(), k.shader(), k.bindings()));
    for (name, shader, bindings) in kernels.chain(passes) {
        let entries =
            layout_entries(&shader.source(), bindings).unwrap_or_else(|e| panic!("{name}: {e}"));
        let slots: Vec<u32> = entries.iter().map(|e| e.binding).collect();
        assert_eq!(slots, bindings, "{name}");
    }
    // The contact lists stay in every detection kernel's layout, used or not.
    let v3 = KernelId::CollisionV3;
    let entries = layout_entries(&v3.shader().source(), v3.bindings()).unwrap();
    let contacts = atoms_bench::gpu::shader::slot::CONTACTS;
    assert!(entries.iter().any(|e| e.binding == contacts
        && matches!(
            e.ty,
            wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: false },
                ..
            }
        )));
    let params = entries.iter().find(|e| e.binding == 0).unwrap();
    assert!(matches!(
        params.ty,
        wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            ..
        }
    ));
    let err = layout_entries(&KernelId::UpdatePosition.shader().source(), &[0, 99]).unwrap_err();
    assert!(err.contains("binding 99"), "{err}");
}

#[test]
fn params_struct_layout_matches_wgsl() {
    let module = parse(KernelId::UpdatePosition);
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("Params"))
        .expect("struct Params in common.wgsl");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("Params is not a struct")
    };
    assert_eq!(
        *span as usize,
        std::mem::size_of::<GpuParams>(),
        "size of Params"
    );
    assert_eq!(
        layouter[handle].size as usize,
        std::mem::size_of::<GpuParams>()
    );
    let host: &[(&str, usize)] = &[
        ("n_atoms", std::mem::offset_of!(GpuParams, n_atoms)),
        ("round_n", std::mem::offset_of!(GpuParams, round_n)),
        (
            "vertices_per_atom",
            std::mem::offset_of!(GpuParams, vertices_per_atom),
        ),
        ("step", std::mem::offset_of!(GpuParams, step)),
        ("min_ext", std::mem::offset_of!(GpuParams, min_ext)),
        ("max_ext", std::mem::offset_of!(GpuParams, max_ext)),
        ("radius", std::mem::offset_of!(GpuParams, radius)),
        ("gravity", std::mem::offset_of!(GpuParams, gravity)),
        (
            "pair_capacity",
            std::mem::offset_of!(GpuParams, pair_capacity),
        ),
        ("half_rows", std::mem::offset_of!(GpuParams, half_rows)),
        ("n_tiles", std::mem::offset_of!(GpuParams, n_tiles)),
        (
            "eating_amplitude",
            std::mem::offset_of!(GpuParams, eating_amplitude),
        ),
        (
            "eating_period",
            std::mem::offset_of!(GpuParams, eating_period),
        ),
        (
            "contact_capacity",
            std::mem::offset_of!(GpuParams, contact_capacity),
        ),
        (
            "approach_test",
            std::mem::offset_of!(GpuParams, approach_test),
        ),
        (
            "contact_scheme",
            std::mem::offset_of!(GpuParams, contact_scheme),
        ),
        ("pad1", std::mem::offset_of!(GpuParams, pad1)),
        ("pad2", std::mem::offset_of!(GpuParams, pad2)),
        ("lj_sigma2", std::mem::offset_of!(GpuParams, lj_sigma2)),
        ("lj_eps24", std::mem::offset_of!(GpuParams, lj_eps24)),
        ("lj_eps4", std::mem::offset_of!(GpuParams, lj_eps4)),
        ("lj_rc2", std::mem::offset_of!(GpuParams, lj_rc2)),
        ("box_len", std::mem::offset_of!(GpuParams, box_len)),
        ("dt", std::mem::offset_of!(GpuParams, dt)),
        ("kick", std::mem::offset_of!(GpuParams, kick)),
        ("lj_eshift", std::mem::offset_of!(GpuParams, lj_eshift)),
        ("pad4", std::mem::offset_of!(GpuParams, pad4)),
    ];
    assert_eq!(members.len(), host.len(), "member count");
    for (m, (name, offset)) in members.iter().zip(host) {
        assert_eq!(m.name.as_deref(), Some(*name));
        assert_eq!(m.offset as usize, *offset, "offset of {name}");
    }
}

#[test]
fn every_import_is_a_known_module() {
    for kernel in KernelId::ALL {
        for import in kernel.shader().imports {
            assert!(
                MODULES.iter().any(|(n, _)| n == import),
                "{} imports {import}",
                kernel.name()
            );
        }
    }
}

/// The workgroup memory each row declares bounds what its WGSL allocates once WG is set, at
/// every size: exact when the tile chunk divides WG, at most one chunk of slots over otherwise.
#[test]
fn every_rows_workgroup_bytes_bound_its_workgroup_variables() {
    use atoms_bench::kernels::TILE_CHUNK;
    fn real_bytes(name: &str, source: &str, wg: u32) -> u32 {
        let module = crate::parse_wgsl(name, source);
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap();
        let mut constants = naga::back::PipelineConstants::default();
        constants.insert("WG".into(), f64::from(wg));
        let (module, _) = naga::back::pipeline_constants::process_overrides(
            &module,
            &info,
            Some((naga::ShaderStage::Compute, "main")),
            &constants,
        )
        .unwrap_or_else(|e| panic!("{name} at WG {wg}: {e}"));
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        module
            .global_variables
            .iter()
            .filter(|(_, g)| g.space == naga::AddressSpace::WorkGroup)
            .map(|(_, g)| layouter[g.ty].size)
            .sum()
    }
    const SIZES: [u32; 7] = [1, 3, 30, 64, 100, 256, 1000];
    // (name, WGSL, bytes per thread, the bytes declared at each of SIZES), both registries.
    let kernels = KernelId::ALL.iter().map(|&k| {
        let declared = SIZES.map(|wg| k.workgroup_bytes(wg));
        let per_thread = k.facts().workgroup_bytes_per_thread;
        (k.name(), k.shader(), per_thread, declared)
    });
    let passes = GridKernel::ALL.iter().map(|&k| {
        let declared = SIZES.map(|wg| k.workgroup_bytes(wg));
        let per_thread = k.facts().workgroup_bytes_per_thread;
        (k.name(), k.shader(), per_thread, declared)
    });
    let mut staged = 0;
    for (name, shader, per_thread, declared) in kernels.chain(passes) {
        let source = shader.source();
        for (wg, said) in SIZES.into_iter().zip(declared) {
            let real = real_bytes(name, &source, wg);
            assert!(
                real <= said,
                "{name} at WG {wg}: {real} B in its WGSL, {said} B declared"
            );
            assert!(
                said - real <= per_thread * (TILE_CHUNK - 1),
                "{name} at WG {wg}: {said} B declared, only {real} B in its WGSL"
            );
            if wg % TILE_CHUNK == 0 {
                assert_eq!(real, said, "{name} at WG {wg}");
            }
        }
        staged += usize::from(per_thread > 0);
    }
    assert!(staged >= 8, "only {staged} rows declare workgroup memory");
}

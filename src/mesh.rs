//! The sphere mesh drawn for each atom: the assignment's 14-segment sphere of 212 vertices,
//! a north pole, RINGS rings of SEGMENTS vertices from north to south, and a south pole
//! (2 + 15 * 14 = 212). `shaders/eating.wgsl` relies on this order to tell the hemispheres.

/// The largest scene whose sphere meshes are drawn and moved by default: sphere mode is the
/// automatic choice up to this many atoms, point mode above. At 20 000 atoms the mesh is 4.2 M
/// vertices, which a CPU rasteriser still draws in about a second.
pub const AUTO_SPHERES_MAX_ATOMS: u32 = 20_000;

pub const SEGMENTS: usize = 14;
pub const RINGS: usize = 15;
pub const VERTICES_PER_ATOM: usize = 2 + RINGS * SEGMENTS;

/// Unit-sphere vertex offsets in ring order (multiply by the radius).
pub fn unit_sphere() -> Vec<[f64; 3]> {
    let mut v = Vec::with_capacity(VERTICES_PER_ATOM);
    v.push([0.0, 1.0, 0.0]);
    for ring in 0..RINGS {
        // Rings are evenly spaced in latitude, strictly between the poles; ring 7 is the equator.
        let lat = std::f64::consts::FRAC_PI_2
            - (ring + 1) as f64 * std::f64::consts::PI / (RINGS + 1) as f64;
        for seg in 0..SEGMENTS {
            let lon = seg as f64 * std::f64::consts::TAU / SEGMENTS as f64;
            v.push([lat.cos() * lon.cos(), lat.sin(), -lat.cos() * lon.sin()]);
        }
    }
    v.push([0.0, -1.0, 0.0]);
    v
}

/// Which hemisphere a vertex of the mesh is in: +1 north, -1 south, 0 on the equator.
pub fn hemisphere(local_vertex: usize) -> f64 {
    if local_vertex == 0 {
        return 1.0;
    }
    if local_vertex == VERTICES_PER_ATOM - 1 {
        return -1.0;
    }
    let ring = (local_vertex - 1) / SEGMENTS;
    match ring.cmp(&(RINGS / 2)) {
        std::cmp::Ordering::Less => 1.0,
        std::cmp::Ordering::Greater => -1.0,
        std::cmp::Ordering::Equal => 0.0,
    }
}

/// Triangle indices (local to one atom) for rendering the mesh.
pub fn triangle_indices() -> Vec<u32> {
    let mut idx = Vec::new();
    let ring_start = |r: usize| 1 + r * SEGMENTS;
    for s in 0..SEGMENTS {
        let s1 = (s + 1) % SEGMENTS;
        idx.extend_from_slice(&[0, (ring_start(0) + s1) as u32, (ring_start(0) + s) as u32]);
    }
    for r in 0..RINGS - 1 {
        for s in 0..SEGMENTS {
            let s1 = (s + 1) % SEGMENTS;
            let a = (ring_start(r) + s) as u32;
            let b = (ring_start(r) + s1) as u32;
            let c = (ring_start(r + 1) + s) as u32;
            let d = (ring_start(r + 1) + s1) as u32;
            idx.extend_from_slice(&[a, b, c, b, d, c]);
        }
    }
    let south = (VERTICES_PER_ATOM - 1) as u32;
    for s in 0..SEGMENTS {
        let s1 = (s + 1) % SEGMENTS;
        idx.extend_from_slice(&[
            south,
            (ring_start(RINGS - 1) + s) as u32,
            (ring_start(RINGS - 1) + s1) as u32,
        ]);
    }
    idx
}

// Sphere mode: the shared sphere-mesh vertex buffer (`vbo`, interleaved xyz, the buffer
// that move-vertices and eating write) drawn as it is. The index buffer holds the triangles
// of a chunk of atoms, and each draw's base vertex moves the chunk along the buffer, so the
// vertex index is the global one: atom = index / vertices_per_atom. Normals come from the
// unit sphere (one per local vertex), which stays right when eating shifts the hemispheres.

@group(0) @binding(2) var<storage, read> normals: array<vec4<f32>>;

struct SphereOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) @interpolate(flat) color: vec3<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32, @location(0) p: vec3<f32>) -> SphereOut {
    let vpa = max(frame.counts.z, 1u);
    let atom = vertex / vpa;
    var out: SphereOut;
    out.clip = frame.view_proj * vec4<f32>(p, 1.0);
    out.normal = normals[vertex % vpa].xyz;
    out.color = atom_color(atom);
    return out;
}

@fragment
fn fs_main(in: SphereOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in.color, normalize(in.normal), frame.light_world.xyz), 1.0);
}

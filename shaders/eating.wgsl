// eating: the assignment's demo. The vertices of even atoms move along y by
// +-eating_amplitude per step, the north and south hemispheres in opposite directions, and
// the direction flips every eating_period steps, so the spheres open and close like mouths.
// Hemispheres are taken from the mesh's ring order (src/mesh.rs): vertex 0 is the north pole,
// then RINGS rings of SEGMENTS vertices from north to south, then the south pole; the middle
// ring is the equator and does not move.

const SEGMENTS: u32 = 14u;
const RINGS: u32 = 15u;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wg_id: vec3<u32>, @builtin(num_workgroups) n_wg: vec3<u32>,
        @builtin(local_invocation_index) local: u32) {
    let v = linear_id(wg_id, n_wg, local);
    let vpa = params.vertices_per_atom;
    if (v >= params.n_atoms * vpa) {
        return;
    }
    let atom = v / vpa;
    if (atom % 2u != 0u) {
        return;
    }
    let local_v = v % vpa;
    var hemisphere = 0.0;
    if (local_v == 0u) {
        hemisphere = 1.0;
    } else if (local_v == vpa - 1u) {
        hemisphere = -1.0;
    } else {
        let ring = (local_v - 1u) / SEGMENTS;
        let equator = RINGS / 2u;
        if (ring < equator) {
            hemisphere = 1.0;
        } else if (ring > equator) {
            hemisphere = -1.0;
        }
    }
    var direction = 1.0;
    if ((params.step / params.eating_period) % 2u == 1u) {
        direction = -1.0;
    }
    let k = 3u * v + 1u;
    vbo[k] = vbo[k] + hemisphere * direction * params.eating_amplitude;
}

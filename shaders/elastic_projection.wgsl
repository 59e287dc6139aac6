// elastic-projection: the same exchange without a change of frame. With n the unit vector
// along the line of centres, delta = ((V_A - V_B) . n) n; V_A -= delta; V_B += delta. It has
// no singular direction and costs fewer operations than the rotation.

fn pair_exchange(ca: vec3<f32>, cb: vec3<f32>, va: vec3<f32>, vb: vec3<f32>) -> array<vec3<f32>, 2> {
    let n = normalize(cb - ca);
    let delta = dot(va - vb, n) * n;
    return array<vec3<f32>, 2>(va - delta, vb + delta);
}

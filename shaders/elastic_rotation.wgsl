// elastic-rotation: the assignment's method. Rotate both speeds into a frame whose first axis
// i = normalize(C_B - C_A) is the line of centres, swap their first components (equal masses
// exchange the normal components, keep the tangential ones), rotate back with M^T. The rows
// of M are stored as vectors and applied with dot(), as the assignment suggests:
//   r0 = (x, y, z)
//   r1 = (-y, x + z^2/(1+x), -y z/(1+x))
//   r2 = (-z, -y z/(1+x), x + y^2/(1+x))
// M is the identity when i is collinear with x; that is also right for i = -x, since the
// exchange along a line does not depend on its sign. Near i = -x the 1/(1+x) terms lose all
// precision in f32: the singularity study measures how much.

fn pair_exchange(ca: vec3<f32>, cb: vec3<f32>, va: vec3<f32>, vb: vec3<f32>) -> array<vec3<f32>, 2> {
    let i = normalize(cb - ca);
    var r0 = vec3<f32>(1.0, 0.0, 0.0);
    var r1 = vec3<f32>(0.0, 1.0, 0.0);
    var r2 = vec3<f32>(0.0, 0.0, 1.0);
    let one_plus_x = 1.0 + i.x;
    if (one_plus_x > 0.0 && !(i.y == 0.0 && i.z == 0.0)) {
        let k = 1.0 / one_plus_x;
        r0 = i;
        r1 = vec3<f32>(-i.y, i.x + i.z * i.z * k, -i.y * i.z * k);
        r2 = vec3<f32>(-i.z, -i.y * i.z * k, i.x + i.y * i.y * k);
    }
    let a = vec3<f32>(dot(r0, va), dot(r1, va), dot(r2, va));
    let b = vec3<f32>(dot(r0, vb), dot(r1, vb), dot(r2, vb));
    // Swap the normal components, then apply M^T: v = r0 * c0 + r1 * c1 + r2 * c2.
    let na = r0 * b.x + r1 * a.y + r2 * a.z;
    let nb = r0 * a.x + r1 * b.y + r2 * b.z;
    return array<vec3<f32>, 2>(na, nb);
}

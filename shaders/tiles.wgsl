// Shared by the tiled symmetric kernels (collision-v3, lj-v2): the enumeration of tile pairs
// (ti <= tj) of the upper triangle by one linear workgroup index.

// Maps a linear index over the lower triangle (a >= b) to (a, b). f32 sqrt gives a first
// guess that the two loops correct exactly.
fn triangle_coords(w: u32) -> vec2<u32> {
    var a = u32((sqrt(8.0 * f32(w) + 1.0) - 1.0) * 0.5);
    loop {
        if (a * (a + 1u) / 2u <= w) { break; }
        a = a - 1u;
    }
    loop {
        if ((a + 1u) * (a + 2u) / 2u > w) { break; }
        a = a + 1u;
    }
    return vec2<u32>(a, w - a * (a + 1u) / 2u);
}


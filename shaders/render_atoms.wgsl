// Shared by the two atom pipelines (render_spheres, render_points): the colour of an atom,
// from its speed in the SoA speed buffer (component c of atom i at speed[i + c * ROUND(N)]).

@group(0) @binding(1) var<storage, read> speed: array<f32>;

fn atom_speed(atom: u32) -> vec3<f32> {
    let r = frame.counts.y;
    return vec3<f32>(speed[atom], speed[atom + r], speed[atom + 2u * r]);
}

// Linear base colour of an atom: by speed along the ramp, or by state, where an atom whose
// speed is exactly zero (what the freeze response writes) is frozen.
fn atom_color(atom: u32) -> vec3<f32> {
    let v = atom_speed(atom);
    if (frame.speed_map.w > 0.5) {
        if (all(v == vec3<f32>(0.0))) {
            return srgb_to_linear(frame.frozen_color.rgb);
        }
        return srgb_to_linear(frame.moving_color.rgb);
    }
    var t = frame.speed_map.z;
    if (frame.speed_map.y > 0.0) {
        t = (length(v) - frame.speed_map.x) * frame.speed_map.y;
    }
    return ramp(t);
}

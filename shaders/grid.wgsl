// The ground: a large plane with a 0.1 m / 1 m grid, antialiased with screen-space
// derivatives and faded with distance.
// Built after scene.wgsl, which declares Camera, VertexIn and InstanceIn.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec2<f32>,
};

const HALF: f32 = 50.0;

@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VertexOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let xy = corners[index] * HALF;
    var out: VertexOut;
    out.clip = camera.view_proj * vec4<f32>(xy, camera.params.z, 1.0);
    out.world = xy;
    return out;
}

fn line(coord: vec2<f32>, spacing: f32) -> f32 {
    let g = coord / spacing;
    let w = fwidth(g);
    let d = abs(fract(g - 0.5) - 0.5) / max(w, vec2<f32>(1e-6));
    return 1.0 - min(min(d.x, d.y), 1.0);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let base = vec3<f32>(0.62, 0.64, 0.66);
    let minor = line(in.world, 0.1);
    let major = line(in.world, 1.0);
    var rgb = mix(base, vec3<f32>(0.5, 0.52, 0.55), minor * 0.6);
    rgb = mix(rgb, vec3<f32>(0.32, 0.34, 0.38), major);
    // The x (red) and y (green) axes through the origin.
    let axis = 1.0 - min(abs(in.world) / max(fwidth(in.world) * 1.5, vec2<f32>(1e-6)), vec2<f32>(1.0));
    rgb = mix(rgb, vec3<f32>(0.8, 0.15, 0.15), axis.y);
    rgb = mix(rgb, vec3<f32>(0.15, 0.6, 0.15), axis.x);
    let fade = clamp(length(in.world - camera.eye.xy) / 25.0, 0.0, 1.0);
    rgb = mix(rgb, vec3<f32>(0.72, 0.76, 0.82), fade);
    return vec4<f32>(rgb, 1.0);
}

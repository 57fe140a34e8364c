// Planar ground shadows: each caster flattened onto the ground plane along the light, drawn
// translucent black over the grid.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light_dir: vec4<f32>,
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct InstanceIn {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> @builtin(position) vec4<f32> {
    let model = mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
    let world = (model * vec4<f32>(v.position, 1.0)).xyz;
    let l = camera.light_dir.xyz;
    let height = camera.params.x;
    // Slide along the light until the plane z = height.
    let t = (world.z - height) / min(l.z, -1e-3);
    let flat = world - l * t;
    return camera.view_proj * vec4<f32>(flat.x, flat.y, height, 1.0);
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, camera.params.y);
}

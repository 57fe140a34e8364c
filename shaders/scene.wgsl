// Shared by every pipeline: prepended to mesh.wgsl, shadow.wgsl and grid.wgsl when they are
// built (WGSL has no includes), so the layouts the renderer writes are declared once.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Direction the light travels (towards the ground), unit.
    light_dir: vec4<f32>,
    // x: shadow plane height [m], y: shadow opacity, z: grid height [m], w: unused.
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

// A unit mesh's vertex (buffer 0) and its instance (buffer 1).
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

fn instance_model(i: InstanceIn) -> mat4x4<f32> {
    return mat4x4<f32>(i.m0, i.m1, i.m2, i.m3);
}


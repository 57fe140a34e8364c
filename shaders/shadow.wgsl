// Planar ground shadows: each caster flattened onto the ground plane along the light, drawn
// translucent black over the grid.
// Built after scene.wgsl, which declares Camera, VertexIn and InstanceIn.

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> @builtin(position) vec4<f32> {
    let model = instance_model(i);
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

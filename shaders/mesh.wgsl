// Lit, instanced unit meshes: robot links, markers, footsteps, arrows, the terrain.
// Hemispheric ambient + one directional light + a little Blinn-Phong; colours are linear.
// Built after scene.wgsl, which declares Camera, VertexIn and InstanceIn.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn, i: InstanceIn) -> VertexOut {
    let model = instance_model(i);
    let world = model * vec4<f32>(v.position, 1.0);
    // The inverse transpose of R·S applied to n is R·S⁻¹·n = M·(n / s²).
    let m3 = mat3x3<f32>(i.m0.xyz, i.m1.xyz, i.m2.xyz);
    let s2 = vec3<f32>(dot(i.m0.xyz, i.m0.xyz), dot(i.m1.xyz, i.m1.xyz), dot(i.m2.xyz, i.m2.xyz));
    var out: VertexOut;
    out.clip = camera.view_proj * world;
    out.world = world.xyz;
    out.normal = normalize(m3 * (v.normal / max(s2, vec3<f32>(1e-12))));
    out.color = i.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = -camera.light_dir.xyz;
    let v = normalize(camera.eye.xyz - in.world);
    let h = normalize(l + v);
    let sky = vec3<f32>(0.55, 0.6, 0.7);
    let ground = vec3<f32>(0.25, 0.22, 0.2);
    let ambient = mix(ground, sky, 0.5 + 0.5 * n.z);
    let diffuse = max(dot(n, l), 0.0);
    let specular = pow(max(dot(n, h), 0.0), 48.0) * 0.25;
    let rgb = in.color.rgb * (0.45 * ambient + 0.75 * diffuse) + vec3<f32>(specular);
    return vec4<f32>(rgb, in.color.a);
}

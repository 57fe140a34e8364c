//! The 3D renderer: three pipelines built once (ground grid, planar shadows, lit meshes), one
//! uniform buffer and one instance buffer rewritten each frame.

use super::camera::OrbitCamera;
use super::mesh::{Mesh, MeshKind, Vertex, terrain_mesh};
use super::scene::Scene;
use crate::sim::Terrain;
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// The depth buffer's format; the stencil lets each shadow pixel darken once.
pub(crate) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;

/// The camera and light, as every shader sees them (`Camera` in `shaders/*.wgsl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct CameraUniform {
    /// World → clip, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// Eye position, w = 1.
    pub eye: [f32; 4],
    /// Direction the light travels, unit, w = 0.
    pub light_dir: [f32; 4],
    /// x: shadow plane height [m], y: shadow opacity, z: grid height [m], w: unused.
    pub params: [f32; 4],
}

/// One instance as the vertex shader reads it (locations 2–6).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct InstanceRaw {
    /// Model → world, column-major.
    pub model: [[f32; 4]; 4],
    /// Linear RGBA.
    pub color: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl GpuMesh {
    fn new(device: &wgpu::Device, mesh: &Mesh, label: &str) -> Self {
        Self {
            vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("{label} vertices")),
                contents: bytemuck::cast_slice(&mesh.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(&format!("{label} indices")),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            count: mesh.indices.len() as u32,
        }
    }
}

/// The three instanced draws, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    Shadow,
    Solid,
    Overlay,
}

struct DepthTarget {
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: [u32; 2],
}

/// Draws a [`Scene`] into a colour target of a fixed format.
pub(crate) struct Renderer {
    mesh_pipeline: wgpu::RenderPipeline,
    overlay_pipeline: wgpu::RenderPipeline,
    shadow_pipeline: wgpu::RenderPipeline,
    grid_pipeline: wgpu::RenderPipeline,
    camera: wgpu::Buffer,
    camera_group: wgpu::BindGroup,
    meshes: Vec<(MeshKind, GpuMesh)>,
    /// The terrain mesh, its one identity instance and its lowest height.
    terrain: Option<(GpuMesh, wgpu::Buffer, f32)>,
    instances: wgpu::Buffer,
    capacity: usize,
    staging: Vec<InstanceRaw>,
    depth: Option<DepthTarget>,
    /// Background colour (linear).
    pub clear: wgpu::Color,
}

/// The declarations every pipeline shares, prepended to each (WGSL has no includes).
pub const PRELUDE: (&str, &str) = ("scene.wgsl", include_str!("../../shaders/scene.wgsl"));

const MESH_WGSL: &str = concat!(
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/mesh.wgsl")
);
const SHADOW_WGSL: &str = concat!(
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/shadow.wgsl")
);
const GRID_WGSL: &str = concat!(
    include_str!("../../shaders/scene.wgsl"),
    include_str!("../../shaders/grid.wgsl")
);

/// Every pipeline's WGSL as built (the prelude and its own file), by its file name.
pub const SHADERS: [(&str, &str); 3] = [
    ("mesh.wgsl", MESH_WGSL),
    ("shadow.wgsl", SHADOW_WGSL),
    ("grid.wgsl", GRID_WGSL),
];

const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
];

fn vertex_layouts() -> [Option<wgpu::VertexBufferLayout<'static>>; 2] {
    [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &VERTEX_ATTRIBUTES,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<InstanceRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &INSTANCE_ATTRIBUTES,
        }),
    ]
}

struct PipelineSpec<'a> {
    label: &'a str,
    source: &'a str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    blend: Option<wgpu::BlendState>,
    depth_write: bool,
    depth_compare: wgpu::CompareFunction,
    cull: Option<wgpu::Face>,
    bias: wgpu::DepthBiasState,
    stencil: wgpu::StencilState,
}

fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    spec: PipelineSpec<'_>,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(spec.label),
        source: wgpu::ShaderSource::Wgsl(spec.source.into()),
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: spec.cull,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(spec.depth_write),
            depth_compare: Some(spec.depth_compare),
            stencil: spec.stencil,
            bias: spec.bias,
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: spec.blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

impl Renderer {
    /// Builds the pipelines for colour targets of `format`.
    // Over 80 lines by design: every labelled wgpu object, built once in the order the passes
    // use them; split up, each part would need the others' layouts back as arguments.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let camera = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera uniform"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let camera_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera bind group"),
            layout: &group_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: camera.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene layout"),
            bind_group_layouts: &[Some(&group_layout)],
            immediate_size: 0,
        });
        let buffers = vertex_layouts();
        let no_bias = wgpu::DepthBiasState::default();
        let mesh_pipeline = pipeline(
            device,
            &layout,
            format,
            PipelineSpec {
                label: "mesh pipeline",
                source: MESH_WGSL,
                buffers: &buffers,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                depth_write: true,
                depth_compare: wgpu::CompareFunction::LessEqual,
                cull: Some(wgpu::Face::Back),
                bias: no_bias,
                stencil: Default::default(),
            },
        );
        let overlay_pipeline = pipeline(
            device,
            &layout,
            format,
            PipelineSpec {
                label: "overlay pipeline",
                source: MESH_WGSL,
                buffers: &buffers,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                depth_write: false,
                depth_compare: wgpu::CompareFunction::Always,
                cull: Some(wgpu::Face::Back),
                bias: no_bias,
                stencil: Default::default(),
            },
        );
        let shadow_pipeline = pipeline(
            device,
            &layout,
            format,
            PipelineSpec {
                label: "shadow pipeline",
                source: SHADOW_WGSL,
                buffers: &buffers,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                depth_write: false,
                depth_compare: wgpu::CompareFunction::LessEqual,
                cull: None,
                bias: wgpu::DepthBiasState {
                    constant: -4,
                    slope_scale: -1.0,
                    clamp: 0.0,
                },
                // Draw where the stencil is still 0 and mark it: overlapping and back-facing
                // shadow triangles darken a pixel once.
                stencil: {
                    let face = wgpu::StencilFaceState {
                        compare: wgpu::CompareFunction::Equal,
                        fail_op: wgpu::StencilOperation::Keep,
                        depth_fail_op: wgpu::StencilOperation::Keep,
                        pass_op: wgpu::StencilOperation::IncrementClamp,
                    };
                    wgpu::StencilState {
                        front: face,
                        back: face,
                        read_mask: 0xff,
                        write_mask: 0xff,
                    }
                },
            },
        );
        let grid_pipeline = pipeline(
            device,
            &layout,
            format,
            PipelineSpec {
                label: "grid pipeline",
                source: GRID_WGSL,
                buffers: &[],
                blend: None,
                depth_write: true,
                depth_compare: wgpu::CompareFunction::LessEqual,
                cull: None,
                bias: no_bias,
                stencil: Default::default(),
            },
        );
        let meshes = MeshKind::ALL
            .iter()
            .map(|&k| (k, GpuMesh::new(device, &k.mesh(), &format!("{k:?} mesh"))))
            .collect();
        let capacity = 256;
        Self {
            mesh_pipeline,
            overlay_pipeline,
            shadow_pipeline,
            grid_pipeline,
            camera,
            camera_group,
            meshes,
            terrain: None,
            instances: Self::instance_buffer(device, capacity),
            capacity,
            staging: Vec::with_capacity(capacity),
            depth: None,
            clear: wgpu::Color {
                r: 0.72,
                g: 0.76,
                b: 0.82,
                a: 1.0,
            },
        }
    }

    fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instances"),
            size: (capacity * std::mem::size_of::<InstanceRaw>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Shows `terrain` (or flat ground for `None`).
    pub fn set_terrain(&mut self, device: &wgpu::Device, terrain: Option<&Terrain>) {
        self.terrain = terrain.map(|t| {
            let mesh = terrain_mesh(t, 2.0);
            let lowest = t.lowest() as f32;
            let identity = InstanceRaw {
                model: nalgebra::Matrix4::<f32>::identity().into(),
                color: [0.55, 0.5, 0.45, 1.0],
            };
            let instance = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("terrain instance"),
                contents: bytemuck::bytes_of(&identity),
                usage: wgpu::BufferUsages::VERTEX,
            });
            (GpuMesh::new(device, &mesh, "terrain"), instance, lowest)
        });
    }

    fn depth_view(&mut self, device: &wgpu::Device, size: [u32; 2]) -> &wgpu::TextureView {
        if self.depth.as_ref().map(|d| d.size) != Some(size) {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("depth"),
                size: wgpu::Extent3d {
                    width: size[0].max(1),
                    height: size[1].max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            self.depth = Some(DepthTarget {
                _texture: texture,
                view,
                size,
            });
        }
        &self.depth.as_ref().expect("just made").view
    }

    /// Records the scene's draw into `encoder`: clears `target` (of `size` pixels) and draws
    /// into `viewport` (x, y, width, height in pixels; `None` is the whole target).
    // Over 80 lines by design: the instances grouped once, then one pass drawing the shadow
    // casters, the solid meshes and the overlays in their order, on the same buffers.
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        size: [u32; 2],
        viewport: Option<[f32; 4]>,
        scene: &Scene,
        camera: &OrbitCamera,
    ) {
        let full = [0.0, 0.0, size[0] as f32, size[1] as f32];
        let [vx, vy, vw, vh] = viewport.unwrap_or(full);
        let (vw, vh) = (vw.clamp(1.0, size[0] as f32), vh.clamp(1.0, size[1] as f32));
        let light = nalgebra::Vector3::new(-0.35f32, -0.25, -1.0).normalize();
        let eye = camera.eye();
        // On terrain the shadows fall on the plane of the stance foot: where the ground is
        // higher they are hidden, where it is lower they float a little.
        let (shadow_height, grid_height) = match &self.terrain {
            Some((_, _, lowest)) => (scene.ground + 0.001, lowest - 0.002),
            None => (0.0005, 0.0),
        };
        let uniform = CameraUniform {
            view_proj: camera
                .view_projection(vw.round() as u32, vh.round() as u32)
                .into(),
            eye: [eye.x, eye.y, eye.z, 1.0],
            light_dir: [light.x, light.y, light.z, 0.0],
            params: [shadow_height, 0.35, grid_height, 0.0],
        };
        queue.write_buffer(&self.camera, 0, bytemuck::bytes_of(&uniform));

        // Instances grouped by pass and mesh: shadow casters, solid meshes, overlays.
        self.staging.clear();
        let mut ranges = Vec::with_capacity(3 * MeshKind::ALL.len());
        for pass in [Pass::Shadow, Pass::Solid, Pass::Overlay] {
            for &kind in &MeshKind::ALL {
                let start = self.staging.len() as u32;
                for i in &scene.instances {
                    let wanted = match pass {
                        Pass::Shadow => i.shadow,
                        Pass::Solid => !i.overlay,
                        Pass::Overlay => i.overlay,
                    };
                    if i.mesh == kind && wanted {
                        self.staging.push(InstanceRaw {
                            model: i.model.into(),
                            color: i.color,
                        });
                    }
                }
                ranges.push((kind, pass, start..self.staging.len() as u32));
            }
        }
        if self.staging.len() > self.capacity {
            self.capacity = self.staging.len().next_power_of_two();
            self.instances = Self::instance_buffer(device, self.capacity);
        }
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&self.staging));

        let clear = self.clear;
        let depth = self.depth_view(device, size).clone();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0),
                    store: wgpu::StoreOp::Discard,
                }),
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_viewport(vx, vy, vw, vh, 0.0, 1.0);
        pass.set_stencil_reference(0);
        pass.set_bind_group(0, &self.camera_group, &[]);
        pass.set_pipeline(&self.grid_pipeline);
        pass.draw(0..6, 0..1);
        if let Some((mesh, instance, _)) = &self.terrain {
            pass.set_pipeline(&self.mesh_pipeline);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, instance.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.count, 0, 0..1);
        }
        pass.set_vertex_buffer(1, self.instances.slice(..));
        for (pipeline, which) in [
            (&self.shadow_pipeline, Pass::Shadow),
            (&self.mesh_pipeline, Pass::Solid),
            (&self.overlay_pipeline, Pass::Overlay),
        ] {
            pass.set_pipeline(pipeline);
            for (kind, of, range) in &ranges {
                if *of != which || range.is_empty() {
                    continue;
                }
                let Some((_, mesh)) = self.meshes.iter().find(|(k, _)| k == kind) else {
                    continue;
                };
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..mesh.count, 0, range.clone());
            }
        }
    }
}

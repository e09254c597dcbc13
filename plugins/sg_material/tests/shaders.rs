//! The WGSL of the SG model, `shaders/sg_lighting.wgsl`: composed and validated by naga the way
//! Bevy composes it (naga_oil), then run on the GPU (Mesa's software Vulkan where there is no
//! GPU) and compared, case by case, with the `lighting` crate's f64 model at the edges of its
//! domain: every sharpness from 0 to 1e9, a light at the surface point, far lights, opposite
//! lobes, zero-length normals, every roughness.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use std::borrow::Cow;
use std::collections::HashMap;

use bevy::math::DVec3;
use lighting::diffuse::clamped_cosine_value;
use lighting::model::light_value;
use lighting::specular::light_specular;
use naga_oil::compose::{
    ComposableModuleDescriptor, Composer, NagaModuleDescriptor, ShaderLanguage,
};
use wgpu::util::DeviceExt;

const SG_LIGHTING: &str = include_str!("../../../shaders/sg_lighting.wgsl");

/// One case per invocation: the three functions at once.
const PROBE: &str = r#"
#import vispi::sg_lighting::{SgLight, sg_diffuse, sg_light_value, sg_light_specular}

struct Case {
    light: SgLight,
    point: vec4<f32>,
    normal: vec4<f32>,
    view: vec4<f32>,   // w: roughness
    extra: vec4<f32>,  // x: μ and y: λ for sg_diffuse, z: f0
}
@group(0) @binding(0) var<storage, read> cases: array<Case>;
@group(0) @binding(1) var<storage, read_write> results: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&cases) {
        return;
    }
    let c = cases[i];
    results[i] = vec4<f32>(
        sg_diffuse(c.extra.x, c.extra.y),
        sg_light_value(c.light, c.point.xyz, c.normal.xyz),
        sg_light_specular(c.light, c.point.xyz, c.normal.xyz, c.view.xyz, c.view.w, c.extra.z),
        0.0,
    );
}
"#;

fn compose() -> naga::Module {
    let mut composer = Composer::default();
    let added = composer.add_composable_module(ComposableModuleDescriptor {
        source: SG_LIGHTING,
        file_path: "shaders/sg_lighting.wgsl",
        language: ShaderLanguage::Wgsl,
        ..Default::default()
    });
    if let Err(e) = added {
        panic!("sg_lighting.wgsl: {}", e.emit_to_string(&composer));
    }
    let module = composer.make_naga_module(NagaModuleDescriptor {
        source: PROBE,
        file_path: "probe.wgsl",
        shader_defs: HashMap::new(),
        ..Default::default()
    });
    module.unwrap_or_else(|e| panic!("probe: {}", e.emit_to_string(&composer)))
}

#[test]
fn the_model_composes_and_validates() {
    let module = compose();
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .expect("validates with no optional capability");
}

/// A case: a light, a surface point and what to evaluate there.
#[derive(Clone, Copy, Debug)]
struct Case {
    position: DVec3,
    axis: DVec3,
    sharpness: f64,
    decay: f64,
    colour: DVec3,
    point: DVec3,
    normal: DVec3,
    view: DVec3,
    roughness: f64,
    f0: f64,
    mu: f64,
    lambda: f64,
}

impl Case {
    fn bytes(&self, out: &mut Vec<u8>) {
        let mut push = |v: DVec3, w: f64| {
            for x in [v.x, v.y, v.z, w] {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        };
        push(self.colour, self.sharpness);
        push(self.position, self.decay);
        push(self.axis, 0.0);
        push(self.point, 0.0);
        push(self.normal, 0.0);
        push(self.view, self.roughness);
        push(DVec3::new(self.mu, self.lambda, self.f0), 0.0);
    }

    /// What the CPU model says, from the f32 inputs the GPU gets.
    fn cpu(&self) -> [f64; 3] {
        let f = |v: DVec3| v.as_vec3().as_dvec3();
        let g = |x: f64| f64::from(x as f32);
        let emission = f(self.axis) * g(self.sharpness);
        let (p, x, n) = (f(self.position), f(self.point), f(self.normal));
        [
            clamped_cosine_value(g(self.mu), g(self.lambda)),
            light_value(p, emission, g(self.decay), x, n),
            light_specular(
                p,
                emission,
                g(self.decay),
                x,
                n,
                f(self.view),
                g(self.roughness),
                g(self.f0),
            ),
        ]
    }
}

/// A deterministic spread of cases (SplitMix64), plus the edges named in the module docs.
fn cases() -> Vec<Case> {
    let mut state = 0x5eed_u64;
    let mut next = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let unit = |r: &mut dyn FnMut() -> f64| {
        let z = 2.0 * r() - 1.0;
        let a = std::f64::consts::TAU * r();
        let s = (1.0 - z * z).sqrt();
        DVec3::new(s * a.cos(), z, s * a.sin())
    };
    let mut out = Vec::new();
    let base = Case {
        position: DVec3::new(0.0, 2.0, 0.0),
        axis: -DVec3::Y,
        sharpness: 2.0,
        decay: 2.0,
        colour: DVec3::ONE,
        point: DVec3::ZERO,
        normal: DVec3::Y,
        view: DVec3::new(0.6, 0.8, 0.0),
        roughness: 0.4,
        f0: 0.04,
        mu: 0.5,
        lambda: 1.0,
    };
    // D over μ and λ from 0 to 1e9.
    for i in 0..=40 {
        for j in 0..=26 {
            let lambda = if j == 0 {
                0.0
            } else {
                10f64.powf(-4.0 + 0.5 * f64::from(j - 1))
            };
            out.push(Case {
                mu: -1.0 + 0.05 * f64::from(i),
                lambda,
                ..base
            });
        }
    }
    // Lights from 1 mm to 100 m, every direction, emission and decay, random views.
    for _ in 0..4000 {
        let distance = 10f64.powf(-3.0 + 5.0 * next());
        let normal = unit(&mut next);
        let towards = unit(&mut next);
        let view = unit(&mut next);
        out.push(Case {
            position: towards * distance + DVec3::new(0.3, -0.2, 0.1),
            axis: unit(&mut next),
            sharpness: if next() < 0.2 {
                0.0
            } else {
                10f64.powf(-3.0 + 5.0 * next())
            },
            decay: 4.0 * next(),
            point: DVec3::new(0.3, -0.2, 0.1),
            normal,
            // Views from the surface's own side, as the renderer sees it.
            view: if view.dot(normal) < 0.0 { -view } else { view },
            roughness: 0.02 + 0.98 * next(),
            mu: 2.0 * next() - 1.0,
            lambda: 10f64.powf(-4.0 + 13.0 * next()),
            ..base
        });
    }
    // The edges: a light at the point, a zero normal, opposite lobes, a mirror view.
    out.push(Case {
        position: DVec3::ZERO,
        ..base
    });
    out.push(Case {
        normal: DVec3::ZERO,
        ..base
    });
    out.push(Case {
        axis: DVec3::Y,
        sharpness: 1e4,
        ..base
    });
    out.push(Case {
        position: DVec3::new(-1.2, 1.6, 0.0),
        roughness: 0.001,
        ..base
    });
    out
}

fn run_on_gpu(cases: &[Case]) -> (Vec<[f32; 4]>, String) {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapter = bevy::tasks::block_on(
        instance.request_adapter(&wgpu::RequestAdapterOptions::default()),
    )
    .expect(
        "no Vulkan device: install Mesa's software Vulkan (`apt-get install mesa-vulkan-drivers`, \
             which .ci/setup does)",
    );
    let name = adapter.get_info().name;
    let (device, queue) =
        bevy::tasks::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("sg_lighting probe"),
        source: wgpu::ShaderSource::Naga(Cow::Owned(compose())),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let mut bytes = Vec::new();
    for c in cases {
        c.bytes(&mut bytes);
    }
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: &bytes,
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (cases.len() * 16) as u64;
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups((cases.len() as u32).div_ceil(64), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
    queue.submit([encoder.finish()]);
    readback
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = readback.slice(..).get_mapped_range();
    let out = data
        .chunks_exact(16)
        .map(|c| {
            std::array::from_fn(|i| f32::from_le_bytes(c[4 * i..4 * i + 4].try_into().unwrap()))
        })
        .collect();
    (out, name)
}

#[test]
fn the_gpu_computes_the_cpu_model() {
    let cases = cases();
    let (gpu, device) = run_on_gpu(&cases);
    // Worst error of each function, absolute for D (which lies in [0, 1]) and relative to the
    // light's unshadowed strength e·a for g and for the specular term (whose scale is e·a too).
    let mut worst = [0.0f64; 3];
    let mut at = [0usize; 3];
    for (i, (c, g)) in cases.iter().zip(&gpu).enumerate() {
        let cpu = c.cpu();
        let ea = lighting::model::incident(
            c.position.as_vec3().as_dvec3(),
            c.axis.as_vec3().as_dvec3() * f64::from(c.sharpness as f32),
            f64::from(c.decay as f32),
            c.point.as_vec3().as_dvec3(),
        )
        .ea;
        for k in 0..3 {
            assert!(
                g[k].is_finite(),
                "case {i} {c:?}: GPU gave {} for output {k}",
                g[k]
            );
            let scale = if k == 0 { 1.0 } else { ea.max(1e-30) };
            let spec_scale = if k == 2 { cpu[2].max(scale) } else { scale };
            let err = (f64::from(g[k]) - cpu[k]).abs() / spec_scale;
            if err > worst[k] {
                worst[k] = err;
                at[k] = i;
            }
        }
    }
    println!(
        "{device}: worst D {:.2e}, g/(e·a) {:.2e}, specular (relative) {:.2e} over {} cases",
        worst[0],
        worst[1],
        worst[2],
        cases.len()
    );
    for k in 0..3 {
        println!(
            "  output {k} worst at {:?}: gpu {:?} cpu {:?}",
            cases[at[k]],
            gpu[at[k]],
            cases[at[k]].cpu()
        );
    }
    assert!(worst[0] < 1e-5, "D: {:.3e}", worst[0]);
    assert!(worst[1] < 3e-5, "g: {:.3e}", worst[1]);
    assert!(worst[2] < 1e-4, "specular: {:.3e}", worst[2]);
}

/// The occluder buffer as `shaders/sg_material.wgsl` declares it, laid out by naga's WGSL front
/// end (the material shader itself needs Bevy's imports, so its declarations are cut out and
/// parsed alone), has the offsets `Occluders::gpu_bytes` writes.
#[test]
fn the_occluder_buffer_is_laid_out_as_pack_writes_it() {
    let shader = include_str!("../../../shaders/sg_material.wgsl");
    let cut = |from: &str, to: &str| {
        let start = shader
            .find(from)
            .unwrap_or_else(|| panic!("{from} not in the shader"));
        let end = start + shader[start..].find(to).unwrap() + to.len();
        &shader[start..end]
    };
    let source = [
        cut("const OCCLUDER_CELLS", ";"),
        cut("struct SgOccluder {", "\n}"),
        cut("struct SgOccluders {", "\n}"),
    ]
    .join("\n");
    let module = naga::front::wgsl::parse_str(&source).expect("the declarations parse");
    let layout = |name: &str| {
        let ty = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name));
        match ty.map(|(_, t)| &t.inner) {
            Some(naga::TypeInner::Struct { members, span }) => (
                members
                    .iter()
                    .map(|m| m.offset as usize)
                    .collect::<Vec<_>>(),
                *span as usize,
            ),
            other => panic!("{name}: {other:?}"),
        }
    };
    assert_eq!(layout("SgOccluder").1, sg_material::GPU_OCCLUDER_BYTES);
    let (offsets, _) = layout("SgOccluders");
    assert_eq!(
        offsets,
        [0, 16, 20, 24, 32, sg_material::GPU_OCCLUDER_HEADER_BYTES]
    );
    assert!(
        cut("const OCCLUDER_CELLS", ";").contains(&format!(
            "{}u",
            sg_material::OCCLUDER_GRID * sg_material::OCCLUDER_GRID
        )),
        "OCCLUDER_CELLS is OCCLUDER_GRID squared"
    );
}

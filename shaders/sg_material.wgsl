// The fragment shader of `sg_material::SgMaterial`: a surface shaded by the scene's SG lights
// (`vispi::sg_lighting`, the `lighting` crate's model), or shown unlit.
//
// Shader definitions (set per pipeline variant by `SgMaterial::shader_defs`):
//   SG_LIGHTS    the number of lights in the buffer, a constant loop bound
//   SG_SPECULAR  GGX specular of each light by the warped-SG method
//   SG_TEXTURE   the base colour times an sRGB texture at UV 0
//   SG_UNLIT     the base colour (and texture) as it is: the photographed room
//
// Output: linear radiance, L = ρ ⊙ (Σ cᵢ·gᵢ + A(n)) + Σ cᵢ·specularᵢ, alpha from the base colour.

#import bevy_pbr::forward_io::VertexOutput
#import bevy_pbr::mesh_view_bindings::view
#import vispi::sg_lighting::{SgLight, sg_light_value, sg_light_specular, sg_sh2}

struct SgSurface {
    base_colour: vec4<f32>,
    roughness: f32,
    f0: f32,
}

// `sg_material::pack_lights` writes this layout.
struct SgLights {
    ambient: array<vec4<f32>, 9>,
    count: u32,
    lights: array<SgLight>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> surface: SgSurface;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var colour_texture: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(2) var colour_sampler: sampler;
@group(#{MATERIAL_BIND_GROUP}) @binding(3) var<storage, read> sg_lights: SgLights;

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> @location(0) vec4<f32> {
    var base = surface.base_colour;
#ifdef SG_TEXTURE
#ifdef VERTEX_UVS_A
    base *= textureSample(colour_texture, colour_sampler, in.uv);
#endif
#endif
#ifdef SG_UNLIT
    return base;
#else
    let x = in.world_position.xyz;
    var n = normalize(in.world_normal);
    if !is_front {
        n = -n;
    }
    var sh: array<vec3<f32>, 9>;
    for (var i = 0; i < 9; i++) {
        sh[i] = sg_lights.ambient[i].xyz;
    }
    var irradiance = sg_sh2(sh, n);
    var specular = vec3<f32>(0.0);
#ifdef SG_SPECULAR
    let v = normalize(view.world_position - x);
#endif
    for (var i = 0u; i < #{SG_LIGHTS}u; i++) {
        let light = sg_lights.lights[i];
        irradiance += light.colour * sg_light_value(light, x, n);
#ifdef SG_SPECULAR
        specular += light.colour * sg_light_specular(light, x, n, v, surface.roughness, surface.f0);
#endif
    }
    return vec4<f32>(base.rgb * irradiance + specular, base.a);
#endif
}

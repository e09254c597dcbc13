// The fragment shader of `sg_material::SgMaterial`: a surface shaded by the scene's SG lights
// (`vispi::sg_lighting`, the `lighting` crate's model), or shown unlit.
//
// Shader definitions (set per pipeline variant by `SgMaterial::shader_defs`):
//   SG_LIGHTS    the number of lights in the buffer, a constant loop bound
//   SG_SPECULAR  GGX specular of each light by the warped-SG method
//   SG_TEXTURE   the base colour times an sRGB texture at UV 0
//   SG_PROJECTED (with SG_TEXTURE) the texture is an equirectangular panorama taken at the world
//                origin: each fragment samples it in its own direction from there (the room),
//                at mip 0, so the seam where u wraps does not pick a coarse level
//   SG_ENVIRONMENT  (with SG_SPECULAR) the photograph's cube map reflected, in place of the
//                lights' specular lobes: a level of its mip chain by roughness, weighted by
//                Schlick's Fresnel with the roughness-aware grazing term
//   SG_UNLIT     the base colour (and texture) as it is: the photographed room
//   SG_SHADOWS   each light's term times its visibility from Bevy's point-light shadow map of a
//                light at the same position; on an unlit surface (the photo), the base colour
//                times the ratio of the shading with and without shadows (differential
//                rendering: what inserted objects take away from the photographed light),
//                except on surfaces facing down (the ceiling); there the ambient term is also
//                occluded by the furniture's contact-shadow ellipsoids, and the lights'
//                shadows fade out three radii from any piece (`contact`)
//
// Output: linear radiance, L = ρ ⊙ (Σ vᵢ·cᵢ·gᵢ + A(n)) + Σ vᵢ·cᵢ·specularᵢ (vᵢ = 1 without
// SG_SHADOWS); unlit, L = base ⊙ (Σ vᵢ·cᵢ·gᵢ + A(n)) / (Σ cᵢ·gᵢ + A(n)). Alpha from the base colour.

#import bevy_pbr::forward_io::VertexOutput
#import bevy_pbr::mesh_view_bindings::view
#import vispi::sg_lighting::{SgLight, sg_light_value, sg_light_specular, sg_sh2}
#ifdef SG_SHADOWS
#import bevy_pbr::mesh_view_bindings as view_bindings
#import bevy_pbr::mesh_view_types::POINT_LIGHT_FLAGS_SHADOWS_ENABLED_BIT
#import bevy_pbr::shadows::fetch_point_shadow
#endif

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

// `sg_material::pack_occluders` writes this layout: each furniture box's contact-shadow
// ellipsoid, as its world centre with the squared radius it acts within, and the map from the
// world into its unit-sphere frame; listed per cell of a grid on the floor plane, each cell
// holding the occluders that reach over it.
struct SgOccluder {
    bound: vec4<f32>,
    unit_from_world: array<vec4<f32>, 3>,
}

// `sg_material::OCCLUDER_GRID` squared.
const OCCLUDER_CELLS: u32 = 1024u;

struct SgOccluders {
    // x and z of the grid's corner, then its cells per metre along x and along z.
    grid: vec4<f32>,
    // Cells along each axis.
    side: u32,
    // The floor's height, and 1 where `floor_contact` holds `contact` on it (and the padding to
    // the cells' offset, 32).
    floor_y: f32,
    @size(8) floor_baked: u32,
    // The first entry of `boxes` and the entries of cell (i, j), at j * side + i.
    cells: array<vec2<u32>, OCCLUDER_CELLS>,
    boxes: array<SgOccluder>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> surface: SgSurface;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var colour_texture: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(2) var colour_sampler: sampler;
@group(#{MATERIAL_BIND_GROUP}) @binding(3) var<storage, read> sg_lights: SgLights;
@group(#{MATERIAL_BIND_GROUP}) @binding(4) var<storage, read> sg_occluders: SgOccluders;
@group(#{MATERIAL_BIND_GROUP}) @binding(5) var environment_cube: texture_cube<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(6) var environment_sampler: sampler;
// `sg_material::Occluders::floor_contact`: `contact` on the floor at floor_y over the grid.
@group(#{MATERIAL_BIND_GROUP}) @binding(7) var floor_contact: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(8) var floor_contact_sampler: sampler;

// The fraction of `light` that reaches `x` past the shadow casters: Bevy's shadow map of the
// point light at the light's position (1 when there is none).
fn visibility(light: SgLight, x: vec3<f32>, n: vec3<f32>, frag_xy: vec2<f32>) -> f32 {
#ifdef SG_SHADOWS
#if AVAILABLE_STORAGE_BUFFER_BINDINGS >= 3
    let count = arrayLength(&view_bindings::clustered_lights.data);
#else
    let count = 204u;
#endif
    for (var j = 0u; j < count; j++) {
        let other = view_bindings::clustered_lights.data[j];
        if (other.flags & POINT_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u
            && distance(other.position_radius.xyz, light.position) < 1e-3 {
            return fetch_point_shadow(j, vec4<f32>(x, 1.0), n, frag_xy);
        }
    }
#endif
    return 1.0;
}

// What the furniture's ellipsoids do to the photographed room at `x` (normal `n`):
// * `x`: the fraction of the ambient light they leave. Each occludes cos θ · (r/d)², a sphere's
//   occlusion with d in units of its radius (at most all of it), faded out by (4 − d²)²/9
//   towards two radii: a contact shadow, since furniture is mostly open (legs, frames) where a
//   solid ellipsoid would darken the room far away. A point inside a piece's own box (a wall
//   the piece was pushed into, a bump of a depth mesh it stands in) is not darkened by it. The
//   fractions they leave multiply, and never go below CONTACT_KEEP: under a sofa a real room
//   is dim, not black.
// * `y`: how much of the lights' shadows to keep, 1 within one radius of a piece, fading to 0 at
//   three. Fitted lights sit where the fit to the photo's shading put them, not where lamps
//   are, and the long shadows they throw across a room land where the photo shows none.
// On the layout's floor both come from `floor_contact`, baked on the CPU when a piece moves: a
// texture sample instead of the loop, which was most of the room's cost (README, "Frame time").
// There a piece also darkens the floor inside its own box (under a sofa, between a table's
// legs), as the floor beside it.
const CONTACT_KEEP: f32 = 0.4;
// The box inside its contact ellipsoid, in the ellipsoid's unit frame: 1 / OCCLUDER_INFLATION
// (`sg_material::OCCLUDER_INFLATION` = 1.2).
const BOX_IN_UNIT: f32 = 0.8333333;
// How far from the floor's height a surface facing up still takes the floor's baked contact.
const FLOOR_TOLERANCE_M: f32 = 0.01;

fn contact(x: vec3<f32>, n: vec3<f32>) -> vec2<f32> {
    var open = 1.0;
    var near = 0.0;
    // The pieces of this point's cell; outside the grid there are none.
    let cell = (x.xz - sg_occluders.grid.xy) * sg_occluders.grid.zw;
    let side = f32(sg_occluders.side);
    if !(all(cell >= vec2<f32>(0.0)) && all(cell < vec2<f32>(side))) {
        return vec2<f32>(1.0, 0.0);
    }
    if sg_occluders.floor_baked != 0u && n.y > 0.999 && abs(x.y - sg_occluders.floor_y) < FLOOR_TOLERANCE_M {
        return textureSampleLevel(floor_contact, floor_contact_sampler, cell / side, 0.0).xy;
    }
    let at = sg_occluders.cells[u32(cell.y) * sg_occluders.side + u32(cell.x)];
    for (var k = at.x; k < at.x + at.y; k++) {
        // The bounding sphere first (16 bytes): most of a cell's pieces are far from a pixel.
        let bound = sg_occluders.boxes[k].bound;
        let offset = x - bound.xyz;
        if dot(offset, offset) >= bound.w {
            continue;
        }
        let m = sg_occluders.boxes[k].unit_from_world;
        let p = vec3<f32>(
            dot(m[0].xyz, x) + m[0].w,
            dot(m[1].xyz, x) + m[1].w,
            dot(m[2].xyz, x) + m[2].w,
        );
        let d2 = dot(p, p);
        // Past three radii a piece does nothing here; most of a room is past all of them.
        if d2 >= 9.0 || all(abs(p) <= vec3<f32>(BOX_IN_UNIT)) {
            continue;
        }
        let cosine = max(dot(n, normalize(-offset)), 0.0);
        let fade = clamp((4.0 - d2) / 3.0, 0.0, 1.0);
        let occluded = cosine / max(d2, 1e-6) * fade * fade;
        open *= 1.0 - clamp(occluded, 0.0, 1.0);
        near = max(near, (9.0 - d2) / 8.0);
    }
    return vec2<f32>(max(open, CONTACT_KEEP), near);
}

// What a surface of normal `n` seen from `v` reflects of the photograph. Bevy's cube lookups
// negate z (`sg_material::panorama_cubemap`).
fn environment_reflection(n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let r = reflect(-v, n);
    let perceptual = sqrt(clamp(surface.roughness, 0.0, 1.0));
    let lod = perceptual * f32(textureNumLevels(environment_cube) - 1u);
    let seen = textureSampleLevel(environment_cube, environment_sampler, vec3<f32>(r.x, r.y, -r.z), lod).rgb;
    let grazing = pow(1.0 - clamp(dot(n, v), 0.0, 1.0), 5.0);
    let fresnel = surface.f0 + (max(1.0 - perceptual, surface.f0) - surface.f0) * grazing;
    return seen * fresnel;
}

// The equirectangular coordinate of the direction from the world origin to `x` (VISPI's mapping:
// longitude atan2(x, −z), column W/2 along −Z, row 0 up).
fn equirect_uv(x: vec3<f32>) -> vec2<f32> {
    let d = normalize(x);
    let longitude = atan2(d.x, -d.z);
    let latitude = asin(clamp(d.y, -1.0, 1.0));
    return vec2<f32>(longitude / (2.0 * 3.14159265358979) + 0.5, 0.5 - latitude / 3.14159265358979);
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> @location(0) vec4<f32> {
    var base = surface.base_colour;
#ifdef SG_TEXTURE
#ifdef SG_PROJECTED
    base *= textureSampleLevel(colour_texture, colour_sampler, equirect_uv(in.world_position.xyz), 0.0);
#else
#ifdef VERTEX_UVS_A
    base *= textureSample(colour_texture, colour_sampler, in.uv);
#endif
#endif
#endif
#ifdef SG_UNLIT
#ifndef SG_SHADOWS
    return base;
#endif
#endif
    let x = in.world_position.xyz;
    var n = normalize(in.world_normal);
    if !is_front {
        n = -n;
    }
#ifdef SG_UNLIT
    // The photo as it is wherever no piece changes it: on the ceiling (fitted lights sit where
    // the fit put them, often below the tops of furniture, and would throw shadows up onto it
    // that no photographed room shows), and past three radii of every piece, where there is no
    // contact shadow and the lights' shadows are faded out, so the ratio below is exactly 1.
    // The pixels that stop here skip the ambient, the lights and their shadow maps.
    if n.y < -0.5 {
        return base;
    }
    let around = contact(x, n);
    if around.y <= 0.0 {
        return base;
    }
#endif
    var sh: array<vec3<f32>, 9>;
    for (var i = 0; i < 9; i++) {
        sh[i] = sg_lights.ambient[i].xyz;
    }
    // The fitted ambient, never below its floor (`lighting::Ambient::shading`): faces turned
    // where the fit saw no surface are dim, not black.
    let floor = vec3<f32>(sg_lights.ambient[0].w, sg_lights.ambient[1].w, sg_lights.ambient[2].w);
    let ambient = max(sg_sh2(sh, n), floor);
#ifdef SG_UNLIT
    var irradiance = ambient * around.x;
#else
    var irradiance = ambient;
#endif
    var unshadowed = ambient;
    var specular = vec3<f32>(0.0);
#ifdef SG_SPECULAR
    let v = normalize(view.world_position - x);
#endif
    for (var i = 0u; i < #{SG_LIGHTS}u; i++) {
        let light = sg_lights.lights[i];
        let g = light.colour * sg_light_value(light, x, n);
#ifdef SG_UNLIT
        let seen = mix(1.0, visibility(light, x, n, in.position.xy), around.y);
#else
        let seen = visibility(light, x, n, in.position.xy);
#endif
        irradiance += seen * g;
        unshadowed += g;
#ifdef SG_SPECULAR
#ifndef SG_ENVIRONMENT
        specular += seen * light.colour * sg_light_specular(light, x, n, v, surface.roughness, surface.f0);
#endif
#endif
    }
#ifdef SG_ENVIRONMENT
    specular += environment_reflection(n, v);
#endif
#ifdef SG_UNLIT
    // Differential rendering: the photo darkened where inserted objects take light away.
    let ratio = select(vec3<f32>(1.0), irradiance / unshadowed, unshadowed > vec3<f32>(1e-6));
    return vec4<f32>(base.rgb * clamp(ratio, vec3<f32>(0.0), vec3<f32>(1.0)), base.a);
#else
    return vec4<f32>(base.rgb * irradiance + specular, base.a);
#endif
}

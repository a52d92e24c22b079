#version 330 core
// The scene pass: per pixel, the ray of reliefkit.scene.generate_rays (uploaded as float
// textures, so both backends trace the same rays), the method's trace, optional
// self-shadowing, the paper's Blinn shading, gl_FragDepth from the found t, and the AOVs.
// Defines: RK_LOD0 (mip 0 everywhere, for parity), RK_FADE (fade to normal mapping with the
// height map's mip level, Tatarchuk 2006), RK_MAX_LIGHTS.
#include "include/ray.glsl"
#include "include/sampling.glsl"
#include "include/blinn.glsl"
#include "include/shadows.glsl"

#ifndef RK_MAX_LIGHTS
#define RK_MAX_LIGHTS 8
#endif

uniform sampler2D rk_px_uv;        // RG uv_mesh, B covered, A the bend (curved surfaces)
uniform sampler2D rk_px_view;      // RGB V
uniform sampler2D rk_px_depth;     // R eye distance to the point the ray met, G cos(ray, camera
                                   // axis), B world units per texture unit there
uniform sampler2D rk_px_light;     // RGB L, light i of pixel (x, y) at (x, y + i·height)
uniform sampler2D rk_px_radiance;  // RGB radiance, same layout
uniform sampler2D rk_normal_map;
uniform sampler2D rk_albedo_map;
uniform int u_lights;
uniform int u_image_height;
uniform float u_scale;
uniform float u_ref_factor;
uniform bool u_geometric_normal;
uniform bool u_bounded;
uniform vec4 u_uv_bounds;          // u0, u1, v0, v1
uniform vec3 u_background;
uniform float u_point_factor;      // that point is at t = u_point_factor·t_max on the ray
uniform float u_near;
uniform float u_far;
uniform vec2 u_height_size;        // (W, H) of the height map, for its mip level
uniform vec2 u_fade_lod;           // fade from the method (lod <= x) to normal mapping (>= y)

layout(location = 0) out vec4 out_colour;  // rgb, shown
layout(location = 1) out vec4 out_hit;     // t, fetches, iterations, converged
layout(location = 2) out vec4 out_extra;   // view depth, shadow fetches, valid, covered

vec4 rk_read(sampler2D tex, ivec2 pixel) {
    return texelFetch(tex, pixel, 0);
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec4 uv_in = rk_read(rk_px_uv, pixel);
    vec2 uv_mesh = uv_in.xy;
    // the pixel's uv footprint (neighbouring pixels' rays), for textureGrad
    rk_grad_x = dFdx(uv_mesh);
    rk_grad_y = dFdy(uv_mesh);
    if (uv_in.z < 0.5) {
        out_colour = vec4(u_background, 0.0);
        out_hit = vec4(0.0);
        out_extra = vec4(0.0);
        gl_FragDepth = 1.0;
        return;
    }
    vec3 V = rk_read(rk_px_view, pixel).xyz;
#ifdef RK_SILHOUETTES
    RkRay ray = rk_make_bent_ray(uv_mesh, V, u_scale, u_ref_factor, uv_in.w);
#else
    RkRay ray = rk_make_ray(uv_mesh, V, u_scale, u_ref_factor);
#endif
    RkHit hit = RK_TRACE(ray);
    float t = hit.t;
#ifdef RK_FADE
    // Tatarchuk 2006: far away (minified) the displacement is invisible; blend it out by mip
    vec2 footprint = max(abs(rk_grad_x), abs(rk_grad_y)) * u_height_size;
    float lod = log2(max(max(footprint.x, footprint.y), 1e-8));
    float keep = 1.0 - smoothstep(u_fade_lod.x, u_fade_lod.y, lod);
    t = mix(ray.t_ref, t, keep);
#endif
    vec2 uv = ray.p0 + t * V.xy;
    bool valid = !hit.missed && (!u_bounded || (uv.x >= u_uv_bounds.x && uv.x <= u_uv_bounds.y
                                                && uv.y >= u_uv_bounds.z
                                                && uv.y <= u_uv_bounds.w));

    vec3 N = vec3(0.0, 0.0, 1.0);
    if (!u_geometric_normal) {
#ifdef RK_LOD0
        N = rk_unit_normal(textureLod(rk_normal_map, uv, 0.0).xyz);
#else
        N = rk_unit_normal(textureGrad(rk_normal_map, uv, rk_grad_x, rk_grad_y).xyz);
#endif
    }
#ifdef RK_LOD0
    vec3 albedo = textureLod(rk_albedo_map, uv, 0.0).rgb;
#else
    vec3 albedo = textureGrad(rk_albedo_map, uv, rk_grad_x, rk_grad_y).rgb;
#endif
    float z0 = 0.0;
    if (u_shadow_mode != RK_SHADOW_NONE) {
        z0 = u_scale * rk_shadow_height(uv);
    }
    vec3 total = u_ambient * u_ka;
    for (int i = 0; i < RK_MAX_LIGHTS; ++i) {
        if (i >= u_lights) {
            break;
        }
        ivec2 at = pixel + ivec2(0, i * u_image_height);
        vec3 L = rk_read(rk_px_light, at).xyz;
        vec3 radiance = rk_read(rk_px_radiance, at).rgb;
        float visibility = 1.0;
        if (u_shadow_mode != RK_SHADOW_NONE) {
            visibility = rk_visibility(uv, z0, L, u_scale);
        }
        total += rk_blinn_term(N, V, L, radiance, visibility);
    }
    vec3 colour = albedo * total;

    // the found point is (t − t_point)·V texture units from the point the ray met, toward the eye
    vec3 eye = rk_read(rk_px_depth, pixel).xyz;
    float view_depth = (eye.x - (t - u_point_factor * ray.t_max) * eye.z) * eye.y;
    // a perspective projection's depth for this view depth, so relief composites with
    // rasterised geometry drawn with the same near and far planes
    float z_ndc = (u_far + u_near) / (u_far - u_near)
                - 2.0 * u_far * u_near / ((u_far - u_near) * view_depth);
    gl_FragDepth = valid ? clamp(0.5 * z_ndc + 0.5, 0.0, 1.0) : 1.0;
    out_colour = valid ? vec4(colour, 1.0) : vec4(u_background, 0.0);
    out_hit = vec4(hit.t, float(rk_fetches), float(hit.iterations), hit.converged ? 1.0 : 0.0);
    out_extra = vec4(view_depth, float(rk_shadow_fetches), valid ? 1.0 : 0.0, 1.0);
}

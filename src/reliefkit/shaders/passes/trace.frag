#version 330 core
// The method-level trace pass: one fragment per ray, inputs from float textures, the method's
// results to a float render target (t, fetches, iterations, converged: 1, 0, or −1 where the
// ray left the relief volume without a hit).
uniform sampler2D rk_rays_uv;    // RG: uv_mesh
uniform sampler2D rk_rays_view;  // RGB: V, A: the bend of a curved reference surface
uniform float u_scale;
uniform float u_ref_factor;
layout(location = 0) out vec4 out_hit;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec2 uv_mesh = texelFetch(rk_rays_uv, pixel, 0).xy;
    vec4 view = texelFetch(rk_rays_view, pixel, 0);
#ifdef RK_SILHOUETTES
    RkRay ray = rk_make_bent_ray(uv_mesh, view.xyz, u_scale, u_ref_factor, view.w);
#else
    RkRay ray = rk_make_ray(uv_mesh, view.xyz, u_scale, u_ref_factor);
#endif
    RkHit hit = RK_TRACE(ray);
    float state = hit.missed ? -1.0 : (hit.converged ? 1.0 : 0.0);
    out_hit = vec4(hit.t, float(rk_fetches), float(hit.iterations), state);
}

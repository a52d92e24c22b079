// `parallax`: Kaneko et al. 2001, the paper's formula (1), from the anchor (DESIGN §2):
//   g = s·h(uv_mesh) − t_ref·V.z,  t = t_ref + g / V.z.
// With the bottom plane g = s·h and uv = uv_mesh + s·h·V.xy/V.z (formula (1) verbatim).
// silhouettes: where the bent ray comes down to the height s·h(uv_mesh) (a quadratic's root);
// a miss where it never does.
#include "include/ray.glsl"
#include "include/sampling.glsl"

RkHit rk_parallax(RkRay ray, bool silhouettes) {
    float h = rk_height(ray.uv_mesh);
#ifdef RK_SILHOUETTES
    if (silhouettes) {
        float depth = ray.s - ray.s * h;
        float disc = ray.V.z * ray.V.z - 4.0 * ray.bend * depth;
        if (disc < 0.0) {
            return rk_miss(ray.t_lo, 1);
        }
        float t = ray.t_max - 2.0 * depth / (ray.V.z + sqrt(disc));
        return rk_hit(clamp(t, ray.t_lo, ray.t_max), 1, true);
    }
#endif
    float g = ray.s * h - ray.t_ref * ray.V.z;
    float t = ray.t_ref + g / ray.V.z;
    // inside [0, t_max] mathematically; the clamp only absorbs rounding at the ends
    return rk_hit(clamp(t, 0.0, ray.t_max), 1, true);
}

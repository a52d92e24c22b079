// `offset_limiting`: Welsh 2004, the paper's formula (2), from the anchor (DESIGN §2):
//   g = s·h(uv_mesh) − t_ref·V.z,  t = t_ref + g  (the offset never exceeds g).
// silhouettes: g against the bent ray height; a point below t_lo has left the volume.
#include "include/ray.glsl"
#include "include/sampling.glsl"

RkHit rk_offset_limiting(RkRay ray, bool silhouettes) {
    float h = rk_height(ray.uv_mesh);
#ifdef RK_SILHOUETTES
    if (silhouettes) {
        float g = ray.s * h - rk_ray_height(ray, ray.t_ref);
        float t = ray.t_ref + g;
        if (t < ray.t_lo && !ray.reaches_bottom) {
            return rk_miss(ray.t_lo, 1);
        }
        return rk_hit(clamp(t, ray.t_lo, ray.t_max), 1, true);
    }
#endif
    float g = ray.s * h - ray.t_ref * ray.V.z;
    float t = ray.t_ref + g;
    return rk_hit(clamp(t, 0.0, ray.t_max), 1, true);
}

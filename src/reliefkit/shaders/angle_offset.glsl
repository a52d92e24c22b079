// `angle_offset`: the paper's reference [7] as reliefkit reads its damaged formula: one step
// from the anchor, t = t_ref + g·sqrt(1 + θ²), θ = arccos V.z, g = s·h(uv_mesh) − t_ref·V.z.
// silhouettes: g against the bent ray height; a point below t_lo has left the volume.
#include "include/ray.glsl"
#include "include/sampling.glsl"

RkHit rk_angle_offset(RkRay ray, bool silhouettes) {
    float h = rk_height(ray.uv_mesh);
    float theta = acos(ray.V.z);
#ifdef RK_SILHOUETTES
    if (silhouettes) {
        float g = ray.s * h - rk_ray_height(ray, ray.t_ref);
        float t = ray.t_ref + g * sqrt(1.0 + theta * theta);
        if (t < ray.t_lo && !ray.reaches_bottom) {
            return rk_miss(ray.t_lo, 1);
        }
        return rk_hit(clamp(t, ray.t_lo, ray.t_max), 1, true);
    }
#endif
    float g = ray.s * h - ray.t_ref * ray.V.z;
    float t = ray.t_ref + g * sqrt(1.0 + theta * theta);
    return rk_hit(clamp(t, 0.0, ray.t_max), 1, true);
}

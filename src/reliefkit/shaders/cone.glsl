// `cone`: relaxed cone stepping (Policarpo & Oliveira 2007, GPU Gems 3 ch. 18) on a relaxed
// cone map, then a binary search. Normalised units: the ray height z = t·V.z/s runs from 1
// (top of the volume) down; the ray ratio r = s·tan θ is its horizontal travel per unit of z.
// Each of `cone_steps` steps (15) reads (h, c) at the ray and moves it down to the boundary of
// the cone standing on the surface, δ = c·(z − h)/(c + r); a point on or under the surface ends
// the march. A relaxed step never passes more than one crossing, so the last point above and
// the first under bracket the visible one, refined by `binary_steps` bisections (6); the
// result is the final bracket's point under the surface. The reference plane is ignored.
// silhouettes (reliefkit.methods._silhouette): the gaps are taken against the bent ray height
// Z = z + (q·t_max²/s)·(1 − z)², the march runs down to z_lo = t_lo/t_max: a step past it stops
// there, under the surface by definition where the ray reaches the bottom of the volume, a miss
// where it leaves through the top (a relaxed step does not pass into the relief and out).
#include "include/ray.glsl"
#include "include/conemap.glsl"

#ifdef RK_SILHOUETTES
RkHit rk_bent_cone(RkRay ray, int cone_steps, int binary_steps) {
    float to_t = ray.t_max;
    float ray_ratio = to_t * length(ray.V.xy);
    vec2 w = to_t * ray.V.xy;
    float lift = ray.bend * to_t * to_t / ray.s;  // the bend in units of s per unit of z²
    float z_end = ray.t_lo / to_t;
    float z = 1.0;
    float z_above = 1.0;
    int steps = 0;
    bool below = false;
    bool at_end = false;
    for (int i = 0; i < cone_steps; ++i) {
        vec2 hc = rk_height_cone(ray.p0 + z * w);
        steps += 1;
        float height = (at_end && ray.reaches_bottom) ? 0.0 : z + lift * ((1.0 - z) * (1.0 - z));
        if (height <= hc.x) {
            below = true;
            break;
        }
        z_above = z;
        z = z - hc.y * (height - hc.x) / (hc.y + ray_ratio);
        if (z <= z_end) {
            if (!ray.reaches_bottom) {
                return rk_miss(ray.t_lo, steps);
            }
            z = z_end;
            at_end = true;
        }
    }
    if (below && z == 1.0) {
        return rk_hit(to_t, steps, true);
    }
    float z_below = z;
    for (int i = 0; i < binary_steps; ++i) {
        float z_mid = 0.5 * (z_above + z_below);
        float h = rk_height_cone(ray.p0 + z_mid * w).x;
        steps += 1;
        if (z_mid + lift * ((1.0 - z_mid) * (1.0 - z_mid)) <= h) {
            z_below = z_mid;
            below = true;
        } else {
            z_above = z_mid;
        }
    }
    return rk_hit(clamp(z_below * to_t, ray.t_lo, to_t), steps, below);
}
#endif

RkHit rk_cone(RkRay ray, int cone_steps, int binary_steps, bool silhouettes) {
#ifdef RK_SILHOUETTES
    if (silhouettes) {
        return rk_bent_cone(ray, cone_steps, binary_steps);
    }
#endif
    float to_t = ray.t_max;  // t per unit of normalised height, s/V.z
    float ray_ratio = to_t * length(ray.V.xy);
    vec2 w = to_t * ray.V.xy;  // the ray's uv travel per unit of z
    float z = 1.0;
    float z_above = 1.0;
    int steps = 0;
    bool below = false;
    for (int i = 0; i < cone_steps; ++i) {
        vec2 hc = rk_height_cone(ray.p0 + z * w);
        steps += 1;
        if (z <= hc.x) {
            below = true;
            break;
        }
        z_above = z;
        z = z - hc.y * (z - hc.x) / (hc.y + ray_ratio);
    }
    float t;
    if (below && z == 1.0) {
        t = to_t;  // the top of the volume is on the surface (h = 1): exact
    } else {
        float z_below = z;
        for (int i = 0; i < binary_steps; ++i) {
            float z_mid = 0.5 * (z_above + z_below);
            float h = rk_height_cone(ray.p0 + z_mid * w).x;
            steps += 1;
            if (z_mid <= h) {
                z_below = z_mid;
                below = true;
            } else {
                z_above = z_mid;
            }
        }
        t = clamp(z_below * to_t, 0.0, to_t);
    }
    return rk_hit(t, steps, below);
}

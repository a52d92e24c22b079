// `iterative`: the paper's iterative parallax mapping, formulas (4)–(5), exactly as published:
//   d = h(P) − H;  P += d·V.xy·s;  H += d·V.z   until |d| < threshold,
// starting at the anchor (P = uv_mesh, H = t_ref·V.z/s = ref_factor). The ray height H is kept
// in units of s and w = s·V.xy is hoisted, so one iteration is 3 multiplications and
// 4 additions beside its one height fetch. From the bottom plane it converges to the crossing
// nearest p0 (a hidden one where the ray crosses the surface twice) and oscillates on steep
// eye-facing walls, as the paper's method does.
// silhouettes (reliefkit.methods._silhouette): the gap is taken against the bent ray height
// H + (q/s)·(t_max − t)², t = t_max·H; it starts at max(anchor, t_lo); an iterate below t_lo has
// left the volume (a miss through the top; clamped to the bottom where the ray reaches it).
#include "include/ray.glsl"
#include "include/sampling.glsl"

RkHit rk_iterative(RkRay ray, int max_iterations, float threshold, bool silhouettes) {
    vec2 w = ray.s * ray.V.xy;  // loop-invariant
    float vz = ray.V.z;
    vec2 P = ray.uv_mesh;
    float H = ray.ref_factor;
    int steps = 0;
    bool done = false;
#ifdef RK_SILHOUETTES
    float lift = 0.0;
    float h_lo = 0.0;
    if (silhouettes) {
        lift = ray.bend / ray.s;
        h_lo = ray.t_lo / ray.t_max;
        if (H < h_lo) {
            H = h_lo;
            P = ray.uv_mesh + (h_lo - ray.ref_factor) * ray.t_max * ray.V.xy;
        }
    }
    bool missed = false;
    for (int i = 0; i < max_iterations; ++i) {
        float height = H;
        if (silhouettes) {
            float tau = ray.t_max - ray.t_max * H;
            height = H + lift * (tau * tau);
        }
        float d = rk_height(P) - height;
        steps += 1;
        if (abs(d) < threshold) {
            done = true;
            break;
        }
        P += d * w;
        H += d * vz;
        if (silhouettes && H < h_lo) {
            if (!ray.reaches_bottom) {
                missed = true;
                break;
            }
            H = h_lo;
            P = ray.uv_mesh + (h_lo - ray.ref_factor) * ray.t_max * ray.V.xy;
        }
    }
    float t = clamp(ray.s * H / vz, h_lo * ray.t_max, ray.t_max);
    if (missed) {
        return rk_miss(t, steps);
    }
    return rk_hit(t, steps, done);
#else
    for (int i = 0; i < max_iterations; ++i) {
        float d = rk_height(P) - H;  // formula (5): 1 fetch, 1 add
        steps += 1;
        if (abs(d) < threshold) {
            done = true;
            break;
        }
        P += d * w;   // formula (4): 2 mul, 2 add
        H += d * vz;  // formula (5): 1 mul, 1 add
    }
    // (5) keeps t·V.z = s·H, so t is recovered once at the end
    return rk_hit(clamp(ray.s * H / vz, 0.0, ray.t_max), steps, done);
#endif
}

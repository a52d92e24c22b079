// `secant`: Unity HDRP's displacement (after Risser et al. 2005): a linear search
// (lerp(15, 5, V.z) layers by default), then up to `secant_steps` regula-falsi steps in the
// bracket, t = t_b + (t_a − t_b)·f_b/(f_b − f_a), one fetch each, keeping the side that still
// brackets the surface; it stops early once the ray-to-surface gap |Δh| = |f|/s is at most
// `tolerance` (height units, 0.01 by default), which is what `converged` reports.
// silhouettes: the search and the steps follow the bent ray; the search may miss.
#include "include/march.glsl"

RkHit rk_secant(RkRay ray, int n_min, int n_max, int layers, bool early_exit, bool silhouettes,
                int secant_steps, float tolerance) {
    int n = rk_layer_count(ray.V.z, n_min, n_max, layers);
    int before = rk_fetches;
    RkBracket b = rk_search(ray, n, early_exit, silhouettes);
#ifdef RK_SILHOUETTES
    if (b.k < 0) {
        return rk_miss(b.t_below, rk_fetches - before);
    }
#endif
    float t_a = b.t_above;
    float f_a = b.f_above;
    float t_b = b.t_below;
    float f_b = b.f_below;
    float t = t_b;
    float tolerance_s = tolerance * ray.s;  // |Δh| <= tolerance  <=>  |f| <= tolerance·s
    bool done = abs(f_b) <= tolerance_s;
    if (b.k > 0) {  // k == 0: the top sample is on the surface, nothing to refine
        for (int i = 0; i < secant_steps; ++i) {
            t = t_b + (t_a - t_b) * (f_b / (f_b - f_a));
#ifdef RK_SILHOUETTES
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy)
                      - (silhouettes ? rk_ray_height(ray, t) : t * ray.V.z);
#else
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy) - t * ray.V.z;
#endif
            done = abs(f) <= tolerance_s;
            if (done) {
                break;
            }
            if (f >= 0.0) {
                t_b = t;
                f_b = f;
            } else {
                t_a = t;
                f_a = f;
            }
        }
    }
    return rk_hit(t, rk_fetches - before, done);
}

// `relief`: relief mapping (Policarpo, Oliveira, Comba 2005): a linear search (10 fixed layers
// by default), then `binary_steps` bisections of the bracket (5 by default, one fetch each),
// keeping a sample under the surface as the lower end; the returned point is the final
// bracket's point under the surface, never in front of it.
// silhouettes: both searches follow the bent ray; the linear one may miss.
#include "include/march.glsl"

RkHit rk_relief(RkRay ray, int n_min, int n_max, int layers, bool early_exit, bool silhouettes,
                int binary_steps) {
    int n = rk_layer_count(ray.V.z, n_min, n_max, layers);
    int before = rk_fetches;
    RkBracket b = rk_search(ray, n, early_exit, silhouettes);
#ifdef RK_SILHOUETTES
    if (b.k < 0) {
        return rk_miss(b.t_below, rk_fetches - before);
    }
#endif
    float t_a = b.t_above;
    float t_b = b.t_below;
    if (b.k > 0) {  // k == 0: the top sample is on the surface, nothing to refine
        for (int i = 0; i < binary_steps; ++i) {
            float t = 0.5 * (t_a + t_b);
#ifdef RK_SILHOUETTES
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy)
                      - (silhouettes ? rk_ray_height(ray, t) : t * ray.V.z);
#else
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy) - t * ray.V.z;
#endif
            if (f >= 0.0) {
                t_b = t;
            } else {
                t_a = t;
            }
        }
    }
    return rk_hit(t_b, rk_fetches - before, true);
}

// `pom`: parallax occlusion mapping (Tatarchuk 2006): steep's linear search, then the gap
// f(t) = s·h(P(t)) − t·V.z interpolated linearly between the last sample above the surface
// and the first below, t = t_b + (t_a − t_b)·f_b/(f_b − f_a). Both gaps come from the search,
// so the interpolation costs no fetch. 8–32 layers by default.
// silhouettes: the search follows the bent ray and may miss (reliefkit.methods._silhouette).
#include "include/march.glsl"

RkHit rk_pom(RkRay ray, int n_min, int n_max, int layers, bool early_exit, bool silhouettes) {
    int n = rk_layer_count(ray.V.z, n_min, n_max, layers);
    int before = rk_fetches;
    RkBracket b = rk_search(ray, n, early_exit, silhouettes);
#ifdef RK_SILHOUETTES
    if (b.k < 0) {
        return rk_miss(b.t_below, rk_fetches - before);
    }
#endif
    float t = b.t_below;
    if (b.k > 0) {  // k == 0: the top sample is on the surface (h = 1), the root is exact
        // f_a < 0 <= f_b: the weight lies in [0, 1), t stays inside the bracket
        t = b.t_below + (b.t_above - b.t_below) * (b.f_below / (b.f_below - b.f_above));
    }
    return rk_hit(t, rk_fetches - before, true);
}

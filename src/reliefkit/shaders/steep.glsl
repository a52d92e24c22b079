// `steep`: steep parallax mapping (McGuire & McGuire 2005), a linear search from the top in
// n layers; the first sample under the surface is returned as it is (the answer lies on a
// layer). n = round(mix(n_max, n_min, V.z)) (defaults 8–32) or the fixed `layers`.
// The reference plane is ignored: the search spans the relief volume from p0.
// silhouettes: the search follows the bent ray and may miss (reliefkit.methods._silhouette).
#include "include/march.glsl"

RkHit rk_steep(RkRay ray, int n_min, int n_max, int layers, bool early_exit, bool silhouettes) {
    int n = rk_layer_count(ray.V.z, n_min, n_max, layers);
    int before = rk_fetches;
    RkBracket b = rk_search(ray, n, early_exit, silhouettes);
#ifdef RK_SILHOUETTES
    if (b.k < 0) {
        return rk_miss(b.t_below, rk_fetches - before);
    }
#endif
    return rk_hit(b.t_below, rk_fetches - before, true);
}

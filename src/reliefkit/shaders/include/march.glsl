// The linear search from the top of the relief volume, shared by steep, pom, relief and secant
// (reliefkit.methods._march, mirrored step for step). The ray is sampled at n + 1 layers
// t_k = t_max·(1 − k/n), k = 0..n, from the top down; the search stops at the first sample
// under the surface, f(t_k) = s·h(P(t_k)) − t_k·V.z >= 0 (McGuire & McGuire 2005). The bottom
// sample (t = 0) always satisfies it. One fetch per sampled layer; the gap of the previous
// layer is kept, so a refinement gets the bracket for free.
// early_exit = false samples every layer, bottom up (the fixed-count loop of many shaders);
// the bracket is the same.
#include "include/ray.glsl"
#include "include/sampling.glsl"

// layers if fixed, else round(mix(n_max, n_min, V.z)), rounded half up
int rk_layer_count(float vz, int n_min, int n_max, int layers) {
    if (layers > 0) {
        return layers;
    }
    int n = int(floor(float(n_max) + float(n_min - n_max) * vz + 0.5));
    return max(n, 1);
}

// The bracket around the first sample under the surface: k (its index; 0 when the top sample
// is already under), its t and gap f, and the previous (above) sample's.
struct RkBracket {
    int k;
    float t_above;
    float f_above;
    float t_below;
    float f_below;
};

RkBracket rk_linear_search(RkRay ray, int n, bool early_exit) {
    float t_max = ray.t_max;
    float dt = t_max / float(n);  // layer spacing in t
    RkBracket b;
    b.k = n;
    b.t_below = 0.0;
    b.f_below = 0.0;
    b.t_above = t_max;
    b.f_above = -1.0;
    if (early_exit) {
        for (int k = 0; k <= n; ++k) {
            float t = k == 0 ? t_max : dt * float(n - k);  // the top is t_max to the bit
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy) - t * ray.V.z;
            if (f >= 0.0) {
                b.k = k;
                b.t_below = t;
                b.f_below = f;
                break;
            }
            b.t_above = t;
            b.f_above = f;
        }
    } else {
        // bottom up: the last overwrite is the smallest k under the surface; the sample one
        // layer above it is read in the very next iteration
        for (int k = n; k >= 0; --k) {
            float t = k == 0 ? t_max : dt * float(n - k);  // the top is t_max to the bit
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy) - t * ray.V.z;
            if (f >= 0.0) {
                b.k = k;
                b.t_below = t;
                b.f_below = f;
            } else if (b.k == k + 1) {
                b.t_above = t;
                b.f_above = f;
            }
        }
    }
    return b;
}

#ifdef RK_SILHOUETTES
// The same search on the bent ray of a curved surface (silhouettes; _march.bent_linear_search):
// n + 1 layers t_k = t_lo + (n − k)·(t_max − t_lo)/n, k = 0 at t_max; the bottom sample is under
// the surface by definition where the ray reaches the bottom; k = −1 (a miss) where it leaves
// through the top with every sample above the surface (t_below = t_lo then).
RkBracket rk_bent_linear_search(RkRay ray, int n, bool early_exit) {
    float t_max = ray.t_max;
    float t_lo = ray.t_lo;
    float dt = (t_max - t_lo) / float(n);
    RkBracket b;
    b.k = -1;
    b.t_below = t_lo;
    b.f_below = 0.0;
    b.t_above = t_max;
    b.f_above = -1.0;
    if (early_exit) {
        for (int k = 0; k <= n; ++k) {
            float t = k == 0 ? t_max : t_lo + dt * float(n - k);
            float z = (k == n && ray.reaches_bottom) ? 0.0 : rk_ray_height(ray, t);
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy) - z;
            if (f >= 0.0) {
                b.k = k;
                b.t_below = t;
                b.f_below = f;
                break;
            }
            b.t_above = t;
            b.f_above = f;
        }
    } else {
        for (int k = n; k >= 0; --k) {
            float t = k == 0 ? t_max : t_lo + dt * float(n - k);
            float z = (k == n && ray.reaches_bottom) ? 0.0 : rk_ray_height(ray, t);
            float f = ray.s * rk_height(ray.p0 + t * ray.V.xy) - z;
            if (f >= 0.0) {
                b.k = k;
                b.t_below = t;
                b.f_below = f;
            } else if (b.k == k + 1) {
                b.t_above = t;
                b.f_above = f;
            }
        }
    }
    return b;
}
#endif

// The search of steep, pom, relief and secant: on the bent ray with silhouettes (compiled only
// with RK_SILHOUETTES; a miss is b.k < 0), else the published linear search.
RkBracket rk_search(RkRay ray, int n, bool early_exit, bool silhouettes) {
#ifdef RK_SILHOUETTES
    return silhouettes ? rk_bent_linear_search(ray, n, early_exit)
                       : rk_linear_search(ray, n, early_exit);
#else
    return rk_linear_search(ray, n, early_exit);
#endif
}

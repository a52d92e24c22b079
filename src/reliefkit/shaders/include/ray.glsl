// The canonical ray of DESIGN §2, shared by every method.
//   tangent space: z up, u = +x, v = +y; V points from the surface toward the eye, V.z > 0.
//   P(t) = p0 + t·V.xy at height t·V.z, t in [0, t_max], t_max = s / V.z.
//   The polygon sits at the anchor t_ref = ref_factor·t_max (bottom 0, top 1, middle 1/2),
//   where the ray meets it at uv_mesh = p0 + t_ref·V.xy.
//   The visible point is the largest t with s·h(P(t)) >= t·V.z.
// Silhouettes (reliefkit.methods._silhouette): on a curved surface the ray enters the volume at
//   t_max and its height above the bent reference surface is z(t) = t·V.z + bend·(t_max − t)²;
//   it leaves the volume at t_lo (through the bottom where reaches_bottom, else the top).
//   The code for it is compiled only with RK_SILHOUETTES defined (a method run with
//   silhouettes = true), so a method's default shader, its op count and an exported shader are
//   the published method's alone.
struct RkRay {
    vec2 uv_mesh;     // mesh texture coordinate (p0 with the bottom reference plane)
    vec3 V;           // unit, toward the eye
    float s;          // relief depth in texture units: the surface is z = s·h(u, v)
    float ref_factor; // 0 bottom, 1 top, 0.5 middle
    float t_max;
    float t_ref;
    vec2 p0;          // where the ray meets z = 0
    float bend;       // q, texture units⁻¹ (0 on a flat surface)
    float t_lo;       // where the bent ray leaves the relief volume
    bool reaches_bottom;
};

// What a method returns; the fetch count is kept in the global rk_fetches (sampling.glsl).
struct RkHit {
    float t;          // ray parameter of the found point; uv = p0 + t·V.xy
    int iterations;   // loop steps (1 for single-step methods)
    bool converged;   // the method's own stopping test was met
    bool missed;      // silhouettes: the ray left the relief volume without a hit
};

RkRay rk_make_ray(vec2 uv_mesh, vec3 V, float s, float ref_factor) {
    RkRay ray;
    ray.uv_mesh = uv_mesh;
    ray.V = V;
    ray.s = s;
    ray.ref_factor = ref_factor;
    ray.t_max = s / V.z;
    ray.t_ref = ref_factor * ray.t_max;
    ray.p0 = uv_mesh - ray.t_ref * V.xy;
    ray.bend = 0.0;
    ray.t_lo = 0.0;
    ray.reaches_bottom = true;
    return ray;
}

#ifdef RK_SILHOUETTES
// The ray with the bend of a curved reference surface, and where it leaves the volume:
// D = V.z² − 4·q·s >= 0 reaches the bottom at τ = 2s/(V.z + √D), else the top at τ = V.z/q.
RkRay rk_make_bent_ray(vec2 uv_mesh, vec3 V, float s, float ref_factor, float bend) {
    RkRay ray = rk_make_ray(uv_mesh, V, s, ref_factor);
    ray.bend = bend;
    float disc = V.z * V.z - 4.0 * bend * s;
    ray.reaches_bottom = disc >= 0.0;
    ray.t_lo = ray.reaches_bottom ? ray.t_max - 2.0 * s / (V.z + sqrt(disc))
                                  : ray.t_max - V.z / bend;
    return ray;
}

// The bent ray's height above the reference surface at t.
float rk_ray_height(RkRay ray, float t) {
    float tau = ray.t_max - t;
    return t * ray.V.z + ray.bend * (tau * tau);
}

// The largest t at which the bent ray comes down to the height s·m (s·m/V.z on the straight
// ray); −3e38 where it turns above that height and never comes down to it.
float rk_plane_crossing(RkRay ray, float m) {
    if (ray.bend == 0.0) {
        return ray.s * m / ray.V.z;
    }
    float depth = ray.s - ray.s * m;
    float disc = ray.V.z * ray.V.z - 4.0 * ray.bend * depth;
    if (disc < 0.0) {
        return -3.0e38;
    }
    return ray.t_max - 2.0 * depth / (ray.V.z + sqrt(disc));
}
#endif

RkHit rk_hit(float t, int iterations, bool converged) {
    RkHit hit;
    hit.t = t;
    hit.iterations = iterations;
    hit.converged = converged;
    hit.missed = false;
    return hit;
}

#ifdef RK_SILHOUETTES
// A ray that left the relief volume without meeting the surface (t: where it left).
RkHit rk_miss(float t, int iterations) {
    RkHit hit = rk_hit(t, iterations, false);
    hit.missed = true;
    return hit;
}
#endif

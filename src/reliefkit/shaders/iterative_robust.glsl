// `iterative_robust`: the paper's update (formulas (4)–(5)) made safe and cheap, reliefkit's own
// method (reliefkit.methods.iterative_robust, mirrored step for step):
//  1. a ray that crosses at most 2·budget texels takes Kaneko's step from its middle (one fetch);
//     once the rest of a ray (from the cone's boundary to the bottom) spans at most 2·min(budget,
//     1) texels, it stops where the tangent of the last patch meets it, within min(budget, 1) of
//     both ends (6. spends the part of a budget over a texel);
//  2. otherwise it starts at the top of the relief volume (H = 1): the first crossing met is the
//     visible one; the volume ends at the map's floor (u_relief_floor, one 16-bit code below its
//     lowest height), where every ray is under the surface: 1.'s spans and 4.'s landings end there
//     (a bent ray's volume, silhouettes on a curved surface, reaches 0);
//  3. every step is the paper's update P += γ·d·w, H += γ·d·V.z; the narrowest of the quad's four
//     conservative cones (each texel's own: no relief inside it) gives γ_c = c/(c·V.z + s·sin θ),
//     the step to the cone's boundary (Kaneko's 1/V.z where the cone is wide), or, where longer,
//     the step to where the ray leaves the own cone of the corner it heads for;
//  4. each fetch reads the texel quad of the cell the point lies in (height and cone at the
//     point, bilinear, and the cell's patch): a step lands just before the ray leaves the cell
//     that holds the cone's boundary, so the part past the cone is solved exactly by the
//     patch's quadratic, and a root there is the hit; the solve goes on past the point to where
//     the ray leaves its cell, so a cone boundary inside the point's own cell frees the ray to
//     the cell's far side;
//  5. where the cone step spans 2·budget texels, or the gap is within 2·budget texels and no
//     check has failed since the cone was last that wide, a step that would leave the cell is
//     `overrelax` cone steps instead (at most 2·budget texels past the cone, at least budget),
//     verified by the landing's cone (c_n·(g_n + u) > u·r) or the own cone of its cell's corner
//     behind it (holding both ends of the part), or taken back to the cone step's landing (4.,
//     6.), keeping what the failed landing frees ahead of it (its cone step, its cell where no
//     root lies in it) for the walk to jump (at budgets up to a texel); no longer step in a cone
//     where nothing rises anywhere; landing
//     under the surface, the crossing is the root of the landing's cell where the ray enters it
//     above the surface, else the secant point of the step (kept within min(budget, 1) of both
//     ends where the part spans at most twice that);
//  6. with a budget over a texel, the landing of 4 moves on by budget − 1 texels (to the far side
//     of the cell that holds that point), the cells it passes taken as empty; a longer step is
//     taken only past it, and a failed one goes back to it.
// One loop pass per fetch, as the CPU kernel counts them. A fetch is one texel quad of the map,
// uploaded packed (R32UI: the 16-bit height in the low half of each texel, the 16-bit encoded
// cone in the high half): one textureGather where reliefkit's runtime has GL_ARB_texture_gather
// (RK_GATHER_PACKED), else four texelFetch (the exports: WebGL 2, GLSL, and through SPIR-V,
// whose HLSL has no gather of an integer texture).
#include "include/ray.glsl"
// two safeguarded Newton steps after a cell's closed-form root (six by default): its hits were
// the same to the bit on 36864 rays of six materials at 30°, 60° and 85°, and the 960×540 frame
// 2.5 % faster against pom (medians of six alternations: 1.265× against 1.295×, llvmpipe)
#ifndef RK_POLISH_STEPS
#define RK_POLISH_STEPS 2
#endif
#include "include/cells.glsl"

uniform highp usampler2D rk_cone_map;  // highp: ES has no default precision for it
// the bottom of the relief volume (2.): one 16-bit code below the map's lowest height (set from
// the map: reliefkit.methods.iterative_robust.relief_floor; 0, the default, is always safe)
uniform float u_relief_floor;

// how far past a cell boundary (texels along the ray) a point is taken to be in the next cell
const float RK_NUDGE_TEXELS = 1e-3;

// The texel quad of the cell whose lower texels are (ci, cj) (float cell indices, as the loop
// keeps them) — the raw 16-bit codes of the heights in .xyzw, of the encoded cones in the second
// vec4 — in textureGather's order: x = (i1, j0), y = (i1, j1), z = (i0, j1), w = (i0, j0).
void rk_cone_quad(float ci, float cj, ivec2 size, vec2 inv_size, bool wrap, out vec4 hs,
                  out vec4 cs) {
    RK_COUNT_FETCH;  // one texel quad
#ifdef RK_GATHER_PACKED
    uvec4 q = textureGather(rk_cone_map, vec2(cj + 1.0, ci + 1.0) * inv_size);
#else
    int i0 = rk_texel_index(int(ci), size.y, wrap);
    int j0 = rk_texel_index(int(cj), size.x, wrap);
    int i1 = wrap ? (i0 + 1 == size.y ? 0 : i0 + 1) : clamp(int(ci) + 1, 0, size.y - 1);
    int j1 = wrap ? (j0 + 1 == size.x ? 0 : j0 + 1) : clamp(int(cj) + 1, 0, size.x - 1);
    uvec4 q = uvec4(texelFetch(rk_cone_map, ivec2(j0, i1), 0).r,
                    texelFetch(rk_cone_map, ivec2(j1, i1), 0).r,
                    texelFetch(rk_cone_map, ivec2(j1, i0), 0).r,
                    texelFetch(rk_cone_map, ivec2(j0, i0), 0).r);
#endif
    // through int: 16-bit codes convert exactly, and a SIMD CPU converts signed ints in one
    // instruction (unsigned in several)
    hs = vec4(ivec4(q & 0xFFFFu));
    cs = vec4(ivec4(q >> 16u));
}

// The corner of a quad at its upper texel along i (upper_i: i1, else i0) and along j, by selects.
float rk_quad_corner(vec4 v, bool upper_i, bool upper_j) {
    vec2 row = upper_i ? v.xy : v.wz;  // (j0, j1) of row i1, else of row i0
    return upper_j ? row.y : row.x;
}

// The bilinear value of a quad at the point (px, py) of its cell (the CPU's bilinear_rg).
float rk_quad_bilinear(vec4 v, float px, float py) {
    float top = v.w + (v.z - v.w) * px;
    return top + (v.x + (v.y - v.x) * px - top) * py;
}

// One axis of the cells, in float arithmetic: x(t) = t·rate + base is the shifted texel
// coordinate (u·n − 0.5) of the ray's point, its cell floor(x), on a clamped field clamped to
// [lo, hi] = [−1, n − 1], where those cells reach to infinity; the ray, going down, leaves cell c
// at t = c·k + exit_at and enters it at t = c·k + entry_at (k = 1/(n·V), rk_cell_exit's
// boundaries), on a clamped field never (∓3e38) from the cell `never_exit` (`never_entry`). A
// tiling field (`wrap`) has no such cells: where the program is built for its field (RK_WRAP),
// those tests fold away.
struct RkAxis {
    bool wrap;
    float rate;
    float base;
    float lo;
    float hi;
    float k;
    float exit_at;
    float entry_at;
    float never_exit;
    float never_entry;
};

RkAxis rk_axis(float p0, float velocity, int n, bool wrap, float t_max) {
    int step = rk_axis_step(velocity, n, t_max);
    float fn = float(n);
    RkAxis axis;
    axis.wrap = wrap;
    axis.rate = velocity * fn;
    axis.base = p0 * fn - 0.5;
    axis.lo = -1.0;
    axis.hi = fn - 1.0;
    float k = step != 0 ? 1.0 / (fn * velocity) : 0.0;
    float o = p0 * fn * k;
    axis.k = k;
    axis.exit_at = step == 0 ? -3.0e38 : (step > 0 ? 1.5 : 0.5) * k - o;
    axis.entry_at = step == 0 ? 3.0e38 : (step > 0 ? 0.5 : 1.5) * k - o;
    // a cell no float reaches where nothing is never (no motion: k = 0)
    axis.never_exit = step == 0 ? 0.5 : (step > 0 ? fn - 1.0 : -1.0);
    axis.never_entry = step == 0 ? 0.5 : (step > 0 ? -1.0 : fn - 1.0);
    return axis;
}

float rk_axis_clamp(RkAxis axis, float c) {
    return axis.wrap ? c : clamp(c, axis.lo, axis.hi);
}

float rk_axis_cell(RkAxis axis, float t) {
    return rk_axis_clamp(axis, floor(t * axis.rate + axis.base));
}

float rk_axis_exit(RkAxis axis, float c) {
    return (!axis.wrap && c == axis.never_exit) ? -3.0e38 : c * axis.k + axis.exit_at;
}

float rk_axis_entry(RkAxis axis, float c) {
    return (!axis.wrap && c == axis.never_entry) ? 3.0e38 : c * axis.k + axis.entry_at;
}

// The bilinear height at uv p (one quad read): rule 1's single fetch.
float rk_cone_map_height(vec2 p, ivec2 size, bool wrap) {
    vec2 x = p * vec2(size) - 0.5;
    vec2 cell = floor(x);
    if (!wrap) {
        cell = clamp(cell, vec2(-1.0), vec2(size) - 1.0);
    }
    vec4 hs;
    vec4 cs;
    rk_cone_quad(cell.y, cell.x, size, 1.0 / vec2(size), wrap, hs, cs);
    return rk_quad_bilinear(hs, x.x - cell.x, x.y - cell.y) * (1.0 / 65535.0);
}

RkHit rk_iterative_robust(RkRay ray, float budget, float overrelax, int max_steps,
                          bool silhouettes) {
    int before = rk_fetches;
#ifdef RK_SILHOUETTES
    if (!silhouettes) {  // the straight ray: every bent formula below is then the flat one
        ray.bend = 0.0;
        ray.t_lo = 0.0;
        ray.reaches_bottom = true;
    }
#endif
    float s = ray.s;
    float a = ray.V.z;
    float b = s * length(ray.V.xy);  // s·sin θ
    float t_max = ray.t_max;
    float r = b / a;  // uv travel per unit of ray height H
    float inv_t_max = 1.0 / t_max;
    ivec2 size = textureSize(rk_cone_map, 0);
    vec2 fsize = vec2(size);
    vec2 inv_size = 1.0 / fsize;
    bool wrap = RK_FIELD_WRAPS;
    float per_t = length(ray.V.xy * fsize);  // texels per unit t
#ifdef RK_SILHOUETTES
    float lift = ray.bend * t_max * t_max / s;  // Z(H) = H + lift·(1 − H)²
    // the straight ray's volume ends at the map's floor, a bent ray's reaches 0 (2.)
    bool straight = ray.bend == 0.0;
    float ray_floor = straight ? u_relief_floor : 0.0;
    float t_end = straight ? s * u_relief_floor / a : ray.t_lo;
    bool bottom = straight || ray.reaches_bottom;
    if ((t_max - t_end) * per_t <= 2.0 * budget) {
        float h = rk_cone_map_height(ray.p0 + 0.5 * (t_end + t_max) * ray.V.xy, size, wrap);
        float t_h = rk_plane_crossing(ray, h);
        if (t_h < t_end) {
            return rk_miss(t_end, rk_fetches - before);
        }
        return rk_hit(min(t_h, t_max), rk_fetches - before, true);
    }
    bool missed = false;
#else
    float t_end = s * u_relief_floor / a;  // the map's floor (2.)
    if ((t_max - t_end) * per_t <= 2.0 * budget) {
        float h = rk_cone_map_height(ray.p0 + 0.5 * (t_end + t_max) * ray.V.xy, size, wrap);
        return rk_hit(s * h / a, rk_fetches - before, true);
    }
#endif
    // the cells along each axis (rk_axis)
    RkAxis ax = rk_axis(ray.p0.x, ray.V.x, size.x, wrap, t_max);
    RkAxis ay = rk_axis(ray.p0.y, ray.V.y, size.y, wrap, t_max);
    // 3.: the corner of each cell the ray heads for (ahead_i, ahead_j: whether it is the cell's
    // upper texel along i, along j; its offset in the cell; the cells where it lies on a clamped
    // field), and the ray's uv travel per unit of H down (|m| = r)
    bool ahead_j = ray.V.x < 0.0;
    bool ahead_i = ray.V.y < 0.0;
    float kj = ahead_j ? 1.0 : 0.0;
    float ki = ahead_i ? 1.0 : 0.0;
    vec2 corner_lo = vec2(-kj, -ki);
    vec2 corner_hi = fsize - 1.0 - vec2(kj, ki);
    // 5.: the corner across the cell from it, the one the ray comes from
    vec2 behind_lo = vec2(kj, ki) - 1.0;
    vec2 behind_hi = fsize - 2.0 + vec2(kj, ki);
    vec2 m = t_max * ray.V.xy;
    float s16 = s * (1.0 / 65535.0);  // s per 16-bit height code
    float c2_rate = s16 * ax.rate * ay.rate;
    float t_texel = 1.0 / per_t;  // t per texel along the ray
    float h_texel = t_texel * inv_t_max;  // H per texel
    float nudge = RK_NUDGE_TEXELS * t_texel;
    float reach_h = 2.0 * budget * h_texel;  // the most a step goes past its cone: 2·budget
    float floor_h = budget * h_texel;  // the shortest longer step: budget texels along the ray
    float skip_t = max(budget - 1.0, 0.0) * t_texel;  // 6.: the cells a landing passes
    // 1.: the rest's share of the budget (6. spends the part over a texel), and the longest rest
    // of a ray that needs no fetch
    float rest_budget = min(budget, 1.0);
    float rest_t = 2.0 * rest_budget * t_texel;
    // the uniforms the loop needs, read before it (the loop counts max_steps down, and the longer
    // step's factor is taken at least 1, the parameter's minimum): a SIMD CPU's shader reads a
    // uniform inside divergent control flow lane by lane, every step (on llvmpipe, reading them
    // here made the bricks frame at 70° 0.953× as long)
    float over = max(overrelax, 1.0);
    float t_b = t_max;     // the point fetched next
    float t_a = t_max;     // the ray is free of crossings on [t_a, t_max]
    float t_exit = t_max;  // the landing after a cone step (4., 6.), and the way back (5.)
    float t_p = t_max;     // the last point fetched above the surface, and its gap
    float g_p = 0.0;
    bool longer = false;   // the landing is a longer step's (5.)
    bool creeping = false; // a longer step failed its check since the cone was last wide
    float kept_lo = 3.0e38;   // a stretch [kept_lo, kept_hi] free of crossings that a landing
    float kept_hi = -3.0e38;  // whose check failed freed (5.)
    bool done = false;
    bool rest = false;     // the hit is estimated on the rest of the ray (1.)
    bool secant = false;   // the hit is the secant point of the step (else a root of the patch)
    bool from_star = false;  // the root's piece starts at the patch's extremum (else at lo)
    bool to_star = false;    // ... and ends there (else at the point t_hi)
    float t = t_max;
    float d = 0.0;
    float lo = 0.0;
    vec3 poly = vec3(0.0);
    float t_hi = t_max;
    for (int left = max_steps; left > 0; --left) {
        float x = t_b * ax.rate + ax.base;
        float y = t_b * ay.rate + ay.base;
        float cj = rk_axis_clamp(ax, floor(x));
        float ci = rk_axis_clamp(ay, floor(y));
        vec4 hs;
        vec4 cs;
        rk_cone_quad(ci, cj, size, inv_size, wrap, hs, cs);
        // the point's place in its cell, and the bilinear height there
        float px = x - cj;
        float py = y - ci;
        float h = rk_quad_bilinear(hs, px, py) * (1.0 / 65535.0);
        // the cone at the point: the narrowest of its cell's corners (the apex at the
        // interpolated surface), and the own cone of the corner ahead (3.)
        float c = min(min(cs.x, cs.y), min(cs.z, cs.w)) * (1.0 / 65535.0);
        float ray_h = t_b * inv_t_max;
        bool at_end = t_b <= t_end;  // the ray is where it leaves the volume
#ifdef RK_SILHOUETTES
        d = (at_end && bottom) ? h - ray_floor
                               : h - (ray_h + lift * ((1.0 - ray_h) * (1.0 - ray_h)));
#else
        d = h - (at_end ? u_relief_floor : ray_h);
#endif
        t = t_b;
        float gap = -d;
        float drop_c;  // 3. the conservative cone step (its drop in H)
#ifdef RK_SILHOUETTES
        if (lift < 0.0) {
            float slope = (1.0 - 2.0 * lift * (1.0 - ray_h)) * c * a + b * (1.0 - c);
            drop_c = 2.0 * c * gap * a
                     / (slope + sqrt(slope * slope - 4.0 * lift * gap * (c * a) * (c * a)));
        } else {
            drop_c = c * gap * a / (c * a + b * (1.0 - c));
        }
#else
        drop_c = c * gap * a / (c * a + b * (1.0 - c));
#endif
        // ... or, where longer, the step in the own cone of the cell's corner ahead (flat or
        // convex: the bent ray lies above the straight one from the point): the drop at which
        // |w − δ·m|² = c_k²·(g_k − δ)², a quadratic in δ scaled by (1 − G_k)²
        float g_k = rk_quad_corner(cs, ahead_i, ahead_j) * (1.0 / 65535.0);
        float gap_k = gap + h - rk_quad_corner(hs, ahead_i, ahead_j) * (1.0 / 65535.0);
        vec2 w_k = vec2(px - kj, py - ki) * inv_size;  // the point's offset from the corner
        float k2 = (1.0 - g_k) * (1.0 - g_k);
        float gg = g_k * g_k;
        float qc = k2 * dot(w_k, w_k) - gg * gap_k * gap_k;
        float qa = k2 * (r * r) - gg;
        float qb = 2.0 * (gg * gap_k - k2 * dot(w_k, m));
        float root = sqrt(max(qb * qb - 4.0 * qa * qc, 0.0));
        // the smaller positive root, in the form that does not cancel (qb < 0 only where qa > 0)
        float num = qb >= 0.0 ? -2.0 * qc : root - qb;
        float den = qb >= 0.0 ? qb + root : 2.0 * qa;
        bool corner = gap_k > 0.0 && qc < 0.0 && den > 0.0
                      && (wrap || (all(greaterThanEqual(vec2(cj, ci), corner_lo))
                                   && all(lessThanEqual(vec2(cj, ci), corner_hi))));
#ifdef RK_SILHOUETTES
        corner = corner && lift >= 0.0;
#endif
        float drop_k = corner ? min(num / den, gap_k) : 0.0;
        float c_step = drop_k > drop_c ? g_k : c;  // the cone the step is taken in
        drop_c = max(drop_c, drop_k);
        bool covered = longer && d < 0.0;
        // 5. above the surface after a longer step: covered back to t_a by the landing's cone,
        // or by the own cone of the cell's corner behind it (the one the ray comes from: a
        // segment whose two ends lie in a cone lies in it), or the check failed (back to the
        // cone step's landing, below); straight-line code, no branch to mask
        float u = (t_a - t_b) * inv_t_max;
#ifdef RK_SILHOUETTES
        float rise = 1.0 - 2.0 * lift * (1.0 - ray_h) + min(lift, 0.0) * u;
#else
        float rise = 1.0;
#endif
        bool own_covers = c * (u * rise - d) > u * r * (1.0 - c);
        float g_b = rk_quad_corner(cs, !ahead_i, !ahead_j) * (1.0 / 65535.0);
        float gap_b = h - rk_quad_corner(hs, !ahead_i, !ahead_j) * (1.0 / 65535.0) - d;
        vec2 w_b = vec2(px - (1.0 - kj), py - (1.0 - ki)) * inv_size;
        vec2 w_a = w_b + u * m;
        float k_b = (1.0 - g_b) * (1.0 - g_b);
        float gg_b = g_b * g_b;
        bool behind_covers = gap_b > 0.0 && k_b * dot(w_b, w_b) < gg_b * gap_b * gap_b
                             && k_b * dot(w_a, w_a) < gg_b * (gap_b + u) * (gap_b + u)
                             && (wrap || (all(greaterThanEqual(vec2(cj, ci), behind_lo))
                                          && all(lessThanEqual(vec2(cj, ci), behind_hi))));
#ifdef RK_SILHOUETTES
        behind_covers = behind_covers && lift == 0.0;
#endif
        bool failed = covered && !own_covers && !behind_covers;
        covered = covered && !failed;
        // 4. the landing's cell, exactly, on to where the ray leaves it (the quad is in hand, so
        // the part ahead of the point is solved too): from the point where its cone covered the
        // step behind it (5.), else from t_a where the cell holds it, else (after a longer step
        // that landed under the surface, or a landing that passed cells, 6.) from where the ray
        // enters the cell; s·h − H on the patch is c0 + c1·τ + c2·τ², τ = t − t_hi
        float entry = min(rk_axis_entry(ax, cj), rk_axis_entry(ay, ci));
        t_hi = covered ? t_b : (entry < t_a - nudge ? entry : t_a);
        float t_free = max(max(rk_axis_exit(ax, cj), rk_axis_exit(ay, ci)), t_end);
        float qx = px + (t_hi - t_b) * ax.rate;
        float qy = py + (t_hi - t_b) * ay.rate;
        float ka = hs.z - hs.w;
        float kb = hs.x - hs.w;
        float kc = hs.w - hs.z - hs.x + hs.y;
        float c0 = s16 * (hs.w + ka * qx + kb * qy + kc * qx * qy) - t_hi * a;
        float c1 = s16 * (ka * ax.rate + kb * ay.rate + kc * (qx * ay.rate + qy * ax.rate)) - a;
        float c2 = c2_rate * kc;
#ifdef RK_SILHOUETTES
        float big_t = t_max - t_hi;
        c0 -= ray.bend * big_t * big_t;
        c1 += 2.0 * ray.bend * big_t;
        c2 -= ray.bend;
#endif
        poly = vec3(c0, c1, c2);
        lo = t_free - t_hi;
        // the largest root on [lo, 0], split at the extremum τ* = −c1/(2·c2) where it lies
        // inside (the upper piece first), without dividing: τ* is in (lo, 0) where c1·w > 0 and
        // (−c1 − w·lo)·w > 0 (w = 2·c2), and f(τ*) = c0 − c1²/(2w) ≥ 0 where
        // (c0·w·2 − c1²)·w ≥ 0
        float w = 2.0 * c2;
        bool inside = c1 * w > 0.0 && (-c1 - w * lo) * w > 0.0;
        bool top = (2.0 * c0 * w - c1 * c1) * w >= 0.0;
        bool upper = c0 < 0.0 && inside && top;
        bool lower = c0 < 0.0 && !upper && rk_poly(c0, c1, c2, lo) >= 0.0;
        bool found = c0 >= 0.0 || upper || lower;
        if (failed) {
            // 5. the check failed: back to the cone step's landing; what the landing frees ahead
            // of it (its cone step, its cell where no root lies in it) is kept, for a cone step
            // of the walk that reaches it to go on to its far end (not where landings pass
            // cells, 6.)
            bool keep = skip_t == 0.0;
            kept_lo = keep ? min(t_b - drop_c * t_max, found ? t_b : t_free) : kept_lo;
            kept_hi = keep ? (found ? t_b : t_hi) : kept_hi;
            t_b = t_exit;
            longer = false;
            creeping = true;
            continue;
        }
        if (found) {
            // the hit, solved after the loop: the piece's root, or where the ray is under
            // already at a cell entry below t_a (the crossing then lies in the step's uncovered
            // part, at most 2·budget texels) the secant point of the step
            secant = !covered && t_hi < t_a && c0 >= 0.0;
            from_star = upper;
            to_star = lower && inside;
            done = true;
            break;
        }
#ifdef RK_SILHOUETTES
        if (at_end) {
            missed = true;  // where the ray leaves the volume through its top
            break;
        }
#endif
        t_p = t_b;
        g_p = gap;
        // the paper's update with the cone's gain, formula (5); where the cone's boundary lies
        // in the point's own cell, the cell's solve reaches further
        t_a = min(t_b - drop_c * t_max, t_free);
        t_a = (kept_lo < t_a && t_a <= kept_hi) ? kept_lo : t_a;  // 5.: a failed check's stretch
        // 1. again: the rest of the ray, where the crossing is, spans at most two texels (two
        // budgets below one): no further fetch (the hit estimated after the loop)
#ifdef RK_SILHOUETTES
        rest = bottom && t_a - t_end <= rest_t;
#else
        rest = t_a - t_end <= rest_t;
#endif
        if (rest) {
            done = true;
            break;
        }
        // 4. the landing: the far side of the cell that holds the cone's boundary (6.: with a
        // budget over a texel, the point budget − 1 texels past it, the cells between taken as
        // empty); where that is the end of the volume, the patch there holds the rest
        float t_land = t_a - skip_t - nudge;
        if (t_land <= t_end) {
            t_a = max(t_a, t_end);
            t_b = t_end;
            longer = false;
            continue;
        }
        float cell_exit = max(rk_axis_exit(ax, rk_axis_cell(ax, t_land)),
                              rk_axis_exit(ay, rk_axis_cell(ay, t_land)));
        if (cell_exit <= t_end) {
            t_b = t_end;
            longer = false;
            continue;
        }
        t_exit = cell_exit + 0.5 * nudge;
        // 5. a longer step where the cone is wide or the surface near
        bool wide = drop_c >= reach_h;
        creeping = creeping && !wide;
        bool near = gap <= reach_h;
        float drop = max(min(over * drop_c, drop_c + reach_h), drop_c + floor_h);
        float t_long = t_p - drop * t_max;
        longer = c_step < 1.0 && t_long < t_exit && (wide || (near && !creeping));
        t_b = longer ? max(t_long, t_end) : t_exit;
    }
    if (rest) {
        // where the tangent of the last patch at its cell's exit (τ = lo) meets the ray, kept
        // within the rest's share of the budget of both ends of the rest (its middle where the
        // tangent does not come down to the ray)
        float f1 = poly.y + 2.0 * poly.z * lo;
        float f0 = rk_poly(poly.x, poly.y, poly.z, lo);
        t = f1 < 0.0 ? t_hi + lo - f0 / f1 : 0.5 * (t_a + t_end);
        t = min(max(t, t_a - rest_budget * t_texel), t_end + rest_budget * t_texel);
    } else if (done) {
        if (secant) {
            // kept within min(budget, 1) texels of both ends of the step's uncovered part
            // [t_hi, t_a] where it spans at most twice that (always, at budgets up to a
            // texel), else within the part
            float half_part = rest_budget * t_texel;
            half_part = t_a - t_hi > 2.0 * half_part ? t_a - t_hi : half_part;
            t = clamp(t_b + (t_p - t_b) * d / (d + g_p), max(t_hi, t_a - half_part),
                      min(t_a, t_hi + half_part));
        } else if (poly.x >= 0.0) {
            t = t_hi;
        } else {
            float star = -poly.y / (2.0 * poly.z);
            t = t_hi + rk_root_in(from_star ? star : lo, to_star ? star : 0.0, poly.x, poly.y,
                                  poly.z);
        }
    }
#ifdef RK_SILHOUETTES
    if (missed) {
        return rk_miss(t_end, rk_fetches - before);
    }
    return rk_hit(clamp(t, t_end, t_max), rk_fetches - before, done);
#else
    return rk_hit(clamp(t, t_end, t_max), rk_fetches - before, done);
#endif
}

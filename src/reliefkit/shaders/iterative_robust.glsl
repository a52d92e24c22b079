// `iterative_robust`: the paper's update (formulas (4)–(5)) made safe and cheap, reliefkit's own
// method (reliefkit.methods.iterative_robust, mirrored step for step):
//  1. a ray that crosses at most 2·budget texels takes Kaneko's step from its middle (one fetch);
//  2. otherwise it starts at the top of the relief volume (H = 1): the first crossing met is the
//     visible one;
//  3. every step is the paper's update P += γ·d·w, H += γ·d·V.z; the conservative cone read with
//     the height (no relief inside it) gives γ_c = c/(c·V.z + s·sin θ), the step to the cone's
//     boundary (Kaneko's 1/V.z where the cone is wide);
//  4. the step taken is `overrelax` cone steps, and at least `budget` texels along the ray; the
//     part past the cone's boundary is covered by the landing point's cone when
//     c_n·(g_n + u) > u·r, else solved exactly cell by cell (up to max(RK_SOLVE_CELLS,
//     ceil(2·budget)) cells) or the ray goes back to the boundary and takes a plain cone step;
//     the solve is deferred: the part is kept (a run of them joined while it spans at most
//     RK_MERGE_TEXELS texels) and the descent goes on from the landing; the kept part is
//     solved at the next covered landing, when a part would not join it, and at the end; a
//     part is kept without its lowest stretch, which the landing point's cone still covers;
//  5. once under the surface, the secant gain in the bracket (regula falsi, Illinois rule) until
//     the bracket spans 2·budget texels or the last correction was under budget/2 texels.
// rk_cone_map: RG, R = height, G = g = c/(1 + c) of the conservative cone ratio c (1: no relief
// rises anywhere), 16-bit unorm, G rounded down; (h, g) is one read, one fetch. The gain is
// written in g, so c is never decoded: γ_c·V.z = g/(g·V.z + s·sin θ·(1 − g)). The exact cell
// solve reads the same heights (R), one patch read per cell (texelFetch, or textureGather
// where RK_GATHER is defined).
// silhouettes (reliefkit.methods.iterative_robust, "Silhouettes"): gaps against the bent height
// Z = H + λ·(1 − H)², λ = q·t_max²/s; on a concave surface (λ < 0) the cone step is the drop at
// which the faster-falling bent ray meets the cone; a step's check takes a line under the bent
// ray (tangent or chord); the cell solve takes the bend (rk_solve_cell); a step below t_lo stops
// there: the bottom of the volume is under the surface, leaving through the top a miss.
#define RK_CELL_TEXTURE rk_cone_map
// no Newton step after the cell's closed-form root (cancellation-free): one moved the hits by
// at most 2.6e-5 texel, on 0.04 % of the rays at most (docs/results.md), and its code ran for
// every SIMD group that solved a part
#define RK_POLISH_STEPS 0
// the conservative cone map has level 0 only (its mips would average cones, which is not
// conservative): read it there, whatever the sampler's mips; on llvmpipe a textureLod also skips
// textureGrad's level computation in every step (docs/results.md)
#define RK_CONE_LEVEL0
#include "include/ray.glsl"
#include "include/conemap.glsl"
#include "include/cells.glsl"

const int RK_SOLVE_CELLS = 2;
// kept parts are joined while the joined part spans at most this many texels along the ray
// (the CPU kernel's MERGE_TEXELS)
const float RK_MERGE_TEXELS = 8.0;

// the largest root on [t_lo, t_hi], solving each cell the segment crosses (one fetch each); the
// walk only finds the cell and its monotone piece, and the root is polished once after it (a
// SIMD group then carries the polish once, not in every cell)
bool rk_solve_segment(RkRay ray, float t_hi, float t_lo, int max_cells, out float t) {
    bool wrap = u_wrap != 0;
    ivec2 size = textureSize(RK_CELL_TEXTURE, 0);
    int sx = rk_axis_step(ray.V.x, size.x, ray.t_max);
    int sy = rk_axis_step(ray.V.y, size.y, ray.t_max);
    // the cell at t_hi without rk_locate's correction: next to a boundary a cell's patch is
    // extended by a rounding error, or the walk solves an empty part of the neighbour first
    int cj = rk_cell_at(t_hi, size.x, wrap, ray.p0.x, ray.V.x);
    int ci = rk_cell_at(t_hi, size.y, wrap, ray.p0.y, ray.V.y);
    t = t_hi;
    bool found = false;
    vec3 poly = vec3(0.0);
    vec2 piece = vec2(0.0);
    for (int cells = 0; cells < max_cells; ++cells) {
        float ex = rk_exit_t(cj, sx, size.x, wrap, ray.p0.x, ray.V.x);
        float ey = rk_exit_t(ci, sy, size.y, wrap, ray.p0.y, ray.V.y);
        float lo = min(max(max(ex, ey), t_lo), t_hi);
        if (rk_cell_piece(ray, wrap, size, ci, cj, lo, t_hi, poly, piece)) {
            found = true;
            break;
        }
        if (lo <= t_lo) {
            t = t_lo;
            return false;
        }
        if (ex >= lo) {
            cj += sx;
        }
        if (ey >= lo) {
            ci += sy;
        }
        t_hi = lo;
        t = t_hi;
    }
    if (found) {
        t = rk_piece_root(poly, piece, t_hi);
    }
    return found;
}

RkHit rk_iterative_robust(RkRay ray, float budget, float overrelax, int max_steps,
                          int refine_steps, float threshold, bool silhouettes) {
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
    vec2 w = s * ray.V.xy;
    float t_max = ray.t_max;
    float inv_a = 1.0 / a;
    float r = b / a;  // uv travel per unit of ray height H
    float per_t = length(ray.V.xy * vec2(textureSize(rk_cone_map, 0)));  // texels per unit t
    float per_h = per_t * t_max;
#ifdef RK_SILHOUETTES
    float lift = ray.bend * t_max * t_max / s;  // Z(H) = H + lift·(1 − H)²
    float t_end = ray.t_lo;
    float h_end = t_end / t_max;
    if ((t_max - t_end) * per_t <= 2.0 * budget) {
        // 1. on the bent ray: where it comes down to the height read at its middle (a miss
        // where it turns above it)
        float h = rk_height_cone(ray.p0 + 0.5 * (t_end + t_max) * ray.V.xy).x;
        float t_h = rk_plane_crossing(ray, h);
        if (t_h < t_end) {
            return rk_miss(t_end, rk_fetches - before);
        }
        return rk_hit(min(t_h, t_max), rk_fetches - before, true);
    }
    bool at_end = false;  // the ray is where it leaves the volume (t_end)
    bool missed = false;
#else
    if (per_h <= 2.0 * budget) {
        // 1. any point of this ray is within budget of the hit; Kaneko's step from its middle
        float h = rk_height_cone(ray.p0 + 0.5 * t_max * ray.V.xy).x;
        return rk_hit(s * h / a, rk_fetches - before, true);
    }
#endif
    float floor_h = budget / per_h;  // the shortest step, budget texels along the ray
    // the longest uncovered part solved exactly, in cells: a forced step's whole length
    int solvable = max(RK_SOLVE_CELLS, int(ceil(2.0 * budget)));
    float solvable_f = float(solvable);
    float reach_h = 2.0 * budget / per_h;  // the most a step goes past its cone: 2·budget texels
    float plain_h = min(floor_h, solvable_f / per_h);  // a plain step's forced part
    int merge_cells = int(ceil(1.4142136 * max(RK_MERGE_TEXELS, solvable_f))) + 3;
    // 2. the top of the relief volume; every pass of the descent makes one fetch
    float ray_h = 1.0;
    vec2 P = ray.p0 + t_max * ray.V.xy;
    float t = t_max;
    float d = -1.0;
    bool done = false;
    bool bracket = false;
    float h_a = 1.0;    // where the last step started (fetched, above the surface)
    float d_a = -1.0;   // its gap
    float top_h = 1.0;  // its cone's boundary: the bracket's upper end, tightened
    bool landed = false;  // the point fetched next is a step's landing (else the top or a
                          // cone's boundary, where on or under the surface is the hit itself)
    bool skip = false;    // step on from the landing unfetched (the kept part solved without
                          // a root)
    bool plain = false;   // after going back to a cone's boundary: one step without overrelax
    vec2 hc = vec2(0.0);
    bool pending = false;  // an uncovered part kept for its exact solve: [pend_lo, pend_hi]
    float pend_hi = 0.0;
    float pend_lo = 0.0;
    // the last uncovered part's lowest stretch, covered by its landing point's cone: up to
    // min(keep_num/keep_den, keep_cover) above pend_lo (in H)
    float keep_num = 0.0;
    float keep_den = 1.0;
    float keep_cover = 0.0;
    float rg = 0.0;       // r·(1 − g): the cone's side of γ_c's denominator, per fetch
    // The exact solve of the kept part sits outside the descent loop: its code is long, and a
    // SIMD group would otherwise carry it through every step. The descent leaves to run it
    // once a run of uncovered parts (and comes back), or it runs after the descent. The
    // fetches are the CPU kernel's, in its order. Only what a later step or the bracket needs
    // is carried from step to step (ray parameters are t_max·H).
    for (int pass = 0; pass < max_steps; ++pass) {
        bool solve = false;
        bool covered = false;  // the descent left at a covered landing, not at a new part
        while (rk_fetches - before < max_steps) {
            if (!skip) {
                hc = rk_height_cone(P);
#ifdef RK_SILHOUETTES
                // the bottom of the volume is under the surface by definition
                d = (at_end && ray.reaches_bottom)
                    ? hc.x : hc.x - (ray_h + lift * ((1.0 - ray_h) * (1.0 - ray_h)));
#else
                d = hc.x - ray_h;
#endif
                t = t_max * ray_h;  // (5) keeps t·V.z = s·H, as in `iterative`
                if (d >= 0.0) {
                    // under after a step: a bracket; on the surface at the top (h = 1) or at a
                    // cone's boundary (the cone is empty): the hit itself
                    bracket = landed;
                    done = !landed;
                    break;
                }
                rg = r - r * hc.y;
                if (landed) {
                    float cover = top_h - ray_h;  // the part the first cone missed
                    // covered backwards by the landing point's cone: c·(g_n + u) > u·r, × (1 − g)
#ifdef RK_SILHOUETTES
                    // the bent ray's rise per unit of H over the part, bounded below by a line
                    float rise = 1.0 - 2.0 * lift * (1.0 - ray_h) + min(lift, 0.0) * cover;
                    if (cover > 0.0 && !(hc.y * (cover * rise - d) > cover * rg)) {
#else
                    if (cover > 0.0 && !(hc.y * (cover - d) > cover * rg)) {
#endif
                        if (cover * per_h <= solvable_f) {
                            // the landing point's cone still covers the part's lower end, up
                            // to u = num/den above the landing (g·(g_n + u·rise) > u·r·(1 − g)):
                            // divided where the part is solved, not in every step
                            keep_num = -d * hc.y;
#ifdef RK_SILHOUETTES
                            keep_den = rg - hc.y * rise;
#else
                            keep_den = rg - hc.y;
#endif
                            keep_cover = cover;
                            if (pending && (pend_hi - t) * per_t > RK_MERGE_TEXELS) {
                                solve = true;  // too far from the kept part: solve it first
                                break;
                            }
                            // kept (joined to the part kept before), and the descent goes on
                            // from the landing as if covered, in this same iteration (one
                            // without a fetch would still cost the whole SIMD group a step)
                            pend_hi = pending ? pend_hi : t_max * top_h;
                            pending = true;
                            pend_lo = t;
                        } else {
                            // too long to solve: back to the cone's boundary (fetched next
                            // pass), then a plain cone step from there
                            ray_h = top_h;
                            P = ray.p0 + (t_max * top_h) * ray.V.xy;
                            landed = false;
                            plain = true;
#ifdef RK_SILHOUETTES
                            at_end = false;
#endif
                            continue;
                        }
                    } else if (pending) {
                        // covered: the run of uncovered parts is over; leave to solve it, then
                        // step on from this landing
                        solve = true;
                        covered = true;
                        break;
                    }
                }
            }
            skip = false;
            // a point known above the surface, with nothing missed above it: the next step
#ifdef RK_SILHOUETTES
            if (at_end) {
                missed = true;  // where the ray leaves the volume through its top
                break;
            }
#endif
            if (-d < threshold) {
                done = true;
                break;
            }
            // 3. the conservative cone step (its drop in H; hc.y = g = c/(1 + c), never
            // decoded): γ_c·V.z·gap = gap·g/(g + r·(1 − g)); 4. the step taken: longer, at least
            // budget texels along the ray; no overrelax where nothing rises anywhere (g = 1):
            // the cone step lands on the highest plane, which the relief may touch
            float drop_c;
#ifdef RK_SILHOUETTES
            if (lift < 0.0) {
                // concave: the bent ray falls faster; the drop at which it meets the cone
                float slope = (1.0 - 2.0 * lift * (1.0 - ray_h)) * hc.y + rg;
                drop_c = -2.0 * hc.y * d
                         / (slope + sqrt(slope * slope + 4.0 * lift * d * hc.y * hc.y));
            } else {
                drop_c = -d * hc.y / (hc.y + rg);
            }
#else
            drop_c = -d * hc.y / (hc.y + rg);
#endif
            // after going back: a plain cone step, forced no further than can be solved
            float drop = plain ? max(drop_c, plain_h)
                               : max(min((hc.y >= 1.0 ? 1.0 : overrelax) * drop_c,
                                         drop_c + reach_h), floor_h);
            plain = false;
            float step = -drop * inv_a;  // γ·d: the paper's update with this gain
            d_a = d;
            h_a = ray_h;
            top_h = ray_h - drop_c;
            P += step * w;          // the paper's update, formula (4)
            ray_h += step * a;      // formula (5)
#ifdef RK_SILHOUETTES
            if (ray_h <= h_end) {
                ray_h = h_end;
                P = ray.p0 + t_end * ray.V.xy;
                at_end = true;
            }
#else
            if (ray_h <= 0.0) {
                ray_h = 0.0;
                P = ray.p0;
            }
#endif
            landed = true;
        }
        bool ended = !solve;  // the descent is over (a hit, a bracket, a miss or no fetches)
        if (pending) {
            // the kept part, before anything the descent found past it: a root there is the hit
            float root;
            float covered_h = keep_den > 0.0 ? min(keep_num / keep_den, keep_cover) : 0.0;
            if (rk_solve_segment(ray, pend_hi, pend_lo + t_max * covered_h, merge_cells, root)) {
                t = root;
                done = true;
                bracket = false;
#ifdef RK_SILHOUETTES
                missed = false;
#endif
                ended = true;
            }
            pending = false;
            if (solve && !ended) {
                // the descent goes on from the landing it left at, unfetched; the part that
                // made it leave (if it was one) is kept next
                pending = !covered;
                pend_hi = t_max * top_h;
                pend_lo = t;
                skip = true;
            }
        }
        if (ended) {
            break;
        }
    }
    float t_a = t_max * h_a;
    float top_a = t_max * top_h;
    if (bracket) {
        // 5. the secant gain inside [t_b, t_a]; the root lies below the cone's boundary
        float t_b = t;
        float d_b = d;
        int side = 0;
        float estimate = t_b + (t_a - t_b) * d_b / (d_b - d_a);
        if (d_b < threshold) {
            estimate = t_b;
            done = true;
        }
        for (int i = 0; i < refine_steps; ++i) {
            if (done || (min(t_a, top_a) - t_b) * per_t <= 2.0 * budget) {
                done = true;
                break;
            }
            float t_s = estimate;
#ifdef RK_SILHOUETTES
            d = rk_height_cone(ray.p0 + t_s * ray.V.xy).x - rk_ray_height(ray, t_s) / s;
#else
            d = rk_height_cone(ray.p0 + t_s * ray.V.xy).x - t_s * a / s;
#endif
            if (abs(d) < threshold) {
                estimate = t_s;
                done = true;
                break;
            }
            if (d >= 0.0) {  // under: the new lower end
                t_b = t_s;
                d_b = d;
                if (side == 1) {
                    d_a *= 0.5;
                }
                side = 1;
            } else {
                t_a = t_s;
                d_a = d;
                top_a = t_s;
                if (side == -1) {
                    d_b *= 0.5;
                }
                side = -1;
            }
            estimate = t_b + (t_a - t_b) * d_b / (d_b - d_a);
            if (abs(estimate - t_s) * per_t <= 0.5 * budget) {
                done = true;
                break;
            }
        }
        t = clamp(estimate, t_b, min(t_a, top_a));
    }
    // one loop step per fetch, as the CPU kernel counts them
#ifdef RK_SILHOUETTES
    if (missed) {
        return rk_miss(t_end, rk_fetches - before);
    }
    return rk_hit(clamp(t, t_end, t_max), rk_fetches - before, done);
#else
    return rk_hit(clamp(t, 0.0, t_max), rk_fetches - before, done);
#endif
}

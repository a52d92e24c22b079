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
//     c_n·(g_n + u) > u·r, else solved exactly cell by cell (up to max(RK_SOLVE_CELLS, ceil(2·budget)) cells) or the
//     ray goes back to the boundary and takes a plain cone step;
//  5. once under the surface, the secant gain in the bracket (regula falsi, Illinois rule) until
//     the bracket spans 2·budget texels or the last correction was under budget/2 texels.
// rk_cone_map: RG, R = height, G = g = c/(1 + c) of the conservative cone ratio c (1: no relief
// rises anywhere), 16-bit unorm, G rounded down; (h, g) is one read, one fetch. The gain is
// written in g, so c is never decoded: γ_c·V.z = g/(g·V.z + s·sin θ·(1 − g)). The exact cell
// solve reads the same heights (R) with texelFetch, one patch read per cell.
#define RK_CELL_TEXTURE rk_cone_map
#include "include/ray.glsl"
#include "include/conemap.glsl"
#include "include/cells.glsl"

const int RK_SOLVE_CELLS = 2;

// the largest root on [t_lo, t_hi], solving each cell the segment crosses (one fetch each)
bool rk_solve_segment(RkRay ray, float t_hi, float t_lo, int max_cells, out float t) {
    bool wrap = u_wrap != 0;
    ivec2 size = textureSize(RK_CELL_TEXTURE, 0);
    int sx = rk_axis_step(ray.V.x, size.x, ray.t_max);
    int sy = rk_axis_step(ray.V.y, size.y, ray.t_max);
    int cj = rk_locate(t_hi, sx, size.x, wrap, ray.p0.x, ray.V.x);
    int ci = rk_locate(t_hi, sy, size.y, wrap, ray.p0.y, ray.V.y);
    t = t_hi;
    for (int cells = 0; cells < max_cells; ++cells) {
        float ex = rk_exit_t(cj, sx, size.x, wrap, ray.p0.x, ray.V.x);
        float ey = rk_exit_t(ci, sy, size.y, wrap, ray.p0.y, ray.V.y);
        float lo = min(max(max(ex, ey), t_lo), t_hi);
        float root;
        if (rk_solve_cell(ray, wrap, size, ci, cj, lo, t_hi, root)) {
            t = root;
            return true;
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
    return false;
}

RkHit rk_iterative_robust(RkRay ray, float budget, float overrelax, int max_steps,
                          int refine_steps, float threshold) {
    int before = rk_fetches;
    float s = ray.s;
    float a = ray.V.z;
    float b = s * length(ray.V.xy);  // s·sin θ
    vec2 w = s * ray.V.xy;
    float t_max = ray.t_max;
    float inv_a = 1.0 / a;
    float r = b / a;  // uv travel per unit of ray height H
    float per_t = length(ray.V.xy * vec2(textureSize(rk_cone_map, 0)));  // texels per unit t
    float per_h = per_t * t_max;
    if (per_h <= 2.0 * budget) {
        // 1. any point of this ray is within budget of the hit; Kaneko's step from its middle
        float h = rk_height_cone(ray.p0 + 0.5 * t_max * ray.V.xy).x;
        return rk_hit(s * h / a, rk_fetches - before, true);
    }
    float floor_h = budget / per_h;  // the shortest step, budget texels along the ray
    // the longest uncovered part solved exactly, in cells: a forced step's whole length
    int solvable = max(RK_SOLVE_CELLS, int(ceil(2.0 * budget)));
    float reach_h = 2.0 * budget / per_h;  // the most a step goes past its cone: 2·budget texels
    // 2. the top of the relief volume; every pass of the descent makes one fetch
    float ray_h = 1.0;
    vec2 P = ray.p0 + t_max * ray.V.xy;
    float t = t_max;
    float d = -1.0;
    bool done = false;
    bool bracket = false;
    float t_a = t_max;
    float d_a = -1.0;
    float top_a = t_max;  // the bracket's upper end, tightened to the last cone's boundary
    float h_a = 1.0;
    vec2 P_a = P;
    float drop_c = 0.0;
    int mode = 0;  // what is fetched next: 0 the top, 1 a step's landing, 2 a cone's boundary,
                   // 3 nothing (the landing's exact solve found no root: step on from it)
    bool plain = false;  // after going back to a cone's boundary: one step without overrelax
    vec2 hc = vec2(0.0);
    // The exact solve of a step's uncovered part sits outside the descent loop, which leaves
    // to run it and comes back: its code is long, and a SIMD group would otherwise carry it
    // through every step. The fetches are the CPU kernel's, in its order.
    for (int pass = 0; pass < max_steps && !done && !bracket; ++pass) {
        bool solve = false;
        while (rk_fetches - before < max_steps) {
            if (mode != 3) {
                hc = rk_height_cone(P);
                d = hc.x - ray_h;
                t = t_max * ray_h;  // (5) keeps t·V.z = s·H, as in `iterative`
                if (d >= 0.0) {
                    // under after a step: a bracket; on the surface at the top (h = 1) or at a
                    // cone's boundary (the cone is empty): the hit itself
                    bracket = mode == 1;
                    done = mode != 1;
                    break;
                }
                if (mode == 1) {
                    float cover = (h_a - drop_c) - ray_h;  // the part the first cone missed
                    // covered backwards by the landing point's cone: c·(g_n + u) > u·r, × (1 − g)
                    if (cover > 0.0 && !(hc.y * (-d + cover) > cover * r * (1.0 - hc.y))) {
                        if (cover * per_h <= float(solvable)) {
                            solve = true;
                            break;
                        }
                        // too long to solve: back to the cone's boundary (fetched next pass),
                        // then a plain cone step from there
                        float back = -drop_c * inv_a;
                        ray_h = h_a + back * a;
                        P = P_a + back * w;
                        mode = 2;
                        plain = true;
                        continue;
                    }
                }
            }
            // a point known above the surface, with nothing missed above it: the next step
            if (-d < threshold) {
                done = true;
                break;
            }
            float gap = -d;
            // 3. the conservative cone step (its drop in H; hc.y = g = c/(1 + c), never
            // decoded), 4. the step taken: longer, at least budget texels along the ray; no
            // overrelax where nothing rises anywhere (g = 1): the cone step lands on the highest
            // plane, which the relief may touch
            drop_c = hc.y * gap * a / (hc.y * a + b * (1.0 - hc.y));
            // after going back: a plain cone step, forced no further than can be solved
            float drop = plain ? max(drop_c, min(floor_h, float(solvable) / per_h))
                               : max(min((hc.y >= 1.0 ? 1.0 : overrelax) * drop_c,
                                         drop_c + reach_h), floor_h);
            plain = false;
            float step = -drop * inv_a;  // γ·d: the paper's update with this gain
            t_a = t;
            d_a = d;
            top_a = t_max * (ray_h - drop_c);
            P_a = P;
            h_a = ray_h;
            P += step * w;          // the paper's update, formula (4)
            ray_h += step * a;      // formula (5)
            if (ray_h <= 0.0) {
                ray_h = 0.0;
                P = ray.p0;
            }
            mode = 1;
        }
        if (!solve) {
            break;
        }
        float root;
        if (rk_solve_segment(ray, top_a, t, solvable + 2, root)) {
            t = root;
            done = true;
        }
        mode = 3;
    }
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
            d = rk_height_cone(ray.p0 + t_s * ray.V.xy).x - t_s * a / s;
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
    return rk_hit(clamp(t, 0.0, t_max), rk_fetches - before, done);
}

// The exact walk (reliefkit.methods._walk.trace_ray, mirrored step for step, in float32):
// in shifted texel coordinates x = u·W − 0.5, y = v·H − 0.5 the height field is one bilinear
// patch per integer cell; along the ray both are linear in t, so inside a cell
// f(t) = s·h(P(t)) − t·V.z is a quadratic. The walk goes down the ray cell by cell, solving each
// cell's quadratic for its largest root (split at the extremum into monotone pieces;
// cancellation-free closed form, then safeguarded Newton steps), and skips empty space with the
// sliding-window min–max pyramid (reliefkit.materials.pyramid; level L is the max over
// (2^(L+1) − 1)² cells, in rk_pyramid): where the ray stays above a window's max it jumps to
// where it leaves the window or comes down to the max, whichever is first (a level up after two
// whole windows in a row, down one when it came down inside the window, down two when the ray
// is already under the window's max). One fetch per pyramid
// read and per patch read (the 4 texels of a cell, read with texelFetch: its exact values).
#include "include/cells.glsl"

uniform highp sampler2DArray rk_pyramid;  // R32F, layer L = level L of the maxima

float rk_window_max(int level, int ci, int cj, bool wrap, ivec2 size) {
    RK_COUNT_FETCH;  // one read of a min–max level
    int i = rk_texel_index(ci, size.y, wrap);
    int j = rk_texel_index(cj, size.x, wrap);
    return texelFetch(rk_pyramid, ivec3(j, i, level), 0).r;
}

// Walk one ray down from t_start (>= t_max: the whole ray, what `exact` does; smaller: a
// point known to lie above the surface, where `iterative_robust` hands over); start_level < 0
// starts at the level whose window first covers the cells left to cross, else there. Returns
// t; `steps` counts every read (pyramid and patch), `finished` whether the walk ended.
float rk_walk(RkRay ray, bool use_pyramid, float t_start, int start_level, out int steps,
              out bool finished) {
    ivec2 size = textureSize(rk_height_map, 0);
    int rows = size.y;
    int cols = size.x;
    bool wrap = RK_FIELD_WRAPS;  // texelFetch ignores the sampler's addressing: index by hand
    float s = ray.s;
    vec3 V = ray.V;
    float t_max = ray.t_max;
    int sx = rk_axis_step(V.x, cols, t_max);
    int sy = rk_axis_step(V.y, rows, t_max);
    int top = use_pyramid ? textureSize(rk_pyramid, 0).z - 1 : 0;
    // a bound the walk cannot reach (each step leaves a cell or changes level), against a hang
    float crossings = t_max * (abs(V.x) * float(cols) + abs(V.y) * float(rows)) + 4.0;
    int limit = int(min(4.0 * float(top + 2) * crossings + 64.0, 1.0e9));
    float t_hi = min(t_max, t_start);
    steps = 0;
    finished = true;
    if (use_pyramid && start_level < 0) {
        // the top level is the global max: the ray is above the surface until it comes down
        steps += 1;
        t_hi = min(t_hi, s * rk_window_max(top, 0, 0, wrap, size) / V.z);
        if (t_hi <= 0.0) {
            return 0.0;
        }
    }
    int cj = rk_locate(t_hi, sx, cols, wrap, ray.p0.x, V.x);
    int ci = rk_locate(t_hi, sy, rows, wrap, ray.p0.y, V.y);
    // after that first read the top level tells nothing new: climb to top − 1 at most
    int highest = max(top - 1, 0);
    int level;
    if (start_level < 0) {
        // a window wider than the rest of the ray can only be higher: start at the level whose
        // radius first covers the cells left to cross
        float left = t_hi * max(abs(V.x) * float(cols), abs(V.y) * float(rows));
        level = 0;
        while (level < highest && float((1 << level) - 1) < left) {
            level += 1;
        }
    } else {
        level = min(start_level, highest);
    }
    int skipped = 0;  // whole windows skipped in a row at this level
    while (steps < limit) {
        steps += 1;
        if (level > 0) {
            float plane = s * rk_window_max(level, ci, cj, wrap, size) / V.z;
            int r = (1 << level) - 1;
            float leave = max(max(
                rk_exit_t(rk_clamp_cell(cj + r * sx, cols, wrap), sx, cols, wrap, ray.p0.x, V.x),
                rk_exit_t(rk_clamp_cell(ci + r * sy, rows, wrap), sy, rows, wrap, ray.p0.y, V.y)),
                0.0);
            float t_new = max(leave, plane);
            if (t_new < t_hi) {
                if (t_new <= 0.0) {
                    // above the surface on (0, t_hi]; f(0) = s·h(P0) >= 0: P0 is the hit
                    return 0.0;
                }
                t_hi = t_new;
                cj = rk_locate(t_hi, sx, cols, wrap, ray.p0.x, V.x);
                ci = rk_locate(t_hi, sy, rows, wrap, ray.p0.y, V.y);
                if (leave < plane) {
                    // it came down to this window's max inside the window: look closer
                    skipped = 0;
                    level -= 1;
                } else {
                    // climb after two whole windows in a row
                    skipped += 1;
                    if (skipped == 2) {
                        skipped = 0;
                        level = min(level + 1, highest);
                    }
                }
            } else {
                // the ray is already under this window's max: two levels down where they exist
                skipped = 0;
                level = level >= 3 ? level - 2 : level - 1;
            }
            continue;
        }
        float ex = rk_exit_t(cj, sx, cols, wrap, ray.p0.x, V.x);
        float ey = rk_exit_t(ci, sy, rows, wrap, ray.p0.y, V.y);
        float t_lo = min(max(max(ex, ey), 0.0), t_hi);
        float t;
        if (rk_solve_cell(ray, wrap, size, ci, cj, t_lo, t_hi, t)) {
            return clamp(t, 0.0, t_max);
        }
        if (t_lo <= 0.0) {
            // f(0) = s·h(P0) >= 0: only rounding can hide the crossing at P0 itself
            return 0.0;
        }
        if (ex >= t_lo) {
            cj += sx;
        }
        if (ey >= t_lo) {
            ci += sy;
        }
        t_hi = t_lo;
        level = min(1, highest);
        skipped = 0;
    }
    finished = false;
    return t_hi;
}

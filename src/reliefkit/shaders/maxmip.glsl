// `maxmip`: maximum mipmaps (Tevs, Ihrke, Seidel 2008), mirroring reliefkit.methods.maxmip step
// for step in float32. The ray goes down from the top of the relief volume through the nodes
// of the max mip (include/maxmip.glsl), from its coarsest level: a node whose max the ray stays
// above until it leaves the node is skipped (one level up when the next node has another
// parent); otherwise the ray comes down to the max and goes one level down; at level 0 the
// cell's bilinear patch is read (one fetch, four texelFetch) and its quadratic solved exactly
// (rk_solve_cell of include/cells.glsl). `max_iterations` caps the steps (node and patch reads,
// one fetch each). The reference plane is ignored.
// silhouettes (reliefkit.methods._silhouette): the same walk on the bent ray over [t_lo, t_max]:
// a node's max is met where the bent ray comes down to it (rk_plane_crossing; never where it
// turns above it), a node's exit is at least t_lo, the cell's quadratic takes the bend; the
// bottom of the volume is the hit, leaving through the top a miss.
#include "include/ray.glsl"
#include "include/maxmip.glsl"

#ifdef RK_SILHOUETTES
RkHit rk_bent_maxmip(RkRay ray, int max_iterations) {
    bool wrap = RK_FIELD_WRAPS;
    ivec2 base = textureSize(rk_max_mip, 0);
    float t_max = ray.t_max;
    float t_end = ray.t_lo;
    ivec2 step = ivec2(rk_axis_step(ray.V.x, base.x, t_max), rk_axis_step(ray.V.y, base.y, t_max));
    int top = rk_top_level();
    int highest = max(top - 1, 0);
    float t = t_max;
    ivec2 cell = rk_cell_at(ray, t, step, wrap);
    int level = top;
    int steps = 0;
    while (steps < max_iterations) {
        steps += 1;
        if (level > 0) {
            float plane = rk_plane_crossing(ray, rk_node_max(level, cell.y, cell.x, wrap));
            float leave = rk_bent_node_exit(ray, level, cell.y, cell.x, step, wrap);
            if (leave > plane) {
                if (leave <= t_end && !ray.reaches_bottom) {
                    return rk_miss(t_end, steps);  // out through the top of the volume
                }
                ivec2 old = cell;
                t = leave;
                cell = rk_cell_at(ray, t, step, wrap);
                if (level < highest && !rk_same_node(level + 1, cell, old, wrap)) {
                    level += 1;
                }
            } else {
                if (plane < t) {
                    t = plane;
                    cell = rk_cell_at(ray, t, step, wrap);
                }
                level -= 1;
            }
            continue;
        }
        float ex = rk_exit_t(cell.x, step.x, base.x, wrap, ray.p0.x, ray.V.x);
        float ey = rk_exit_t(cell.y, step.y, base.y, wrap, ray.p0.y, ray.V.y);
        float t_lo = min(max(max(ex, ey), t_end), t);
        float root;
        if (rk_solve_cell(ray, wrap, base, cell.y, cell.x, t_lo, t, root)) {
            return rk_hit(clamp(root, t_end, t_max), steps, true);
        }
        if (t_lo <= t_end) {
            // the bottom: s·h >= 0 there, only rounding hides a root; the top: a miss
            return ray.reaches_bottom ? rk_hit(t_end, steps, true) : rk_miss(t_end, steps);
        }
        ivec2 old = cell;
        if (ex >= t_lo) {
            cell.x += step.x;
        }
        if (ey >= t_lo) {
            cell.y += step.y;
        }
        t = t_lo;
        if (highest >= 1 && !rk_same_node(1, cell, old, wrap)) {
            level = 1;
        }
    }
    return rk_hit(t, steps, false);
}
#endif

RkHit rk_maxmip(RkRay ray, int max_iterations, bool silhouettes) {
#ifdef RK_SILHOUETTES
    if (silhouettes) {
        return rk_bent_maxmip(ray, max_iterations);
    }
#endif
    bool wrap = RK_FIELD_WRAPS;
    ivec2 base = textureSize(rk_max_mip, 0);
    float s = ray.s;
    float vh = ray.V.z;
    float t_max = ray.t_max;
    ivec2 step = ivec2(rk_axis_step(ray.V.x, base.x, t_max), rk_axis_step(ray.V.y, base.y, t_max));
    int top = rk_top_level();
    int highest = max(top - 1, 0);  // the top node covers everything: skipping it ends the ray
    float t = t_max;
    ivec2 cell = rk_cell_at(ray, t, step, wrap);
    int level = top;
    int steps = 0;
    while (steps < max_iterations) {
        steps += 1;
        if (level > 0) {
            float plane = s * rk_node_max(level, cell.y, cell.x, wrap) / vh;
            float leave = rk_node_exit(ray, level, cell.y, cell.x, step, wrap);
            if (leave > plane) {
                // above the node's max all the way through it: skip to the next node
                ivec2 old = cell;
                t = leave;
                cell = rk_cell_at(ray, t, step, wrap);
                if (level < highest && !rk_same_node(level + 1, cell, old, wrap)) {
                    level += 1;
                }
            } else {
                if (plane < t) {
                    t = plane;
                    cell = rk_cell_at(ray, t, step, wrap);
                }
                level -= 1;
            }
            continue;
        }
        float ex = rk_exit_t(cell.x, step.x, base.x, wrap, ray.p0.x, ray.V.x);
        float ey = rk_exit_t(cell.y, step.y, base.y, wrap, ray.p0.y, ray.V.y);
        float t_lo = min(max(max(ex, ey), 0.0), t);
        float root;
        if (rk_solve_cell(ray, wrap, base, cell.y, cell.x, t_lo, t, root)) {
            return rk_hit(clamp(root, 0.0, t_max), steps, true);
        }
        if (t_lo <= 0.0) {
            return rk_hit(0.0, steps, true);  // f(0) = s·h(P0) >= 0
        }
        ivec2 old = cell;
        if (ex >= t_lo) {
            cell.x += step.x;
        }
        if (ey >= t_lo) {
            cell.y += step.y;
        }
        t = t_lo;
        if (highest >= 1 && !rk_same_node(1, cell, old, wrap)) {
            level = 1;
        }
    }
    return rk_hit(t, steps, false);
}

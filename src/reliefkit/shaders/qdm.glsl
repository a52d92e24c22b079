// `qdm`: quadtree displacement mapping (Drobot 2010), mirroring reliefkit.methods.qdm step for
// step in float32. From the coarsest level of the max mip (include/maxmip.glsl), the ray going
// down from the top of the relief volume: above a node's max it moves down to the max (then one
// level down) or to the node's boundary if it leaves the node first (same level); at or below
// the max it goes one level down. At level 0 (a cell's patch max) the height where the ray
// leaves the cell is read: under the surface there, the cell brackets the crossing and
// `refinement_steps` bisections refine it (the result is the bracket's point under the
// surface); otherwise the descent goes on from the cell's exit. `max_iterations` caps the
// descent. One fetch per node read and per height read. The reference plane is ignored.
// silhouettes (reliefkit.methods._silhouette): the same descent on the bent ray over
// [t_lo, t_max]: it comes down to a node's max where the bent ray does (rk_plane_crossing), a
// node's exit is at least t_lo, the cell test and the bisections take the bent gap (the bottom
// of the volume is under the surface by definition); past t_lo through the top is a miss.
#include "include/ray.glsl"
#include "include/maxmip.glsl"

#ifdef RK_SILHOUETTES
RkHit rk_bent_qdm(RkRay ray, int max_iterations, int refinement_steps) {
    bool wrap = RK_FIELD_WRAPS;
    ivec2 base = textureSize(rk_max_mip, 0);
    float s = ray.s;
    float t_max = ray.t_max;
    float t_end = ray.t_lo;
    ivec2 step = ivec2(rk_axis_step(ray.V.x, base.x, t_max), rk_axis_step(ray.V.y, base.y, t_max));
    float t = t_max;
    ivec2 cell = rk_cell_at(ray, t, step, wrap);
    int level = rk_top_level();
    int steps = 0;
    while (steps < max_iterations) {
        steps += 1;
        float plane = rk_plane_crossing(ray, rk_node_max(level, cell.y, cell.x, wrap));
        if (plane < t) {
            float leave = rk_bent_node_exit(ray, level, cell.y, cell.x, step, wrap);
            if (leave > plane) {
                if (leave <= t_end && !ray.reaches_bottom) {
                    return rk_miss(t_end, steps);  // out through the top of the volume
                }
                t = leave;
                cell = rk_cell_at(ray, t, step, wrap);
                continue;
            }
            t = plane;
            cell = rk_cell_at(ray, t, step, wrap);
        }
        if (level > 0) {
            level -= 1;
            continue;
        }
        float ex = rk_exit_t(cell.x, step.x, base.x, wrap, ray.p0.x, ray.V.x);
        float ey = rk_exit_t(cell.y, step.y, base.y, wrap, ray.p0.y, ray.V.y);
        float t_lo = min(max(max(ex, ey), t_end), t);
        float h = rk_height(ray.p0 + t_lo * ray.V.xy);
        // the bottom of the volume is under the surface by definition
        float z = (t_lo <= t_end && ray.reaches_bottom) ? 0.0 : rk_ray_height(ray, t_lo);
        if (s * h - z >= 0.0) {
            float t_hi = t;
            for (int k = 0; k < refinement_steps; ++k) {
                float mid = 0.5 * (t_lo + t_hi);
                steps += 1;
                if (s * rk_height(ray.p0 + mid * ray.V.xy) - rk_ray_height(ray, mid) >= 0.0) {
                    t_lo = mid;
                } else {
                    t_hi = mid;
                }
            }
            return rk_hit(t_lo, steps, true);
        }
        if (t_lo <= t_end) {
            return rk_miss(t_end, steps);  // out through the top of the volume
        }
        if (ex >= t_lo) {
            cell.x += step.x;
        }
        if (ey >= t_lo) {
            cell.y += step.y;
        }
        t = t_lo;
    }
    return rk_hit(t, steps, false);
}
#endif

RkHit rk_qdm(RkRay ray, int max_iterations, int refinement_steps, bool silhouettes) {
#ifdef RK_SILHOUETTES
    if (silhouettes) {
        return rk_bent_qdm(ray, max_iterations, refinement_steps);
    }
#endif
    bool wrap = RK_FIELD_WRAPS;
    ivec2 base = textureSize(rk_max_mip, 0);
    float s = ray.s;
    float vh = ray.V.z;
    float t_max = ray.t_max;
    ivec2 step = ivec2(rk_axis_step(ray.V.x, base.x, t_max), rk_axis_step(ray.V.y, base.y, t_max));
    float t = t_max;
    ivec2 cell = rk_cell_at(ray, t, step, wrap);
    int level = rk_top_level();
    int steps = 0;
    while (steps < max_iterations) {
        steps += 1;
        float plane = s * rk_node_max(level, cell.y, cell.x, wrap) / vh;
        if (plane < t) {
            float leave = rk_node_exit(ray, level, cell.y, cell.x, step, wrap);
            if (leave > plane) {
                // it leaves the node before coming down to its max: the next node, same level
                t = leave;
                cell = rk_cell_at(ray, t, step, wrap);
                continue;
            }
            t = plane;
            cell = rk_cell_at(ray, t, step, wrap);
        }
        if (level > 0) {
            level -= 1;
            continue;
        }
        // at or under a cell's max: is the ray under the surface where it leaves the cell?
        float ex = rk_exit_t(cell.x, step.x, base.x, wrap, ray.p0.x, ray.V.x);
        float ey = rk_exit_t(cell.y, step.y, base.y, wrap, ray.p0.y, ray.V.y);
        float t_lo = min(max(max(ex, ey), 0.0), t);
        if (s * rk_height(ray.p0 + t_lo * ray.V.xy) - t_lo * vh >= 0.0) {
            float t_hi = t;
            for (int k = 0; k < refinement_steps; ++k) {
                float mid = 0.5 * (t_lo + t_hi);
                steps += 1;
                if (s * rk_height(ray.p0 + mid * ray.V.xy) - mid * vh >= 0.0) {
                    t_lo = mid;
                } else {
                    t_hi = mid;
                }
            }
            return rk_hit(t_lo, steps, true);
        }
        if (ex >= t_lo) {
            cell.x += step.x;
        }
        if (ey >= t_lo) {
            cell.y += step.y;
        }
        t = t_lo;
    }
    return rk_hit(t, steps, false);
}

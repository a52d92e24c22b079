// The maximum mipmap (reliefkit.materials.maxmip): one R16 unorm texture whose explicit mip
// levels are the max mip, read with texelFetch (nearest, no filtering). Level 0 texel (i, j)
// holds the max of the bilinear patch of cell (i, j) (x = u·W − 0.5 in [j, j + 1], y likewise);
// level k has GL's size max(1, n >> k) and holds the max over 2×2 texels of level k − 1, the
// odd last row/column folded into the last one. Values are rounded up to 16-bit codes, so a
// node is never below the field in its footprint. Cells are unwrapped integers, indexed by
// hand (u_wrap) as the cell solve of include/cells.glsl indexes them; each node read is one fetch.
#include "include/cells.glsl"

uniform sampler2D rk_max_mip;

// the node of `level` (size texels along the axis) over level-0 cell index `cell` (in [0, n))
int rk_node_of(int cell, int level, int size) {
    return min(cell >> level, size - 1);
}

ivec2 rk_level_size(int level) {
    return max(textureSize(rk_max_mip, 0) >> level, ivec2(1));
}

// the coarsest level (1×1): floor(log2(max(W, H)))
int rk_top_level() {
    ivec2 size = textureSize(rk_max_mip, 0);
    int n = max(size.x, size.y);
    int top = 0;
    while ((n >> (top + 1)) > 0) {
        top += 1;
    }
    return top;
}

// the value of the node of `level` over the unwrapped cell (ci, cj): one fetch
float rk_node_max(int level, int ci, int cj, bool wrap) {
    RK_COUNT_FETCH;
    ivec2 base = textureSize(rk_max_mip, 0);
    ivec2 size = rk_level_size(level);
    int i = rk_node_of(rk_texel_index(ci, base.y, wrap), level, size.y);
    int j = rk_node_of(rk_texel_index(cj, base.x, wrap), level, size.x);
    return texelFetch(rk_max_mip, ivec2(j, i), level).r;
}

// the unwrapped cells (first, last) along one axis of the node over `cell`; on a clamped field
// the first node starts at cell −1 and the last ends at cells − 1 (both reach beyond the edges)
ivec2 rk_node_cells(int cell, int level, int cells, int size, bool wrap) {
    int index = rk_texel_index(cell, cells, wrap);
    int node = rk_node_of(index, level, size);
    int first = node << level;
    int last = node == size - 1 ? cells - 1 : ((node + 1) << level) - 1;
    if (wrap) {
        return ivec2(first, last) + (cell - index);
    }
    return ivec2(node == 0 ? -1 : first, last);
}

// identity of the node over `cell` along one axis (0 where one node covers every cell)
int rk_node_key(int cell, int level, int cells, int size, bool wrap) {
    if (wrap && size == 1) {
        return 0;
    }
    return rk_node_cells(cell, level, cells, size, wrap).x;
}

// the t at which the ray, going down, leaves the node over `cell` along one axis (−1: never)
float rk_axis_exit(int cell, int level, int cells, int size, int step, bool wrap, float p0,
                   float velocity) {
    if (step == 0 || (wrap && size == 1)) {
        return -1.0;
    }
    ivec2 span = rk_node_cells(cell, level, cells, size, wrap);
    return rk_exit_t(step > 0 ? span.y : span.x, step, cells, wrap, p0, velocity);
}

// the t at which the ray leaves the node of `level` over cell (ci, cj) (0: never)
float rk_node_exit(RkRay ray, int level, int ci, int cj, ivec2 step, bool wrap) {
    ivec2 base = textureSize(rk_max_mip, 0);
    ivec2 size = rk_level_size(level);
    float ex = rk_axis_exit(cj, level, base.x, size.x, step.x, wrap, ray.p0.x, ray.V.x);
    float ey = rk_axis_exit(ci, level, base.y, size.y, step.y, wrap, ray.p0.y, ray.V.y);
    return max(max(ex, ey), 0.0);
}

#ifdef RK_SILHOUETTES
// the same for the bent ray (silhouettes): t_end where it leaves the relief volume inside the node
float rk_bent_node_exit(RkRay ray, int level, int ci, int cj, ivec2 step, bool wrap) {
    ivec2 base = textureSize(rk_max_mip, 0);
    ivec2 size = rk_level_size(level);
    float ex = rk_axis_exit(cj, level, base.x, size.x, step.x, wrap, ray.p0.x, ray.V.x);
    float ey = rk_axis_exit(ci, level, base.y, size.y, step.y, wrap, ray.p0.y, ray.V.y);
    return max(max(ex, ey), ray.t_lo);
}
#endif

bool rk_same_node(int level, ivec2 cell, ivec2 other, bool wrap) {
    ivec2 base = textureSize(rk_max_mip, 0);
    ivec2 size = rk_level_size(level);
    return rk_node_key(cell.y, level, base.y, size.y, wrap)
               == rk_node_key(other.y, level, base.y, size.y, wrap)
        && rk_node_key(cell.x, level, base.x, size.x, wrap)
               == rk_node_key(other.x, level, base.x, size.x, wrap);
}

// the cell (x = column cj, y = row ci) the ray occupies just below t
ivec2 rk_cell_at(RkRay ray, float t, ivec2 step, bool wrap) {
    ivec2 base = textureSize(rk_max_mip, 0);
    return ivec2(rk_locate(t, step.x, base.x, wrap, ray.p0.x, ray.V.x),
                 rk_locate(t, step.y, base.y, wrap, ray.p0.y, ray.V.y));
}

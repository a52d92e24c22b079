// Cells of the bilinear height field (reliefkit.methods._walk, mirrored in float32): in shifted
// texel coordinates x = u·W − 0.5, y = v·H − 0.5 the field is one bilinear patch per integer
// cell; along the ray both are linear in t, so inside a cell f(t) = s·h(P(t)) − t·V.z is a
// quadratic, solved for its largest root (split at the extremum into monotone pieces;
// cancellation-free closed form, then safeguarded Newton steps). One fetch per patch read (the
// 4 texels of a cell, read with texelFetch or one textureGather: their exact values) from
// RK_CELL_TEXTURE's red channel (the height map unless a method defines another texture holding
// the heights).
// With RK_SILHOUETTES the cell solve takes the ray's bend (reliefkit.methods._silhouette): the
// bent ray's height t·V.z + q·(t_max − t)² is a quadratic too, so the equation stays one.
#include "include/ray.glsl"
#include "include/sampling.glsl"

#ifndef RK_CELL_TEXTURE
#define RK_CELL_TEXTURE rk_height_map
#endif
#ifndef RK_POLISH_STEPS
#define RK_POLISH_STEPS 6  // safeguarded Newton steps after the closed form
#endif
// RK_GATHER: a patch read is one textureGather instead of four texelFetch (defined here from
// GLSL 4.00 on unless RK_NO_GATHER is; reliefkit's runtime defines it where the driver has
// GL_ARB_texture_gather); the texture's sampler must then address as u_wrap says (REPEAT on a
// tiling field, CLAMP_TO_EDGE otherwise)
#if !defined(RK_GATHER) && !defined(RK_NO_GATHER) && __VERSION__ >= 400
#define RK_GATHER
#endif

uniform int u_wrap;                 // 1: the field tiles (REPEAT), 0: it clamps to the edge
// the field's addressing where the program is built for one (RK_WRAP 1 or 0, as reliefkit's
// runtime defines it): a constant, so the tests of the other addressing fold away; else u_wrap
#ifdef RK_WRAP
#define RK_FIELD_WRAPS (RK_WRAP != 0)
#else
#define RK_FIELD_WRAPS (u_wrap != 0)
#endif

const float RK_STATIONARY_CELLS = 1e-9;

int rk_texel_index(int i, int n, bool wrap) {
    if (wrap) {
        // i mod n in float arithmetic (exact for |i| < 2^24): integer division has no SIMD
        // instruction on most CPUs, so a software rasterizer would do it lane by lane
        float fi = float(i);
        float fn = float(n);
        int m = int(fi - fn * floor(fi / fn));
        return m >= n ? m - n : (m < 0 ? m + n : m);
    }
    return clamp(i, 0, n - 1);
}

int rk_axis_step(float velocity, int n, float t_max) {
    if (abs(velocity) * float(n) * t_max < RK_STATIONARY_CELLS) {
        return 0;
    }
    return velocity > 0.0 ? -1 : 1;
}

float rk_boundary_t(int b, int n, float p0, float velocity) {
    return ((float(b) + 0.5) / float(n) - p0) / velocity;
}

// the t at which the ray, going down, leaves cell c along this axis (−1: never); on a clamped
// field cells −1 and n − 1 reach to infinity
float rk_exit_t(int c, int step, int n, bool wrap, float p0, float velocity) {
    if (step == 0) {
        return -1.0;
    }
    if (step > 0) {
        if (!wrap && c >= n - 1) {
            return -1.0;
        }
        return rk_boundary_t(c + 1, n, p0, velocity);
    }
    if (!wrap && c <= -1) {
        return -1.0;
    }
    return rk_boundary_t(c, n, p0, velocity);
}

float rk_entry_t(int c, int step, int n, bool wrap, float p0, float velocity) {
    if (step == 0) {
        return 3.0e38;
    }
    if (step > 0) {
        if (!wrap && c <= -1) {
            return 3.0e38;
        }
        return rk_boundary_t(c, n, p0, velocity);
    }
    if (!wrap && c >= n - 1) {
        return 3.0e38;
    }
    return rk_boundary_t(c + 1, n, p0, velocity);
}

int rk_clamp_cell(int c, int n, bool wrap) {
    return wrap ? c : clamp(c, -1, n - 1);
}

// the cell holding the ray's point at t, as float32 rounds it (a cell off next to a boundary)
int rk_cell_at(float t, int n, bool wrap, float p0, float velocity) {
    return rk_clamp_cell(int(floor((p0 + t * velocity) * float(n) - 0.5)), n, wrap);
}

// the cell the ray occupies just below t, decided by the same boundary formula as rk_exit_t
int rk_locate(float t, int step, int n, bool wrap, float p0, float velocity) {
    int c = rk_cell_at(t, n, wrap, p0, velocity);
    if (step == 0) {
        return c;
    }
    // bounded: float32 rounding moves the first guess by a cell or two at most
    for (int k = 0; k < 8 && rk_exit_t(c, step, n, wrap, p0, velocity) >= t; ++k) {
        c += step;
    }
    for (int k = 0; k < 8 && rk_entry_t(c, step, n, wrap, p0, velocity) < t; ++k) {
        c -= step;
    }
    return c;
}

float rk_poly(float c0, float c1, float c2, float tau) {
    return c0 + tau * (c1 + tau * c2);
}

// the root of c0 + c1·τ + c2·τ² on [lo, hi] where it is monotone, f(lo) >= 0 > f(hi)
float rk_root_in(float lo, float hi, float c0, float c1, float c2) {
    float r;
    if (c2 == 0.0) {
        r = -c0 / c1;
    } else {
        float disc = max(c1 * c1 - 4.0 * c0 * c2, 0.0);
        // both roots without cancellation: q = −(c1 + sign(c1)·√D)/2, roots q/c2 and c0/q
        float q = -0.5 * (c1 + (c1 >= 0.0 ? sqrt(disc) : -sqrt(disc)));
        r = 0.5 * (lo + hi);
        float best = 3.0e38;
        float r1 = q / c2;
        float d1 = max(max(lo - r1, r1 - hi), 0.0);
        if (d1 < best) {
            best = d1;
            r = r1;
        }
        if (q != 0.0) {
            float r2 = c0 / q;
            float d2 = max(max(lo - r2, r2 - hi), 0.0);
            if (d2 < best) {
                r = r2;
            }
        }
    }
    if (!(r >= lo)) {  // also catches NaN
        r = lo;
    }
    if (r > hi) {
        r = hi;
    }
    // polish against the bracket: a Newton step that would leave it is a bisection instead
    for (int k = 0; k < RK_POLISH_STEPS; ++k) {
        float fr = rk_poly(c0, c1, c2, r);
        if (fr >= 0.0) {
            lo = r;
        } else {
            hi = r;
        }
        float slope = c1 + 2.0 * c2 * r;
        float nxt = slope != 0.0 ? r - fr / slope : 0.5 * (lo + hi);
        if (!(lo <= nxt && nxt <= hi)) {
            nxt = 0.5 * (lo + hi);
        }
        if (nxt == r) {
            break;
        }
        r = nxt;
    }
    return r;
}

#ifndef RK_GATHER
float rk_texel(int i, int j) {
    return texelFetch(RK_CELL_TEXTURE, ivec2(j, i), 0).r;
}
#endif

// the monotone piece of cell (ci, cj) on [t_lo, t_hi] holding its largest root: found, the
// quadratic f(τ) = c0 + c1·τ + c2·τ² (τ = t − t_hi; `poly`), and the piece [lo, hi] in τ with
// f(lo) >= 0 > f(hi) (lo = hi = 0 where the cell starts under the surface: the root is t_hi).
// One patch read; the root itself is rk_root_in's, so a caller walking several cells can polish
// only the one it keeps.
bool rk_cell_piece(RkRay ray, bool wrap, ivec2 size, int ci, int cj, float t_lo, float t_hi,
                   out vec3 poly, out vec2 piece) {
    int rows = size.y;
    int cols = size.x;
    RK_COUNT_FETCH;  // one bilinear patch read
#ifdef RK_GATHER
    // the cell's corners are the footprint of a bilinear read at their shared corner; the
    // sampler's addressing wraps or clamps them as u_wrap says
    vec2 corner = vec2((float(cj) + 1.0) / float(cols), (float(ci) + 1.0) / float(rows));
    vec4 corners = textureGather(RK_CELL_TEXTURE, corner);
    float h00 = corners.w;
    float h01 = corners.z;
    float h10 = corners.x;
    float h11 = corners.y;
#else
    int i0 = rk_texel_index(ci, rows, wrap);
    int j0 = rk_texel_index(cj, cols, wrap);
    // the next texel from the first one's index: no second wrap
    int i1 = wrap ? (i0 + 1 == rows ? 0 : i0 + 1) : clamp(ci + 1, 0, rows - 1);
    int j1 = wrap ? (j0 + 1 == cols ? 0 : j0 + 1) : clamp(cj + 1, 0, cols - 1);
    float h00 = rk_texel(i0, j0);
    float h01 = rk_texel(i0, j1);
    float h10 = rk_texel(i1, j0);
    float h11 = rk_texel(i1, j1);
#endif
    float s = ray.s;
    vec3 V = ray.V;
    // local coordinates in the cell at t_hi, and their rates: fx = px + bx·τ, τ = t − t_hi
    float px = (ray.p0.x + t_hi * V.x) * float(cols) - 0.5 - float(cj);
    float py = (ray.p0.y + t_hi * V.y) * float(rows) - 0.5 - float(ci);
    float bx = V.x * float(cols);
    float by = V.y * float(rows);
    float a = h01 - h00;
    float b = h10 - h00;
    float c = h00 - h01 - h10 + h11;
    float c0 = s * (h00 + a * px + b * py + c * px * py) - t_hi * V.z;
    float c1 = s * (a * bx + b * by + c * (px * by + py * bx)) - V.z;
    float c2 = s * c * bx * by;
#ifdef RK_SILHOUETTES
    // the bent ray's extra height q·(T − τ)², T = t_max − t_hi: the equation stays a quadratic
    float big_t = ray.t_max - t_hi;
    c0 -= ray.bend * big_t * big_t;
    c1 += 2.0 * ray.bend * big_t;
    c2 -= ray.bend;
#endif
    poly = vec3(c0, c1, c2);
    piece = vec2(0.0);
    if (c0 >= 0.0) {
        return true;
    }
    float lo = t_lo - t_hi;
    float hi = 0.0;
    // split at the extremum: the upper monotone piece first (larger t is nearer the eye)
    if (c2 != 0.0) {
        float star = -c1 / (2.0 * c2);
        if (lo < star && star < hi) {
            if (rk_poly(c0, c1, c2, star) >= 0.0) {
                piece = vec2(star, hi);
                return true;
            }
            hi = star;
        }
    }
    if (rk_poly(c0, c1, c2, lo) >= 0.0) {
        piece = vec2(lo, hi);
        return true;
    }
    return false;
}

// the root of a piece rk_cell_piece found, as a t
float rk_piece_root(vec3 poly, vec2 piece, float t_hi) {
    if (poly.x >= 0.0) {
        return t_hi;
    }
    return t_hi + rk_root_in(piece.x, piece.y, poly.x, poly.y, poly.z);
}

// largest root of f on [t_lo, t_hi] inside cell (ci, cj): found, and t (t_lo when not found)
bool rk_solve_cell(RkRay ray, bool wrap, ivec2 size, int ci, int cj, float t_lo, float t_hi,
                   out float t) {
    vec3 poly;
    vec2 piece;
    t = t_lo;
    if (!rk_cell_piece(ray, wrap, size, ci, cj, t_lo, t_hi, poly, piece)) {
        return false;
    }
    t = rk_piece_root(poly, piece, t_hi);
    return true;
}

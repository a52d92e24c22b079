// A cone map (reliefkit.materials.conemap) as `reliefkit bake` writes it: an RG texture, R =
// height h (always height, also where the height map itself is a depth map), G = the cone
// ratio as the method encodes it; one read of both channels is one fetch (DESIGN §2).
// RK_CONE_LEVEL0 (defined by a method whose map must never be read at a mip: a mean of cones is
// wider than the narrowest, so a conservative map has level 0 only): every read is at level 0,
// as RK_LOD0 makes it; without either, textureGrad with the pixel's footprint (the relaxed map
// of `cone` may have mips).
#include "include/sampling.glsl"

uniform sampler2D rk_cone_map;

vec2 rk_height_cone(vec2 p) {
    RK_COUNT_FETCH;
#if defined(RK_LOD0) || defined(RK_CONE_LEVEL0)
    vec2 hc = textureLod(rk_cone_map, p, 0.0).rg;
#else
    vec2 hc = textureGrad(rk_cone_map, p, rk_grad_x, rk_grad_y).rg;
#endif
    return hc;
}

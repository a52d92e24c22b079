// A cone map (reliefkit.materials.conemap) as `reliefkit bake` writes it: an RG texture, R =
// height h (always height, also where the height map itself is a depth map), G = the cone
// ratio as the method encodes it; one read of both channels is one fetch (DESIGN §2). Read at
// level 0 under RK_LOD0, else with textureGrad and the pixel's footprint (the relaxed map of
// `cone` may have mips). `iterative_robust` reads its conservative map packed, unfiltered, in
// its own shader.
#include "include/sampling.glsl"

uniform sampler2D rk_cone_map;

vec2 rk_height_cone(vec2 p) {
    RK_COUNT_FETCH;
#ifdef RK_LOD0
    vec2 hc = textureLod(rk_cone_map, p, 0.0).rg;
#else
    vec2 hc = textureGrad(rk_cone_map, p, rk_grad_x, rk_grad_y).rg;
#endif
    return hc;
}

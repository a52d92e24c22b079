// ---- reliefkit's three.js runtime (the same for every method; METHOD and GLSL above differ)
import * as THREE from 'three';
import { decode as decodePng } from 'fast-png';
import { EXRLoader } from 'three/addons/loaders/EXRLoader.js';

const REFERENCE_PLANES = { bottom: 0.0, top: 1.0, middle: 0.5 };
const OUTPUTS = { lit: 0, albedo: 1, fetches: 2, uv: 3 };

function wrapMode(name) {
  return name === 'REPEAT' ? THREE.RepeatWrapping : THREE.ClampToEdgeWrapping;
}

async function fetchBytes(url) {
  const response = await fetch(url);
  if (!response.ok) {
    throw new Error(`reliefkit: cannot load ${url} (HTTP ${response.status})`);
  }
  return response.arrayBuffer();
}

// Texels of one file as a typed array in texture order (row 0 = v = 0), `channels` per texel
// (3 is padded to 4: three has no RGB texture format).
async function readLevel(url, encoding, channels) {
  const bytes = await fetchBytes(url);
  const stride = channels === 3 ? 4 : channels;
  if (encoding === 'float32') {
    const exr = new EXRLoader().setDataType(THREE.FloatType).parse(bytes);
    const { width, height, data } = exr;
    const given = data.length / (width * height);
    const out = new Float32Array(width * height * stride);
    // EXRLoader returns rows bottom-up already
    for (let k = 0; k < width * height; k++) {
      for (let c = 0; c < stride; c++) {
        out[k * stride + c] = c < channels ? data[k * given + c] : 1.0;
      }
    }
    return { width, height, data: out, stride };
  }
  const png = decodePng(new Uint8Array(bytes));
  const { width, height, data } = png;
  const given = png.channels;
  const top = encoding === 'unorm8' ? 255 : 65535;
  if ((encoding === 'unorm8') !== (png.depth === 8)) {
    throw new Error(`reliefkit: ${url} is a ${png.depth}-bit PNG, ${encoding} expected`);
  }
  // 8-bit codes go up as 8-bit unorm; 16-bit codes as floats (exact: code/65535)
  const out = encoding === 'unorm8' ? new Uint8Array(width * height * stride)
    : new Float32Array(width * height * stride);
  for (let y = 0; y < height; y++) {
    const source = (height - 1 - y) * width;  // the file's top row is the highest v
    for (let x = 0; x < width; x++) {
      for (let c = 0; c < stride; c++) {
        const code = c < channels ? data[(source + x) * given + c] : top;
        out[(y * width + x) * stride + c] = encoding === 'unorm8' ? code : code / 65535;
      }
    }
  }
  return { width, height, data: out, stride };
}

function textureFormat(stride) {
  return { 1: THREE.RedFormat, 2: THREE.RGFormat, 4: THREE.RGBAFormat }[stride];
}

// A packed map (the sidecar's upload "packed"): each texel's two 16-bit codes in one R32UI
// texel, the first channel in the low half; read unfiltered (texelFetch) by the shader.
async function loadPackedTexture(base, entry) {
  const url = new URL(entry.levels[0].file, base).href;
  const png = decodePng(new Uint8Array(await fetchBytes(url)));
  const { width, height, data } = png;
  if (png.depth !== 16 || png.channels < 2) {
    throw new Error(`reliefkit: ${url} must be a 16-bit PNG of two channels (packed upload)`);
  }
  const packed = new Uint32Array(width * height);
  for (let y = 0; y < height; y++) {
    const source = (height - 1 - y) * width;  // the file's top row is the highest v
    for (let x = 0; x < width; x++) {
      const k = (source + x) * png.channels;
      packed[y * width + x] = (data[k] | (data[k + 1] << 16)) >>> 0;
    }
  }
  const texture = new THREE.DataTexture(packed, width, height, THREE.RedIntegerFormat,
    THREE.UnsignedIntType);
  texture.internalFormat = 'R32UI';
  texture.flipY = false;
  texture.generateMipmaps = false;
  texture.unpackAlignment = 4;
  texture.magFilter = texture.minFilter = THREE.NearestFilter;
  texture.wrapS = texture.wrapT = wrapMode(entry.wrap);
  texture.colorSpace = THREE.NoColorSpace;
  texture.name = entry.uniform;
  texture.needsUpdate = true;
  return texture;
}

// One texture as the sidecar describes it: encoding, channels, layout, mips, filtering, wrap.
async function loadTexture(base, entry) {
  if (entry.upload === 'packed') {
    return loadPackedTexture(base, entry);
  }
  const channels = entry.channels.length;
  const files = entry.levels ? entry.levels.map((level) => level.file) : [entry.file];
  const levels = await Promise.all(files.map(
    (file) => readLevel(new URL(file, base).href, entry.encoding, channels)));
  const first = levels[0];
  const type = entry.encoding === 'unorm8' ? THREE.UnsignedByteType : THREE.FloatType;
  const format = textureFormat(first.stride);
  const nearest = entry.filtering === 'nearest';
  let texture;
  if (entry.layout === 'array') {
    const layer = first.data.length;
    const data = new first.data.constructor(layer * levels.length);
    levels.forEach((level, k) => data.set(level.data, k * layer));
    texture = new THREE.DataArrayTexture(data, first.width, first.height, levels.length);
  } else {
    texture = new THREE.DataTexture(first.data, first.width, first.height);
    if (entry.mipmaps === 'levels' && levels.length > 1) {
      texture.mipmaps = levels.map((level) => ({
        data: level.data, width: level.width, height: level.height }));
    }
  }
  texture.format = format;
  texture.type = type;
  texture.flipY = false;  // rows are in texture order already
  texture.generateMipmaps = false;
  texture.unpackAlignment = 1;
  const explicit = texture.mipmaps && texture.mipmaps.length > 1;
  texture.magFilter = nearest ? THREE.NearestFilter : THREE.LinearFilter;
  texture.minFilter = explicit
    ? (nearest ? THREE.NearestMipmapNearestFilter : THREE.LinearMipmapLinearFilter)
    : texture.magFilter;
  texture.wrapS = texture.wrapT = wrapMode(entry.wrap);
  texture.colorSpace = entry.colour_space === 'sRGB' ? THREE.SRGBColorSpace
    : THREE.NoColorSpace;
  texture.name = entry.uniform;
  texture.needsUpdate = true;
  return texture;
}

/**
 * Load a folder written by `reliefkit bake` for this method: the sidecar and every texture.
 * @param {string} url - the folder (ending in '/') or its reliefkit-bake.json
 * @param {{renderer?: THREE.WebGLRenderer}} options - checks the float filtering extension
 * @returns {Promise<object>} { sidecar, method, params, textures: {uniform: THREE.Texture} }
 */
export async function loadBaked(url, { renderer } = {}) {
  const sidecarUrl = new URL(
    url.endsWith('.json') ? url : url.replace(/\/?$/, '/reliefkit-bake.json'),
    globalThis.location ? globalThis.location.href : undefined);
  const base = new URL('.', sidecarUrl);
  const sidecar = JSON.parse(new TextDecoder().decode(await fetchBytes(sidecarUrl.href)));
  if (sidecar.format !== 'reliefkit-bake') {
    throw new Error(`reliefkit: ${sidecarUrl.href} is not a reliefkit-bake sidecar`);
  }
  const baked = sidecar.methods[METHOD.name];
  if (!baked) {
    throw new Error(`reliefkit: the bake at ${base.href} was not made for ${METHOD.name} `
      + `(it has ${Object.keys(sidecar.methods).join(', ')})`);
  }
  if (renderer && !renderer.extensions.has('OES_texture_float_linear')) {
    throw new Error('reliefkit: this WebGL 2 device cannot filter float textures '
      + '(no OES_texture_float_linear); 16-bit maps are uploaded as floats');
  }
  const entries = [
    { ...sidecar.height_map, layout: '2d' },
    { ...sidecar.normal_map, channels: ['x', 'y', 'z'], wrap: sidecar.height_map.wrap },
    ...(sidecar.albedo ? [{ ...sidecar.albedo, channels: ['r', 'g', 'b'],
      wrap: sidecar.height_map.wrap }] : []),
    ...baked.textures,
  ];
  const loaded = await Promise.all(entries.map((entry) => loadTexture(sidecarUrl, entry)));
  const textures = {};
  entries.forEach((entry, k) => { textures[entry.uniform] = loaded[k]; });
  if (!textures.rk_albedo_map) {
    const grey = new THREE.DataTexture(new Uint8Array([188, 188, 188, 255]), 1, 1);
    grey.needsUpdate = true;
    textures.rk_albedo_map = grey;
  }
  return { sidecar, method: METHOD.name, params: { ...baked.params }, textures };
}

/**
 * The #defines of this method's program for a loaded bake: RK_WRAP, the map's addressing built in
 * (1: it tiles, 0: it clamps), so the tests of the other addressing fold away; the program then
 * ignores u_wrap. A bake of the other addressing needs its own program (three keys it by these).
 */
export function reliefDefines(baked) {
  return { RK_WRAP: baked.sidecar.wrap ? 1 : 0 };
}

/**
 * The uniforms of this method for a loaded bake: textures, u_scale, u_ref_factor, u_wrap, the
 * ones the map sets (the sidecar's, e.g. u_relief_floor) and one u_<param> per parameter (the
 * bake's values, overridden by options.params).
 */
export function reliefUniforms(baked, options = {}) {
  const params = { ...baked.params, ...(options.params || {}) };
  const sidecar = baked.sidecar;
  const reference = options.referencePlane || sidecar.reference_plane;
  const written = sidecar.methods[baked.method].uniforms || {};
  const uniforms = {
    ...Object.fromEntries(Object.entries(written).map(([name, value]) => [name, { value }])),
    u_scale: { value: options.scale ?? sidecar.scale },
    u_ref_factor: { value: REFERENCE_PLANES[reference] },
    u_wrap: { value: sidecar.wrap ? 1 : 0 },
    rk_uv_scale: { value: new THREE.Vector2(...(options.uvScale || [1, 1])) },
  };
  for (const param of METHOD.params) {
    const value = params[param.name];
    uniforms[`u_${param.name}`] = { value: param.type === 'bool' ? (value ? 1 : 0) : value };
  }
  for (const [name, texture] of Object.entries(baked.textures)) {
    uniforms[name] = { value: texture };
  }
  return uniforms;
}

// The relief in any space: V and the frame in one space, the mesh uv in, the found uv out.
const TRACE_GLSL = `
uniform float u_scale;
uniform float u_ref_factor;
uniform vec2 rk_uv_scale;
RkHit rk_relief_hit;
vec2 rk_relief_uv(vec2 mesh_uv, vec3 eye_dir, vec3 normal, vec4 tangent) {
    vec3 N = normalize(normal);
    vec3 T = normalize(tangent.xyz - N * dot(N, tangent.xyz));
    vec3 B = cross(N, T) * (tangent.w < 0.0 ? -1.0 : 1.0);
    vec3 V = vec3(dot(eye_dir, T), dot(eye_dir, B), dot(eye_dir, N));
    V.z = max(V.z, 1e-4);  // a grazing pixel (rounding) still gets a ray into the relief
    V = normalize(V);
    vec2 uv_mesh = mesh_uv * rk_uv_scale;
    rk_grad_x = dFdx(uv_mesh);
    rk_grad_y = dFdy(uv_mesh);
    RkRay ray = rk_make_ray(uv_mesh, V, u_scale, u_ref_factor);
    rk_relief_hit = RK_TRACE(ray);
    return ray.p0 + rk_relief_hit.t * V.xy;
}
`;

function reliefGlsl() {
  return `#define RK_LOD0\n${GLSL}\n${TRACE_GLSL}`;
}

const VERTEX = `
varying vec3 rk_world_position;
varying vec3 rk_world_normal;
varying vec4 rk_world_tangent;
varying vec2 rk_mesh_uv;
void main() {
    vec4 world = modelMatrix * vec4(position, 1.0);
    rk_world_position = world.xyz;
    rk_world_normal = normalize(mat3(modelMatrix) * normal);
    rk_world_tangent = vec4(normalize(mat3(modelMatrix) * tangent.xyz), tangent.w);
    rk_mesh_uv = uv;
    gl_Position = projectionMatrix * viewMatrix * world;
}
`;

const FRAGMENT = `
varying vec3 rk_world_position;
varying vec3 rk_world_normal;
varying vec4 rk_world_tangent;
varying vec2 rk_mesh_uv;
uniform sampler2D rk_normal_map;
uniform sampler2D rk_albedo_map;
uniform int rk_output;
uniform float rk_heat_max;
uniform float rk_normal_green;
uniform vec3 rk_light_direction;
uniform vec3 rk_light_colour;
uniform vec3 rk_ambient;

// a perceptual ramp for the heat map (dark blue, cyan, yellow, red)
vec3 rk_heat(float x) {
    x = clamp(x, 0.0, 1.0);
    return clamp(vec3(1.5 * x * x + 0.1, sin(3.14159 * x) * 0.9 + 0.1 * x,
                      0.6 * (1.0 - x) * (1.0 - x) + 0.2 * (1.0 - x)), 0.0, 1.0);
}

void main() {
    vec3 eye = normalize(cameraPosition - rk_world_position);
    vec2 uv = rk_relief_uv(rk_mesh_uv, eye, rk_world_normal, rk_world_tangent);
    vec3 albedo = textureLod(rk_albedo_map, uv, 0.0).rgb;
    vec3 colour;
    if (rk_output == ${OUTPUTS.albedo}) {
        colour = albedo;
    } else if (rk_output == ${OUTPUTS.fetches}) {
        colour = rk_heat(float(rk_fetches) / rk_heat_max);
    } else if (rk_output == ${OUTPUTS.uv}) {
        colour = vec3(fract(uv), 0.0);
    } else {
        // Lambert + Blinn highlight in tangent space, one directional light
        vec3 N = normalize(rk_world_normal);
        vec3 T = normalize(rk_world_tangent.xyz - N * dot(N, rk_world_tangent.xyz));
        vec3 B = cross(N, T) * (rk_world_tangent.w < 0.0 ? -1.0 : 1.0);
        vec3 n = textureLod(rk_normal_map, uv, 0.0).xyz * 2.0 - 1.0;
        n.y *= rk_normal_green;
        n = normalize(n);
        vec3 L = normalize(rk_light_direction);
        vec3 l = vec3(dot(L, T), dot(L, B), dot(L, N));
        vec3 v = vec3(dot(eye, T), dot(eye, B), dot(eye, N));
        float diffuse = max(dot(n, l), 0.0);
        float highlight = diffuse > 0.0 ? pow(max(dot(n, normalize(l + v)), 0.0), 32.0) : 0.0;
        colour = albedo * (rk_ambient + rk_light_colour * diffuse)
               + 0.2 * highlight * rk_light_colour;
    }
    gl_FragColor = vec4(colour, 1.0);
    #include <colorspace_fragment>
}
`;

/**
 * A ShaderMaterial that runs this method on a mesh with uv, normals and tangents.
 * @param {object} baked - from loadBaked
 * @param {object} options - params, scale, referencePlane, uvScale ([su, sv]), output
 *   ('lit' | 'albedo' | 'fetches' | 'uv'), heatMax (fetches shown as the hottest colour),
 *   lightDirection (world, toward the light)
 */
export function createReliefMaterial(baked, options = {}) {
  const output = options.output || 'lit';
  if (!(output in OUTPUTS)) {
    throw new Error(`reliefkit: output must be one of ${Object.keys(OUTPUTS).join(', ')}`);
  }
  const uniforms = {
    ...reliefUniforms(baked, options),
    rk_output: { value: OUTPUTS[output] },
    rk_heat_max: { value: options.heatMax ?? 64 },
    rk_normal_green: { value: baked.sidecar.normal_map.convention === 'directx' ? -1 : 1 },
    rk_light_direction: { value: new THREE.Vector3(...(options.lightDirection || [1, -1, 1.5])) },
    rk_light_colour: { value: new THREE.Color(1, 0.96, 0.9) },
    rk_ambient: { value: new THREE.Color(0.12, 0.12, 0.14) },
  };
  return new THREE.ShaderMaterial({
    name: `reliefkit-${METHOD.name}`,
    uniforms,
    defines: { USE_TANGENT: '', ...reliefDefines(baked) },
    vertexShader: VERTEX,
    fragmentShader: `${reliefGlsl()}\n${FRAGMENT}`,
  });
}

/**
 * Add this method to three's MeshStandardMaterial (or MeshPhysicalMaterial): its map,
 * normalMap, roughnessMap, metalnessMap and aoMap are read at the displaced uv. The mesh needs
 * tangents (BufferGeometry.computeTangents()). The method's uniforms are in
 * material.userData.relief (change their .value to retune).
 */
export function addRelief(material, baked, options = {}) {
  const uniforms = reliefUniforms(baked, options);
  material.map = material.map || baked.textures.rk_albedo_map;
  material.normalMap = baked.textures.rk_normal_map;
  if (baked.sidecar.normal_map.convention === 'directx') {
    material.normalScale.set(1, -1);
  }
  material.userData.relief = uniforms;
  const chunks = {
    map_fragment: 'vMapUv',
    normal_fragment_maps: 'vNormalMapUv',
    roughnessmap_fragment: 'vRoughnessMapUv',
    metalnessmap_fragment: 'vMetalnessMapUv',
    aomap_fragment: 'vAoMapUv',
  };
  material.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    shader.vertexShader = shader.vertexShader
      .replace('#include <common>', `#include <common>
#ifndef USE_TANGENT
attribute vec4 tangent;
#endif
varying vec3 rk_view_position;
varying vec3 rk_view_normal;
varying vec4 rk_view_tangent;
varying vec2 rk_mesh_uv;`)
      .replace('#include <project_vertex>', `#include <project_vertex>
rk_view_position = mvPosition.xyz;
rk_view_normal = normalize(normalMatrix * normal);
rk_view_tangent = vec4(normalize((modelViewMatrix * vec4(tangent.xyz, 0.0)).xyz), tangent.w);
rk_mesh_uv = uv;`);
    let fragment = shader.fragmentShader
      .replace('#include <common>', `#include <common>
varying vec3 rk_view_position;
varying vec3 rk_view_normal;
varying vec4 rk_view_tangent;
varying vec2 rk_mesh_uv;
${reliefGlsl()}`)
      .replace('void main() {', `void main() {
    vec2 rk_found_uv = rk_relief_uv(rk_mesh_uv, normalize(-rk_view_position), rk_view_normal,
                                    rk_view_tangent);`);
    for (const [chunk, uv] of Object.entries(chunks)) {
      fragment = fragment.replace(`#include <${chunk}>`,
        THREE.ShaderChunk[chunk].replaceAll(uv, 'rk_found_uv'));
    }
    shader.fragmentShader = fragment;
  };
  const defines = reliefDefines(baked);
  material.defines = { ...(material.defines || {}), ...defines };
  const key = `reliefkit-${METHOD.name}-wrap${defines.RK_WRAP}`;
  material.customProgramCacheKey = () => key;
  material.needsUpdate = true;
  return material;
}

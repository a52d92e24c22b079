// reliefkit web: every method's exported three.js module (/module/<name>.js) on a plane and a
// torus, with the bake the server made of the user's height map.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const HEAT_MAX = 64;
// texture repeats per mesh: one tile per world unit on the plane, square texels on the torus
const UV_SCALE = { plane: [3, 3], torus: [6, 2] };

// what the tests read: the state of the last change
const status = { ready: false, method: null, source: null, output: null, error: null, frames: 0 };
window.reliefkit = status;

const $ = (id) => document.getElementById(id);
const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.debug.onShaderError = (gl, program, vertex, fragment) => {
  const log = gl.getShaderInfoLog(fragment) || gl.getShaderInfoLog(vertex)
    || gl.getProgramInfoLog(program);
  status.error = `shader error: ${log}`;
  console.error(`reliefkit: ${status.error}`);
};
view.appendChild(renderer.domElement);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1d22);
const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
camera.up.set(0, 0, 1);
camera.position.set(0.2, -5.4, 3.7);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0, 0.2);
controls.update();
scene.add(new THREE.HemisphereLight(0xc8d0e0, 0x302a28, 0.6));
const sun = new THREE.DirectionalLight(0xfff4e6, 2.2);
sun.position.set(3, -2, 4);
scene.add(sun);

function withTangents(geometry) {
  geometry.computeTangents();
  return geometry;
}
const meshes = {
  plane: new THREE.Mesh(withTangents(new THREE.PlaneGeometry(3, 3, 1, 1))),
  torus: new THREE.Mesh(withTangents(new THREE.TorusGeometry(0.85, 0.34, 96, 192))),
};
meshes.plane.position.set(-1.7, 0, 0);
meshes.torus.position.set(1.7, 0, 0.34);
Object.values(meshes).forEach((mesh) => scene.add(mesh));

const state = { methods: [], bake: null, method: null, params: {}, scale: null,
                output: 'standard', modules: {}, loaded: {} };

function setStatus(text, error = false) {
  $('status').textContent = text;
  $('status').classList.toggle('error', error);
}

async function module(name) {
  if (!state.modules[name]) {
    state.modules[name] = await import(`/module/${name}.js`);
  }
  return state.modules[name];
}

async function baked(name) {
  const key = `${state.bake.id}/${name}`;
  if (!state.loaded[key]) {
    state.loaded[key] = (await module(name)).loadBaked(state.bake.url, { renderer });
  }
  return state.loaded[key];
}

function uniformsOf(material) {
  return material.isShaderMaterial ? material.uniforms : material.userData.relief;
}

function setUniform(name, value) {
  for (const mesh of Object.values(meshes)) {
    const uniforms = uniformsOf(mesh.material);
    if (uniforms && uniforms[name]) {
      uniforms[name].value = value;
    }
  }
}

async function applyMaterials() {
  status.ready = false;
  const name = state.method;
  const relief = await module(name);
  const maps = await baked(name);
  for (const [shape, mesh] of Object.entries(meshes)) {
    const options = { uvScale: UV_SCALE[shape], params: state.params, scale: state.scale,
                      heatMax: HEAT_MAX, output: state.output };
    const material = state.output === 'standard'
      ? relief.addRelief(new THREE.MeshStandardMaterial({ roughness: 0.75, metalness: 0.0 }),
        maps, options)
      : relief.createReliefMaterial(maps, options);
    if (mesh.material && mesh.material.dispose) {
      mesh.material.dispose();
    }
    mesh.material = material;
  }
  $('legend').textContent = state.output === 'fetches'
    ? `heat map: 0 (blue) to ${HEAT_MAX} or more (red) height fetches per pixel` : '';
  Object.assign(status, { method: name, source: state.bake.source, output: state.output,
                          frames: 0, ready: true });
  setStatus(`${name} on ${state.bake.source} (${state.bake.size.join('×')} texels)`);
}

function paramControls(info) {
  const box = $('params');
  box.replaceChildren();
  state.params = {};
  for (const param of info.params) {
    state.params[param.name] = param.default;
    if (param.type === 'float') {
      continue;  // thresholds and tolerances: the sliders are for counts
    }
    const label = document.createElement('label');
    label.title = param.doc;
    const input = document.createElement('input');
    input.id = `param-${param.name}`;
    if (param.type === 'bool') {
      input.type = 'checkbox';
      input.checked = param.default;
      label.append(input, ` ${param.name}`);
      input.addEventListener('change', () => {
        state.params[param.name] = input.checked;
        setUniform(`u_${param.name}`, input.checked ? 1 : 0);
      });
    } else {
      const shown = document.createElement('output');
      input.type = 'range';
      input.min = param.minimum ?? 0;
      input.max = Math.min(param.maximum ?? 256, 256);
      input.step = 1;
      input.value = param.default;
      shown.textContent = param.default;
      label.append(`${param.name} `, shown, input);
      input.addEventListener('input', () => {
        const value = Number(input.value);
        shown.textContent = value;
        state.params[param.name] = value;
        setUniform(`u_${param.name}`, value);
      });
    }
    box.appendChild(label);
  }
}

async function selectMethod(name) {
  state.method = name;
  const info = state.methods.find((m) => m.name === name);
  $('summary').textContent = info.summary;
  paramControls(info);
  await applyMaterials();
}

function useBake(bake) {
  state.bake = bake;
  state.scale = bake.scale;
  $('scale').value = bake.scale;
  $('scale-value').textContent = bake.scale.toFixed(3);
}

async function upload(file) {
  setStatus(`baking ${file.name}…`);
  status.ready = false;
  const response = await fetch(`/api/bake?scale=${state.scale}`, {
    method: 'POST', body: file, headers: { 'X-Filename': file.name } });
  const answer = await response.json();
  if (!response.ok) {
    status.error = answer.error;
    status.ready = true;
    setStatus(`cannot use ${file.name}: ${answer.error}`, true);
    return;
  }
  status.error = null;
  useBake(answer);
  await applyMaterials();
}

function resize() {
  const { clientWidth: width, clientHeight: height } = view;
  renderer.setSize(width, height);
  camera.aspect = width / height;
  camera.updateProjectionMatrix();
}

async function main() {
  const info = await (await fetch('/api/methods')).json();
  state.methods = info.methods;
  const select = $('method');
  for (const method of info.methods) {
    select.add(new Option(`${method.name} (${method.kind})`, method.name));
  }
  const first = info.methods.find((m) => m.name === 'iterative_robust') || info.methods[0];
  select.value = first.name;
  useBake(info.first);
  select.addEventListener('change', () => selectMethod(select.value).catch(fail));
  $('output').addEventListener('change', () => {
    state.output = $('output').value;
    applyMaterials().catch(fail);
  });
  $('scale').addEventListener('input', () => {
    state.scale = Number($('scale').value);
    $('scale-value').textContent = state.scale.toFixed(3);
    setUniform('u_scale', state.scale);
  });
  $('file').addEventListener('change', () => {
    if ($('file').files.length) {
      upload($('file').files[0]).catch(fail);
    }
  });
  window.addEventListener('dragover', (event) => {
    event.preventDefault();
    document.body.classList.add('dragging');
  });
  window.addEventListener('dragleave', () => document.body.classList.remove('dragging'));
  window.addEventListener('drop', (event) => {
    event.preventDefault();
    document.body.classList.remove('dragging');
    if (event.dataTransfer.files.length) {
      upload(event.dataTransfer.files[0]).catch(fail);
    }
  });
  window.addEventListener('resize', resize);
  resize();
  await selectMethod(first.name);
  renderer.setAnimationLoop(() => {
    controls.update();
    renderer.render(scene, camera);
    status.frames += 1;
  });
}

function fail(error) {
  status.error = String(error && error.message ? error.message : error);
  status.ready = true;
  setStatus(status.error, true);
  console.error(error);
}

main().catch(fail);

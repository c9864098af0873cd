// three.js's own shadow maps, rendered as a SHADOW-VISIBILITY buffer in hybrid's view.
//
// Runs in the page render.mjs opens. renderVisibility(config) loads the
// folder `hybrid export` wrote (served at /export/), renders, for every
// light and every {type, size} asked, the shadow factor three.js's
// shaders compute (1 lit, 0 shadowed; PCF and VSM give fractions), with no
// shading, tone mapping or colour-space conversion, into a float target
// without multisampling, and returns the buffers with row 0 at the TOP
// (hybrid's convention; readPixels gives row 0 at the bottom).
//
// hybrid's matrices (camera.json) are ROW-major 4x4 acting on column
// vectors. three.js's Matrix4.set(...) takes its 16 arguments row-major;
// Matrix4.fromArray(...) reads COLUMN-major (it is .elements' order), so
// fromArray(json.flat()) would silently transpose every matrix.

import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";

const TYPES = { basic: THREE.BasicShadowMap, pcf: THREE.PCFShadowMap, vsm: THREE.VSMShadowMap };

// Bias per shadow-map type, in texels of the map at the receivers (a world
// length of `texel` = the map's world width / its size), so one rule holds
// at every size. normal: three.js's normalBias, the lookup point moved along
// the surface normal (world units); depth: three.js's bias, in the depth
// texture's [0, 1] units (negative pulls the receiver toward the light).
// Basic reads one texel: a texel's half-diagonal of normal offset keeps a
// sloped receiver out of its own texel. PCF takes five bilinear compares on
// a disk of `radius` texels: its footprint reaches further, so it needs more.
// VSM compares with the blurred mean (its receivers are in the map too):
// Chebyshev's bound needs no depth bias, the normal offset keeps the mean
// below the receiver on slopes.
export const BIAS = {
  basic: { normal: 0.5, depth: 0.5 },
  pcf: { normal: 1.0, depth: 0.5 },
  vsm: { normal: 1.0, depth: 0.0 },
};

/** hybrid's row-major [[...4], ...4] as a three.js Matrix4 (Matrix4.set takes row-major arguments). */
export function rowMajor(rows) {
  if (rows.length !== 4 || rows.some((r) => r.length !== 4)) throw new Error("expected a 4x4 matrix (list of 4 rows)");
  return new THREE.Matrix4().set(...rows.flat());
}

// What --mistake fromarray-camera / fromarray-light does: hybrid's rows read as three.js's columns (a transpose).
const columnMajorMistake = (rows) => new THREE.Matrix4().fromArray(rows.flat());

/** A three.js Matrix4 as hybrid's row-major list of rows (Matrix4.elements is column-major). */
function rows(m) {
  const e = m.elements;
  return [0, 1, 2, 3].map((r) => [0, 1, 2, 3].map((c) => e[c * 4 + r]));
}

const visibilityVertex = /* glsl */ `
#include <common>
#include <shadowmap_pars_vertex>
void main() {
  #include <beginnormal_vertex>
  #include <defaultnormal_vertex>
  #include <begin_vertex>
  #include <project_vertex>
  #include <worldpos_vertex>
  #include <shadowmap_vertex>
}`;

// Only the shadow factor: three.js's own getShadowMask() (the product over the
// lights that cast shadows; one light casts at a time here), nothing else.
const visibilityFragment = /* glsl */ `
#include <common>
#include <packing>
uniform bool receiveShadow;
#include <shadowmap_pars_fragment>
#include <shadowmask_pars_fragment>
void main() {
  float visibility = getShadowMask();
  gl_FragColor = vec4(visibility, visibility, visibility, 1.0);
}`;

function visibilityMaterial() {
  return new THREE.ShaderMaterial({
    lights: true, // three.js fills in the shadow matrices, maps and biases
    uniforms: THREE.UniformsUtils.clone(THREE.UniformsLib.lights),
    vertexShader: visibilityVertex,
    fragmentShader: visibilityFragment,
    toneMapped: false,
  });
}

// World position per pixel (w = 1 where covered): the receivers a fitted light box must hold.
function positionMaterial() {
  return new THREE.ShaderMaterial({
    vertexShader: `varying vec3 vWorld; void main() { vec4 w = modelMatrix * vec4(position, 1.0); vWorld = w.xyz; gl_Position = projectionMatrix * viewMatrix * w; }`,
    fragmentShader: `varying vec3 vWorld; void main() { gl_FragColor = vec4(vWorld, 1.0); }`,
    side: THREE.DoubleSide,
    toneMapped: false,
  });
}

/** Render `scene` with `camera` into a float target and read it back as RGBA float32, row 0 at the TOP. */
function readBack(renderer, scene, camera, width, height, flip = true) {
  const target = new THREE.WebGLRenderTarget(width, height, { type: THREE.FloatType, samples: 0, depthBuffer: true });
  renderer.setRenderTarget(target);
  renderer.setClearColor(0x000000, 0);
  renderer.clear();
  renderer.render(scene, camera);
  const bottomUp = new Float32Array(width * height * 4);
  renderer.readRenderTargetPixels(target, 0, 0, width, height, bottomUp); // glReadPixels: row 0 is the BOTTOM
  renderer.setRenderTarget(null);
  target.dispose();
  if (!flip) return bottomUp; // --mistake no-flip
  const topDown = new Float32Array(bottomUp.length);
  const row = width * 4;
  for (let y = 0; y < height; y++) topDown.set(bottomUp.subarray((height - 1 - y) * row, (height - y) * row), y * row);
  return topDown;
}

/** The camera of camera.json, exactly: its matrices, never recomputed from fov and aspect. */
function jsonCamera(doc, read = rowMajor) {
  const view = read(doc.view);
  const projection = read(doc.projection);
  const camera = new THREE.PerspectiveCamera();
  camera.matrixAutoUpdate = false;
  camera.matrixWorldAutoUpdate = false; // the renderer would recompute matrixWorldInverse from matrixWorld
  camera.matrix.copy(view).invert();
  camera.matrixWorld.copy(camera.matrix);
  camera.matrixWorldInverse.copy(view);
  camera.projectionMatrix.copy(projection);
  camera.projectionMatrixInverse.copy(projection).invert(); // three.js reads it (frustum, raycasting): set it with the projection
  return camera; // never call updateProjectionMatrix(): it would rebuild the projection from fov/aspect
}

function viewProjection(camera) {
  return new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse);
}

function largestDifference(a, b) {
  let worst = 0;
  for (let i = 0; i < 16; i++) worst = Math.max(worst, Math.abs(a.elements[i] - b.elements[i]) / Math.max(1, Math.abs(b.elements[i])));
  return worst;
}

// three.js's GLTFLoader names objects through PropertyBinding.sanitizeNodeName.
const sanitized = (name) => THREE.PropertyBinding.sanitizeNodeName(name || "");

function lightDirection(light) {
  const from = new THREE.Vector3().setFromMatrixPosition(light.matrixWorld);
  const to = new THREE.Vector3().setFromMatrixPosition(light.target.matrixWorld);
  return to.sub(from).normalize();
}

/** A three.js light built from a camera.json light entry (position and target for a spot, a direction for a sun). */
function jsonLight(entry, sceneCentre, sceneRadius) {
  let light;
  if (entry.type === "directional") {
    light = new THREE.DirectionalLight(0xffffff, entry.intensity ?? 1);
    const d = new THREE.Vector3(...entry.direction).normalize();
    light.position.copy(sceneCentre).addScaledVector(d, -2 * sceneRadius);
    light.target.position.copy(sceneCentre);
  } else if (entry.type === "spot") {
    light = new THREE.SpotLight(0xffffff, entry.intensity ?? 1);
    light.position.set(...entry.position);
    light.target.position.set(...entry.target);
    light.angle = THREE.MathUtils.degToRad(entry.fov_degrees / 2); // three.js's angle is the half-angle; hybrid's fov the full cone
  } else if (entry.type === "point") {
    light = new THREE.PointLight(0xffffff, entry.intensity ?? 1);
    light.position.set(...entry.position);
  } else {
    throw new Error(`light ${entry.name}: a ${entry.type} light has no three.js shadow map here`);
  }
  light.name = entry.name;
  return light;
}

/** hybrid's own fit of a directional light's box (hybrid/raster/light_space.py, fit_directional): square around the receivers, depth over the scene. */
function fittedDirectional(direction, receivers, bounds) {
  const centre = bounds.getCenter(new THREE.Vector3());
  const radius = Math.max(bounds.getSize(new THREE.Vector3()).length() / 2, 1e-6);
  const eye = centre.clone().addScaledVector(direction, -2 * radius);
  const up = Math.abs(direction.y) > 0.99 ? new THREE.Vector3(1, 0, 0) : new THREE.Vector3(0, 1, 0);
  const view = new THREE.Matrix4().lookAt(eye, centre, up).setPosition(eye).invert();
  const lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
  const p = new THREE.Vector3();
  for (let i = 0; i < receivers.length; i += 3) {
    p.set(receivers[i], receivers[i + 1], receivers[i + 2]).applyMatrix4(view);
    lo[0] = Math.min(lo[0], p.x); lo[1] = Math.min(lo[1], p.y); hi[0] = Math.max(hi[0], p.x); hi[1] = Math.max(hi[1], p.y);
  }
  const half = (Math.max(hi[0] - lo[0], hi[1] - lo[1]) / 2) * 1.02;
  const mid = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2];
  const [near, far] = depthRange(view, bounds);
  const projection = new THREE.Matrix4().makeOrthographic(mid[0] - half, mid[0] + half, mid[1] + half, mid[1] - half, near, far);
  return { view, projection };
}

function fittedSpot(light, bounds) {
  const eye = new THREE.Vector3().setFromMatrixPosition(light.matrixWorld);
  const target = new THREE.Vector3().setFromMatrixPosition(light.target.matrixWorld);
  const axis = target.clone().sub(eye).normalize();
  const up = Math.abs(axis.y) > 0.99 ? new THREE.Vector3(1, 0, 0) : new THREE.Vector3(0, 1, 0);
  const view = new THREE.Matrix4().lookAt(eye, target, up).setPosition(eye).invert();
  const far = Math.max(depthRange(view, bounds)[1], 1e-3);
  const near = far * 1e-3;
  const f = 1 / Math.tan(light.angle); // the cone's half-angle: the map's frustum is the whole cone
  const projection = new THREE.Matrix4().set(f, 0, 0, 0, 0, f, 0, 0, 0, 0, -(far + near) / (far - near), (-2 * far * near) / (far - near), 0, 0, -1, 0);
  return { view, projection };
}

function depthRange(view, bounds) {
  let near = Infinity, far = -Infinity;
  for (const x of [bounds.min.x, bounds.max.x]) for (const y of [bounds.min.y, bounds.max.y]) for (const z of [bounds.min.z, bounds.max.z]) {
    const depth = -new THREE.Vector3(x, y, z).applyMatrix4(view).z;
    near = Math.min(near, depth); far = Math.max(far, depth);
  }
  return [Math.max(near * 0.99, 0), far * 1.01];
}

/** The light frustum of a camera.json light entry, where the export wrote one (`shadow_map`, `frustum` or `view`/`projection`). */
function exportedFrustum(entry, read = rowMajor) {
  for (const f of [entry?.shadow_map, entry?.frustum, entry?.shadow, entry]) {
    if (f && Array.isArray(f.view) && Array.isArray(f.projection)) return { view: read(f.view), projection: read(f.projection) };
  }
  return null;
}

/**
 * Pin a light's shadow camera to (view, projection): three.js otherwise rebuilds it every frame from the
 * light's position and target (LightShadow.updateMatrices) and its projection from left/right/... or fov
 * (updateProjectionMatrix, called when the map is created).
 */
function pinShadowCamera(light, view, projection) {
  const shadow = light.shadow;
  const camera = shadow.camera;
  camera.matrixAutoUpdate = false;
  camera.matrixWorldAutoUpdate = false;
  shadow.updateMatrices = function () {
    camera.matrixWorldInverse.copy(view);
    camera.matrixWorld.copy(view).invert();
    camera.projectionMatrix.copy(projection);
    camera.projectionMatrixInverse.copy(projection).invert();
    const clip = new THREE.Matrix4().multiplyMatrices(projection, view);
    this.getFrustum().setFromProjectionMatrix(clip); // what the shadow pass culls casters by
    // texture coordinates and depth in [0, 1]: the GL clip cube's [-1, 1] halved and shifted
    this.matrix.set(0.5, 0, 0, 0.5, 0, 0.5, 0, 0.5, 0, 0, 0.5, 0.5, 0, 0, 0, 1).multiply(clip);
  };
}

/** World size of one texel of a map of `size` texels, and the map's depth extent, at the middle of the receivers. */
function texelScale(view, projection, size, centre) {
  const p = projection.elements; // column-major: p[0] is row 0, column 0
  const orthographic = p[15] === 1 && p[11] === 0;
  if (orthographic) return { texel: 2 / p[0] / size, depth: 2 / Math.abs(p[10]) };
  const distance = -centre.clone().applyMatrix4(view).z; // perspective: at the receivers' middle
  const [a, b] = [p[10], p[14]]; // z_ndc = (a z + b) / -z, z = -distance
  const dDepth01 = 0.5 * Math.abs(b) / (distance * distance); // d(depth in [0, 1]) / d(distance)
  return { texel: (2 * distance) / p[0] / size, depth: 1 / dDepth01 };
}

/** float32 values as base64 of their little-endian bytes (what page.evaluate can hand back). */
function base64(values) {
  const bytes = new Uint8Array(values.buffer, values.byteOffset, values.byteLength);
  let text = "";
  for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
  return btoa(text);
}

export async function renderVisibility(config) {
  const doc = await (await fetch("/export/camera.json")).json();
  const [width, height] = doc.resolution;
  const gltf = await new GLTFLoader().loadAsync("/export/scene.glb");
  const scene = gltf.scene;
  scene.updateMatrixWorld(true);

  const meshes = [];
  scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  for (const mesh of meshes) {
    if (!mesh.geometry.attributes.normal) {
      // hybrid's normals are per triangle (the geometric normal): split shared vertices, then face normals
      mesh.geometry = mesh.geometry.index ? mesh.geometry.toNonIndexed() : mesh.geometry;
      mesh.geometry.computeVertexNormals();
    }
    mesh.castShadow = true;
    mesh.receiveShadow = true;
    mesh.frustumCulled = false;
  }
  const bounds = new THREE.Box3().setFromObject(scene);
  const centre = bounds.getCenter(new THREE.Vector3());
  const radius = bounds.getSize(new THREE.Vector3()).length() / 2;

  // The camera: the GLB's where it has one (then held to camera.json's matrices), else camera.json's.
  const notes = [];
  const mistake = config.mistake ?? "none";
  if (mistake !== "none") notes.push(`MISTAKE ${mistake}: a wrong buffer on purpose, for hybrid compare to refuse`);
  const useGlbCamera = config.camera !== "json" && gltf.cameras.length > 0 && mistake !== "fromarray-camera";
  if (config.camera === "glb" && gltf.cameras.length === 0) throw new Error("scene.glb has no camera (--camera glb)");
  let camera;
  if (useGlbCamera) {
    camera = gltf.cameras[0];
    camera.aspect = width / height; // the image's, whatever the file's aspectRatio
    camera.updateProjectionMatrix();
    camera.updateMatrixWorld(true);
    const off = largestDifference(viewProjection(camera), viewProjection(jsonCamera(doc)));
    notes.push(`camera: scene.glb's "${camera.name}" (its projection and view differ from camera.json's by ${off.toExponential(1)})`);
    if (off > 1e-4) throw new Error(`scene.glb's camera differs from camera.json's by ${off.toExponential(2)} (relative): the buffers would not register`);
  } else {
    camera = jsonCamera(doc, mistake === "fromarray-camera" ? columnMajorMistake : rowMajor);
    notes.push(gltf.cameras.length ? "camera: camera.json's matrices (--camera json)" : "camera: camera.json's matrices (scene.glb has no camera)");
  }

  // The lights: the GLB's KHR_lights_punctual lights where it has them (matched to camera.json's by name), else camera.json's.
  const glbLights = [];
  scene.traverse((o) => { if (o.isDirectionalLight || o.isSpotLight || o.isPointLight) glbLights.push(o); });
  if (config.lights === "glb" && glbLights.length === 0) throw new Error("scene.glb has no lights (--lights glb)");
  const useGlbLights = config.lights !== "json" && glbLights.length > 0;
  const lights = [];
  for (const [index, entry] of doc.lights.entries()) {
    let light;
    if (useGlbLights) {
      light = glbLights.find((l) => l.name === entry.name || l.name === sanitized(entry.name) || l.parent?.name === sanitized(entry.name));
      if (!light && glbLights.length === doc.lights.length) light = glbLights[index];
      if (!light) throw new Error(`camera.json's light ${entry.name} is not among scene.glb's lights (${glbLights.map((l) => l.name).join(", ")})`);
      if (entry.direction) {
        const angle = lightDirection(light).angleTo(new THREE.Vector3(...entry.direction).normalize());
        if (angle > 1e-4) throw new Error(`light ${entry.name}: scene.glb's direction is ${angle.toExponential(2)} rad from camera.json's`);
      }
      notes.push(`light ${entry.name}: scene.glb's ${light.type} "${light.name}"`);
    } else {
      light = jsonLight(entry, centre, radius);
      scene.add(light, light.target);
      notes.push(`light ${entry.name}: built from camera.json (scene.glb has ${glbLights.length ? "other" : "no"} lights)`);
    }
    light.updateMatrixWorld(true);
    light.target.updateMatrixWorld(true);
    lights.push({ entry, light });
  }

  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true, powerPreference: "high-performance" });
  renderer.setPixelRatio(1);
  renderer.setSize(width, height, false);
  renderer.toneMapping = THREE.NoToneMapping; // tone mapping or sRGB encoding would bend the values: the targets are linear floats
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.shadowMap.enabled = true;
  const gl = renderer.getContext();
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  const glRenderer = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);

  // The receivers the camera sees, for lights whose box the export does not give.
  let receivers = null;
  const needReceivers = lights.some(({ entry, light }) => !exportedFrustum(entry) && light.isDirectionalLight);
  if (needReceivers) {
    const material = positionMaterial();
    const saved = meshes.map((m) => m.material);
    meshes.forEach((m) => (m.material = material));
    renderer.shadowMap.enabled = false;
    const pixels = readBack(renderer, scene, camera, width, height);
    renderer.shadowMap.enabled = true;
    meshes.forEach((m, i) => (m.material = saved[i]));
    const points = [];
    for (let i = 0; i < pixels.length; i += 4) if (pixels[i + 3] > 0.5) points.push(pixels[i], pixels[i + 1], pixels[i + 2]);
    receivers = points;
  }

  const frusta = {};
  for (const { entry, light } of lights) {
    let frustum = exportedFrustum(entry, mistake === "fromarray-light" ? columnMajorMistake : rowMajor);
    if (frustum) notes.push(`light ${entry.name}: shadow camera from camera.json's frustum`);
    else if (light.isDirectionalLight) {
      frustum = fittedDirectional(lightDirection(light), receivers, bounds);
      notes.push(`light ${entry.name}: shadow camera fitted here to the ${receivers.length / 3} receivers seen (camera.json has no frustum)`);
    } else if (light.isSpotLight) {
      frustum = fittedSpot(light, bounds);
      notes.push(`light ${entry.name}: shadow camera from the spot's cone (camera.json has no frustum)`);
    }
    if (frustum) pinShadowCamera(light, frustum.view, frustum.projection);
    else {
      light.shadow.camera.near = radius * 1e-3; // a point light's cube: three.js's own six cameras, over the whole scene
      light.shadow.camera.far = radius * 4;
      notes.push(`light ${entry.name}: three.js's own cube shadow camera (near ${light.shadow.camera.near.toPrecision(3)}, far ${light.shadow.camera.far.toPrecision(3)})`);
    }
    frusta[entry.name] = frustum ? { view: rows(frustum.view), projection: rows(frustum.projection) } : null;
  }

  // The visibility material takes each mesh's sidedness from its glTF material (hybrid's scene.glb: double-sided,
  // as hybrid culls nothing), so three.js draws the faces into the camera view and the shadow map as it would.
  const materials = {};
  for (const mesh of meshes) {
    const loaded = Array.isArray(mesh.material) ? mesh.material[0] : mesh.material;
    const side = config.side === "double" ? THREE.DoubleSide : config.side === "front" ? THREE.FrontSide : loaded.side;
    materials[side] ??= Object.assign(visibilityMaterial(), { side });
    mesh.material = materials[side];
  }
  const buffers = [];
  for (const { entry, light } of lights) {
    for (const other of lights) other.light.castShadow = other.light === light; // one light's shadow factor at a time
    for (const { type, size } of config.buffers) {
      if (type === "vsm" && light.isPointLight) { notes.push(`light ${entry.name}: three.js has no VSM for point lights, skipped`); continue; }
      const shadow = light.shadow;
      shadow.map?.dispose();
      shadow.map = null; // a new map of the new size and type
      shadow.mapPass?.dispose();
      shadow.mapPass = null;
      shadow.mapSize.set(size, size);
      const frustum = frusta[entry.name];
      const scale = frustum ? texelScale(rowMajor(frustum.view), rowMajor(frustum.projection), size, centre) : { texel: 0, depth: 1 };
      const bias = { ...BIAS[type], ...(config.bias?.[type] ?? {}) };
      shadow.normalBias = bias.normal * scale.texel;
      shadow.bias = -bias.depth * scale.texel / scale.depth;
      renderer.shadowMap.type = TYPES[type];
      renderer.shadowMap.needsUpdate = true;
      Object.values(materials).forEach((m) => (m.needsUpdate = true)); // the sampler type differs between PCF and the others
      const t0 = performance.now();
      const pixels = readBack(renderer, scene, camera, width, height, mistake !== "no-flip");
      const ms = performance.now() - t0;
      const values = new Float32Array(width * height);
      for (let i = 0; i < values.length; i++) values[i] = pixels[i * 4];
      buffers.push({
        light: entry.name, type, size, ms,
        normal_bias: shadow.normalBias, bias: shadow.bias, texel: scale.texel,
        data: base64(values),
      });
    }
  }
  renderer.dispose();
  const sides = Object.keys(materials).map((side) => ({ [THREE.FrontSide]: "front", [THREE.BackSide]: "back", [THREE.DoubleSide]: "double" })[side]);
  notes.push(`faces: ${sides.join(", ")}-sided materials (${config.side === "glb" || !config.side ? "scene.glb's" : "--side"})`);
  return { width, height, glRenderer, three: THREE.REVISION, notes, frusta, buffers };
}

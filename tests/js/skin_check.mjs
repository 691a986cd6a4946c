// three.js checks of rigged glTF files, with GLTFLoader under Node (no DOM):
//  1. skinning at the bind pose reproduces the rest positions (1e-4 of the size);
//  2. rotating a joint moves exactly the vertices weighted to it or its descendants;
//  3. every animation clip binds to the joints and plays with finite, moving vertices,
//     while unskinned meshes (a ground piece's node) stay where they are.
// three.js skins with JOINTS_0/WEIGHTS_0 only; files with JOINTS_1 are skinned here
// with all eight slots from three's bone matrices instead.
// Usage: node skin_check.mjs [--require-animation] FILE.glb|FILE.gltf ...
import fs from 'fs';
import path from 'path';
import { pathToFileURL } from 'url';
import { exitUnlessNpmPackages } from './npm_ready.mjs';

// The two browser globals GLTFLoader's FileLoader touches when it fetches data: URIs.
globalThis.self ??= globalThis;
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};

const prefix = process.env.AUTORIG_NODE_PREFIX || process.cwd();
exitUnlessNpmPackages(prefix);
const mod = (p) => pathToFileURL(path.join(prefix, 'node_modules', p)).href;
const THREE = await import(mod('three/build/three.module.js'));
const { GLTFLoader } = await import(mod('three/examples/jsm/loaders/GLTFLoader.js'));

let requireAnimation = false;
const files = [];
for (const a of process.argv.slice(2)) {
  if (a === '--require-animation') requireAnimation = true;
  else files.push(a);
}

function fail(file, msg) {
  throw new Error(`${file}: ${msg}`);
}

// The glTF JSON and its buffers, straight from the file (GLB or .gltf with data: URIs).
function rawFile(file) {
  const buf = fs.readFileSync(file);
  let json, bin = null;
  if (buf.readUInt32LE(0) === 0x46546c67) {
    const jsonLen = buf.readUInt32LE(12);
    json = JSON.parse(buf.subarray(20, 20 + jsonLen).toString('utf8'));
    const at = 20 + jsonLen;
    if (at + 8 <= buf.length) bin = buf.subarray(at + 8, at + 8 + buf.readUInt32LE(at));
  } else {
    json = JSON.parse(buf.toString('utf8'));
  }
  const buffers = json.buffers.map((b) =>
    b.uri === undefined ? bin : Buffer.from(b.uri.slice(b.uri.indexOf(',') + 1), 'base64'));
  return { json, buffers };
}

// Values of one accessor as a flat Float64Array (tightly packed views only, as ours are).
function rawAccessor(raw, index) {
  const a = raw.json.accessors[index];
  const v = raw.json.bufferViews[a.bufferView];
  const size = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT4: 16 }[a.type];
  const Type = { 5121: Uint8Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array }[a.componentType];
  if (v.byteStride && v.byteStride !== size * Type.BYTES_PER_ELEMENT) throw new Error('strided accessor');
  const b = raw.buffers[v.buffer];
  const start = b.byteOffset + (v.byteOffset || 0) + (a.byteOffset || 0);
  const arr = new Type(b.buffer.slice(start, start + a.count * size * Type.BYTES_PER_ELEMENT));
  return { count: a.count, getComponent: (i, k) => arr[i * size + k] };
}

async function load(file) {
  const buf = fs.readFileSync(file);
  const data = file.toLowerCase().endsWith('.gltf')
    ? buf.toString('utf8')
    : buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  const loader = new GLTFLoader();
  return new Promise((resolve, reject) => loader.parse(data, '', resolve, reject));
}

// Skinned position of vertex i, using up to 8 influences (skinIndex/skinWeight and,
// when present, the JOINTS_1/WEIGHTS_1 attributes that three.js leaves unused).
const _m = new THREE.Matrix4();
const _v = new THREE.Vector3();
const _acc = new THREE.Vector3();
function skinned(mesh, extra, i, target) {
  const g = mesh.geometry;
  if (!extra) return mesh.getVertexPosition(i, target);
  const rest = new THREE.Vector3().fromBufferAttribute(g.attributes.position, i).applyMatrix4(mesh.bindMatrix);
  _acc.set(0, 0, 0);
  const bones = mesh.skeleton.bones, inv = mesh.skeleton.boneInverses;
  for (const [ji, wi] of extra) {
    for (let k = 0; k < 4; ++k) {
      const w = wi.getComponent(i, k);
      if (w === 0) continue;
      const b = ji.getComponent(i, k);
      _m.multiplyMatrices(bones[b].matrixWorld, inv[b]);
      _acc.addScaledVector(_v.copy(rest).applyMatrix4(_m), w);
    }
  }
  return target.copy(_acc).applyMatrix4(mesh.bindMatrixInverse);
}

function positions(mesh, extra) {
  const n = mesh.geometry.attributes.position.count;
  const out = new Float64Array(n * 3);
  const v = new THREE.Vector3();
  for (let i = 0; i < n; ++i) {
    skinned(mesh, extra, i, v);
    out[3 * i] = v.x; out[3 * i + 1] = v.y; out[3 * i + 2] = v.z;
  }
  return out;
}

async function check(file) {
  const gltf = await load(file);
  const scene = gltf.scene;
  const meshes = [];
  scene.traverse((o) => { if (o.isSkinnedMesh) meshes.push(o); });
  if (meshes.length === 0) fail(file, 'no SkinnedMesh');
  const mesh = meshes[0];
  const g = mesh.geometry;
  const n = g.attributes.position.count;
  const bones = mesh.skeleton.bones;

  // The file's own JOINTS/WEIGHTS accessors: GLTFLoader renormalizes skinWeight to
  // the first four slots, which hides a wrong sum and drops JOINTS_1/WEIGHTS_1.
  const file_data = rawFile(file);
  const prim = file_data.json.meshes[gltf.parser.associations.get(mesh).meshes].primitives[0];
  const acc = (name) => rawAccessor(file_data, prim.attributes[name]);
  const raw = [[acc('JOINTS_0'), acc('WEIGHTS_0')]];
  if ('JOINTS_1' in prim.attributes) raw.push([acc('JOINTS_1'), acc('WEIGHTS_1')]);
  const extra = raw.length > 1 ? raw : null;

  const rest = g.attributes.position;
  const box = new THREE.Box3().setFromBufferAttribute(rest);
  const diag = box.getSize(new THREE.Vector3()).length();

  // Per vertex: influences (all slots).
  const influences = [];
  for (let i = 0; i < n; ++i) {
    const list = [];
    let sum = 0;
    for (const [ji, wi] of raw)
      for (let k = 0; k < 4; ++k) {
        const w = wi.getComponent(i, k);
        if (w !== 0) list.push([ji.getComponent(i, k), w]);
        sum += w;
      }
    if (Math.abs(sum - 1) > 1e-5) fail(file, `vertex ${i} weights sum to ${sum}`);
    influences.push(list);
  }

  // 1. Bind pose.
  scene.updateMatrixWorld(true);
  const bind = positions(mesh, extra);
  let worst = 0;
  for (let i = 0; i < n; ++i)
    for (let c = 0; c < 3; ++c) worst = Math.max(worst, Math.abs(bind[3 * i + c] - rest.getComponent(i, c)));
  if (!(worst <= 1e-4 * diag)) fail(file, `bind pose differs from rest by ${worst} (size ${diag})`);

  // 2. Rotating each joint moves exactly its (and its descendants') vertices.
  const index = new Map(bones.map((b, i) => [b, i]));
  const subtree = (b) => {
    const s = new Set();
    b.traverse((o) => { if (index.has(o)) s.add(index.get(o)); });
    return s;
  };
  const axis = new THREE.Vector3(1, 2, 3).normalize();
  const q = new THREE.Quaternion().setFromAxisAngle(axis, 0.7);
  let checked = 0;
  for (const b of bones) {
    const sub = subtree(b);
    const weight = new Float64Array(n);
    let any = false;
    for (let i = 0; i < n; ++i)
      for (const [j, w] of influences[i]) if (sub.has(j)) { weight[i] += w; any = true; }
    if (!any) continue;
    const saved = b.quaternion.clone();
    b.quaternion.multiply(q);
    scene.updateMatrixWorld(true);
    const moved = positions(mesh, extra);
    b.quaternion.copy(saved);
    scene.updateMatrixWorld(true);
    // The subtree turns rigidly by 0.7 rad about the joint, around the local axis
    // expressed in world space: a vertex at distance r from that line moves by
    // exactly w * 2 r sin(0.35), w = its weight on the subtree.
    const center = new THREE.Vector3().setFromMatrixPosition(b.matrixWorld);
    const worldAxis = axis.clone().applyQuaternion(b.getWorldQuaternion(new THREE.Quaternion()));
    let strays = 0, stuck = 0;
    const p = new THREE.Vector3();
    for (let i = 0; i < n; ++i) {
      const d = Math.hypot(moved[3 * i] - bind[3 * i], moved[3 * i + 1] - bind[3 * i + 1], moved[3 * i + 2] - bind[3 * i + 2]);
      if (weight[i] === 0) {
        if (d > 1e-6 * diag) ++strays;
      } else {
        p.set(bind[3 * i], bind[3 * i + 1], bind[3 * i + 2]).sub(center);
        const r = p.sub(worldAxis.clone().multiplyScalar(p.dot(worldAxis))).length();
        const expected = weight[i] * 2 * r * Math.sin(0.35);
        if (Math.abs(d - expected) > 1e-4 * diag + 1e-3 * expected) ++stuck;
      }
    }
    if (strays > 0) fail(file, `rotating ${b.name} moved ${strays} vertices not weighted to it or below`);
    if (stuck > 0) fail(file, `rotating ${b.name} moved ${stuck} weighted vertices by the wrong amount`);
    ++checked;
  }
  if (checked === 0) fail(file, 'no joint has weights');

  // 3. Animations.
  if (requireAnimation && gltf.animations.length === 0) fail(file, 'no animation clip');
  const statics = [];
  scene.traverse((o) => { if (o.isMesh && !o.isSkinnedMesh) statics.push(o); });
  for (const o of statics)
    for (let a = o.parent; a; a = a.parent) if (a.isBone) fail(file, `unskinned mesh ${o.name} hangs under joint ${a.name}`);
  const staticRest = statics.map((o) => o.matrixWorld.clone());
  for (const clip of gltf.animations) {
    for (const track of clip.tracks) {
      const node = track.name.slice(0, track.name.lastIndexOf('.'));
      if (!scene.getObjectByName(node) && !scene.getObjectByProperty('uuid', node))
        fail(file, `clip ${clip.name}: track ${track.name} has no target`);
    }
    const mixer = new THREE.AnimationMixer(scene);
    mixer.clipAction(clip).play();
    let maxMove = 0;
    const steps = 8;
    for (let s = 0; s <= steps; ++s) {
      mixer.setTime((clip.duration * s) / steps);
      scene.updateMatrixWorld(true);
      const p = positions(mesh, extra);
      const b = new THREE.Box3();
      for (let i = 0; i < n; ++i) {
        if (!Number.isFinite(p[3 * i]) || !Number.isFinite(p[3 * i + 1]) || !Number.isFinite(p[3 * i + 2]))
          fail(file, `clip ${clip.name}: non-finite vertex ${i} at t=${mixer.time}`);
        b.expandByPoint(new THREE.Vector3(p[3 * i], p[3 * i + 1], p[3 * i + 2]));
        maxMove = Math.max(maxMove, Math.hypot(p[3 * i] - bind[3 * i], p[3 * i + 1] - bind[3 * i + 1], p[3 * i + 2] - bind[3 * i + 2]));
      }
      statics.forEach((o, k) => {
        if (!o.matrixWorld.equals(staticRest[k])) fail(file, `clip ${clip.name}: unskinned mesh ${o.name} moves`);
      });
      // The body keeps its size (no exploding limbs); it may travel.
      const size = b.getSize(new THREE.Vector3()).length();
      if (!(size < 2.5 * diag)) fail(file, `clip ${clip.name}: posed size ${size} vs rest ${diag} at t=${mixer.time}`);
    }
    if (!(maxMove > 1e-2 * diag)) fail(file, `clip ${clip.name}: vertices do not move (max ${maxMove})`);
    mixer.stopAllAction();
    mixer.uncacheRoot(scene);
    console.log(`${file}: clip ${clip.name}: ${clip.tracks.length} tracks, ${clip.duration.toFixed(2)} s, max move ${(maxMove / diag).toFixed(3)} of size`);
  }
  console.log(`${file}: ${n} vertices, ${bones.length} joints, bind error ${(worst / diag).toExponential(2)} of size, ${checked} joints rotated, ${gltf.animations.length} clips, ${statics.length} unskinned meshes: ok`);
}

let failed = false;
for (const f of files) {
  try {
    await check(f);
  } catch (e) {
    console.error(String(e.message || e));
    failed = true;
  }
}
process.exit(failed ? 1 : 0);

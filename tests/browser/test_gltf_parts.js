#!/usr/bin/env node
// `cefm segment --node-per-part` GLBs as three.js's GLTFLoader (node_modules/three, the
// version `cefm view` embeds) reads them in headless Chromium, offline: every request the
// page makes is answered from the source tree or the output folder, and any other is a
// failure. Per mesh instance of the input, the loaded scene must hold one object per part,
// named "<node>.part<N>" (kept in userData.name: three.js drops the dot from object names)
// under the object of the instance's node, each a Mesh (or, for a part spanning several
// primitives, a Group of one Mesh per primitive), and no other Mesh; the parts' triangles
// add up to the input's; skinned inputs give SkinnedMeshes bound to the skin's bones,
// morphing ones meshes with their morph targets and weight tracks per part. The expected
// parts come from the input's JSON and the .seg labels alone: the default scene walked
// depth first, children in order, triangles per primitive counted from its accessors.
//
// Usage: node tests/browser/test_gltf_parts.js CEFM DATA_DIR OUT_DIR [CASE...]
// Exit 0 passed, 1 failed, 77 skipped (chromium, puppeteer-core, three.js or the data missing
// outside CI; under CI=true that fails instead, as tests/require.sh does).
'use strict';

const fs = require('fs');
const path = require('path');
const { execFileSync } = require('child_process');

const harness = require('./harness');
const { check, missing, root } = harness;

const { cefm, dataDir, outDir, only } = harness.args('test_gltf_parts.js');
const threeDir = path.join(root, 'node_modules', 'three');
const tools = harness.browserTools();
if (!fs.existsSync(path.join(threeDir, 'examples', 'jsm', 'loaders', 'GLTFLoader.js'))) {
  missing('three.js missing: ' + threeDir + ' (npm ci in the source tree)');
}
const assimp = '/usr/share/assimp/models/glTF2';
const cases = [
  // name, input, what it stands for
  { name: 'engine', input: path.join(dataDir, 'gltf', '2CylinderEngine.glb'), kind: 'multi-node' },
  { name: 'cesium_man', input: path.join(dataDir, 'gltf', 'CesiumMan.glb'), kind: 'skinned' },
  { name: 'brain_stem', input: path.join(dataDir, 'gltf', 'BrainStem.glb'), kind: 'skinned' },
  { name: 'morph_cube', input: path.join(assimp, 'glTF-Sample-Models', 'AnimatedMorphCube-glTF', 'AnimatedMorphCube.gltf'), kind: 'morph' },
  // The default output (labels as _FEATURE_ID_0), which three.js must read as well.
  { name: 'labelled', input: path.join(dataDir, 'gltf', 'CesiumMan.glb'), kind: 'labelled' },
].filter((c) => only.length === 0 || only.includes(c.name));
for (const c of cases) {
  if (!fs.existsSync(c.input)) {
    missing(c.input + ' missing (' + (c.input.startsWith(assimp) ? 'Debian package assimp-testmodels' : 'test data, CEFM_DATA_DIR') + ')');
  }
}

// The JSON of a .gltf or .glb.
function gltfJson(file) {
  const bytes = fs.readFileSync(file);
  if (file.endsWith('.gltf')) return JSON.parse(bytes.toString('utf8'));
  const length = bytes.readUInt32LE(12);
  return JSON.parse(bytes.subarray(20, 20 + length).toString('utf8'));
}

// The triangles of a primitive as cefm counts them: lists, strips and fans with POSITION;
// other modes have none.
function primitiveTriangles(j, prim) {
  const mode = prim.mode === undefined ? 4 : prim.mode;
  if (![4, 5, 6].includes(mode) || prim.attributes.POSITION === undefined) return 0;
  const n = prim.indices !== undefined ? j.accessors[prim.indices].count : j.accessors[prim.attributes.POSITION].count;
  return mode === 4 ? Math.floor(n / 3) : Math.max(n - 2, 0);
}

// The parts the output must have: per mesh instance of the default scene (depth first,
// children in order), the distinct labels of its triangles, as { name, parent } pairs.
function expectedParts(j, labels) {
  const scene = j.scenes[j.scene === undefined ? 0 : j.scene];
  const parts = [];
  let at = 0;
  const stack = scene.nodes.slice().reverse();
  while (stack.length > 0) {
    const index = stack.pop();
    const node = j.nodes[index];
    for (const c of (node.children || []).slice().reverse()) stack.push(c);
    if (node.mesh === undefined) continue;
    const mesh = j.meshes[node.mesh];
    let count = 0;
    for (const p of mesh.primitives) count += primitiveTriangles(j, p);
    const distinct = [...new Set(labels.slice(at, at + count))].sort((a, b) => a - b);
    at += count;
    const base = node.name || mesh.name || 'node' + index;
    for (const l of distinct) parts.push({ name: base + '.part' + l, parent: index, skinned: node.skin !== undefined, morph: mesh.primitives.some((p) => (p.targets || []).length > 0) });
  }
  return { parts, triangles: at };
}

// What three.js made of the GLB, run in the page: the part objects (userData.name ending
// in .part<N>) with their node and parent node indices, their meshes and what those are.
const kPage = `<!doctype html><html><head><meta charset="utf-8"><link rel="icon" href="data:,">
<script type="importmap">{"imports": {"three": "/three/build/three.module.js", "three/addons/": "/three/examples/jsm/"}}</script>
</head><body style="margin:0"><script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
try {
  const gltf = await new GLTFLoader().loadAsync('/model.glb');
  const assoc = (o) => (o && gltf.parser.associations.has(o) ? gltf.parser.associations.get(o).nodes : undefined);
  const parts = [];
  let meshes = 0, outside = 0, featureIds = 0;
  gltf.scene.traverse((o) => {
    if (!o.isMesh) return;
    ++meshes;
    if (o.geometry.attributes._feature_id_0) ++featureIds;
    let p = o;
    while (p && !/\\.part\\d+$/.test(p.userData.name || '')) p = p.parent;
    if (!p) ++outside;
  });
  gltf.scene.traverse((o) => {
    const name = o.userData.name || '';
    if (!/\\.part\\d+$/.test(name)) return;
    const ms = o.isMesh ? [o] : o.children.filter((c) => c.isMesh);
    let triangles = 0;
    for (const m of ms) {
      const g = m.geometry;
      triangles += (g.index ? g.index.count : g.attributes.position.count) / 3;
    }
    parts.push({
      name, threeName: o.name, node: assoc(o), parent: assoc(o.parent),
      isMesh: !!o.isMesh, isGroup: !!o.isGroup, meshes: ms.length, triangles,
      onlyMeshChildren: o.isMesh || o.children.every((c) => c.isMesh),
      skinned: ms.length > 0 && ms.every((m) => m.isSkinnedMesh && m.skeleton && m.skeleton.bones.length > 0),
      morph: ms.length > 0 && ms.every((m) => (m.morphTargetInfluences || []).length > 0 && Object.keys(m.geometry.morphAttributes).length > 0),
    });
  });
  const tracks = [];
  for (const a of gltf.animations) for (const t of a.tracks) tracks.push(t.name);
  const renderer = new THREE.WebGLRenderer({ antialias: false });
  renderer.setSize(640, 480);
  document.body.appendChild(renderer.domElement);
  const box = new THREE.Box3().setFromObject(gltf.scene);
  const size = box.getSize(new THREE.Vector3()).length() || 1;
  const centre = box.getCenter(new THREE.Vector3());
  const camera = new THREE.PerspectiveCamera(45, 640 / 480, size / 100, size * 10);
  camera.position.copy(centre).add(new THREE.Vector3(0.6, 0.4, 1).multiplyScalar(size));
  camera.lookAt(centre);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xffffff);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 3));
  scene.add(gltf.scene);
  renderer.render(scene, camera);
  window.cefmResult = { parts, meshes, outside, featureIds, tracks };
} catch (e) {
  window.cefmResult = { error: String(e && e.stack ? e.stack : e) };
}
</script></body></html>`;

const kTypes = { '.js': 'text/javascript', '.html': 'text/html', '.glb': 'model/gltf-binary' };

async function openModel(browser, glb, name) {
  const page = await browser.newPage();
  await page.setViewport({ width: 640, height: 480 });
  const errors = [], refused = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.setRequestInterception(true);
  page.on('request', (r) => {
    const url = new URL(r.url());
    let file = null;
    if (url.origin === 'http://cefm.test') {
      if (url.pathname === '/') {
        return r.respond({ status: 200, contentType: 'text/html', body: kPage });
      }
      if (url.pathname === '/model.glb') file = glb;
      if (url.pathname.startsWith('/three/')) {
        const p = path.resolve(threeDir, '.' + url.pathname.slice('/three'.length));
        if (p.startsWith(threeDir + path.sep) && fs.existsSync(p)) file = p;
      }
    }
    if (file === null) {
      refused.push(r.url());
      return r.abort();
    }
    return r.respond({ status: 200, contentType: kTypes[path.extname(file)] || 'application/octet-stream', body: fs.readFileSync(file) });
  });
  await page.goto('http://cefm.test/', { waitUntil: 'load', timeout: 240000 });
  await page.waitForFunction(() => window.cefmResult !== undefined, { timeout: 240000 });
  const result = await page.evaluate(() => window.cefmResult);
  check(errors.length === 0, name + ': no console error' + (errors.length ? ': ' + errors.join(' | ') : ''));
  check(refused.length === 0, name + ': no request outside the page' + (refused.length ? ': ' + refused.join(' ') : ''));
  await page.screenshot({ path: path.resolve(outDir, name + '.png') });
  await page.close();
  return result;
}

function key(p) {
  return p.parent + ' ' + p.name;
}

async function modelCase(browser, c) {
  console.log(c.name + ' (' + c.kind + ', ' + path.basename(c.input) + '):');
  const glb = path.resolve(outDir, c.name + '_parts.glb');
  const seg = path.resolve(outDir, c.name + '.seg');
  const perPart = c.kind === 'labelled' ? [] : ['--node-per-part'];
  execFileSync(cefm, ['segment', c.input, '-o', glb, '-o', seg, ...perPart, '--stage', 'initial', '--param', 'sdf.rays=6'], { stdio: ['ignore', 'pipe', 'pipe'] });
  const labels = fs.readFileSync(seg, 'utf8').split('\n').filter((l) => l.trim() !== '').map(Number);
  const want = expectedParts(gltfJson(c.input), labels);
  check(want.triangles === labels.length, c.name + ': the .seg has one label per triangle (' + labels.length + ' for ' + want.triangles + ')');
  const got = await openModel(browser, glb, c.name);
  if (got.error) {
    check(false, c.name + ': GLTFLoader loads the file: ' + got.error);
    return;
  }
  if (c.kind === 'labelled') {
    check(got.parts.length === 0 && got.meshes > 0 && got.featureIds === got.meshes,
          c.name + ': every Mesh has its _FEATURE_ID_0 labels (' + got.featureIds + ' of ' + got.meshes + '), no part objects');
    return;
  }
  const instances = new Set(want.parts.map((p) => p.parent)).size;
  console.log('  ' + c.name + ': ' + instances + ' mesh instances, ' + want.parts.length + ' parts expected; three.js made ' +
              got.parts.length + ' part objects holding ' + got.meshes + ' meshes; e.g. ' +
              got.parts.slice(0, 3).map((p) => JSON.stringify(p.name) + ' (object name ' + JSON.stringify(p.threeName) + ')').join(', '));
  const wantKeys = want.parts.map(key).sort();
  const gotKeys = got.parts.map(key).sort();
  check(JSON.stringify(wantKeys) === JSON.stringify(gotKeys),
        c.name + ': one object per part per instance, named <node>.part<N>, under its node (' + gotKeys.length + ' of ' + wantKeys.length + ')' +
        (JSON.stringify(wantKeys) === JSON.stringify(gotKeys) ? '' : ': missing ' + wantKeys.filter((k) => !gotKeys.includes(k)).slice(0, 5).join(', ') + '; unexpected ' + gotKeys.filter((k) => !wantKeys.includes(k)).slice(0, 5).join(', ')));
  check(got.parts.every((p) => p.meshes >= 1 && p.onlyMeshChildren && (p.isMesh || p.isGroup)),
        c.name + ': every part object is a Mesh, or a Group of one Mesh per primitive');
  check(got.outside === 0, c.name + ': no Mesh outside the part objects (' + got.outside + ')');
  check(got.meshes === got.parts.reduce((s, p) => s + p.meshes, 0), c.name + ': every Mesh belongs to one part (' + got.meshes + ')');
  const triangles = got.parts.reduce((s, p) => s + p.triangles, 0);
  check(triangles === labels.length, c.name + ': the parts\' triangles add up to the input\'s (' + triangles + ' of ' + labels.length + ')');
  if (c.kind === 'multi-node') {
    check(instances > 1, c.name + ': several mesh instances (' + instances + ')');
    const perNode = new Map();
    for (const p of got.parts) perNode.set(p.parent, (perNode.get(p.parent) || 0) + 1);
    check([...perNode.values()].some((n) => n > 1), c.name + ': some instance has several parts');
  }
  if (c.kind === 'skinned') {
    check(want.parts.every((p) => p.skinned) && got.parts.every((p) => p.skinned), c.name + ': every part is a SkinnedMesh bound to bones');
  }
  if (c.kind === 'morph') {
    check(got.parts.length > 0 && got.parts.every((p) => p.morph), c.name + ': every part keeps its morph targets');
    const weightTracks = got.tracks.filter((t) => t.endsWith('.morphTargetInfluences'));
    const partMeshes = got.parts.reduce((s, p) => s + p.meshes, 0);
    check(weightTracks.length === partMeshes,
          c.name + ': the weight animation drives every part\'s meshes (' + weightTracks.join(', ') + ')');
  }
}

async function main() {
  const browser = await harness.launch(tools);
  try {
    for (const c of cases) await modelCase(browser, c);
  } finally {
    await browser.close();
  }
}

harness.run(main);

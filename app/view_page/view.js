// The page `cefm view` writes: the mesh and its parts (the JSON in #cefm-data) drawn with
// three.js, which the page carries itself. Orbit (drag), pan (right or shift drag), zoom
// (wheel); hover names a part; click isolates it (again: all back), shift-click hides it.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('cefm-data').textContent);
  const mesh = data.mesh;
  const panels = data.panels;

  function bytes(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; ++i) out[i] = s.charCodeAt(i);
    return out;
  }

  // Positions: uint16 per axis, min + q * step. Triangles: uint32 vertex triples.
  const q = new Uint16Array(bytes(mesh.positions).buffer);
  const tri = new Uint32Array(bytes(mesh.indices).buffer);
  const nt = mesh.triangles;
  const corners = new Float32Array(nt * 9);
  for (let t = 0; t < nt; ++t) {
    for (let k = 0; k < 3; ++k) {
      const v = tri[3 * t + k];
      for (let a = 0; a < 3; ++a) {
        corners[9 * t + 3 * k + a] = mesh.min[a] + q[3 * v + a] * mesh.step[a];
      }
    }
  }
  const position = new THREE.BufferAttribute(corners, 3);
  let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < corners.length; i += 3) {
    for (let a = 0; a < 3; ++a) {
      lo[a] = Math.min(lo[a], corners[i + a]);
      hi[a] = Math.max(hi[a], corners[i + a]);
    }
  }
  if (nt === 0) { lo = [0, 0, 0]; hi = [1, 1, 1]; }
  const center = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
  const radius = Math.max(1e-9, 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));

  // Page layout: the drawing, a side bar with the legend and tools, a hover tip.
  const view = document.createElement('div');
  view.id = 'view';
  const side = document.createElement('div');
  side.id = 'side';
  const tip = document.createElement('div');
  tip.id = 'tip';
  document.body.append(view, side, tip);

  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0xffffff, 1);
  renderer.autoClear = false;
  view.appendChild(renderer.domElement);
  const canvas = renderer.domElement;

  const kCols = 1024;  // parts per row of the state texture
  const vertexShader = [
    'attribute float part;',
    'flat varying int vPart;',
    'varying vec3 vView;',
    'void main() {',
    '  vPart = int(floor(part + 0.5));',
    '  vec4 mv = modelViewMatrix * vec4(position, 1.0);',
    '  vView = mv.xyz;',
    '  gl_Position = projectionMatrix * mv;',
    '}'].join('\n');
  const stateLookup = [
    'uniform sampler2D states;',
    'vec4 state(int p) {',
    '  if (p < 0) return vec4(0.5, 0.5, 0.5, 1.0);',
    '  return texelFetch(states, ivec2(p % ' + kCols + ', p / ' + kCols + '), 0);',
    '}'].join('\n');
  const shadeShader = [
    stateLookup,
    'flat varying int vPart;',
    'varying vec3 vView;',
    'uniform int highlight;',
    'void main() {',
    '  vec4 s = state(vPart);',
    '  if (s.a < 0.5) discard;',
    '  vec3 n = normalize(cross(dFdx(vView), dFdy(vView)));',
    '  vec3 c = s.rgb * (0.4 + 0.6 * abs(n.z));',
    '  if (vPart == highlight) c = mix(c, vec3(1.0), 0.3);',
    '  gl_FragColor = vec4(c, 1.0);',
    '}'].join('\n');
  const pickShader = [
    stateLookup,
    'flat varying int vPart;',
    'varying vec3 vView;',
    'void main() {',
    '  if (state(vPart).a < 0.5) discard;',
    '  int id = vPart + 1;',
    '  gl_FragColor = vec4(float(id % 256), float((id / 256) % 256), float(id / 65536), 255.0) / 255.0;',
    '}'].join('\n');
  const wireShader = [
    stateLookup,
    'flat varying int vPart;',
    'varying vec3 vView;',
    'void main() {',
    '  if (state(vPart).a < 0.5) discard;',
    '  gl_FragColor = vec4(0.1, 0.1, 0.1, 0.35);',
    '}'].join('\n');
  const lineVertex = [
    'attribute vec2 parts;',
    'flat varying ivec2 vParts;',
    'void main() {',
    '  vParts = ivec2(floor(parts + 0.5));',
    '  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);',
    '}'].join('\n');
  const lineShader = [
    stateLookup,
    'flat varying ivec2 vParts;',
    'void main() {',
    '  if (state(vParts.x).a < 0.5 && state(vParts.y).a < 0.5) discard;',
    '  gl_FragColor = vec4(0.07, 0.07, 0.07, 1.0);',
    '}'].join('\n');

  // One panel per labelling: its scene, pick scene, legend and part states.
  function makePanel(p, index) {
    const parts = p.parts;
    const n = parts.length;
    const raw = bytes(p.triangle_parts);
    const perTri = p.part_bytes === 2 ? new Uint16Array(raw.buffer) : new Int32Array(raw.buffer);
    const none = p.part_bytes === 2 ? 65535 : -1;
    const partAttr = new Float32Array(nt * 3);
    for (let t = 0; t < nt; ++t) {
      const k = perTri[t] === none ? -1 : perTri[t];
      partAttr[3 * t] = partAttr[3 * t + 1] = partAttr[3 * t + 2] = k;
    }
    const rows = Math.max(1, Math.ceil(n / kCols));
    const state = new Uint8Array(kCols * rows * 4);
    const texture = new THREE.DataTexture(state, kCols, rows, THREE.RGBAFormat);
    texture.needsUpdate = true;
    const uniforms = { states: { value: texture }, highlight: { value: -1 } };

    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', position);
    geometry.setAttribute('part', new THREE.BufferAttribute(partAttr, 1));
    const shaded = new THREE.ShaderMaterial({
      uniforms, vertexShader, fragmentShader: shadeShader, side: THREE.DoubleSide,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 });
    const picked = new THREE.ShaderMaterial({
      uniforms, vertexShader, fragmentShader: pickShader, side: THREE.DoubleSide });
    const wired = new THREE.ShaderMaterial({
      uniforms, vertexShader, fragmentShader: wireShader, wireframe: true, transparent: true,
      depthWrite: false });
    const surface = new THREE.Mesh(geometry, shaded);
    const pickSurface = new THREE.Mesh(geometry, picked);
    const wire = new THREE.Mesh(geometry, wired);
    wire.visible = false;
    for (const m of [surface, pickSurface, wire]) m.frustumCulled = false;

    // Boundary lines: vertex pairs and the two parts each separates.
    const edges = new Int32Array(bytes(p.boundary).buffer);
    const ne = edges.length / 4;
    const linePos = new Float32Array(ne * 6);
    const lineParts = new Float32Array(ne * 4);
    for (let e = 0; e < ne; ++e) {
      for (let k = 0; k < 2; ++k) {
        const v = edges[4 * e + k];
        for (let a = 0; a < 3; ++a) {
          linePos[6 * e + 3 * k + a] = mesh.min[a] + q[3 * v + a] * mesh.step[a];
        }
        lineParts[4 * e + 2 * k] = edges[4 * e + 2];
        lineParts[4 * e + 2 * k + 1] = edges[4 * e + 3];
      }
    }
    const lineGeometry = new THREE.BufferGeometry();
    lineGeometry.setAttribute('position', new THREE.BufferAttribute(linePos, 3));
    lineGeometry.setAttribute('parts', new THREE.BufferAttribute(lineParts, 2));
    const lines = new THREE.LineSegments(lineGeometry, new THREE.ShaderMaterial({
      uniforms, vertexShader: lineVertex, fragmentShader: lineShader }));
    lines.frustumCulled = false;

    const scene = new THREE.Scene();
    scene.add(surface, wire, lines);
    const pickScene = new THREE.Scene();
    pickScene.add(pickSurface);

    const panel = { index, name: p.name, parts, shown: new Array(n).fill(true), state, texture,
                    uniforms, scene, pickScene, wire, lines, entries: [] };
    panel.update = function () {
      for (let k = 0; k < n; ++k) {
        const c = parts[k].color;
        state.set([c[0], c[1], c[2], panel.shown[k] ? 255 : 0], 4 * k);
        if (panel.entries[k]) panel.entries[k].classList.toggle('hidden', !panel.shown[k]);
      }
      texture.needsUpdate = true;
      requestRender();
    };
    return panel;
  }

  const all = panels.map(makePanel);

  // Side bar.
  const title = document.createElement('h1');
  title.textContent = data.title;
  side.appendChild(title);
  const note = document.createElement('div');
  note.className = 'note';
  note.textContent = mesh.source_faces + ' faces' +
      (nt < mesh.source_faces ? ' (drawn with ' + nt + ' triangles)' : '') +
      '. Drag: orbit; right or shift drag: pan; wheel: zoom; click a part: isolate it; ' +
      'shift-click: hide it.';
  side.appendChild(note);
  const tools = document.createElement('div');
  tools.className = 'tools';
  function toggle(label, checked, onChange) {
    const l = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = checked;
    box.addEventListener('change', () => onChange(box.checked));
    l.append(box, ' ' + label);
    tools.appendChild(l);
    return box;
  }
  const boundaryBox = toggle('Boundary lines', true, (on) => {
    for (const p of all) p.lines.visible = on;
    requestRender();
  });
  boundaryBox.id = 'boundaries';
  const wireBox = toggle('Wireframe', false, (on) => {
    for (const p of all) p.wire.visible = on;
    requestRender();
  });
  wireBox.id = 'wireframe';
  const showAll = document.createElement('button');
  showAll.textContent = 'Show all';
  showAll.id = 'show-all';
  showAll.addEventListener('click', () => {
    for (const p of all) { p.shown.fill(true); p.update(); }
  });
  const reset = document.createElement('button');
  reset.textContent = 'Reset view';
  reset.addEventListener('click', () => { home(); requestRender(); });
  tools.append(showAll, reset);
  side.appendChild(tools);

  for (const p of all) {
    const legend = document.createElement('div');
    legend.className = 'legend';
    legend.id = 'legend-' + p.index;
    const h = document.createElement('h2');
    h.textContent = (all.length > 1 ? (p.index === 0 ? 'Left: ' : 'Right: ') : '') + p.name +
        ' (' + p.parts.length + (p.parts.length === 1 ? ' part)' : ' parts)');
    legend.appendChild(h);
    const order = p.parts.map((_, k) => k).sort((a, b) => p.parts[b].faces - p.parts[a].faces);
    for (const k of order.slice(0, 2000)) {
      const part = p.parts[k];
      const e = document.createElement('div');
      e.className = 'entry';
      e.title = 'Click: show or hide';
      const sw = document.createElement('span');
      sw.className = 'swatch';
      sw.style.background = 'rgb(' + part.color.join(',') + ')';
      const name = document.createElement('span');
      name.textContent = 'part ' + part.label;
      const count = document.createElement('span');
      count.className = 'count';
      count.textContent = part.faces + ' faces';
      e.append(sw, name, count);
      e.addEventListener('click', () => { p.shown[k] = !p.shown[k]; p.update(); });
      p.entries[k] = e;
      legend.appendChild(e);
    }
    side.appendChild(legend);
  }
  for (const p of all) {
    if (all.length > 1) {
      const c = document.createElement('div');
      c.className = 'caption';
      c.textContent = p.name;
      c.style.left = (p.index === 0 ? 6 : 0) + 'px';
      if (p.index === 1) c.style.left = '50%';
      view.appendChild(c);
    }
  }

  // One camera for every panel: their views stay linked.
  const camera = new THREE.PerspectiveCamera(35, 1, radius / 100, radius * 100);
  const orbit = { theta: 0, phi: 0, distance: 1, target: center.clone() };
  function home() {
    // cefm render's iso view: azimuth 45 degrees, elevation atan(1 / sqrt 2).
    orbit.theta = Math.PI / 4;
    orbit.phi = Math.PI / 2 - Math.atan(Math.SQRT1_2);
    orbit.distance = radius / Math.sin((camera.fov * Math.PI) / 360) * 1.02;
    orbit.target.copy(center);
  }
  home();
  function placeCamera(aspect) {
    camera.aspect = aspect;
    camera.near = Math.max(orbit.distance - 2 * radius, orbit.distance / 1000);
    camera.far = orbit.distance + 2 * radius;
    camera.updateProjectionMatrix();
    const s = Math.sin(orbit.phi);
    camera.position.set(orbit.target.x + orbit.distance * s * Math.sin(orbit.theta),
                        orbit.target.y + orbit.distance * Math.cos(orbit.phi),
                        orbit.target.z + orbit.distance * s * Math.cos(orbit.theta));
    camera.up.set(0, 1, 0);
    camera.lookAt(orbit.target);
  }

  // Each panel's rectangle in CSS pixels.
  function rect(i) {
    const w = view.clientWidth, h = view.clientHeight;
    const pw = Math.floor(w / all.length);
    return { x: i * pw, y: 0, w: i === all.length - 1 ? w - i * pw : pw, h };
  }

  let pending = false;
  function requestRender() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(draw);
  }
  function resize() {
    renderer.setSize(view.clientWidth, view.clientHeight, false);
  }
  function draw() {
    pending = false;
    resize();
    renderer.setScissorTest(false);
    renderer.setRenderTarget(null);
    renderer.clear();
    renderer.setScissorTest(true);
    for (const p of all) {
      const r = rect(p.index);
      const y = view.clientHeight - r.y - r.h;
      renderer.setViewport(r.x, y, r.w, r.h);
      renderer.setScissor(r.x, y, r.w, r.h);
      placeCamera(r.w / Math.max(1, r.h));
      renderer.render(p.scene, camera);
    }
    renderer.setScissorTest(false);
  }

  // Picking: each panel's part ids drawn into an offscreen target.
  const pickTarget = new THREE.WebGLRenderTarget(1, 1);
  function renderPick(p) {
    const r = rect(p.index);
    const ratio = renderer.getPixelRatio();
    const w = Math.max(1, Math.round(r.w * ratio)), h = Math.max(1, Math.round(r.h * ratio));
    pickTarget.setSize(w, h);
    renderer.setRenderTarget(pickTarget);
    renderer.setViewport(0, 0, r.w, r.h);
    renderer.setClearColor(0x000000, 0);
    renderer.clear();
    placeCamera(r.w / Math.max(1, r.h));
    renderer.render(p.pickScene, camera);
    renderer.setClearColor(0xffffff, 1);
    renderer.setRenderTarget(null);
    return { w, h, ratio, r };
  }
  function idOf(px, o) { return px[o] + 256 * px[o + 1] + 65536 * px[o + 2] - 1; }
  // The panel and part under a point of the drawing (CSS pixels from its top left).
  function pick(x, y) {
    for (const p of all) {
      const r = rect(p.index);
      if (x < r.x || x >= r.x + r.w || y < r.y || y >= r.y + r.h) continue;
      const g = renderPick(p);
      const px = new Uint8Array(4);
      const gx = Math.min(g.w - 1, Math.floor((x - r.x) * g.ratio));
      const gy = Math.min(g.h - 1, Math.floor((y - r.y) * g.ratio));
      renderer.readRenderTargetPixels(pickTarget, gx, g.h - 1 - gy, 1, 1, px);
      const k = idOf(px, 0);
      return { panel: p, part: k >= 0 && k < p.parts.length ? k : -1 };
    }
    return null;
  }
  // The parts in sight in a panel: part -> pixels.
  function visibleParts(i) {
    const p = all[i];
    const g = renderPick(p);
    const px = new Uint8Array(g.w * g.h * 4);
    renderer.readRenderTargetPixels(pickTarget, 0, 0, g.w, g.h, px);
    const seen = {};
    for (let o = 0; o < px.length; o += 4) {
      const k = idOf(px, o);
      if (k >= 0 && k < p.parts.length) seen[k] = (seen[k] || 0) + 1;
    }
    return seen;
  }

  function describe(p, k) {
    const part = p.parts[k];
    const c = part.convexity === null ? 'n/a' : part.convexity.toFixed(3);
    return (all.length > 1 ? p.name + ': ' : '') + 'part ' + part.label + '\n' + part.faces +
        ' faces\narea ' + Number(part.area).toPrecision(4) + '\nconvexity ' + c;
  }
  let hovered = null;
  function hover(x, y, clientX, clientY) {
    const hit = pick(x, y);
    for (const p of all) p.uniforms.highlight.value = -1;
    if (hit && hit.part >= 0) {
      hit.panel.uniforms.highlight.value = hit.part;
      tip.textContent = describe(hit.panel, hit.part);
      tip.style.display = 'block';
      tip.style.left = clientX + 14 + 'px';
      tip.style.top = clientY + 14 + 'px';
      tip.dataset.panel = hit.panel.index;
      tip.dataset.label = hit.panel.parts[hit.part].label;
      hovered = hit;
    } else {
      tip.style.display = 'none';
      hovered = null;
    }
    requestRender();
  }

  function click(x, y, shift) {
    const hit = pick(x, y);
    if (!hit || hit.part < 0) {
      for (const p of all) { p.shown.fill(true); p.update(); }
      return;
    }
    const p = hit.panel, k = hit.part;
    if (shift) {
      p.shown[k] = false;
    } else {
      const alone = p.shown.every((s, j) => s === (j === k));
      p.shown.fill(alone);
      p.shown[k] = true;
    }
    p.update();
    hover(x, y, lastClient[0], lastClient[1]);
  }

  // Orbit, pan, zoom.
  let drag = null;
  const lastClient = [0, 0];
  function local(e) {
    const b = canvas.getBoundingClientRect();
    return [e.clientX - b.left, e.clientY - b.top];
  }
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    drag = { x: e.clientX, y: e.clientY, moved: false,
             pan: e.button === 2 || e.button === 1 || e.shiftKey, shift: e.shiftKey };
  });
  canvas.addEventListener('pointermove', (e) => {
    lastClient[0] = e.clientX;
    lastClient[1] = e.clientY;
    if (drag) {
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      if (!drag.moved && Math.hypot(dx, dy) < 4) return;
      drag.moved = true;
      drag.x = e.clientX;
      drag.y = e.clientY;
      const h = Math.max(1, view.clientHeight);
      if (drag.pan) {
        const scale = (2 * orbit.distance * Math.tan((camera.fov * Math.PI) / 360)) / h;
        const right = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 0);
        const up = new THREE.Vector3().setFromMatrixColumn(camera.matrix, 1);
        orbit.target.addScaledVector(right, -dx * scale).addScaledVector(up, dy * scale);
      } else {
        orbit.theta -= (dx / h) * Math.PI;
        orbit.phi = Math.min(Math.PI - 1e-3, Math.max(1e-3, orbit.phi - (dy / h) * Math.PI));
      }
      tip.style.display = 'none';
      for (const p of all) p.uniforms.highlight.value = -1;
      requestRender();
      return;
    }
    const [x, y] = local(e);
    hover(x, y, e.clientX, e.clientY);
  });
  canvas.addEventListener('pointerup', (e) => {
    if (drag && !drag.moved) {
      const [x, y] = local(e);
      click(x, y, drag.shift);
    }
    drag = null;
  });
  canvas.addEventListener('pointerleave', () => {
    tip.style.display = 'none';
    for (const p of all) p.uniforms.highlight.value = -1;
    requestRender();
  });
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    orbit.distance = Math.min(radius * 50, Math.max(radius * 0.05,
        orbit.distance * Math.exp(e.deltaY * 0.001)));
    requestRender();
  }, { passive: false });
  window.addEventListener('keydown', (e) => {
    if (e.key === 'w') { wireBox.checked = !wireBox.checked; wireBox.dispatchEvent(new Event('change')); }
    if (e.key === 'b') { boundaryBox.checked = !boundaryBox.checked; boundaryBox.dispatchEvent(new Event('change')); }
    if (e.key === 'r') { home(); requestRender(); }
  });
  window.addEventListener('resize', requestRender);

  for (const p of all) p.update();
  draw();
  // For scripts that drive the page (cefm's browser test among them).
  window.cefmView = {
    panels: all.map((p) => ({ name: p.name, parts: p.parts })),
    triangles: nt,
    sourceFaces: mesh.source_faces,
    visibleParts,
    hovered: () => (hovered ? { panel: hovered.panel.index,
                                label: hovered.panel.parts[hovered.part].label } : null),
    draw,
    ready: true,
  };
})();

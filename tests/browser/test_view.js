#!/usr/bin/env node
// The pages `cefm view` writes, in headless Chromium (Debian's `chromium`, driven by
// puppeteer-core) with every request that is not the page itself refused: each page loads
// without a console error or a network request; WebGL draws as many distinct part colours as
// there are parts in sight (up to the palette's 20 fixed colours); hovering a pixel of a part
// names that part; clicking isolates it; the boundary and wireframe toggles change the
// picture; --compare shows two panels; a batch folder's index links to its pages; the
// `cefm psb --html` report's charts, thumbnails and links are there and its table sorts; a
// 1M-face mesh is drawn within the face budget and stays quick to redraw.
//
// Usage: node tests/browser/test_view.js CEFM DATA_DIR OUT_DIR [CASE...]
// Screenshots go to OUT_DIR. Exit 0 passed, 1 failed, 77 skipped (chromium or puppeteer-core
// missing outside CI; under CI=true that fails instead, as tests/require.sh does).
'use strict';

const fs = require('fs');
const path = require('path');
const { execFileSync } = require('child_process');

const harness = require('./harness');
const { check } = harness;

const { cefm, dataDir, outDir, only } = harness.args('test_view.js');
const tools = harness.browserTools();

function run(args) {
  return execFileSync(cefm, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
}
function runStatus(args) {
  try {
    execFileSync(cefm, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    return 0;
  } catch (e) {
    return e.status;
  }
}

// Meshes written here: OFF text.
function writeOff(file, positions, triangles) {
  const lines = ['OFF', positions.length / 3 + ' ' + triangles.length / 3 + ' 0'];
  for (let i = 0; i < positions.length; i += 3) {
    lines.push(positions[i] + ' ' + positions[i + 1] + ' ' + positions[i + 2]);
  }
  for (let i = 0; i < triangles.length; i += 3) {
    lines.push('3 ' + triangles[i] + ' ' + triangles[i + 1] + ' ' + triangles[i + 2]);
  }
  fs.writeFileSync(file, lines.join('\n') + '\n');
}
function readOff(file) {
  const words = fs.readFileSync(file, 'utf8').replace(/#.*$/gm, '').split(/\s+/).filter(Boolean);
  let at = words[0].startsWith('OFF') && words[0] !== 'OFF' ? 0 : 1;
  if (at === 0) words[0] = words[0].slice(3);
  const nv = +words[at++], nf = +words[at++];
  ++at;
  const positions = [];
  for (let i = 0; i < 3 * nv; ++i) positions.push(+words[at++]);
  const triangles = [];
  for (let f = 0; f < nf; ++f) {
    const k = +words[at++];
    const face = words.slice(at, at + k).map(Number);
    at += k;
    for (let j = 1; j + 1 < k; ++j) triangles.push(face[0], face[j], face[j + 1]);
  }
  return { positions, triangles };
}
// Every face on its own three vertices, turned and scaled: a mesh cefm has not seen.
function unweld(mesh, angle, scale) {
  const c = Math.cos(angle), s = Math.sin(angle);
  const positions = [], triangles = [];
  for (let t = 0; t < mesh.triangles.length; ++t) {
    const v = mesh.triangles[t];
    const x = mesh.positions[3 * v], y = mesh.positions[3 * v + 1], z = mesh.positions[3 * v + 2];
    positions.push(scale * (c * x + s * z), scale * y, scale * (-s * x + c * z));
    triangles.push(t);
  }
  return { positions, triangles };
}

// Colour census of the drawing, run in the page: for every panel, the parts the pick buffer
// shows (with their pixel counts) and, from the canvas's own pixels, how many of those
// parts' colours appear. A pixel counts for the part colour nearest in chromaticity (rgb /
// max, which the page's shading keeps), within 0.06, skipping background and lines.
async function census(page) {
  return page.evaluate(() => {
    const v = window.cefmView;
    const src = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const g = c.getContext('2d');
    v.draw();
    g.drawImage(src, 0, 0);
    const img = g.getImageData(0, 0, c.width, c.height).data;
    const chroma = (r, gg, b) => {
      const m = Math.max(r, gg, b, 1);
      return [r / m, gg / m, b / m];
    };
    const out = [];
    const pw = Math.floor(c.width / v.panels.length);
    for (let i = 0; i < v.panels.length; ++i) {
      const parts = v.panels[i].parts;
      const counts = v.visibleParts(i);
      const visible = Object.keys(counts).map(Number).filter((k) => counts[k] >= 50);
      const colours = [];
      for (const k of visible) {
        const key = parts[k].color.join(',');
        if (!colours.some((e) => e.key === key)) {
          colours.push({ key, chroma: chroma(...parts[k].color), pixels: 0, at: null, parts: [] });
        }
        colours.find((e) => e.key === key).parts.push(k);
      }
      let dark = 0;
      for (let y = 0; y < c.height; ++y) {
        for (let x = i * pw; x < (i === v.panels.length - 1 ? c.width : (i + 1) * pw); ++x) {
          const o = 4 * (y * c.width + x);
          const r = img[o], gg = img[o + 1], b = img[o + 2];
          if (Math.max(r, gg, b) < 40) { ++dark; continue; }
          if (Math.min(r, gg, b) > 240) continue;
          const ch = chroma(r, gg, b);
          let best = null, bestD = 0.06;
          for (const e of colours) {
            const d = Math.hypot(ch[0] - e.chroma[0], ch[1] - e.chroma[1], ch[2] - e.chroma[2]);
            if (d < bestD) { bestD = d; best = e; }
          }
          if (best) {
            ++best.pixels;
            // A pixel deep inside the colour: the point to hover.
            if (!best.at && x > 3 && y > 3) {
              let inside = true;
              for (const [dx, dy] of [[-3, 0], [3, 0], [0, -3], [0, 3]]) {
                const p = 4 * ((y + dy) * c.width + x + dx);
                const q = chroma(img[p], img[p + 1], img[p + 2]);
                if (Math.hypot(q[0] - best.chroma[0], q[1] - best.chroma[1], q[2] - best.chroma[2]) > 0.03) inside = false;
              }
              if (inside) best.at = [x, y];
            }
          }
        }
      }
      out.push({
        total: parts.length,
        visible: visible.length,
        colours: colours.length,
        found: colours.filter((e) => e.pixels >= 10).length,
        dark,
        probes: colours.filter((e) => e.at && e.parts.length === 1)
          .sort((a, b) => b.pixels - a.pixels)
          .map((e) => ({ part: e.parts[0], label: parts[e.parts[0]].label, at: e.at })),
        ratio: window.devicePixelRatio || 1,
      });
    }
    return out;
  });
}

async function openPage(browser, file, name, viewer = true) {
  const page = await browser.newPage();
  await page.setViewport({ width: 1100, height: 700 });
  const errors = [], requests = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.setRequestInterception(true);
  page.on('request', (r) => {
    const url = r.url();
    if (url === 'file://' + file || url.startsWith('data:')) {
      r.continue();
    } else {
      requests.push(url);
      r.abort();
    }
  });
  const t0 = Date.now();
  await page.goto('file://' + file, { waitUntil: 'load', timeout: 240000 });
  if (viewer) await page.waitForFunction(() => window.cefmView && window.cefmView.ready, { timeout: 240000 });
  const loadMs = Date.now() - t0;
  check(errors.length === 0, name + ': no console error' + (errors.length ? ': ' + errors.join(' | ') : ''));
  check(requests.length === 0, name + ': no network request' + (requests.length ? ': ' + requests.join(' ') : ''));
  return { page, loadMs, errors };
}

// The hue census and the hover probe of one page.
async function drawsAndHovers(page, name, minColours) {
  const c = await census(page);
  for (let i = 0; i < c.length; ++i) {
    const p = c[i];
    const want = Math.min(p.colours, 20);
    console.log('  ' + name + ' panel ' + i + ': ' + p.visible + ' parts in sight, ' + p.colours +
                ' colours among them, ' + p.found + ' found in the pixels');
    check(p.visible > 0, name + ' panel ' + i + ': the canvas is not blank');
    check(p.found >= want, name + ' panel ' + i + ': every colour of the parts in sight is drawn (' + p.found + ' >= ' + want + ')');
    // Up to the palette's 20 parts every part has its own colour; beyond, each colour is
    // shared by at most ceil(total / 20) parts, so those in sight show at least that many.
    const shared = Math.ceil(p.total / 20);
    check(p.colours >= Math.ceil(p.visible / shared), name + ' panel ' + i + ': parts in sight have distinct colours, or evenly shared ones (' + p.colours + ' for ' + p.visible + ' of ' + p.total + ')');
    if (minColours) check(p.found >= minColours, name + ' panel ' + i + ': at least ' + minColours + ' part colours (' + p.found + ')');
    check(p.probes.length > 0, name + ' panel ' + i + ': a pixel to hover');
    if (p.probes.length === 0) continue;
    const probe = p.probes[0];
    const box = await (await page.$('#view canvas')).boundingBox();
    await page.mouse.move(box.x + probe.at[0] / p.ratio, box.y + probe.at[1] / p.ratio);
    await page.waitForFunction(() => document.getElementById('tip').style.display === 'block', { timeout: 20000 }).catch(() => {});
    const tip = await page.evaluate(() => {
      const t = document.getElementById('tip');
      return { shown: t.style.display === 'block', text: t.textContent, label: t.dataset.label, panel: t.dataset.panel };
    });
    check(tip.shown && Number(tip.label) === probe.label && Number(tip.panel) === i &&
          tip.text.includes('part ' + probe.label) && /faces/.test(tip.text) && /area/.test(tip.text) && /convexity/.test(tip.text),
          name + ' panel ' + i + ': hovering a pixel of part ' + probe.label + ' names it (' + JSON.stringify(tip.text) + ')');
  }
  return c;
}

async function meshCase(browser, name, mesh, args, minColours) {
  console.log(name + ':');
  const file = path.resolve(outDir, name + '.html');
  const t0 = Date.now();
  run(['view', mesh, ...args, '-o', file]);
  const writeMs = Date.now() - t0;
  const size = fs.statSync(file).size;
  const { page, loadMs } = await openPage(browser, file, name);
  console.log('  ' + name + ': ' + size + ' bytes, written in ' + writeMs + ' ms, loaded in ' + loadMs + ' ms');
  const c = await drawsAndHovers(page, name, minColours);
  await page.screenshot({ path: path.resolve(outDir, name + '.png') });
  return { page, census: c, size, loadMs };
}

async function main() {
  const browser = await harness.launch(tools);
  const want = (c) => only.length === 0 || only.includes(c);
  try {
    if (want('unwelded')) {
      // Done when: an unseen mesh, every face on its own vertices, drawn in four colours.
      const src = readOff(path.join(dataDir, 'psb/off/1.off'));
      const mesh = path.resolve(outDir, 'unwelded.off');
      const u = unweld(src, 0.7, 3.0);
      writeOff(mesh, u.positions, u.triangles);
      const png = path.resolve(outDir, 'unwelded_render.png');
      run(['render', mesh, '-o', png]);
      const { page, census: c } = await meshCase(browser, 'unwelded', mesh, [], 4);
      // Isolate the hovered part by a click: only it is left in sight.
      const probe = c[0].probes[0];
      const box = await (await page.$('#view canvas')).boundingBox();
      await page.mouse.click(box.x + probe.at[0] / c[0].ratio, box.y + probe.at[1] / c[0].ratio);
      const left = await page.evaluate(() => Object.keys(window.cefmView.visibleParts(0)).map(Number));
      check(left.length === 1 && left[0] === probe.part, 'unwelded: a click isolates part ' + probe.label + ' (in sight: ' + left.join(',') + ')');
      await page.screenshot({ path: path.resolve(outDir, 'unwelded_isolated.png') });
      await page.click('#show-all');
      const back = await page.evaluate(() => Object.keys(window.cefmView.visibleParts(0)).length);
      check(back === c[0].visible, 'unwelded: show all brings every part back (' + back + ')');
      // The toggles: fewer dark pixels without boundary lines, more with the wireframe.
      await page.mouse.move(0, 0);
      const before = (await census(page))[0].dark;
      await page.click('#boundaries');
      const noLines = (await census(page))[0].dark;
      await page.click('#wireframe');
      const wired = (await census(page))[0].dark;
      await page.screenshot({ path: path.resolve(outDir, 'unwelded_wireframe.png') });
      check(noLines < before, 'unwelded: boundary lines toggle off (' + before + ' -> ' + noLines + ' dark pixels)');
      check(wired > noLines, 'unwelded: the wireframe toggles on (' + noLines + ' -> ' + wired + ' dark pixels)');
      // A .seg of the wrong length: exit 3, no page.
      const bad = path.resolve(outDir, 'short.seg');
      fs.writeFileSync(bad, '0\n1\n');
      const badOut = path.resolve(outDir, 'bad.html');
      check(runStatus(['view', mesh, '--labels', bad, '-o', badOut]) === 3 && !fs.existsSync(badOut),
            'a .seg of the wrong length exits 3 and writes nothing');
      await page.close();
    }
    if (want('fox')) {
      const { page } = await meshCase(browser, 'fox', path.join(dataDir, 'gltf/Fox.glb'), [], 4);
      await page.close();
    }
    if (want('engine')) {
      const { page } = await meshCase(browser, 'engine', path.join(dataDir, 'gltf/2CylinderEngine.glb'), [], 4);
      await page.close();
    }
    if (want('compare')) {
      const mesh = path.join(dataDir, 'psb/off/21.off');
      const seg = path.resolve(outDir, '21_cefm.seg');
      run(['segment', mesh, '-o', seg]);
      const human = fs.readdirSync(path.join(dataDir, 'psb/seg/21')).filter((f) => f.endsWith('.seg'))[0];
      const { page, census: c } = await meshCase(browser, 'compare', mesh,
        ['--labels', seg, '--compare', path.join(dataDir, 'psb/seg/21', human)], 2);
      check(c.length === 2, 'compare: two panels');
      // Linked cameras: a drag in the left panel turns the right one too.
      const box = await (await page.$('#view canvas')).boundingBox();
      const before = await page.evaluate(() => [0, 1].map((i) => JSON.stringify(window.cefmView.visibleParts(i))));
      await page.mouse.move(box.x + box.width * 0.25, box.y + box.height * 0.5);
      await page.mouse.down();
      await page.mouse.move(box.x + box.width * 0.25 + 120, box.y + box.height * 0.5 + 40, { steps: 5 });
      await page.mouse.up();
      const after = await page.evaluate(() => [0, 1].map((i) => JSON.stringify(window.cefmView.visibleParts(i))));
      check(before[0] !== after[0] && before[1] !== after[1], 'compare: dragging one panel turns both');
      await page.screenshot({ path: path.resolve(outDir, 'compare_turned.png') });
      await page.close();
    }
    if (want('index')) {
      console.log('index:');
      const results = path.resolve(outDir, 'batch');
      fs.rmSync(results, { recursive: true, force: true });
      run(['batch', path.join(dataDir, 'psb/off/1.off'), path.join(dataDir, 'psb/off/21.off'),
           '--out-dir', results, '--format', 'seg,json', '--quiet']);
      const index = path.resolve(outDir, 'index', 'index.html');
      fs.mkdirSync(path.dirname(index), { recursive: true });
      run(['view', results, '-o', index]);
      const { page } = await openPage(browser, index, 'index', false);
      const cells = await page.evaluate(() => Array.from(document.querySelectorAll('.grid a.cell')).map((a) => ({
        href: a.getAttribute('href'), img: a.querySelector('img').naturalWidth })));
      check(cells.length === 2, 'index: a cell per result (' + cells.length + ')');
      check(cells.every((c) => c.img > 0), 'index: every thumbnail decodes');
      for (const cell of cells) {
        const target = path.resolve(path.dirname(index), cell.href);
        check(fs.existsSync(target), 'index: ' + cell.href + ' exists');
        const sub = await openPage(browser, target, 'index/' + cell.href);
        await drawsAndHovers(sub.page, 'index/' + cell.href, 2);
        await sub.page.close();
      }
      await page.screenshot({ path: path.resolve(outDir, 'index.png'), fullPage: true });
      await page.close();
    }
    if (want('report')) {
      console.log('report:');
      const dir = path.resolve(outDir, 'psb');
      fs.rmSync(dir, { recursive: true, force: true });
      fs.mkdirSync(dir, { recursive: true });
      const report = path.join(dir, 'report.html');
      run(['psb', path.join(dataDir, 'psb'), '-o', path.join(dir, 'results'), '--ids', '1,2,21,22',
           '--html', report]);
      const { page } = await openPage(browser, report, 'report', false);
      const facts = await page.evaluate(() => ({
        charts: document.querySelectorAll('svg.bars').length,
        bars: Array.from(document.querySelectorAll('svg.bars')).map((s) => s.querySelectorAll('rect.cefm').length),
        human: document.querySelectorAll('svg.bars line.human').length,
        categories: document.querySelectorAll('#categories tbody tr').length,
        rows: document.querySelectorAll('#models tbody tr').length,
        images: Array.from(document.querySelectorAll('#models img')).map((i) => i.naturalWidth),
        links: Array.from(document.querySelectorAll('#models a')).map((a) => a.getAttribute('href')),
      }));
      check(facts.categories === 2 && facts.rows === 4, 'report: 2 categories, 4 models (' + facts.categories + ', ' + facts.rows + ')');
      check(facts.charts >= 4 && facts.bars.every((b) => b === 2) && facts.human >= 2 * facts.charts - 2,
            'report: a bar chart per error with a bar per category and human levels (' + JSON.stringify(facts.bars) + ', ' + facts.human + ' marks)');
      check(facts.images.length === 8 && facts.images.every((w) => w > 0), 'report: cefm and human thumbnails decode (' + facts.images.length + ')');
      check(facts.links.length === 4 && facts.links.every((l) => fs.existsSync(path.join(dir, l))), 'report: every model links to its page');
      // Sorting: by 1-RI, up, then down.
      const column = await page.evaluate(() => Array.from(document.querySelectorAll('#models thead th')).findIndex((t) => t.textContent === '1-RI'));
      const values = () => page.evaluate((c) => Array.from(document.querySelectorAll('#models tbody tr')).map((r) => parseFloat(r.cells[c].dataset.value)), column);
      const first = await values();
      await page.click('#models thead th:nth-child(' + (column + 1) + ')');
      const up = await values();
      await page.click('#models thead th:nth-child(' + (column + 1) + ')');
      const down = await values();
      const sorted = (a, sign) => a.every((v, i) => i === 0 || sign * (v - a[i - 1]) >= 0);
      check(column >= 0 && sorted(up, 1) && sorted(down, -1) &&
            JSON.stringify(up.slice().reverse()) === JSON.stringify(down),
            'report: the models table sorts by 1-RI both ways (' + up.join(',') + ')');
      await page.screenshot({ path: path.resolve(outDir, 'report.png'), fullPage: true });
      await page.close();
      const sub = await openPage(browser, path.join(dir, facts.links[0]), 'report/' + facts.links[0]);
      const c = await drawsAndHovers(sub.page, 'report/' + facts.links[0], 2);
      check(c.length === 2, 'report: a model page shows cefm beside a human segmentation');
      await sub.page.screenshot({ path: path.resolve(outDir, 'report_model.png') });
      await sub.page.close();
    }
    if (want('million')) {
      // A 1M-triangle torus in 8 labelled sectors: the page draws at most the face budget,
      // boundaries kept, and redraws quickly.
      console.log('million:');
      const n = 1000, m = 500;
      const positions = [], triangles = [], labels = [];
      for (let i = 0; i < n; ++i) {
        for (let j = 0; j < m; ++j) {
          const u = (2 * Math.PI * i) / n, v = (2 * Math.PI * j) / m;
          positions.push(((2 + 0.7 * Math.cos(v)) * Math.cos(u)).toFixed(6), (0.7 * Math.sin(v)).toFixed(6),
                         ((2 + 0.7 * Math.cos(v)) * Math.sin(u)).toFixed(6));
        }
      }
      for (let i = 0; i < n; ++i) {
        for (let j = 0; j < m; ++j) {
          const a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + ((j + 1) % m), d = i * m + ((j + 1) % m);
          triangles.push(a, b, c, a, c, d);
          const label = Math.floor((8 * i) / n);
          labels.push(label, label);
        }
      }
      const mesh = path.resolve(outDir, 'million.off');
      writeOff(mesh, positions, triangles);
      const seg = path.resolve(outDir, 'million.seg');
      fs.writeFileSync(seg, labels.join('\n') + '\n');
      const { page, loadMs } = await meshCase(browser, 'million', mesh, ['--labels', seg], 4);
      const info = await page.evaluate(() => {
        const v = window.cefmView;
        const t = [];
        for (let k = 0; k < 3; ++k) {
          const t0 = performance.now();
          v.draw();
          v.visibleParts(0);  // reads pixels back: the frame is finished
          t.push(performance.now() - t0);
        }
        return { triangles: v.triangles, source: v.sourceFaces, frameMs: Math.min(...t) };
      });
      console.log('  million: ' + info.source + ' faces drawn as ' + info.triangles +
                  ' triangles; load ' + loadMs + ' ms; a frame and a pick ' + info.frameMs.toFixed(0) + ' ms');
      check(info.source === 1000000 && info.triangles <= 400000, 'million: drawn within the face budget');
      check(info.frameMs < 5000, 'million: a redraw takes under 5 s on the software renderer');
      await page.close();
    }
  } finally {
    await browser.close();
  }
}

harness.run(main);

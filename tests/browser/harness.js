// What the headless-Chromium tests share: their command line (CEFM DATA_DIR OUT_DIR [CASE...]),
// the rule for a missing requirement (skip with 77, or fail under CI=true, as
// tests/require.sh does), Debian's chromium driven by puppeteer-core, the checks' tally and
// the exit status.
'use strict';

const fs = require('fs');
const path = require('path');

const root = path.resolve(__dirname, '..', '..');
const inCi = !['', '0', 'false'].includes(process.env.CI || '');

function missing(what) {
  if (inCi) {
    console.log('FAIL: ' + what + ' (required when CI is set)');
    process.exit(1);
  }
  console.log('SKIP: ' + what);
  process.exit(77);
}

// The arguments of `node tests/browser/SCRIPT CEFM DATA_DIR OUT_DIR [CASE...]`; OUT_DIR is
// created. Exits 2 when one is missing.
function args(script) {
  const [cefm, dataDir, outDir, ...only] = process.argv.slice(2);
  if (!cefm || !dataDir || !outDir) {
    console.error('usage: node tests/browser/' + script + ' CEFM DATA_DIR OUT_DIR [CASE...]');
    process.exit(2);
  }
  fs.mkdirSync(outDir, { recursive: true });
  return { cefm, dataDir, outDir, only };
}

// puppeteer-core and the chromium it drives (CEFM_CHROMIUM, else Debian's), or missing().
function browserTools() {
  const chromium = process.env.CEFM_CHROMIUM || '/usr/bin/chromium';
  if (!fs.existsSync(chromium)) missing('chromium missing: ' + chromium + ' (Debian package chromium)');
  let puppeteer;
  try {
    puppeteer = require(path.join(root, 'node_modules', 'puppeteer-core'));
  } catch (e) {
    missing('puppeteer-core missing (npm ci in the source tree)');
  }
  return { puppeteer, chromium };
}

// Headless chromium with WebGL on the software renderer.
function launch({ puppeteer, chromium }) {
  return puppeteer.launch({
    executablePath: chromium,
    headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
    protocolTimeout: 600000,
  });
}

let failures = 0;
function check(ok, message) {
  if (ok) {
    console.log('  ok: ' + message);
  } else {
    console.log('  FAILED: ' + message);
    ++failures;
  }
}

// Runs the async `main` and exits: 0 when every check held, 1 when one failed or main threw.
function run(main) {
  main().then(() => {
    console.log(failures === 0 ? 'PASS' : failures + ' check(s) failed');
    process.exit(failures === 0 ? 0 : 1);
  }, (e) => {
    console.log('FAIL: ' + (e && e.stack ? e.stack : e));
    process.exit(1);
  });
}

module.exports = { root, inCi, missing, args, browserTools, launch, check, run };

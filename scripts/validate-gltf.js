#!/usr/bin/env node
// Validates each .gltf/.glb file given with the Khronos glTF-Validator (npm package
// gltf-validator, pinned in package.json) and prints its issues.
//
// Usage: node scripts/validate-gltf.js [--json] FILE...
// One summary line per file: "<file>: errors E, warnings W, infos I, hints H", then one line
// per error or warning ("  error CODE at POINTER: MESSAGE"). With --json, the validator's full
// reports are printed instead, as one JSON array. Exit status: 0 when no file has an error,
// 1 when any has, 2 on bad usage or a file that cannot be read.
'use strict';

const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

const kSeverity = ['error', 'warning', 'info', 'hint'];

async function validateFile(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const dir = path.dirname(file);
  return validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        fs.readFile(path.resolve(dir, decodeURIComponent(uri)), (err, data) => {
          if (err) reject(err.toString());
          else resolve(new Uint8Array(data));
        });
      }),
  });
}

async function main() {
  const args = process.argv.slice(2);
  const asJson = args.includes('--json');
  const files = args.filter((a) => a !== '--json');
  if (files.length === 0) {
    console.error('usage: node scripts/validate-gltf.js [--json] FILE...');
    return 2;
  }
  let failed = false;
  let unreadable = false;
  const reports = [];
  for (const file of files) {
    let report;
    try {
      report = await validateFile(file);
    } catch (e) {
      console.error(`${file}: cannot validate: ${e}`);
      unreadable = true;
      continue;
    }
    reports.push(report);
    const n = report.issues;
    if (n.numErrors > 0) failed = true;
    if (asJson) continue;
    console.log(`${file}: errors ${n.numErrors}, warnings ${n.numWarnings}, ` +
                `infos ${n.numInfos}, hints ${n.numHints}`);
    for (const m of n.messages) {
      if (m.severity > 1) continue;
      const where = m.pointer ? ` at ${m.pointer}` : (m.offset !== undefined ? ` at byte ${m.offset}` : '');
      console.log(`  ${kSeverity[m.severity]} ${m.code}${where}: ${m.message}`);
    }
  }
  if (asJson) console.log(JSON.stringify(reports, null, 2));
  if (unreadable) return 2;
  return failed ? 1 : 0;
}

main().then((code) => process.exit(code), (e) => {
  console.error(e);
  process.exit(2);
});

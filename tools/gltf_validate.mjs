#!/usr/bin/env node
// Runs the Khronos glTF validator on one .glb/.gltf file (issue 3).
//   node tools/gltf_validate.mjs FILE.glb [--json]
// Prints the counts of errors, warnings, infos and hints and one line per
// message ("--json" prints the validator's full report instead). Exit status:
// 0 no errors, 1 errors, 2 usage or I/O problems (file or validator missing).
// The validator (npm package gltf-validator) is looked up in
// $INNERMOUTH_NODE_MODULES, else ../build/npm/node_modules beside this script
// (tools/setup.sh installs it there), so the tests need no global install.
import { readFile } from 'node:fs/promises';
import { existsSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { createRequire } from 'node:module';

const here = path.dirname(fileURLToPath(import.meta.url));

function usage(msg) {
  if (msg) console.error(`gltf_validate: ${msg}`);
  console.error('usage: node tools/gltf_validate.mjs FILE.glb|FILE.gltf [--json]');
  process.exit(2);
}

const args = process.argv.slice(2);
const json = args.includes('--json');
const files = args.filter((a) => a !== '--json');
if (files.length !== 1 || files[0].startsWith('-')) usage(files.length ? `unknown option ${files[0]}` : 'no file');
const file = files[0];

const modulesDir = process.env.INNERMOUTH_NODE_MODULES || path.join(here, '..', 'build', 'npm', 'node_modules');
const pkgDir = path.join(modulesDir, 'gltf-validator');
if (!existsSync(path.join(pkgDir, 'package.json'))) {
  console.error(`gltf_validate: ${pkgDir}: gltf-validator not installed (run tools/setup.sh or set INNERMOUTH_NODE_MODULES)`);
  process.exit(2);
}
// The package is CommonJS (index.js); load it through require so both its
// module layouts work.
let validator;
try {
  validator = createRequire(pathToFileURL(path.join(modulesDir, 'x.js')))('gltf-validator');
} catch (e) {
  console.error(`gltf_validate: ${pkgDir}: cannot load gltf-validator: ${e.message}`);
  process.exit(2);
}

let bytes;
try {
  bytes = new Uint8Array(await readFile(file));
} catch (e) {
  console.error(`gltf_validate: ${file}: cannot read: ${e.code || e.message}`);
  process.exit(2);
}

const dir = path.dirname(path.resolve(file));
let report;
try {
  report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    // External buffers/images of a .gltf are resolved beside the file; a .glb
    // from make_head embeds everything and never calls this.
    externalResourceFunction: (uri) =>
      readFile(path.join(dir, decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
  });
} catch (e) {
  // The validator throws when the bytes are neither GLB nor JSON: that is an
  // invalid asset (exit 1), not a usage problem.
  const msg = e && e.message ? e.message : String(e);
  if (json) {
    console.log(JSON.stringify({ uri: path.basename(file), issues: { numErrors: 1, numWarnings: 0, numInfos: 0, numHints: 0,
      messages: [{ code: 'INVALID_DATA', message: msg, severity: 0 }], truncated: false } }, null, 2));
  } else {
    console.log(`${file}: 1 errors, 0 warnings, 0 infos, 0 hints`);
    console.log(`  error: INVALID_DATA: ${msg}`);
  }
  process.exit(1);
}

const is = report.issues;
if (json) {
  console.log(JSON.stringify(report, null, 2));
} else {
  console.log(`${file}: ${is.numErrors} errors, ${is.numWarnings} warnings, ${is.numInfos} infos, ${is.numHints} hints`);
  const sev = ['error', 'warning', 'info', 'hint'];
  for (const m of is.messages) console.log(`  ${sev[m.severity] || m.severity}: ${m.code}: ${m.message}${m.pointer ? ` (${m.pointer})` : ''}`);
}
process.exit(is.numErrors > 0 ? 1 : 0);

// Runs the Khronos glTF-Validator on each file given on the command line.
// Fails on any error or warning, and on infos other than the few listed below
// (which describe facts of the data, not mistakes in the file).
// Usage: node validate.mjs FILE.glb|FILE.gltf ...
import { createRequire } from 'module';
import fs from 'fs';
import path from 'path';
import { exitUnlessNpmPackages } from './npm_ready.mjs';

const prefix = process.env.AUTORIG_NODE_PREFIX || process.cwd();
exitUnlessNpmPackages(prefix);
const require = createRequire(path.join(prefix, 'node_modules', 'x.js'));
const validator = require('gltf-validator');

// The infos we accept: all primitives share one vertex buffer (the mesh's vertex
// order is kept), so a primitive whose material has no texture still lists the
// shared TEXCOORD_0 that only the textured primitives read; and a texture keeps the
// size the input file gave it, which glTF 2.0 allows to be other than a power of two.
const accepted = (m) => (m.code === 'UNUSED_OBJECT' && /\/attributes\/TEXCOORD_0$/.test(m.pointer || '')) ||
                        m.code === 'IMAGE_NPOT_DIMENSIONS';

let failed = false;
for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: () => Promise.reject(new Error('external resources are not expected')),
  });
  const issues = report.issues;
  const bad = issues.messages.filter(
    (m) => m.severity <= 1 || (m.severity === 2 && !accepted(m)));
  console.log(`${file}: ${issues.numErrors} errors, ${issues.numWarnings} warnings, ` +
              `${issues.numInfos} infos, ${issues.numHints} hints`);
  for (const m of issues.messages)
    console.log(`  [${['error', 'warning', 'info', 'hint'][m.severity]}] ${m.code} ${m.pointer || ''}: ${m.message}`);
  if (bad.length > 0 || issues.numErrors > 0 || issues.numWarnings > 0) failed = true;
}
process.exit(failed ? 1 : 0);

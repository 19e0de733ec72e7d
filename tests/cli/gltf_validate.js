// Validates glTF files with the Khronos glTF-Validator; exits 1 on any
// error (warnings and infos are printed, not fatal). usage: node
// gltf_validate.js VALIDATOR_DIR FILE...
'use strict';
const fs = require('fs');
const path = require('path');
const validator = require(path.resolve(process.argv[2], 'gltf-validator'));

async function check(file) {
  const data = new Uint8Array(fs.readFileSync(file));
  const report = await validator.validateBytes(data, { maxIssues: 100 });
  const n = report.issues;
  console.log(`${file}: ${n.numErrors} errors, ${n.numWarnings} warnings, ${n.numInfos} infos`);
  for (const m of n.messages.slice(0, 10))
    if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code}: ${m.message} (${m.pointer || ''})`);
  return n.numErrors === 0;
}

(async () => {
  let ok = true;
  for (const f of process.argv.slice(3)) ok = (await check(f)) && ok;
  process.exit(ok ? 0 : 1);
})().catch((e) => { console.error(e); process.exit(1); });

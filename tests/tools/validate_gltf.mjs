// Validates a glTF or GLB file with the Khronos glTF-Validator (npm package) and prints
// its JSON report on stdout.
//
//   node validate_gltf.mjs VALIDATOR_DIR FILE
//
// VALIDATOR_DIR is the installed package directory (node_modules/gltf-validator), passed
// explicitly so the tests never depend on a global install. External resources (.bin
// buffers, images) are loaded relative to FILE, so a missing or broken sidecar is reported
// as an error rather than silently skipped. Exit status: 0 when the report has no errors,
// 1 when it has, 2 when the validator could not run at all (bad arguments, unreadable
// file, undetectable format).
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';

function fail(message) {
  process.stderr.write(`validate_gltf: ${message}\n`);
  process.exit(2);
}

const [validatorDir, file] = process.argv.slice(2);
if (!validatorDir || !file) fail('usage: node validate_gltf.mjs VALIDATOR_DIR FILE');
if (!fs.existsSync(path.join(validatorDir, 'package.json'))) {
  fail(`${validatorDir}: no gltf-validator package here (run scripts/setup.sh)`);
}

let validator;
try {
  validator = createRequire(import.meta.url)(path.resolve(validatorDir));
} catch (e) {
  fail(`${validatorDir}: cannot load gltf-validator: ${e}`);
}

let bytes;
try {
  bytes = fs.readFileSync(file);
} catch (e) {
  fail(`${file}: cannot read: ${e.message}`);
}

const baseDir = path.dirname(path.resolve(file));
const options = {
  uri: path.basename(file),
  maxIssues: 0,  // report everything: the tests print the report when it has errors
  writeTimestamp: false,
  externalResourceFunction: (uri) =>
    new Promise((resolve, reject) => {
      fs.readFile(path.resolve(baseDir, decodeURIComponent(uri)), (err, data) => {
        if (err) reject(err.toString());
        else resolve(new Uint8Array(data));
      });
    }),
};

validator.validateBytes(new Uint8Array(bytes), options).then(
  (report) => {
    process.stdout.write(JSON.stringify(report, null, 2) + '\n');
    process.exit(report.issues.numErrors === 0 ? 0 : 1);
  },
  (error) => fail(`${file}: validator rejected the input: ${error}`));

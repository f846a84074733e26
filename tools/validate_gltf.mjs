// Validates one glTF/GLB file with the Khronos glTF-Validator and prints its JSON report to stdout.
// Usage: node tools/validate_gltf.mjs FILE.glb   (exit 0 when the report has no errors, 1 otherwise)
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const file = process.argv[2];
if (!file) {
  console.error("usage: node tools/validate_gltf.mjs FILE.glb");
  process.exit(2);
}
const data = new Uint8Array(await readFile(file));
const dir = path.dirname(file);
const report = await validator.validateBytes(data, {
  uri: path.basename(file),
  maxIssues: 200,
  externalResourceFunction: async (uri) => new Uint8Array(await readFile(path.join(dir, decodeURIComponent(uri)))),
});
console.log(JSON.stringify(report));
process.exit(report.issues.numErrors === 0 ? 0 : 1);

// Validates a .glb with the Khronos glTF validator; prints the report summary, exits 1 on errors.
import { readFileSync } from "node:fs";
import validator from "gltf-validator";

const path = process.argv[2];
const report = await validator.validateBytes(new Uint8Array(readFileSync(path)));
const issues = report.issues;
console.log(JSON.stringify({ errors: issues.numErrors, warnings: issues.numWarnings, messages: issues.messages.slice(0, 10) }));
process.exit(issues.numErrors > 0 ? 1 : 0);

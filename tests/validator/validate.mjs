// Validates glTF/GLB files with the Khronos glTF validator and prints one
// JSON line per file: {"file", "errors", "warnings", "infos", "hints",
// "messages": [{"code", "severity", "pointer", "message"}]}. Severity 0 is
// an error, 1 a warning, 2 info, 3 a hint. Exits 1 when any file has an
// error, 2 on bad usage.
//
//   npm ci --prefix tests/validator
//   node tests/validator/validate.mjs OUT.glb ...

import { readFile } from "node:fs/promises";
import validator from "gltf-validator";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node validate.mjs FILE.glb ...");
  process.exit(2);
}
let failed = false;
for (const file of files) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: file,
    maxIssues: 0, // report everything
    // Everything a bake writes is inside the GLB; an external reference
    // would be a bug, so refuse to load one.
    externalResourceFunction: (uri) =>
      Promise.reject(new Error(`external resource ${uri} in a self-contained file`)),
  });
  const issues = report.issues;
  console.log(
    JSON.stringify({
      file,
      validator: report.validatorVersion,
      errors: issues.numErrors,
      warnings: issues.numWarnings,
      infos: issues.numInfos,
      hints: issues.numHints,
      messages: issues.messages.map(({ code, severity, pointer, message }) => ({
        code,
        severity,
        pointer,
        message,
      })),
    }),
  );
  failed ||= issues.numErrors > 0;
}
process.exit(failed ? 1 : 0);

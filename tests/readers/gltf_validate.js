// Khronos's glTF validator on each file named on the command line; prints one JSON report per file.
// Run from tests/ (node_modules installed there by `npm ci`, see tests/package.json).
const fs = require("fs");
const validator = require("gltf-validator");

async function main() {
  const out = {};
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      maxIssues: 100,
      // The VRMA extension is not one the validator knows; it reports it as unsupported (info), not an error.
    });
    out[file] = {
      errors: report.issues.numErrors,
      warnings: report.issues.numWarnings,
      infos: report.issues.numInfos,
      messages: report.issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ""} ${m.message}`),
    };
  }
  process.stdout.write(JSON.stringify(out));
}
main().catch((e) => { console.error(String(e)); process.exit(1); });

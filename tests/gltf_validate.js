// Validates a glTF file with Khronos's glTF validator (npm package
// gltf-validator, found through NODE_PATH) and prints one line of JSON:
// counts of errors, warnings, infos and hints, the first messages, the
// validator's version. Exit 2 when the validator itself fails.
const fs = require('fs');
const validator = require('gltf-validator');
validator.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2])), {maxIssues: 50}).then((report) => {
  console.log(JSON.stringify({
    errors: report.issues.numErrors, warnings: report.issues.numWarnings,
    infos: report.issues.numInfos, hints: report.issues.numHints,
    messages: report.issues.messages.slice(0, 5).map((m) => m.code + ' ' + m.pointer),
    version: report.validatorVersion}));
}).catch((error) => {
  console.error(String(error));
  process.exit(2);
});

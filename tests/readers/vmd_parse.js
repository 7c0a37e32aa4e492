// three.js's MMD parser (npm mmd-parser) on one VMD file: prints its header and every bone key,
// in the parser's right-handed conversion (parseVmd(buffer, true)), as JSON.
const fs = require("fs");
const { Parser } = require("mmd-parser");

const buf = fs.readFileSync(process.argv[2]);
const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
const vmd = new Parser().parseVmd(ab, true);
process.stdout.write(JSON.stringify({
  metadata: vmd.metadata,
  motions: vmd.motions.map((m) => [m.boneName, m.frameNum, Array.from(m.position), Array.from(m.rotation),
                                    Array.from(m.interpolation)]),
}));

// three.js r160 as an independent MMD player: loads a PMX and a VMD with MMDLoader, plays the motion
// with MMDAnimationHelper (AnimationMixer, then CCDIKSolver, then the grant (付与) solver, as a
// three.js page does) and prints the world positions of the asked-for bones at each 30 fps frame,
// in three.js's right-handed MMD units, as JSON: {"frames": [...], "bones": {name: [[x, y, z], ...]}}.
//
//   node mmd_play.mjs MODEL.pmx MOTION.vmd --bones 左足首,右足首 --frames 90 [--ik solver|record|off]
//
// --ik solver (default): three.js as it is; its loader never reads the VMD's IK on/off record,
//      so every IK chain of the model is solved on every frame.
// --ik record: the chains are switched on and off as the VMD's IK record says (MMD's reading),
//      a harness-only addition (docs/three-mmd-quirks.md).
// --ik off: no IK at all (pure forward kinematics of the keys).
//
// Harness-only workarounds (docs/three-mmd-quirks.md): no file loaders (node has no XHR and the
// bones-only test models have no textures: the bytes go to the loader's own parser and builders);
// frame k is sampled at k/30 + 0.1 ms, because track times are Float32 and keys one frame apart do not
// interpolate, so sampling at exactly k/30 can land just before key k and give key k - 1; the clip is
// played once and clamped, so the last frame is not wrapped back to frame 0.
import fs from "fs";
import { LoopOnce } from "three";
import { MMDLoader } from "three/examples/jsm/loaders/MMDLoader.js";
import { MMDAnimationHelper } from "three/examples/jsm/animation/MMDAnimationHelper.js";

const FPS = 30;
const SAMPLE_AFTER_KEY = 1e-4; // seconds

function args(argv) {
  const out = { model: argv[0], motion: argv[1], bones: [], frames: null, ik: "solver" };
  for (let i = 2; i < argv.length; i += 2) {
    const key = argv[i].replace(/^--/, ""), value = argv[i + 1];
    if (key === "bones") out.bones = value.split(",").filter((b) => b);
    else if (key === "frames") out.frames = value.split(",").map(Number);
    else if (key === "ik") out.ik = value;
    else throw new Error(`unknown option ${argv[i]}`);
  }
  if (!["solver", "record", "off"].includes(out.ik)) throw new Error(`--ik must be solver, record or off`);
  return out;
}

function arrayBuffer(path) {
  const buf = fs.readFileSync(path);
  return buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
}

// The VMD's IK records, which three.js's parser stops before: [{frame, states: {bone: on}}].
// After the bone (111-byte) and morph (23) keys: cameras (61), lights (28), self-shadows (9), then
// IK records (frame u32, show u8, count u32, count x (name 20 bytes Shift-JIS, on u8)).
function ikRecords(path) {
  const b = fs.readFileSync(path);
  const sjis = new TextDecoder("shift_jis");
  let p = 50;
  const skip = (size) => { if (p + 4 > b.length) return false; p += 4 + b.readUInt32LE(p) * size; return true; };
  for (const size of [111, 23, 61, 28, 9]) if (!skip(size)) return [];
  const out = [];
  if (p + 4 > b.length) return out;
  const n = b.readUInt32LE(p); p += 4;
  for (let i = 0; i < n; i++) {
    const frame = b.readUInt32LE(p), count = b.readUInt32LE(p + 5); p += 9;
    const states = {};
    for (let j = 0; j < count; j++, p += 21) {
      const raw = b.subarray(p, p + 20), end = raw.indexOf(0);
      states[sjis.decode(end < 0 ? raw : raw.subarray(0, end))] = b[p + 20] !== 0;
    }
    out.push({ frame, states });
  }
  return out.sort((a, c) => a.frame - c.frame);
}

// Which IK chains (by their IK bone's name) are on at `frame`, by the records before it (on before any).
function ikOn(records, frame) {
  const on = {};
  for (const r of records) if (r.frame <= frame) Object.assign(on, r.states);
  return on;
}

const opt = args(process.argv.slice(2));
const loader = new MMDLoader();
const parser = loader._getParser();
const mesh = loader.meshBuilder.build(parser.parsePmx(arrayBuffer(opt.model), true), "", undefined, (e) => { throw e; });
const vmd = parser.parseVmd(arrayBuffer(opt.motion), true);
const clip = loader.animationBuilder.build(vmd, mesh);

const helper = new MMDAnimationHelper();
helper.add(mesh, { animation: clip, physics: false });
const objects = helper.objects.get(mesh);
for (const action of objects.mixer._actions) { action.setLoop(LoopOnce); action.clampWhenFinished = true; }
if (opt.ik === "off") helper.enable("ik", false);
const allIks = objects.ikSolver.iks.slice();
const records = opt.ik === "record" ? ikRecords(opt.motion) : [];

const lastFrame = vmd.motions.reduce((m, k) => Math.max(m, k.frameNum), 0);
const frames = opt.frames ?? Array.from({ length: lastFrame + 1 }, (_, k) => k);
const byName = new Map(mesh.skeleton.bones.map((b) => [b.name, b]));
const missing = opt.bones.filter((n) => !byName.has(n));
if (missing.length) throw new Error(`the model has no bone ${missing.join(", ")}`);
const out = Object.fromEntries(opt.bones.map((n) => [n, []]));

let now = 0;
for (const k of frames) {
  if (opt.ik === "record") {
    const on = ikOn(records, k);
    objects.ikSolver.iks = allIks.filter((ik) => on[mesh.skeleton.bones[ik.target].name] !== false);
  }
  const t = k / FPS + SAMPLE_AFTER_KEY;
  if (t < now) throw new Error("--frames must not go back in time (the helper only plays forwards)");
  helper.update(t - now);
  now = t;
  mesh.updateMatrixWorld(true); // the grant step changes local rotations after the last world update
  for (const n of opt.bones) {
    const e = byName.get(n).matrixWorld.elements;
    out[n].push([e[12], e[13], e[14]]);
  }
}
process.stdout.write(JSON.stringify({ frames, bones: out }));

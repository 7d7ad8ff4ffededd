// Usage: node threejs_positions.mjs FILE.bvh|FILE.glb|FILE.gltf TIMES_JSON
// Reads FILE with three.js's own BVHLoader or GLTFLoader (no browser: both parse in Node),
// plays its first animation clip with an AnimationMixer at each time in TIMES_JSON (seconds)
// and prints {"positions": [{"<node>": [x, y, z]}, ...]} (one per time) as JSON. BVH End Sites (named
// "ENDSITE" by the loader) are printed as "ENDSITE@<parent>#<k>" (k-th end site of that joint).
import { readFile } from "node:fs/promises";
import { AnimationMixer, Object3D, Vector3 } from "three";
import { BVHLoader } from "three/addons/loaders/BVHLoader.js";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";

// Node shim: three's FileLoader (used for a .gltf's data: URI buffers) reports progress with
// the browser's ProgressEvent, which Node lacks.
globalThis.ProgressEvent ??= class ProgressEvent extends Event {
  constructor(type, init = {}) { super(type); Object.assign(this, init); }
};

const [file, timesJson] = process.argv.slice(2);
if (!file || !timesJson) {
  console.error("usage: node threejs_positions.mjs FILE TIMES_JSON");
  process.exit(2);
}
const times = JSON.parse(timesJson);
const errors = [];
const originalError = console.error;
console.error = (...args) => { errors.push(args.join(" ")); originalError(...args); };

let holder, clip, named;
if (file.toLowerCase().endsWith(".bvh")) {
  const result = new BVHLoader().parse(await readFile(file, "utf8"));
  holder = new Object3D();
  holder.add(result.skeleton.bones[0]);
  holder.skeleton = result.skeleton;   // the clip's tracks bind to ".bones[<name>]"
  clip = result.clip;
  const count = new Map();
  named = result.skeleton.bones.map((bone) => {
    if (bone.name !== "ENDSITE") return [bone.name, bone];
    const parent = bone.parent.name;
    const k = count.get(parent) ?? 0;
    count.set(parent, k + 1);
    return [`ENDSITE@${parent}#${k}`, bone];
  });
} else {
  const data = await readFile(file);
  const buffer = data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength);
  const gltf = await new Promise((resolve, reject) =>
    new GLTFLoader().parse(buffer, "", resolve, reject));
  holder = gltf.scene;
  clip = gltf.animations[0];
  named = [];
  holder.traverse((node) => { if (node.name && !node.isMesh) named.push([node.name, node]); });
}
const mixer = new AnimationMixer(holder);
if (clip) mixer.clipAction(clip).play();
const out = [];
const v = new Vector3();
for (const t of times) {
  mixer.setTime(t);
  holder.updateMatrixWorld(true);
  const frame = {};
  for (const [name, node] of named) frame[name] = node.getWorldPosition(v).toArray();
  out.push(frame);
}
console.log(JSON.stringify({ positions: out, errors, duration: clip ? clip.duration : 0 }));

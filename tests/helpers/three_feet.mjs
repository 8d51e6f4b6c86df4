// Reads a GLB with three.js itself (the run page's, installed by `make viewer` into
// .tools/web) as an application does: GLTFLoader.parse, then the AnimationMixer of its clip set
// to each time given, and prints the world position of every node whose name ends "_foot" at
// each time, one JSON object: {"names": [...], "positions": [[[x, y, z], ...], ...]}.
// usage: node three_feet.mjs FILE.glb T0 T1 ...
import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const web = process.env.MUKADE_WEB ?? join(here, "..", "..", ".tools", "web");
const three = join(web, "node_modules", "three");
const { AnimationMixer, LoopOnce, Vector3 } = await import(pathToFileURL(join(three, "build", "three.module.js")));
const { GLTFLoader } = await import(
  pathToFileURL(join(three, "examples", "jsm", "loaders", "GLTFLoader.js")));

const [file, ...times] = process.argv.slice(2);
const bytes = readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const gltf = await new Promise((ok, fail) => new GLTFLoader().parse(buffer, "", ok, fail));
const feet = [];
gltf.scene.traverse((o) => { if (o.name.endsWith("_foot")) feet.push(o); });
const mixer = new AnimationMixer(gltf.scene);
const action = mixer.clipAction(gltf.animations[0]);
action.setLoop(LoopOnce, 1);               // the last sample is the clip's end, not its start
action.clampWhenFinished = true;
action.play();
const positions = [];
const p = new Vector3();
for (const t of times.map(Number)) {
  mixer.setTime(t);
  gltf.scene.updateMatrixWorld(true);
  positions.push(feet.map((o) => o.getWorldPosition(p).toArray()));
}
console.log(JSON.stringify({ names: feet.map((o) => o.name), positions }));

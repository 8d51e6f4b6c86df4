// The run page's 3-D view: a run's animation.glb (embedded in the page as base64, so that the
// page works from file:// with no network) shown with three.js, its animation playing, the
// camera following the models. Bundled with three.js into one script by `make viewer`.
import {
  AnimationMixer, Box3, Color, DirectionalLight, HemisphereLight, LoopRepeat,
  PerspectiveCamera, Scene, SRGBColorSpace, Timer, Vector3, WebGLRenderer,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";

function bytesOf(base64) {
  const text = atob(base64.replace(/\s+/g, ""));
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  return bytes.buffer;
}

// the centre of the models' first segments (the ground and its lines stay where they are)
function modelsCentre(models, out) {
  out.set(0, 0, 0);
  const p = new Vector3();
  for (const m of models) out.add(m.getWorldPosition(p));
  return models.length ? out.divideScalar(models.length) : out;
}

// view(canvas, base64, readout): shows the glTF on the canvas; returns a promise of
// {mixer, duration} once it is loaded and playing. readout: an element for the time.
export function view(canvas, base64, readout, playButton) {
  const renderer = new WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.outputColorSpace = SRGBColorSpace;
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  const scene = new Scene();
  scene.background = new Color(0xb9d3ee);
  scene.add(new HemisphereLight(0xffffff, 0x6b6b5e, 1.6));
  const sun = new DirectionalLight(0xffffff, 2.2);
  sun.position.set(-20, 40, 25);
  scene.add(sun);
  const camera = new PerspectiveCamera(40, 16 / 9, 0.05, 2000);
  const controls = new OrbitControls(camera, canvas);
  controls.enableDamping = true;

  function resize() {
    const w = canvas.clientWidth || 960, h = canvas.clientHeight || 540;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  window.addEventListener("resize", resize);
  resize();

  return new Promise((resolve, reject) => {
    new GLTFLoader().parse(bytesOf(base64), "", (gltf) => {
      const root = gltf.scene;
      scene.add(root);
      const models = root.children.filter((n) => n.name !== "ground" && n.name !== "lines")
        .map((n) => n.children[0] || n);
      const clip = gltf.animations[0];
      const mixer = new AnimationMixer(root);
      if (clip) mixer.clipAction(clip).setLoop(LoopRepeat, Infinity).play();
      mixer.update(0);
      root.updateMatrixWorld(true);
      // frame the models as they stand at the start
      const box = new Box3();
      for (const n of root.children) if (n.name !== "ground" && n.name !== "lines") box.expandByObject(n);
      const size = box.getSize(new Vector3()).length() || 10;
      const centre = box.getCenter(new Vector3());
      camera.position.copy(centre).add(new Vector3(size * 0.3, size * 0.5, size * 0.9));
      controls.target.copy(centre);
      controls.update();
      const last = modelsCentre(models, new Vector3()), now = new Vector3();
      const timer = new Timer();
      timer.connect(document);
      let playing = true;
      if (playButton) {
        playButton.addEventListener("click", () => {
          playing = !playing;
          playButton.textContent = playing ? "pause" : "play";
        });
      }
      renderer.setAnimationLoop(() => {
        timer.update();
        const dt = Math.min(timer.getDelta(), 0.1);   // a hidden tab does not jump
        if (playing) mixer.update(dt);
        root.updateMatrixWorld(true);
        modelsCentre(models, now);
        const step = now.clone().sub(last);      // follow the models as they walk
        camera.position.add(step);
        controls.target.add(step);
        last.copy(now);
        controls.update();
        renderer.render(scene, camera);
        if (readout && clip) readout.textContent = `t = ${(mixer.time % clip.duration).toFixed(2)} s`;
      });
      resolve({ mixer, duration: clip ? clip.duration : 0 });
    }, reject);
  });
}

window.mukadeView = view;

// The interactive 3D view of jointdq's report.html: parses the joint mesh from a GLB embedded in
// the page as base64 and shows it with orbit controls. Bundled by esbuild into one classic
// script (an IIFE that defines the global `JointdqViewer`), so the report needs no network and
// opens from file://.
//
// The mesh frame is jointdq's: x along the joint, y across it, z up, millimetres.
//
// Completion is marked for tests and for readers of the page: document.body.dataset.viewer is
// "ok" after the first frame showed the mesh, or "error: ..." when something failed.

import {
  Box3,
  Color,
  DoubleSide,
  MeshBasicMaterial,
  MeshLambertMaterial,
  PerspectiveCamera,
  Scene,
  Vector3,
  WebGLRenderer,
  DirectionalLight,
  AmbientLight,
} from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const kBackground = 0xf4f4f4;

function mark(status) {
  document.body.dataset.viewer = status;
}

function base64ToArrayBuffer(base64) {
  const binary = atob(base64.replace(/\s+/g, ''));
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
  return bytes.buffer;
}

// Counts the pixels of the drawing buffer that differ from the background: 0 means the mesh
// did not reach the screen (a broken mesh or a WebGL context that draws nothing).
function countMeshPixels(renderer) {
  const gl = renderer.getContext();
  const w = gl.drawingBufferWidth;
  const h = gl.drawingBufferHeight;
  const pixels = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  const bg = new Color(kBackground);
  const r = Math.round(bg.r * 255), g = Math.round(bg.g * 255), b = Math.round(bg.b * 255);
  let count = 0;
  for (let i = 0; i < pixels.length; i += 4) {
    if (Math.abs(pixels[i] - r) > 2 || Math.abs(pixels[i + 1] - g) > 2 ||
        Math.abs(pixels[i + 2] - b) > 2) {
      ++count;
    }
  }
  return count;
}

function materialsFor(source) {
  // The colours are the photographs' colours (and the damage paint), so the default view is
  // unlit; the shaded view shows the relief of spalls and the sawcut.
  const common = { vertexColors: source.vertexColors, side: DoubleSide };
  return {
    colours: new MeshBasicMaterial(common),
    shaded: new MeshLambertMaterial({ ...common, flatShading: true }),
  };
}

// Shows the GLB (base64) in `container`. `options.shadedToggle` may name a checkbox that
// switches between the unlit colours and flat shading.
function show(container, glbBase64, options = {}) {
  try {
    if (!glbBase64) throw new Error('no mesh in the report');
    const width = Math.max(container.clientWidth, 320);
    const height = Math.max(container.clientHeight, 240);

    const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setSize(width, height);
    renderer.setClearColor(kBackground, 1);
    container.appendChild(renderer.domElement);

    const scene = new Scene();
    scene.add(new AmbientLight(0xffffff, 1.2));
    const sun = new DirectionalLight(0xffffff, 2.0);
    sun.position.set(0.3, -0.5, 1.0);
    scene.add(sun);

    const camera = new PerspectiveCamera(40, width / height, 0.1, 1e6);
    camera.up.set(0, 0, 1);  // z is up in the mesh frame

    new GLTFLoader().parse(
      base64ToArrayBuffer(glbBase64),
      '',
      (gltf) => {
        try {
          const model = gltf.scene;
          const meshes = [];
          model.traverse((o) => { if (o.isMesh) meshes.push(o); });
          if (meshes.length === 0) throw new Error('the GLB has no mesh');
          const sets = meshes.map((m) => materialsFor(m.material));
          const apply = (shaded) => meshes.forEach((m, i) => {
            m.material = shaded ? sets[i].shaded : sets[i].colours;
          });
          apply(false);
          scene.add(model);

          const box = new Box3().setFromObject(model);
          if (box.isEmpty()) throw new Error('the mesh is empty');
          const center = box.getCenter(new Vector3());
          const size = box.getSize(new Vector3());
          // Far enough that the joint's length fills the width and its width the height.
          const vfov = (camera.fov * Math.PI) / 180;
          const hfov = 2 * Math.atan(Math.tan(vfov / 2) * camera.aspect);
          const distance = 1.3 * Math.max(size.x / 2 / Math.tan(hfov / 2),
                                          Math.hypot(size.y, size.z) / 2 / Math.tan(vfov / 2), 1);
          // From the south-west, above: the joint runs left to right.
          camera.position.copy(center).add(new Vector3(0, -0.65, 0.76).multiplyScalar(distance));
          camera.near = distance / 100;
          camera.far = distance * 10;
          camera.updateProjectionMatrix();

          const controls = new OrbitControls(camera, renderer.domElement);
          controls.target.copy(center);
          controls.update();
          const render = () => renderer.render(scene, camera);
          controls.addEventListener('change', render);
          window.addEventListener('resize', () => {
            const w = Math.max(container.clientWidth, 320);
            camera.aspect = w / height;
            camera.updateProjectionMatrix();
            renderer.setSize(w, height);
            render();
          });
          if (options.shadedToggle) {
            options.shadedToggle.addEventListener('change', () => {
              apply(options.shadedToggle.checked);
              render();
            });
          }

          render();
          const gl = renderer.getContext();
          const info = gl.getExtension('WEBGL_debug_renderer_info');
          container.dataset.renderer =
              String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
          const pixels = countMeshPixels(renderer);
          container.dataset.meshPixels = String(pixels);
          mark(pixels > 0 ? 'ok' : 'error: the mesh was not drawn');
        } catch (e) {
          mark('error: ' + e.message);
        }
      },
      (e) => mark('error: ' + (e && e.message ? e.message : String(e))),
    );
  } catch (e) {
    mark('error: ' + e.message);
  }
}

window.JointdqViewer = { show };

// What report.html's viewer (viewer.js) takes from three.js r187 (npm: three@0.187.0), bundled into three.min.js
// as one classic script that defines the global THREE:
//   (cd /tmp && npm pack three@0.187.0 && tar xzf three-0.187.0.tgz && npm install esbuild)
//   /tmp/node_modules/.bin/esbuild hybridc/report/static/three.entry.js --bundle --minify --format=iife --global-name=THREE \
//     --alias:three=/tmp/package/build/three.module.js \
//     --alias:three/addons=/tmp/package/examples/jsm --legal-comments=none \
//     '--banner:js=/* three.js r187 (three@0.187.0) and its OrbitControls, https://threejs.org, MIT License: LICENSE.three.txt */' \
//     --outfile=hybridc/report/static/three.min.js
// three.js is MIT licensed: LICENSE.three.txt beside this file.
export {
  BoxGeometry, CapsuleGeometry, Color, ConeGeometry, CylinderGeometry, DirectionalLight, GridHelper, Group,
  HemisphereLight, Mesh, MeshBasicMaterial, MeshStandardMaterial, PerspectiveCamera, Quaternion, Scene,
  SphereGeometry, Vector3, WebGLRenderer,
} from "three";
export { OrbitControls } from "three/addons/controls/OrbitControls.js";

// The 3-D viewer of report.html: link poses computed in Python (hybridc/report/viewer.py) played back with
// three.js (three.min.js beside this file, inlined into the page). Nothing here knows the robot: every link is
// a group of shapes in its own frame, posed per frame by a position and a quaternion.
//
// The page holds, as gzip + base64 text, the three.js bundle (#hybridc-three) and the data (#hybridc-viewer-data):
//   {fps, duration, size, force_scale, base (the link the camera follows), links: [{name, side, shapes: [...]}],
//    tracks: [{name, kind, frames, poses: [[x y z qx qy qz qw per link] per frame],
//              contacts: [[[px py pz fx fy fz] per contact] per frame], domain: [index per frame],
//              step: [index per frame], domains: [names], note}]}
// The URL fragment sets the view: #t=0.35 (paused at 0.35 s), &view=side|front|top|3d, &speed=0.25.
(function () {
  "use strict";
  const root = document.getElementById("hybridc-viewer");
  if (!root) return;
  const fail = (why) => { root.querySelector(".v3d-canvas").textContent = "The 3-D viewer cannot run here: " + why; };

  async function unpack(id) {
    const text = document.getElementById(id).textContent.trim();
    const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).text();
  }

  function params() {
    const out = {};
    for (const part of location.hash.replace(/^#/, "").split("&")) {
      const [k, v] = part.split("=");
      if (k) out[decodeURIComponent(k)] = decodeURIComponent(v || "");
    }
    return out;
  }

  const SIDE = {left: 0x1f77b4, right: 0xd62728, none: 0x444444};
  const GHOST = {left: 0x6baed6, right: 0xfc9272, none: 0x9a9a9a};

  function shapeMesh(THREE, s, material) {
    let geom, mesh;
    if (s.type === "capsule") {
      const a = new THREE.Vector3(...s.a), b = new THREE.Vector3(...s.b);
      const axis = b.clone().sub(a);
      geom = new THREE.CapsuleGeometry(s.r, axis.length(), 4, 12);
      mesh = new THREE.Mesh(geom, material);
      mesh.position.copy(a.clone().add(b).multiplyScalar(0.5));
      mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), axis.normalize());
      return mesh;
    }
    if (s.type === "box") geom = new THREE.BoxGeometry(...s.size);
    else if (s.type === "sphere") geom = new THREE.SphereGeometry(s.r, 16, 12);
    else if (s.type === "cylinder") {  // URDF cylinders lie along z, three's along y
      geom = new THREE.CylinderGeometry(s.r, s.r, s.l, 16);
      geom.rotateX(Math.PI / 2);
    } else return null;
    mesh = new THREE.Mesh(geom, material);
    mesh.position.set(...s.p);
    if (s.q) mesh.quaternion.set(...s.q);
    return mesh;
  }

  // One robot of a track: a group per link and a pool of contact arrows.
  function buildRobot(THREE, data, track, ghost) {
    const group = new THREE.Group();
    const colors = ghost ? GHOST : SIDE;
    const materials = {};
    for (const side of Object.keys(colors)) {
      materials[side] = new THREE.MeshStandardMaterial({color: colors[side], roughness: 0.6, metalness: 0.1,
        transparent: ghost, opacity: ghost ? 0.55 : 1.0, depthWrite: !ghost});
    }
    const links = data.links.map((link) => {
      const g = new THREE.Group();
      for (const s of link.shapes) {
        const m = shapeMesh(THREE, s, materials[link.side || "none"]);
        if (m) g.add(m);
      }
      group.add(g);
      return g;
    });
    let most = 0;
    for (const c of track.contacts || []) most = Math.max(most, c.length);
    const arrows = [], dots = [];
    const color = ghost ? 0x2a9d8f : 0x2e7d32;
    const dotGeom = new THREE.SphereGeometry(0.012 * data.size, 10, 8);
    const dotMat = new THREE.MeshBasicMaterial({color});
    // drawn over the links (a point foot's force runs along its shin)
    const arrowMat = new THREE.MeshBasicMaterial({color, depthTest: false, transparent: true, opacity: 0.85});
    const shaftGeom = new THREE.CylinderGeometry(1, 1, 1, 8), headGeom = new THREE.ConeGeometry(1, 1, 12);
    for (let k = 0; k < most; k++) {
      const arrow = new THREE.Group();
      const shaft = new THREE.Mesh(shaftGeom, arrowMat), head = new THREE.Mesh(headGeom, arrowMat);
      shaft.renderOrder = head.renderOrder = 10;
      arrow.add(shaft, head);
      arrow.userData = {shaft, head};
      const dot = new THREE.Mesh(dotGeom, dotMat);
      arrow.visible = dot.visible = false;
      group.add(arrow, dot);
      arrows.push(arrow);
      dots.push(dot);
    }
    return {group, links, arrows, dots, track};
  }

  const pa = [0, 0, 0], pb = [0, 0, 0];
  let UP;  // three's y axis, the axis of its cylinders and cones

  // Pose a robot at time t: links interpolated between the two nearest frames (positions linearly, rotations by
  // slerp); contacts of the nearer frame.
  function pose(THREE, data, robot, t, showForces) {
    const tr = robot.track;
    const f = Math.min(Math.max(t * data.fps, 0), tr.frames - 1);
    const i = Math.floor(f), j = Math.min(i + 1, tr.frames - 1), w = f - i;
    const A = tr.poses[i], B = tr.poses[j];
    const qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
    robot.links.forEach((g, l) => {
      const o = 7 * l;
      for (let k = 0; k < 3; k++) { pa[k] = A[o + k]; pb[k] = B[o + k]; }
      g.position.set(pa[0] + w * (pb[0] - pa[0]), pa[1] + w * (pb[1] - pa[1]), pa[2] + w * (pb[2] - pa[2]));
      qa.set(A[o + 3], A[o + 4], A[o + 5], A[o + 6]).normalize();
      qb.set(B[o + 3], B[o + 4], B[o + 5], B[o + 6]).normalize();
      g.quaternion.slerpQuaternions(qa, qb, w);
    });
    const n = w < 0.5 ? i : j;
    const contacts = (tr.contacts && tr.contacts[n]) || [];
    robot.arrows.forEach((arrow, k) => {
      const c = contacts[k];
      const dot = robot.dots[k];
      dot.visible = !!c;
      if (!c) { arrow.visible = false; return; }
      dot.position.set(c[0], c[1], c[2]);
      const v = new THREE.Vector3(c[3], c[4], c[5]).multiplyScalar(data.force_scale);
      const len = v.length();
      arrow.visible = showForces && len > 1e-4;
      if (!arrow.visible) return;
      // a unit cylinder and cone along y, scaled: the shaft to the head, the head at the force's end
      const head = Math.min(0.3 * len, 0.07 * data.size), r = 0.006 * data.size;
      const {shaft, head: cone} = arrow.userData;
      shaft.scale.set(r, len - head, r);
      shaft.position.set(0, (len - head) / 2, 0);
      cone.scale.set(2.5 * r, head, 2.5 * r);
      cone.position.set(0, len - head / 2, 0);
      arrow.position.set(c[0], c[1], c[2]);
      arrow.quaternion.setFromUnitVectors(UP, v.normalize());
    });
    return n;
  }

  function base(data, track, t) {
    const f = Math.min(Math.max(Math.round(t * data.fps), 0), track.frames - 1);
    return [track.poses[f][7 * data.base], track.poses[f][7 * data.base + 1]];
  }

  async function main() {
    if (typeof DecompressionStream === "undefined") return fail("this browser has no DecompressionStream.");
    const [code, json] = await Promise.all([unpack("hybridc-three"), unpack("hybridc-viewer-data")]);
    const script = document.createElement("script");
    script.textContent = code;  // defines window.THREE (three.js and its OrbitControls)
    document.head.appendChild(script);
    const THREE = window.THREE;
    UP = new THREE.Vector3(0, 1, 0);
    const data = JSON.parse(json);
    const canvasBox = root.querySelector(".v3d-canvas");
    let renderer;
    try {
      renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
    } catch (e) {
      return fail("no WebGL (" + e.message + ").");
    }
    const width = canvasBox.clientWidth || 900, height = Math.round(width * 0.5);
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setSize(width, height);
    canvasBox.textContent = "";
    canvasBox.appendChild(renderer.domElement);

    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0xf7f7f7);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(1, -2, 3);
    scene.add(sun);

    // the floor: a grid of 0.1 m over the walked distance, in the x-y plane (z up)
    let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    for (const tr of data.tracks) {
      for (const p of tr.poses) { xmin = Math.min(xmin, p[0]); xmax = Math.max(xmax, p[0]);
        ymin = Math.min(ymin, p[1]); ymax = Math.max(ymax, p[1]); }
    }
    const span = Math.max(xmax - xmin, ymax - ymin) + 4 * data.size;
    const cells = Math.min(400, Math.ceil(span / 0.1));
    const grid = new THREE.GridHelper(cells * 0.1, cells, 0xb0b0b0, 0xd8d8d8);
    grid.rotation.x = Math.PI / 2;
    grid.position.set((xmin + xmax) / 2, (ymin + ymax) / 2, 0);
    scene.add(grid);

    const robots = data.tracks.map((tr, k) => {
      const r = buildRobot(THREE, data, tr, tr.kind !== "gait");
      scene.add(r.group);
      return r;
    });

    const camera = new THREE.PerspectiveCamera(35, width / height, 0.01, 100);
    camera.up.set(0, 0, 1);
    const controls = new THREE.OrbitControls(camera, renderer.domElement);
    const H = data.size;
    const VIEWS = {side: [0, -2.4, 0.2], front: [2.4, 0, 0.2], top: [0, -0.01, 2.8], "3d": [1.3, -1.9, 0.8]};
    function setView(name) {
      const v = VIEWS[name] || VIEWS["3d"];
      const b = base(data, data.tracks[0], time);
      controls.target.set(b[0], b[1], 0.5 * H);
      camera.position.set(b[0] + v[0] * H, b[1] + v[1] * H, 0.5 * H + v[2] * H);
      controls.update();
    }

    const q = params();
    const $ = (sel) => root.querySelector(sel);
    const slider = $(".v3d-slider"), play = $(".v3d-play"), label = $(".v3d-time"), speedSel = $(".v3d-speed");
    slider.max = data.duration.toFixed(3);
    let time = Math.min(Math.max(parseFloat(q.t) || 0, 0), data.duration);
    let playing = !("t" in q);
    if (q.speed) speedSel.value = q.speed;
    const toggles = {};
    for (const el of root.querySelectorAll("input[data-toggle]")) toggles[el.dataset.toggle] = el;
    for (const [k, el] of Object.entries(toggles)) if (k in q) el.checked = q[k] !== "0";
    setView(q.view || "3d");
    for (const b of root.querySelectorAll("button[data-view]")) b.onclick = () => setView(b.dataset.view);

    let followed = base(data, data.tracks[0], time);
    function draw() {
      const showForces = toggles.forces.checked;
      let where = "";
      robots.forEach((r, k) => {
        const on = k === 0 ? toggles.gait.checked : toggles.mujoco ? toggles.mujoco.checked : true;
        r.group.visible = on;
        r.group.position.y = k > 0 && toggles.apart && toggles.apart.checked ? 1.2 * H : 0;
        const n = pose(THREE, data, r, time, showForces);
        const tr = r.track, at = `step ${tr.step[n] + 1}, ${tr.domains[tr.domain[n]]}`;
        if (k === 0) where = at;
        else if (on) where += time > (tr.frames - 1) / data.fps + 1e-9 ? ` · ${tr.name} ${tr.note}` : ` · ${tr.name} ${at}`;
      });
      if (toggles.follow.checked) {  // the camera keeps its offset to the optimised gait's base
        const b = base(data, data.tracks[0], time);
        const dx = b[0] - followed[0], dy = b[1] - followed[1];
        camera.position.x += dx; camera.position.y += dy;
        controls.target.x += dx; controls.target.y += dy;
        followed = b;
      }
      controls.update();
      label.textContent = `t = ${time.toFixed(3)} s · ${where}`;
      slider.value = time.toFixed(3);
      renderer.render(scene, camera);
    }

    slider.oninput = () => { time = parseFloat(slider.value); playing = false; play.textContent = "▶"; draw(); };
    play.onclick = () => { playing = !playing; play.textContent = playing ? "❚❚" : "▶"; last = null; };
    play.textContent = playing ? "❚❚" : "▶";
    for (const el of Object.values(toggles)) el.onchange = draw;
    controls.addEventListener("change", () => { if (!playing) renderer.render(scene, camera); });
    let last = null, inView = true;  // plays while on the screen, not while the rest of the report is read
    if (window.IntersectionObserver) new IntersectionObserver((e) => { inView = e[0].isIntersecting; }).observe(root);
    function tick(now) {
      if (playing && inView) {
        if (last !== null) time += (now - last) / 1000 * parseFloat(speedSel.value);
        if (time > data.duration) time = 0;
        last = now;
        draw();
      } else last = null;
      requestAnimationFrame(tick);
    }
    window.addEventListener("resize", () => {  // the page's width, half as high
      const w = canvasBox.clientWidth;
      if (!w) return;
      renderer.setSize(w, Math.round(w * 0.5));
      camera.aspect = w / Math.round(w * 0.5);
      camera.updateProjectionMatrix();
      draw();
    });
    draw();
    root.dataset.ready = "1";
    requestAnimationFrame(tick);
  }

  if (/(^#|&)t=/.test(location.hash)) root.scrollIntoView();  // a link to a moment of the walk: show it
  main().catch((e) => fail(e.message));
})();

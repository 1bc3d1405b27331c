// vgrip view: the cell in 3D from the viewer's WebSocket (cell once, then scene frames). Read-only: the page
// sends only play, pause, speed and seek. Colours are fixed (the screenshot tests look for them):
// arm orange, true parts steel blue, tracked part green edges (drawn over everything) with its 3-sigma
// ellipsoid, predicted part cyan edges and its path over the next second cyan dots, belt grey.
'use strict';
(function () {
  const params = new URLSearchParams(location.search);
  const COL = { arm: 0xff8c00, jaw: 0xdddddd, tracked: 0x00ff40, pred: 0x00d0ff, truth: 0x3c78d8, belt: 0x505050,
                frustum: 0xffff60, ellipsoid: 0x60ff90 };
  const stats = { frames: 0, fps: 0, connected: false, t: -1, ready: false, reconnects: 0, cell: false };
  window.vgrip = stats;

  const host = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  host.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x1b1d22);
  scene.add(new THREE.AmbientLight(0xffffff, 0.75));
  const sun = new THREE.DirectionalLight(0xffffff, 0.45);
  sun.position.set(2, -3, 5);
  scene.add(sun);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.02, 50);
  camera.up.set(0, 0, 1);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  const grid = new THREE.GridHelper(6, 12, 0x444444, 0x333333);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  scene.add(new THREE.AxesHelper(0.3));

  function mat(a) { const m = new THREE.Matrix4(); m.set.apply(m, a); return m; }
  function place(obj, a) { obj.matrixAutoUpdate = false; obj.matrix.copy(mat(a)); obj.visible = true; }
  function lambert(c, extra) { return new THREE.MeshLambertMaterial(Object.assign({ color: c, emissive: c, emissiveIntensity: 0.35 }, extra || {})); }

  // The arm: a cylinder per segment between consecutive points (base, six joint frames, flange, TCP).
  const armGroup = new THREE.Group();
  scene.add(armGroup);
  const segs = [];
  const radii = [0.12, 0.11, 0.09, 0.08, 0.07, 0.06, 0.05, 0.025];
  const unitCyl = new THREE.CylinderGeometry(1, 1, 1, 20);
  for (let i = 0; i < 8; ++i) {
    const m = new THREE.Mesh(unitCyl, lambert(i === 7 ? COL.jaw : COL.arm));
    m.visible = false;
    armGroup.add(m);
    segs.push(m);
  }
  const jaws = [0, 1].map(() => { const j = new THREE.Mesh(new THREE.BoxGeometry(0.015, 0.03, 0.06), lambert(COL.jaw)); j.visible = false; scene.add(j); return j; });
  function segment(m, a, b, r) {
    const pa = new THREE.Vector3().fromArray(a), pb = new THREE.Vector3().fromArray(b);
    const d = new THREE.Vector3().subVectors(pb, pa), len = d.length();
    if (len < 1e-4) { m.visible = false; return; }
    m.visible = true;
    m.position.copy(pa).addScaledVector(d, 0.5);
    m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d.clone().normalize());
    m.scale.set(r, len, r);
  }

  let cell = null, seekSent = false;
  const frusta = [];
  let trackedBox = null, predBox = null, ellipsoid = null, gbAxes = null, gaAxes = null, belt = null;
  // The predicted path: the part's origin over the next second as the planner's predictor says (cyan).
  const pathLine = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: COL.pred }));
  pathLine.geometry.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(3 * 65), 3));
  pathLine.visible = false;
  scene.add(pathLine);
  // ... with a dot where it will be every step (every 0.1 s), drawn over everything like the tracked part.
  const pathDots = [];
  for (let i = 0; i < 64; ++i) {
    const m = new THREE.Mesh(new THREE.SphereGeometry(0.012, 10, 8), new THREE.MeshBasicMaterial({ color: COL.pred, depthTest: false }));
    m.visible = false;
    m.renderOrder = 2;
    scene.add(m);
    pathDots.push(m);
  }
  const truthBoxes = new Map();
  function boxGeometry() { const s = cell ? cell.part_size : [0.2, 0.15, 0.1]; return new THREE.BoxGeometry(s[0], s[1], s[2]); }
  function edges(geom, colour, onTop) {
    return new THREE.LineSegments(new THREE.EdgesGeometry(geom), new THREE.LineBasicMaterial({ color: colour, depthTest: !onTop }));
  }

  function onCell(c) {
    cell = c;
    stats.cell = true;
    for (const f of frusta) scene.remove(f);
    frusta.length = 0;
    for (const cam of c.cameras) {
      // The image's corners at 0.25 m in the camera frame (z forward), as lines from the centre.
      const z = 0.25, pts = [];
      const corner = (u, v) => new THREE.Vector3((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z);
      const k = [corner(0, 0), corner(cam.width, 0), corner(cam.width, cam.height), corner(0, cam.height)];
      for (let i = 0; i < 4; ++i) pts.push(new THREE.Vector3(), k[i], k[i], k[(i + 1) % 4]);
      const g = new THREE.BufferGeometry().setFromPoints(pts);
      const f = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: COL.frustum }));
      // The latest picture (vgrip sends at most 10 a second, shrunk) on a small image plane 0.08 m out.
      const zi = 0.08, q = [corner(0, 0), corner(cam.width, 0), corner(cam.width, cam.height), corner(0, cam.height)]
        .map(v => v.multiplyScalar(zi / z));
      const pg = new THREE.BufferGeometry();
      pg.setAttribute('position', new THREE.Float32BufferAttribute([q[0], q[1], q[2], q[0], q[2], q[3]].flatMap(v => [v.x, v.y, v.z]), 3));
      pg.setAttribute('uv', new THREE.Float32BufferAttribute([0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1], 2));
      const plane = new THREE.Mesh(pg, new THREE.MeshBasicMaterial({ color: 0xffffff, side: THREE.DoubleSide }));
      plane.visible = false;
      f.add(plane);
      f.userData.plane = plane;
      f.visible = false;
      scene.add(f);
      frusta.push(f);
    }
    for (const o of [trackedBox, predBox, ellipsoid, gbAxes, gaAxes, belt]) if (o) scene.remove(o);
    for (const o of truthBoxes.values()) scene.remove(o);
    truthBoxes.clear();
    trackedBox = edges(boxGeometry(), COL.tracked, true);
    predBox = edges(boxGeometry(), COL.pred);
    ellipsoid = new THREE.Mesh(new THREE.SphereGeometry(1, 16, 12), new THREE.MeshBasicMaterial({ color: COL.ellipsoid, transparent: true, opacity: 0.35 }));
    gbAxes = new THREE.AxesHelper(0.12);
    gaAxes = new THREE.AxesHelper(0.12);
    for (const o of [trackedBox, predBox, ellipsoid, gbAxes, gaAxes]) { o.visible = false; o.matrixAutoUpdate = false; scene.add(o); }
    if (c.belt) {
      const b = c.belt;
      belt = new THREE.Mesh(new THREE.BoxGeometry(b.width, b.length, 0.02), lambert(COL.belt));
      belt.position.set(b.centre[0], b.centre[1], b.centre[2] - 0.01);
      belt.rotation.z = Math.atan2(b.direction[1], b.direction[0]) - Math.PI / 2;
      scene.add(belt);
    }
    const sel = document.getElementById('preset');
    sel.innerHTML = '';
    for (const p of c.presets) { const o = document.createElement('option'); o.textContent = p.name; sel.appendChild(o); }
    sel.value = params.get('view') || 'overview';
    applyPreset(null);
    if (params.has('t') && !seekSent) {
      seekSent = true;
      send({ type: 'control', op: 'pause' });
      send({ type: 'control', op: 'seek', value: Number(params.get('t')) });
    }
  }

  function preset() { return cell && cell.presets.find(p => p.name === document.getElementById('preset').value); }
  function applyPreset(X_RF) {
    const p = preset();
    if (!p) return;
    const eye = new THREE.Vector3().fromArray(p.eye), at = new THREE.Vector3().fromArray(p.at), up = new THREE.Vector3().fromArray(p.up);
    if (p.follows === 'flange') {
      if (!X_RF) return;
      const m = mat(X_RF);
      eye.applyMatrix4(m);
      at.applyMatrix4(m);
      up.transformDirection(m);
    }
    camera.up.copy(up);
    camera.fov = p.fov_y_deg;
    camera.position.copy(eye);
    controls.target.copy(at);
    camera.lookAt(at);
    camera.updateProjectionMatrix();
    controls.enabled = p.follows !== 'flange';  // orbit about the fixed views only (OrbitControls keeps +z up)
    if (controls.enabled) controls.update();
  }
  document.getElementById('preset').addEventListener('change', () => applyPreset(last && last.arm ? last.arm.X_RF : null));

  // Plots: a few series kept in the page, bounded (the grasps come whole with every frame).
  const series = { target: [], command: [], pred: [], tracked: [] };
  let lastCommand = -1;
  function push(s, t, v) { s.push([t, v]); if (s.length > 2000) s.shift(); }
  // Each of `lines` is [points [[x, y]...], colour]; `dots` draws points instead of a line.
  function plot(id, lines, dots) {
    const c = document.getElementById(id), g = c.getContext('2d');
    g.clearRect(0, 0, c.width, c.height);
    const all = [].concat(...lines.map(l => l[0]));
    if (!all.length) return;
    const x0 = Math.min(...all.map(p => p[0])), x1 = Math.max(...all.map(p => p[0]), x0 + 1e-3);
    const ymax = Math.max(1e-3, ...all.map(p => p[1])) * 1.1;
    const X = x => dots ? 8 + (x - x0) / Math.max(1, x1 - x0) * (c.width - 16) : 4 + (x - x0) / (x1 - x0) * (c.width - 8);
    for (const [s, colour] of lines) {
      g.fillStyle = g.strokeStyle = colour;
      g.beginPath();
      s.forEach((p, i) => {
        const x = X(p[0]), y = c.height - 4 - p[1] / ymax * (c.height - 16);
        // A gap of over half a second in a series (nothing known then) is left open, not bridged.
        if (dots) g.fillRect(x - 3, y - 3, 6, 6); else if (i && p[0] - s[i - 1][0] <= 0.5) g.lineTo(x, y); else g.moveTo(x, y);
      });
      if (!dots) g.stroke();
    }
    g.fillStyle = '#aab';
    g.fillText('max ' + (ymax / 1.1).toFixed(2), 6, 11);
  }

  let last = null, lastT = -1;
  function onScene(f) {
    last = f;
    stats.frames += 1;
    stats.t = f.t;
    if (f.t < lastT) for (const k in series) series[k].length = 0;  // seeked back: the plots start again
    lastT = f.t;
    const a = f.arm;
    for (const m of segs) m.visible = !!a;
    for (const j of jaws) j.visible = !!a;
    if (a) {
      for (let i = 0; i + 1 < a.points.length && i < segs.length; ++i) segment(segs[i], a.points[i], a.points[i + 1], radii[i]);
      const G = mat(a.X_RG), half = Math.max(0.005, a.opening_m / 2);
      jaws.forEach((j, k) => {
        j.matrixAutoUpdate = false;
        j.matrix.copy(G).multiply(new THREE.Matrix4().makeTranslation((k ? 1 : -1) * (half + 0.0075), 0, -0.03));
      });
      (f.cameras || []).forEach((X, i) => { if (frusta[i]) place(frusta[i], X); });
      if (preset() && preset().follows === 'flange') applyPreset(a.X_RF);
    }
    const tr = f.tracked;
    if (trackedBox) {
      trackedBox.visible = ellipsoid.visible = !!(tr && tr.has_pose);
      if (tr && tr.has_pose) {
        place(trackedBox, tr.X_RW);
        const ax = tr.sigma3_axes.map(v => new THREE.Vector3().fromArray(v));
        const m = new THREE.Matrix4().makeBasis(ax[0], ax[1], ax[2]);
        m.setPosition(new THREE.Vector3().setFromMatrixPosition(mat(tr.X_RW)));
        ellipsoid.matrix.copy(m);
        if (tr.truth_error_mm !== undefined) push(series.tracked, f.t, tr.truth_error_mm);
      }
      const g = f.grip;
      if (g) push(series.target, f.t, g.pos_err_mm);
      if (g && g.truth_error_mm !== undefined) push(series.pred, f.t, g.truth_error_mm);
      const cmd = f.command;
      if (cmd && cmd.latency_ms !== undefined && cmd.latency_features_seq !== lastCommand) push(series.command, f.t, cmd.latency_ms);
      if (cmd && cmd.latency_ms !== undefined) lastCommand = cmd.latency_features_seq;
      predBox.visible = gbAxes.visible = gaAxes.visible = pathLine.visible = false;
      for (const m of pathDots) m.visible = false;
      if (g && g.phase !== 'SEARCH') {
        place(predBox, g.X_RW_pred);
        if (g.X_RGb) place(gbAxes, g.X_RGb);
        if (g.X_RGa) place(gaAxes, g.X_RGa);
      }
      if (g && g.path && g.path.length) {
        const a = pathLine.geometry.attributes.position, o = new THREE.Vector3().setFromMatrixPosition(mat(g.X_RW_pred));
        a.setXYZ(0, o.x, o.y, o.z);
        g.path.forEach((p, i) => {
          a.setXYZ(i + 1, p[0], p[1], p[2]);
          if (i < pathDots.length) { pathDots[i].position.set(p[0], p[1], p[2]); pathDots[i].visible = true; }
        });
        a.needsUpdate = true;
        pathLine.geometry.setDrawRange(0, g.path.length + 1);
        pathLine.geometry.computeBoundingSphere();
        pathLine.visible = true;
      }
      const seen = new Set();
      for (const p of (f.truth ? f.truth.parts : [])) {
        seen.add(p.id);
        if (!truthBoxes.has(p.id)) { const e = new THREE.Mesh(boxGeometry(), lambert(COL.truth)); scene.add(e); truthBoxes.set(p.id, e); }
        place(truthBoxes.get(p.id), p.X_RW);
      }
      for (const [id, e] of truthBoxes) if (!seen.has(id)) e.visible = false;
    }
    hud(f);
    renderer.render(scene, camera);
    if (params.has('t') && !stats.ready && Math.abs(f.t - Number(params.get('t'))) < 1e-3) {
      stats.ready = true;
      document.title = 'vgrip view ready t=' + f.t.toFixed(3);
    }
  }

  // A log's plots of the half minute before the play head (after a seek, or on opening mid-log): they
  // replace what the page had, and the frames go on from there.
  function onHistory(m) {
    series.tracked = m.tracked.slice();
    series.pred = m.predicted.slice();
    series.target = m.target.slice();
    series.command = m.latency.slice();
    lastT = m.t;
  }

  function onImage(m) {
    const f = frusta[m.camera];
    if (!f) return;
    const raw = atob(m.gray_b64), px = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; ++i) px[i] = raw.charCodeAt(i);
    const plane = f.userData.plane, mat = plane.material;
    if (mat.map && (mat.map.image.width !== m.width || mat.map.image.height !== m.height)) { mat.map.dispose(); mat.map = null; }
    if (!mat.map) {
      mat.map = new THREE.DataTexture(px, m.width, m.height, THREE.LuminanceFormat);
      mat.needsUpdate = true;
    } else {
      mat.map.image.data.set(px);
    }
    mat.map.needsUpdate = true;
    plane.visible = true;
    stats.images = (stats.images || 0) + 1;
  }

  function hud(f) {
    const g = f.grip, tr = f.tracked;
    document.getElementById('phase').textContent = g ? g.phase + (g.message ? ' · ' + g.message : '') : (f.arm ? 'no planner' : 'waiting for the cell');
    const lines = [];
    if (tr) lines.push(tr.has_pose ? 'tracked: quality ' + tr.quality.toFixed(2) + ', ' + tr.features + ' features, ' + tr.processing_ms.toFixed(1) + ' ms' +
      (tr.truth_error_mm !== undefined ? ', ' + tr.truth_error_mm.toFixed(2) + ' mm from truth' : '') : 'tracker: no pose');
    if (g) lines.push('TCP to target ' + g.pos_err_mm.toFixed(1) + ' mm, ' + g.rot_err_deg.toFixed(2) + ' deg');
    if (f.arm) lines.push('gripper ' + (f.arm.holding ? 'holding a part' : f.arm.closed ? 'closed' : 'open ' + (f.arm.opening_m * 1e3).toFixed(0) + ' mm'));
    // The arm's own state: HOLD or STOP after a watchdog or a refusal (the planner's message says which).
    if (f.arm) lines.push('arm: ' + (['HOLD', 'STOP', 'PTP', 'LIN', 'TRACK'][f.arm.mode] || '?'));
    document.getElementById('info').innerHTML = lines.join('<br>');
    document.getElementById('time').textContent = f.t.toFixed(2) + ' s';
    if (duration > 0 && !dragging) document.getElementById('slider').value = String(Math.round(f.t / duration * 1000));
    // Names and errors come off the bus: written as text, never as markup.
    const esc = t => String(t).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');
    const rows = Object.entries(f.health || {}).map(([n, h]) =>
      '<tr><td>' + esc(n) + '</td><td>rx ' + Number(h.received) + '</td><td class="' + (h.rejected ? 'bad' : '') + '">rej ' + Number(h.rejected) +
      '</td><td>late ' + Number(h.late) + '</td></tr>' + (h.last_error ? '<tr><td colspan="4" class="bad">' + esc(h.last_error) + '</td></tr>' : ''));
    document.getElementById('health').innerHTML = rows.join('');
    const grasps = f.grasps || [];
    plot('plot_grasp', [[grasps.filter(e => e.mm !== undefined && e.held).map(e => [e.n, e.mm]), '#3c78d8'],
                        [grasps.filter(e => e.mm !== undefined && !e.held).map(e => [e.n, e.mm]), '#f55']], true);
    const scored = grasps.filter(e => e.mm !== undefined);
    document.getElementById('grasp_last').textContent = scored.length ? 'last ' + scored[scored.length - 1].mm.toFixed(2) + ' mm, ' +
      scored[scored.length - 1].deg.toFixed(2) + ' deg; ' + grasps.filter(e => e.held).length + ' of ' + grasps.length + ' held' : '';
    plot('plot_command', [[series.command, '#9cf']], false);
    plot('plot_pred', [[series.tracked, '#0c4'], [series.pred, '#00d0ff']], false);
    plot('plot_target', [[series.target, '#ff8c00']], false);
  }

  // Transport: reconnects every second while the server is away.
  let ws = null, duration = 0, playing = true, dragging = false;
  function send(o) { if (ws && ws.readyState === 1) ws.send(JSON.stringify(o)); }
  function connect() {
    ws = new WebSocket('ws://' + location.host + '/ws');
    ws.onopen = () => { stats.connected = true; document.getElementById('link').textContent = 'connected'; document.getElementById('link').className = 'up'; };
    ws.onclose = () => {
      stats.connected = false;
      document.getElementById('link').textContent = 'reconnecting';
      document.getElementById('link').className = '';
      setTimeout(() => { stats.reconnects += 1; connect(); }, 1000);
    };
    ws.onmessage = ev => {
      let m;
      try { m = JSON.parse(ev.data); } catch (e) { return; }
      if (m.type === 'cell') onCell(m);
      else if (m.type === 'scene') onScene(m);
      else if (m.type === 'image') onImage(m);
      else if (m.type === 'history') onHistory(m);
      else if (m.type === 'play') {
        duration = m.duration_s || 0;
        playing = m.playing;
        document.getElementById('play').textContent = playing ? 'pause' : 'play';
        document.getElementById('bar').style.visibility = m.live ? 'hidden' : 'visible';
      }
    };
  }
  document.getElementById('play').addEventListener('click', () => send({ type: 'control', op: playing ? 'pause' : 'play' }));
  document.getElementById('speed').addEventListener('change', e => send({ type: 'control', op: 'speed', value: Number(e.target.value) }));
  const slider = document.getElementById('slider');
  slider.addEventListener('input', () => { dragging = true; send({ type: 'control', op: 'seek', value: slider.value / 1000 * duration }); });
  slider.addEventListener('change', () => { dragging = false; });

  function resize() {
    const w = host.clientWidth, h = host.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  window.addEventListener('resize', resize);
  resize();
  let counted = 0, since = performance.now();
  setInterval(() => {
    const now = performance.now();
    stats.fps = (stats.frames - counted) * 1000 / (now - since);
    counted = stats.frames;
    since = now;
  }, 1000);
  (function loop() { if (controls.enabled) controls.update(); renderer.render(scene, camera); requestAnimationFrame(loop); })();
  connect();
})();

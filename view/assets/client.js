// The haptic client's live view (docs/view.md). The client streams a frame per screen refresh
// over /live: the user, the force, the guidance state, the current and next cell; the cached
// window of the local channel comes along whenever it changes. 2-D scenes are drawn flat on a
// canvas, 3-D scenes with three.js (WebGL, or SVG where the browser has no WebGL). The page
// tells the client what it drew (`rendered`), and with `--device mouse` sends the mouse.
'use strict';
(function () {
  const $ = (id) => document.getElementById(id);
  // What the page has drawn; tests and curious people read it from the console.
  const view = {
    frames: 0, received: 0, connected: false, scene: null, channel: null, last: null, renderer: '',
    drawn: { q: null, cell: -1, next: -1, target_heading: null },
  };
  window.ariadneView = view;
  let ws = null;

  // --- colours: the potential from the goal (0) outwards, over the cells of the window ---
  const stops = [[0.0, [253, 231, 37]], [0.25, [94, 201, 98]], [0.5, [33, 145, 140]], [0.75, [59, 82, 139]],
    [1.0, [68, 1, 84]]];
  function ramp(t) {
    t = Math.min(1, Math.max(0, t));
    for (let i = 1; i < stops.length; i++) {
      if (t <= stops[i][0]) {
        const [t0, a] = stops[i - 1], [t1, b] = stops[i], k = (t - t0) / (t1 - t0);
        return a.map((x, j) => Math.round(x + k * (b[j] - x)));
      }
    }
    return stops[stops.length - 1][1];
  }
  const rgb = (c, a) => (a === undefined ? `rgb(${c})` : `rgba(${c},${a})`);
  function potentialRange(cells) {
    let lo = Infinity, hi = -Infinity;
    for (const c of cells) if (c.u !== null && c.cls !== 'obstacle') { lo = Math.min(lo, c.u); hi = Math.max(hi, c.u); }
    if (!(hi > lo)) { hi = lo + 1; }
    return [lo, hi];
  }
  function drawLegend() {
    const bar = $('bar'), g = bar.getContext('2d');
    for (let x = 0; x < bar.width; x++) { g.fillStyle = rgb(ramp(x / (bar.width - 1))); g.fillRect(x, 0, 1, bar.height); }
  }

  // --- the obstacles' geometry, in world coordinates ---
  function matrixOf(pose) {
    const m = new THREE.Matrix4();
    m.compose(new THREE.Vector3(...pose.p), new THREE.Quaternion(...pose.r), new THREE.Vector3(1, 1, 1));
    return m;
  }
  function bodyPose(scene, channel, i) {
    if (channel) for (const mv of channel.moved) if (mv.index === i) return mv.pose;
    return scene.obstacles[i].pose;
  }
  // Points whose xy hull is the shape's footprint (sphere: null, drawn as a circle).
  function footprintPoints(shape, world) {
    const pts = [];
    const add = (x, y, z) => pts.push(new THREE.Vector3(x, y, z).applyMatrix4(world));
    if (shape.kind === 'box') {
      const [a, b, c] = shape.size.map((s) => s / 2);
      for (const sx of [-a, a]) for (const sy of [-b, b]) for (const sz of [-c, c]) add(sx, sy, sz);
    } else if (shape.kind === 'cylinder') {
      for (let k = 0; k < 32; k++) {
        const t = (2 * Math.PI * k) / 32;
        for (const z of [-shape.length / 2, shape.length / 2]) add(shape.radius * Math.cos(t), shape.radius * Math.sin(t), z);
      }
    }
    return pts;
  }
  function hull(points) {  // Andrew's monotone chain over xy
    const p = points.map((v) => [v.x, v.y]).sort((a, b) => a[0] - b[0] || a[1] - b[1]);
    if (p.length < 3) return p;
    const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    const lower = [], upper = [];
    for (const q of p) { while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], q) <= 0) lower.pop(); lower.push(q); }
    for (let i = p.length - 1; i >= 0; i--) {
      const q = p[i];
      while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], q) <= 0) upper.pop();
      upper.push(q);
    }
    return lower.slice(0, -1).concat(upper.slice(0, -1));
  }

  // ===================== 2-D: a flat canvas, y up =====================
  class Flat {
    constructor(scene, stage) {
      this.scene = scene;
      this.canvas = document.createElement('canvas');
      stage.appendChild(this.canvas);
      this.g = this.canvas.getContext('2d');
      this.channel = null;
      this.layer = null;  // obstacles and cells, redrawn when the window changes
      this.resize();
      window.addEventListener('resize', () => { this.resize(); this.layer = null; });
      view.renderer = '2d';
    }
    resize() {
      const r = this.canvas.getBoundingClientRect(), d = window.devicePixelRatio || 1;
      this.canvas.width = Math.max(1, Math.round(r.width * d));
      this.canvas.height = Math.max(1, Math.round(r.height * d));
      const s = this.scene, m = 24 * d;
      const w = s.hi[0] - s.lo[0], h = s.hi[1] - s.lo[1];
      this.k = Math.min((this.canvas.width - 2 * m) / w, (this.canvas.height - 2 * m) / h);
      this.ox = (this.canvas.width - this.k * w) / 2;
      this.oy = (this.canvas.height - this.k * h) / 2;
    }
    X(x) { return this.ox + (x - this.scene.lo[0]) * this.k; }
    Y(y) { return this.canvas.height - this.oy - (y - this.scene.lo[1]) * this.k; }
    toWorld(px, py) {
      return [this.scene.lo[0] + (px - this.ox) / this.k, this.scene.lo[1] + (this.canvas.height - this.oy - py) / this.k];
    }
    setChannel(c) { this.channel = c; this.layer = null; }
    rect(g, c) { g.rect(this.X(c.c[0] - c.s[0] / 2), this.Y(c.c[1] + c.s[1] / 2), c.s[0] * this.k, c.s[1] * this.k); }
    buildLayer() {
      const L = document.createElement('canvas');
      L.width = this.canvas.width; L.height = this.canvas.height;
      const g = L.getContext('2d'), s = this.scene;
      g.fillStyle = '#0f1115'; g.fillRect(0, 0, L.width, L.height);
      g.fillStyle = '#1a1d23'; g.fillRect(this.X(s.lo[0]), this.Y(s.hi[1]), (s.hi[0] - s.lo[0]) * this.k, (s.hi[1] - s.lo[1]) * this.k);
      if (this.channel) {
        const [lo, hi] = potentialRange(this.channel.cells);
        for (const c of this.channel.cells) {
          g.beginPath(); this.rect(g, c);
          g.fillStyle = c.cls === 'obstacle' ? 'rgba(90,90,100,0.55)' : rgb(ramp(((c.u ?? hi) - lo) / (hi - lo)), 0.55);
          g.fill();
          g.strokeStyle = 'rgba(255,255,255,0.12)'; g.lineWidth = 1; g.stroke();
        }
      }
      g.fillStyle = '#6b7280';
      s.obstacles.forEach((o, i) => {
        const body = matrixOf(bodyPose(s, this.channel, i));
        for (const sh of o.shapes) {
          const world = body.clone().multiply(matrixOf(sh.pose));
          if (sh.kind === 'sphere') {
            const c = new THREE.Vector3().applyMatrix4(world);
            g.beginPath(); g.arc(this.X(c.x), this.Y(c.y), sh.radius * this.k, 0, 2 * Math.PI); g.fill();
          } else if (sh.kind === 'mesh') {
            // Each triangle filled on its own: in one path, a closed mesh's upper and lower faces
            // project with opposite windings and cancel out.
            const v = sh.vertices, P = [];
            for (let k = 0; k < v.length; k += 3) P.push(new THREE.Vector3(v[k], v[k + 1], v[k + 2]).applyMatrix4(world));
            for (let k = 0; k < sh.triangles.length; k += 3) {
              const [a, b, c] = [P[sh.triangles[k]], P[sh.triangles[k + 1]], P[sh.triangles[k + 2]]];
              g.beginPath();
              g.moveTo(this.X(a.x), this.Y(a.y)); g.lineTo(this.X(b.x), this.Y(b.y)); g.lineTo(this.X(c.x), this.Y(c.y));
              g.closePath(); g.fill();
            }
          } else {
            const h = hull(footprintPoints(sh, world));
            g.beginPath();
            h.forEach(([x, y], k) => (k ? g.lineTo(this.X(x), this.Y(y)) : g.moveTo(this.X(x), this.Y(y))));
            g.closePath(); g.fill();
          }
        }
      });
      g.strokeStyle = '#3a404c'; g.lineWidth = 2;
      g.strokeRect(this.X(s.lo[0]), this.Y(s.hi[1]), (s.hi[0] - s.lo[0]) * this.k, (s.hi[1] - s.lo[1]) * this.k);
      this.layer = L;
    }
    line(pts, style, width, dash) {
      const g = this.g;
      g.beginPath(); g.setLineDash(dash || []);
      pts.forEach((p, k) => (k ? g.lineTo(this.X(p[0]), this.Y(p[1])) : g.moveTo(this.X(p[0]), this.Y(p[1]))));
      g.strokeStyle = style; g.lineWidth = width; g.stroke(); g.setLineDash([]);
    }
    circle(c, r, fill, stroke, width) {
      const g = this.g;
      g.beginPath(); g.arc(this.X(c[0]), this.Y(c[1]), Math.max(2, r * this.k), 0, 2 * Math.PI);
      if (fill) { g.fillStyle = fill; g.fill(); }
      if (stroke) { g.strokeStyle = stroke; g.lineWidth = width || 2; g.stroke(); }
    }
    draw(f) {
      if (!this.layer) this.buildLayer();
      const g = this.g, s = this.scene, d = window.devicePixelRatio || 1, ch = this.channel;
      g.drawImage(this.layer, 0, 0);
      const cellOf = (id) => (ch ? ch.cells.find((c) => c.id === id) : undefined);
      // The method's own guide.
      if (ch && s.method === 'path' && ch.path.length > 1) {
        this.line(ch.path, 'rgba(245,245,245,0.45)', 2 * d);
        if (f.index >= 0 && f.index + 1 < ch.path.length) this.line([ch.path[f.index], ch.path[f.index + 1]], '#f5f5f5', 4 * d);
      }
      if (ch && s.method === 'balls' && ch.balls.length) {
        this.line(ch.balls.map((b) => b.c), 'rgba(245,245,245,0.3)', 1 * d, [4 * d, 4 * d]);
        const i = f.index;
        if (i >= 0 && i < ch.balls.length) {
          const b = ch.balls[i];
          this.circle(b.c, b.w / 2, 'rgba(255,176,32,0.15)', '#ffb020', 2 * d);  // B_home^i
          if (i + 1 < ch.balls.length) {
            const n = ch.balls[i + 1];
            this.circle(n.c, b.w + n.w / 2, null, 'rgba(79,209,255,0.8)', 1.5 * d);  // B_next^i
            this.circle(n.c, n.w / 2, 'rgba(79,209,255,0.15)', '#4fd1ff', 1.5 * d);  // B_home^(i+1)
          }
        }
      }
      const cur = cellOf(f.cell), nxt = cellOf(f.next);
      if (cur) { g.beginPath(); this.rect(g, cur); g.strokeStyle = '#ffb020'; g.lineWidth = 3 * d; g.stroke(); }
      if (nxt) {
        g.beginPath(); this.rect(g, nxt); g.setLineDash([6 * d, 4 * d]); g.strokeStyle = '#4fd1ff'; g.lineWidth = 2 * d;
        g.stroke(); g.setLineDash([]);
      }
      if (f.next_centre) this.circle(f.next_centre, 0, '#4fd1ff');
      if (f.local_path.length > 1) this.line(f.local_path, '#f5f5f5', 2.5 * d);
      if (ch) this.circle(ch.goal, 0, null, '#fde725', 3 * d);
      // With contact on, the device where a wall holds the robot back: a grey ring, tied to it.
      if (f.d) {
        this.line([f.q, f.d], '#bbbbbb', 1.5 * d);
        this.circle(f.d, s.robot_radius / 3, null, '#bbbbbb', 2 * d);
      }
      // The user and the force (the arrow: 15 % of the scene at the device's largest force).
      this.circle(f.q, s.robot_radius, 'rgba(255,77,77,0.25)', '#ff4d4d', 1.5 * d);  // the robot's reach
      this.circle(f.q, 0, '#ff4d4d', '#ffffff', 1.5 * d);
      // SE2: the robot's heading across its swing, and (a device without torque) the heading to turn to.
      const axis = (t) => [[f.q[0] - s.swing * Math.cos(t), f.q[1] - s.swing * Math.sin(t)],
        [f.q[0] + s.swing * Math.cos(t), f.q[1] + s.swing * Math.sin(t)]];
      if (s.space === 'SE2') this.line(axis(f.q[2]), '#ff4d4d', 3 * d);
      if (s.space === 'SE2' && f.target_heading !== null) this.line(axis(f.target_heading), '#fde725', 2 * d, [6 * d, 4 * d]);
      const fn = Math.hypot(f.f[0], f.f[1]);
      if (fn > 1e-3) {
        const L = (0.15 * Math.max(s.hi[0] - s.lo[0], s.hi[1] - s.lo[1]) * fn) / s.max_force_n;
        const e = [f.q[0] + (L * f.f[0]) / fn, f.q[1] + (L * f.f[1]) / fn];
        this.line([f.q, e], '#ff4df0', 3 * d);
        const a = Math.atan2(f.f[1], f.f[0]), h = 10 * d, X = this.X(e[0]), Y = this.Y(e[1]);
        g.beginPath(); g.moveTo(X, Y);
        g.lineTo(X - h * Math.cos(a - 0.4), Y + h * Math.sin(a - 0.4));
        g.lineTo(X - h * Math.cos(a + 0.4), Y + h * Math.sin(a + 0.4));
        g.closePath(); g.fillStyle = '#ff4df0'; g.fill();
      }
    }
    // The mouse drives the user (device "mouse"): press and drag anywhere.
    enableMouse(send) {
      let down = false;
      const at = (e) => {
        const r = this.canvas.getBoundingClientRect(), d = window.devicePixelRatio || 1;
        send(this.toWorld((e.clientX - r.left) * d, (e.clientY - r.top) * d));
      };
      this.canvas.addEventListener('pointerdown', (e) => { down = true; this.canvas.setPointerCapture(e.pointerId); at(e); });
      this.canvas.addEventListener('pointermove', (e) => { if (down) at(e); });
      this.canvas.addEventListener('pointerup', () => { down = false; });
      this.canvas.addEventListener('pointercancel', () => { down = false; });
      this.canvas.addEventListener('lostpointercapture', () => { down = false; });
      $('hint').textContent = 'No device: press and drag to move the user. The arrow is the force a device would render.';
    }
  }

  // ===================== 3-D: three.js, orbit with the mouse =====================
  function webglRenderer() {
    try {
      const probe = document.createElement('canvas');
      if (!(probe.getContext('webgl') || probe.getContext('experimental-webgl'))) return null;
      return new THREE.WebGLRenderer({ antialias: true });
    } catch (e) {
      return null;
    }
  }
  class Orbit {
    constructor(scene, stage) {
      this.scene = scene;
      this.stage = stage;
      // ?renderer=svg asks for the SVG renderer (no WebGL needed; slower on large windows).
      const gl = new URLSearchParams(location.search).get('renderer') === 'svg' ? null : webglRenderer();
      this.r = gl || new THREE.SVGRenderer();
      view.renderer = gl ? 'webgl' : 'svg';
      if (gl) this.r.setPixelRatio(window.devicePixelRatio || 1);
      this.r.setClearColor(0x0f1115, 1);
      stage.appendChild(this.r.domElement);
      const s = scene, lo = new THREE.Vector3(...s.lo), hi = new THREE.Vector3(...s.hi);
      this.centre = lo.clone().add(hi).multiplyScalar(0.5);
      this.extent = hi.clone().sub(lo).length();
      this.world = new THREE.Scene();
      this.camera = new THREE.PerspectiveCamera(45, 1, this.extent / 100, this.extent * 20);
      this.camera.up.set(0, 0, 1);
      this.camera.position.copy(this.centre).add(new THREE.Vector3(0.55, -0.95, 0.6).multiplyScalar(this.extent));
      this.controls = new THREE.OrbitControls(this.camera, this.r.domElement);
      this.controls.target.copy(this.centre);
      this.controls.update();
      this.world.add(new THREE.AmbientLight(0xffffff, 0.55));
      const sun = new THREE.DirectionalLight(0xffffff, 0.7);
      sun.position.set(1, -2, 3);
      this.world.add(sun);
      const bounds = new THREE.Box3(lo, hi);
      this.world.add(new THREE.Box3Helper(bounds, 0x3a404c));
      this.obstacles = s.obstacles.map((o) => {
        const group = new THREE.Group();
        for (const sh of o.shapes) {
          let geo;
          if (sh.kind === 'box') geo = new THREE.BoxBufferGeometry(...sh.size);
          else if (sh.kind === 'sphere') geo = new THREE.SphereBufferGeometry(sh.radius, 24, 16);
          else if (sh.kind === 'cylinder') geo = new THREE.CylinderBufferGeometry(sh.radius, sh.radius, sh.length, 32).rotateX(Math.PI / 2);
          else {
            geo = new THREE.BufferGeometry();
            geo.setAttribute('position', new THREE.Float32BufferAttribute(sh.vertices, 3));
            geo.setIndex(sh.triangles);
            geo.computeVertexNormals();
          }
          const m = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ color: 0x8a93a3, transparent: true, opacity: 0.45,
            side: THREE.DoubleSide, depthWrite: false }));
          m.applyMatrix(matrixOf(sh.pose));
          group.add(m);
        }
        group.matrixAutoUpdate = false;
        group.matrix.copy(matrixOf(o.pose));  // where the scene file has it, until a window says otherwise
        this.world.add(group);
        return group;
      });
      this.unitBox = new THREE.BoxBufferGeometry(1, 1, 1);  // every cell: one geometry, scaled
      this.cells = new THREE.Group();
      this.world.add(this.cells);
      this.guide = new THREE.Group();
      this.world.add(this.guide);
      const box = () => new THREE.LineSegments(new THREE.EdgesGeometry(new THREE.BoxBufferGeometry(1, 1, 1)),
        new THREE.LineBasicMaterial({ color: 0xffffff }));
      this.cur = box(); this.cur.material.color.set(0xffb020); this.world.add(this.cur);
      this.nxt = box(); this.nxt.material.color.set(0x4fd1ff); this.world.add(this.nxt);
      this.nextDot = new THREE.Mesh(new THREE.SphereBufferGeometry(this.extent / 150, 12, 8), new THREE.MeshBasicMaterial({ color: 0x4fd1ff }));
      this.world.add(this.nextDot);
      // The user is drawn over everything (cells and obstacles are translucent boxes around it).
      this.user = new THREE.Mesh(new THREE.SphereBufferGeometry(s.robot_radius, 24, 16),
        new THREE.MeshLambertMaterial({ color: 0xff4d4d, transparent: true, opacity: 0.9, depthTest: false }));
      this.user.renderOrder = 10;
      this.world.add(this.user);
      // With contact on, the device beyond the proxy the user sees: a grey wire sphere.
      this.device = new THREE.Mesh(new THREE.SphereBufferGeometry(s.robot_radius / 3, 12, 8),
        new THREE.MeshBasicMaterial({ color: 0xbbbbbb, wireframe: true, depthTest: false }));
      this.device.renderOrder = 11;
      this.device.visible = false;
      this.world.add(this.device);
      this.arrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, 0xff4df0);
      this.world.add(this.arrow);
      this.localPath = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0xf5f5f5 }));
      this.localPath.geometry.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(18), 3));
      this.localPath.frustumCulled = false;  // its bounding sphere is computed once, the points move
      this.world.add(this.localPath);
      this.balls = [0, 1, 2].map((k) => {
        const m = new THREE.Mesh(new THREE.SphereBufferGeometry(1, 20, 14), new THREE.MeshBasicMaterial({
          color: k === 0 ? 0xffb020 : 0x4fd1ff, wireframe: true, transparent: true, opacity: k === 1 ? 0.35 : 0.6 }));
        m.visible = false;
        this.world.add(m);
        return m;
      });
      this.goal = new THREE.Mesh(new THREE.SphereBufferGeometry(this.extent / 100, 12, 8), new THREE.MeshBasicMaterial({ color: 0xfde725 }));
      this.goal.position.set(...s.goal);
      this.world.add(this.goal);
      this.channel = null;
      this.resize();
      window.addEventListener('resize', () => this.resize());
    }
    resize() {
      const r = this.stage.getBoundingClientRect();
      this.r.setSize(Math.max(1, r.width), Math.max(1, r.height));
      this.camera.aspect = Math.max(1, r.width) / Math.max(1, r.height);
      this.camera.updateProjectionMatrix();
    }
    setChannel(c) {
      this.channel = c;
      while (this.cells.children.length) this.cells.remove(this.cells.children[0]);
      for (const m of this.cellMaterials || []) m.dispose();
      this.cellMaterials = [];
      const [lo, hi] = potentialRange(c.cells);
      for (const cell of c.cells) {
        if (cell.cls === 'obstacle') continue;
        const col = ramp(((cell.u ?? hi) - lo) / (hi - lo));
        const mat = new THREE.MeshBasicMaterial({
          color: new THREE.Color(col[0] / 255, col[1] / 255, col[2] / 255), transparent: true, opacity: 0.18, depthWrite: false });
        this.cellMaterials.push(mat);
        const m = new THREE.Mesh(this.unitBox, mat);
        m.position.set(...cell.c);
        m.scale.set(...cell.s);
        this.cells.add(m);
      }
      this.scene.obstacles.forEach((o, i) => {
        this.obstacles[i].matrix.copy(matrixOf(bodyPose(this.scene, c, i)));
        this.obstacles[i].matrixWorldNeedsUpdate = true;
      });
      this.goal.position.set(...c.goal);
      while (this.guide.children.length) {
        const line = this.guide.children[0];
        this.guide.remove(line);
        line.geometry.dispose(); line.material.dispose();
      }
      const pts = this.scene.method === 'path' ? c.path : this.scene.method === 'balls' ? c.balls.map((b) => b.c) : [];
      if (pts.length > 1) {
        const g = new THREE.BufferGeometry().setFromPoints(pts.map((p) => new THREE.Vector3(...p)));
        this.guide.add(new THREE.Line(g, new THREE.LineBasicMaterial({ color: 0xf5f5f5, transparent: true, opacity: 0.5 })));
      }
    }
    placeBox(obj, cell) {
      obj.visible = !!cell;
      if (cell) { obj.position.set(...cell.c); obj.scale.set(...cell.s); }
    }
    draw(f) {
      const ch = this.channel, cellOf = (id) => (ch ? ch.cells.find((c) => c.id === id) : undefined);
      this.placeBox(this.cur, cellOf(f.cell));
      this.placeBox(this.nxt, cellOf(f.next));
      this.nextDot.visible = !!f.next_centre;
      if (f.next_centre) this.nextDot.position.set(...f.next_centre);
      this.user.position.set(...f.q);
      this.device.visible = !!f.d;
      if (f.d) this.device.position.set(...f.d);
      const F = new THREE.Vector3(...f.f), n = F.length();
      this.arrow.visible = n > 1e-3;
      if (n > 1e-3) {
        this.arrow.position.set(...f.q);
        this.arrow.setDirection(F.clone().divideScalar(n));
        const L = (0.15 * this.extent * n) / this.scene.max_force_n;
        this.arrow.setLength(L, Math.min(0.3 * L, this.extent / 30), Math.min(0.15 * L, this.extent / 60));
      }
      const pos = this.localPath.geometry.attributes.position;
      f.local_path.slice(0, 6).forEach((p, k) => pos.setXYZ(k, p[0], p[1], p[2]));
      pos.needsUpdate = true;
      this.localPath.geometry.setDrawRange(0, Math.min(6, f.local_path.length));
      this.localPath.visible = f.local_path.length > 1;
      for (const b of this.balls) b.visible = false;
      if (ch && this.scene.method === 'balls' && f.index >= 0 && f.index < ch.balls.length) {
        const b = ch.balls[f.index], n1 = ch.balls[f.index + 1];
        const put = (m, c, r) => { m.visible = true; m.position.set(...c); m.scale.setScalar(r); };
        put(this.balls[0], b.c, b.w / 2);
        if (n1) { put(this.balls[1], n1.c, b.w + n1.w / 2); put(this.balls[2], n1.c, n1.w / 2); }
      }
      this.controls.update();
      this.r.render(this.world, this.camera);
    }
    // The mouse drives the user: drag the red sphere (in the plane facing the camera); drag
    // elsewhere to orbit, wheel to zoom.
    enableMouse(send) {
      const ray = new THREE.Raycaster(), plane = new THREE.Plane(), hit = new THREE.Vector3();
      let dragging = false;
      const ndc = (e) => {
        const r = this.r.domElement.getBoundingClientRect();
        return new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
      };
      const el = this.r.domElement;
      el.addEventListener('pointerdown', (e) => {
        ray.setFromCamera(ndc(e), this.camera);
        if (ray.intersectObject(this.user).length) {
          dragging = true;
          this.controls.enabled = false;
          plane.setFromNormalAndCoplanarPoint(this.camera.getWorldDirection(new THREE.Vector3()), this.user.position);
          el.setPointerCapture(e.pointerId);
        }
      });
      el.addEventListener('pointermove', (e) => {
        if (!dragging) return;
        ray.setFromCamera(ndc(e), this.camera);
        if (ray.ray.intersectPlane(plane, hit)) send([hit.x, hit.y, hit.z]);
      });
      el.addEventListener('pointerup', () => { dragging = false; this.controls.enabled = true; });
      $('hint').textContent = 'No device: drag the red sphere to move the user; drag elsewhere to orbit, wheel to zoom. '
        + 'The arrow is the force a device would render.';
    }
  }

  // --- the panel ---
  const fmt = (v, d) => (v === null || v === undefined ? '-' : Number(v).toFixed(d));
  function panel(f) {
    const link = view.connected ? f.link : 'offline';
    const b = $('link');
    // Why the guidance fades: a stale model (a world that may move) or the user outside the cache.
    const why = f.fade && f.fade !== 'none' ? ` (${f.fade})` : '';
    b.textContent = view.connected ? `link ${link}${why}` : 'view offline';
    b.className = `badge ${link}`;
    $('state').textContent = f.state;
    $('cell').textContent = f.cell >= 0 ? (f.index >= 0 ? `${f.cell} (${view.scene.method === 'balls' ? 'ball' : 'segment'} ${f.index})` : f.cell) : '-';
    $('next').textContent = f.next >= 0 ? f.next : '-';
    $('user').textContent = f.q.slice(0, view.scene.dim).map((x) => fmt(x, 3)).join(', ');
    $('force').textContent = `${fmt(Math.hypot(...f.f), 2)} N`;
    $('gain').textContent = fmt(f.gain, 2);
    $('rtt').textContent = `${fmt(f.rtt_ms, 2)} ms`;
    $('quality').textContent = fmt(f.quality, 2);
    $('window').textContent = `epoch ${f.epoch}, window ${f.window}`;
    $('collisions').textContent = f.collisions;
    $('time').textContent = `${fmt(f.t, 1)} s${f.completed ? ' (goal reached)' : ''}`;
  }

  function connect() {
    ws = new WebSocket(`ws://${location.host}/live`);
    ws.onopen = () => { view.connected = true; };
    ws.onmessage = (e) => {
      const f = JSON.parse(e.data);
      if (f.channel) { view.channel = f.channel; view.draw.setChannel(f.channel); }
      view.last = f;
      view.received++;
    };
    ws.onclose = () => { view.connected = false; if (view.last) panel(view.last); setTimeout(connect, 1000); };
  }

  function frame() {
    const f = view.last;
    if (f && f.valid) {
      view.draw.draw(f);
      view.frames++;
      view.drawn = { q: f.q, cell: f.cell, next: f.next, target_heading: f.target_heading };
      panel(f);
      if (view.frames % 10 === 0 && ws && ws.readyState === WebSocket.OPEN)
        ws.send(JSON.stringify({ rendered: view.frames, q: f.q, cell: f.cell }));
    }
    requestAnimationFrame(frame);
  }

  async function main() {
    drawLegend();
    const scene = await (await fetch('/scene.json')).json();
    view.scene = scene;
    $('scene-name').textContent = scene.name;
    $('method').textContent = scene.method;
    $('device').textContent = scene.device === 'mouse' ? 'mouse (no force felt)' : scene.device;
    document.title = `Ariadne: ${scene.name}`;
    const stage = $('stage');
    // SE2 is planar: its top view, the heading drawn on the robot.
    view.draw = scene.dim === 2 || scene.space === 'SE2' ? new Flat(scene, stage) : new Orbit(scene, stage);
    if (scene.device === 'mouse') {
      let pending = null;
      view.draw.enableMouse((q) => { pending = q; });
      setInterval(() => {  // at most 60 positions a second
        if (pending && ws && ws.readyState === WebSocket.OPEN) { ws.send(JSON.stringify({ mouse: pending })); pending = null; }
      }, 16);
    }
    connect();
    requestAnimationFrame(frame);
  }
  main().catch((e) => { $('hint').textContent = `view error: ${e}`; console.error(e); });
})();

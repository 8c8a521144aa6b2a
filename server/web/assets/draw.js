// The job page's drawing: the scene top-down (static solids, each uncertain object's states,
// start, goals) and the path tree (each hypothesis' branch in its own colour, observation nodes
// with every sensor's view: a camera's wedge, a range sensor's circle), as SVG. The same rules
// as the CLI's pictures (client/picture_*.cc): solids are projected under their full pose, a
// pose's yaw is its third coordinate.
'use strict';

const Draw = {};
PTO.draw = Draw;

const SVG_NS = 'http://www.w3.org/2000/svg';
const HYPOTHESIS_PALETTE = ['#4e79a7', '#f28e2b', '#e15759', '#76b7b2', '#59a14f', '#d7b335', '#b07aa1', '#ff9da7', '#9c755f'];
const OBJECT_PALETTE = ['#7b3294', '#00807a', '#c51b7d', '#8c6d1f', '#2c5fa8', '#d95f0e'];
const CIRCLE_SEGMENTS = 32;
// Defaults of scene.proto, as in client/picture_model.cc.
const DEFAULT_FOV_DEG = 45;
const DEFAULT_FAR = 8;
const DEFAULT_MAX_RANGE = 2;  // RangeSensor.max_range's default (scene.proto)
// Each sensor's view in its own colour, by its place in robot.sensors.
const SENSOR_COLOURS = ['#2c5fa8', '#b54708', '#6941c6', '#067647', '#c11574', '#475467', '#0e9384', '#854a0e'];
const DEFAULT_DISK_RADIUS = 0.2;
const DEFAULT_BOX = [0.5, 0.3];
const MOBILE_BASE = [0.6, 0.5];
const DEFAULT_POSITION_TOLERANCE = 0.1;
const BRANCH_SPACING_PX = 3;
const MAP_WIDTH_PX = 900;
const MARGIN_PX = 24;

Draw.hypothesisColour = (h) => {
  const base = HYPOTHESIS_PALETTE[h % HYPOTHESIS_PALETTE.length];
  const variant = Math.floor(h / HYPOTHESIS_PALETTE.length) % 3;
  if (variant === 0) return base;
  const rgb = [1, 3, 5].map((i) => parseInt(base.slice(i, i + 2), 16));
  const mixed = rgb.map((c) => (variant === 1 ? 0.6 * c : 0.55 * c + 0.45 * 255));
  return 'rgb(' + mixed.map(Math.round).join(',') + ')';
};

const svg = (tag, attributes = {}) => {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attributes)) e.setAttribute(k, v);
  return e;
};

// ---- Geometry in the world's plane ------------------------------------------------------------

/** A pose seen from above: where (x, y, z) of its frame lands in the world's x, y. */
function planarFrame(pose = {}) {
  const p = pose.position || {};
  const roll = PTO.num(pose.roll), pitch = PTO.num(pose.pitch), yaw = PTO.num(pose.yaw);
  const cr = Math.cos(roll), sr = Math.sin(roll), cp = Math.cos(pitch), sp = Math.sin(pitch);
  const cy = Math.cos(yaw), sy = Math.sin(yaw);
  const rx = [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr];
  const ry = [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr];
  const ox = PTO.num(p.x), oy = PTO.num(p.y);
  return {
    origin: [ox, oy],
    upright: roll === 0 && pitch === 0,
    at: (x, y, z) => [ox + rx[0] * x + rx[1] * y + rx[2] * z, oy + ry[0] * x + ry[1] * y + ry[2] * z],
  };
}

/** Counter-clockwise convex hull (monotone chain). */
function convexHull(points) {
  const pts = points.slice().sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  if (pts.length < 3) return pts;
  const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  const half = (list) => {
    const out = [];
    for (const p of list) {
      while (out.length >= 2 && cross(out[out.length - 2], out[out.length - 1], p) <= 0) out.pop();
      out.push(p);
    }
    out.pop();
    return out;
  };
  return half(pts).concat(half(pts.slice().reverse()));
}

function circle(centre, radius) {
  const out = [];
  for (let i = 0; i < CIRCLE_SEGMENTS; ++i) {
    const a = (2 * Math.PI * i) / CIRCLE_SEGMENTS;
    out.push([centre[0] + radius * Math.cos(a), centre[1] + radius * Math.sin(a)]);
  }
  return out;
}

/** A pto.v1.Solid's footprint as a polygon (world metres), or null without a shape. */
Draw.solidOutline = (solid) => {
  const frame = planarFrame(solid.pose);
  if (solid.box) {
    const s = solid.box.size || {};
    const h = [PTO.num(s.x) / 2, PTO.num(s.y) / 2, PTO.num(s.z) / 2].map(Math.abs);
    const corners = [];
    for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) corners.push(frame.at(sx * h[0], sy * h[1], sz * h[2]));
    return convexHull(corners);
  }
  if (solid.cylinder) {
    const r = Math.abs(PTO.num(solid.cylinder.radius)), half = Math.abs(PTO.num(solid.cylinder.length)) / 2;
    if (frame.upright) return circle(frame.origin, r);
    const rims = [];
    for (const [x, y] of circle([0, 0], r)) rims.push(frame.at(x, y, -half), frame.at(x, y, half));
    return convexHull(rims);
  }
  if (solid.sphere) return circle(frame.origin, Math.abs(PTO.num(solid.sphere.radius)));
  return null;
};

/**
 * One sensor as the drawing needs it: a camera's wedge (position and yaw in the robot frame, half
 * field of view, far) or a range sensor's circle (max_range). An arm's sensor pose comes from the
 * server's kinematics instead of its mount.
 */
function sensorModel(sensor, manipulator) {
  const spec = sensor.range || sensor.camera || {};
  const mount = spec.mount || {};
  const position = manipulator ? [0, 0] : [PTO.num((mount.position || {}).x), PTO.num((mount.position || {}).y)];
  if (sensor.range) {
    return { name: sensor.name || '', range: true, position, yaw: 0, maxRange: spec.max_range !== undefined ? PTO.num(spec.max_range) : DEFAULT_MAX_RANGE };
  }
  const fov = spec.horizontal_fov_deg !== undefined ? PTO.num(spec.horizontal_fov_deg) : DEFAULT_FOV_DEG;
  return {
    name: sensor.name || '', range: false, position, yaw: manipulator ? 0 : PTO.num(mount.yaw),
    halfFov: (fov * Math.PI) / 360, far: spec.far !== undefined ? PTO.num(spec.far) : DEFAULT_FAR,
  };
}

/** Poses from configurations: [x, y] and the yaw when the robot has one. */
const poseOf = (values, hasYaw) => ({ x: PTO.num(values[0]), y: PTO.num(values[1]), yaw: hasYaw && values.length > 2 ? PTO.num(values[2]) : null });

/** The scene as the drawing needs it (defaults of scene.proto filled in). */
Draw.sceneModel = (scene) => {
  const robot = scene.robot || {};
  const b = robot.bounds || {};
  const kind = robot.kind || 'KIND_UNSPECIFIED';
  const hasYaw = kind !== 'DISK';
  const fp = robot.footprint || {};
  const manipulator = kind === 'MOBILE_MANIPULATOR';
  let footprint = { disk: true, radius: DEFAULT_DISK_RADIUS, size: DEFAULT_BOX, offset: [0, 0] };
  if (manipulator) footprint = { disk: false, size: MOBILE_BASE, offset: [0, 0] };
  else if (fp.box) footprint = { disk: false, size: [Math.abs(PTO.num((fp.box.size || {}).x)) || DEFAULT_BOX[0], Math.abs(PTO.num((fp.box.size || {}).y)) || DEFAULT_BOX[1]] };
  else if (fp.disk && fp.disk.radius !== undefined) footprint.radius = Math.abs(PTO.num(fp.disk.radius));
  if (!manipulator && fp.offset) footprint.offset = [PTO.num(fp.offset.x), PTO.num(fp.offset.y)];
  // robot.sensors, or the one camera robot.camera (the shorthand) named "camera".
  const sensors = robot.sensors && robot.sensors.length ? robot.sensors : [{ name: 'camera', camera: robot.camera || {} }];
  return {
    id: scene.id || '',
    kind,
    hasYaw,
    manipulator,
    bounds: {
      xMin: b.x_min !== undefined ? PTO.num(b.x_min) : -1, xMax: b.x_max !== undefined ? PTO.num(b.x_max) : 1,
      yMin: b.y_min !== undefined ? PTO.num(b.y_min) : -1, yMax: b.y_max !== undefined ? PTO.num(b.y_max) : 1,
    },
    footprint,
    sensors: sensors.map((sensor) => sensorModel(sensor, manipulator)),
    obstacles: (scene.obstacles || []).map(Draw.solidOutline).filter(Boolean),
    objects: (scene.objects || []).map((o) => ({
      id: o.id,
      states: (o.states || []).map((s) => ({ name: s.name, solids: (s.solids || []).map(Draw.solidOutline).filter(Boolean) })),
    })),
    start: scene.start && scene.start.length >= 2 ? poseOf(scene.start, hasYaw) : null,
    goals: (scene.goals || []).map((g, i) => {
      const label = g.name || ('goal ' + (i + 1));
      if (g.box) return { label, box: [PTO.num((g.box.min || [])[0]), PTO.num((g.box.min || [])[1]), PTO.num((g.box.max || [])[0]), PTO.num((g.box.max || [])[1])] };
      const pose = g.pose || {};
      return { label, centre: poseOf(pose.configuration || [0, 0], hasYaw), radius: pose.position_tolerance !== undefined ? Math.abs(PTO.num(pose.position_tolerance)) : DEFAULT_POSITION_TOLERANCE };
    }),
  };
};

// ---- Pixels -----------------------------------------------------------------------------------

function transformFor(bounds) {
  const w = bounds.xMax - bounds.xMin, h = bounds.yMax - bounds.yMin;
  const ppm = (MAP_WIDTH_PX - 2 * MARGIN_PX) / w;
  const height = Math.round(h * ppm + 2 * MARGIN_PX);
  const px = ([x, y]) => [MARGIN_PX + (x - bounds.xMin) * ppm, MARGIN_PX + (bounds.yMax - y) * ppm];
  return { ppm, width: MAP_WIDTH_PX, height, px };
}

const pointsAttr = (points) => points.map(([x, y]) => x.toFixed(1) + ',' + y.toFixed(1)).join(' ');

/** The polyline moved sideways by d pixels (corners mitred, at most 3 d). */
function offsetPolyline(points, d) {
  if (d === 0 || points.length < 2) return points;
  const normal = (a, b) => {
    const dx = b[0] - a[0], dy = b[1] - a[1], l = Math.hypot(dx, dy) || 1;
    return [-dy / l, dx / l];
  };
  return points.map((p, i) => {
    const n1 = i > 0 ? normal(points[i - 1], p) : normal(p, points[i + 1]);
    const n2 = i < points.length - 1 ? normal(p, points[i + 1]) : n1;
    let nx = n1[0] + n2[0], ny = n1[1] + n2[1];
    const l = Math.hypot(nx, ny);
    if (l < 1e-9) { nx = n1[0]; ny = n1[1]; } else { nx /= l; ny /= l; }
    const cos = nx * n1[0] + ny * n1[1];
    const k = Math.min(3, 1 / Math.max(cos, 1 / 3));
    return [p[0] + nx * d * k, p[1] + ny * d * k];
  });
}

/** Drops points within a quarter pixel of the one before. */
function withoutRepeats(points) {
  const out = [];
  for (const p of points) {
    const last = out[out.length - 1];
    if (!last || Math.hypot(p[0] - last[0], p[1] - last[1]) > 0.25) out.push(p);
  }
  return out;
}

function robotOutline(model, pose) {
  const f = model.footprint;
  const yaw = pose.yaw || 0;
  const c = Math.cos(yaw), s = Math.sin(yaw);
  const place = ([x, y]) => [pose.x + c * x - s * y, pose.y + s * x + c * y];
  if (f.disk) return circle(place(f.offset), f.radius);
  const [hx, hy] = [f.size[0] / 2, f.size[1] / 2];
  return [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]].map(([x, y]) => place([x + f.offset[0], y + f.offset[1]]));
}

/** A camera's field of view at a pose: [x, y, yaw] of the camera, as a wedge polygon. */
function cameraWedge(sensor, camera) {
  const [x, y, yaw] = camera;
  const out = [[x, y]];
  const steps = 12;
  for (let i = 0; i <= steps; ++i) {
    const a = yaw - sensor.halfFov + (2 * sensor.halfFov * i) / steps;
    out.push([x + sensor.far * Math.cos(a), y + sensor.far * Math.sin(a)]);
  }
  return out;
}

/** A sensor's [x, y, yaw] at a robot pose (not for arms: theirs comes from the server's kinematics). */
function sensorAt(sensor, pose) {
  const yaw = pose.yaw || 0;
  const [cx, cy] = sensor.position;
  return [pose.x + Math.cos(yaw) * cx - Math.sin(yaw) * cy, pose.y + Math.sin(yaw) * cx + Math.cos(yaw) * cy, yaw + sensor.yaw];
}

/**
 * Every sensor's view at an observation node: a camera's wedge, a range sensor's circle of
 * max_range, each in its sensor's colour. An arm's pose gives its first sensor's place only.
 */
function drawViews(layer, model, node, n, armPose, t) {
  model.sensors.forEach((sensor, k) => {
    let at = null;
    if (!model.manipulator) at = sensorAt(sensor, node.pose);
    else if (k === 0 && armPose && armPose.camera) at = armPose.camera.map(Number);
    if (!at) return;
    const colour = SENSOR_COLOURS[k % SENSOR_COLOURS.length];
    const style = { 'data-node': n, 'data-sensor': sensor.name, 'clip-path': 'url(#bounds-clip)', fill: colour, 'fill-opacity': 0.06, stroke: colour, 'stroke-opacity': 0.45 };
    if (sensor.range) {
      const [cx, cy] = t.px(at);
      layer.append(svg('circle', { class: 'view range', cx, cy, r: sensor.maxRange * t.ppm, 'stroke-dasharray': '4 3', ...style }));
    } else {
      layer.append(svg('polygon', { class: 'view camera', points: pointsAttr(cameraWedge(sensor, at).map(t.px)), ...style }));
    }
  });
}

// ---- The scene --------------------------------------------------------------------------------

function drawScene(root, model, t) {
  const layer = svg('g', { class: 'scene' });
  const b = model.bounds;
  const [x0, y0] = t.px([b.xMin, b.yMax]), [x1, y1] = t.px([b.xMax, b.yMin]);
  // Camera views are clipped to the robot's bounds.
  const clip = svg('clipPath', { id: 'bounds-clip' });
  clip.append(svg('rect', { x: x0, y: y0, width: x1 - x0, height: y1 - y0 }));
  const defs = svg('defs');
  defs.append(clip);
  root.append(defs);
  layer.append(svg('rect', { x: x0, y: y0, width: x1 - x0, height: y1 - y0, fill: '#fbfbfc', stroke: '#98a2b3', 'stroke-dasharray': '4 3' }));
  for (const outline of model.obstacles) {
    layer.append(svg('polygon', { class: 'obstacle', points: pointsAttr(outline.map(t.px)), fill: '#667085', stroke: '#475467' }));
  }
  model.objects.forEach((object, oi) => {
    const colour = OBJECT_PALETTE[oi % OBJECT_PALETTE.length];
    object.states.forEach((state, si) => {
      const g = svg('g', { class: 'object-state', 'data-object': object.id, 'data-state': state.name });
      const title = svg('title');
      title.textContent = object.id + ' = ' + state.name;
      g.append(title);
      for (const outline of state.solids) {
        g.append(svg('polygon', {
          points: pointsAttr(outline.map(t.px)), fill: colour, 'fill-opacity': si === 0 ? 0.35 : 0.12,
          stroke: colour, 'stroke-dasharray': si === 0 ? '' : (3 + 2 * si) + ' 3',
        }));
      }
      layer.append(g);
    });
    const first = object.states.find((s) => s.solids.length);
    if (first) {
      const [lx, ly] = t.px(first.solids[0][0]);
      const label = svg('text', { x: lx, y: ly - 4, class: 'object-label', fill: colour, 'font-size': 12 });
      label.textContent = object.id;
      layer.append(label);
    }
  });
  for (const goal of model.goals) {
    let shape;
    if (goal.box) {
      const [gx0, gy0] = t.px([goal.box[0], goal.box[3]]), [gx1, gy1] = t.px([goal.box[2], goal.box[1]]);
      shape = svg('rect', { x: gx0, y: gy0, width: gx1 - gx0, height: gy1 - gy0 });
    } else {
      const [cx, cy] = t.px([goal.centre.x, goal.centre.y]);
      shape = svg('circle', { cx, cy, r: Math.max(4, goal.radius * t.ppm) });
    }
    shape.setAttribute('class', 'goal');
    shape.setAttribute('fill', '#12b76a');
    shape.setAttribute('fill-opacity', 0.25);
    shape.setAttribute('stroke', '#027a48');
    const title = svg('title');
    title.textContent = goal.label;
    shape.append(title);
    layer.append(shape);
  }
  if (model.start) {
    layer.append(svg('polygon', { class: 'start', points: pointsAttr(robotOutline(model, model.start).map(t.px)), fill: 'none', stroke: '#1d2330', 'stroke-width': 2 }));
  }
  root.append(layer);
}

// ---- The tree ---------------------------------------------------------------------------------

/** Per node of the pto.v1.PathTree: its pose, motion (pixels) and belief; trajectories by hypothesis. */
function treeModel(tree, model) {
  const nodes = (tree.nodes || []).map((n) => ({
    kind: n.kind || 'KIND_UNSPECIFIED',
    pose: poseOf(((n.configuration || {}).values) || [0, 0], model.hasYaw),
    path: (n.path || []).map((c) => [PTO.num((c.values || [])[0]), PTO.num((c.values || [])[1])]),
    belief: (n.belief || []).map(Number).sort((a, b) => a - b),
    probability: PTO.num(n.probability),
    parent: n.parent === undefined ? 0 : Number(n.parent),
    outcome: (n.outcome || []).map((o) => o.object + '=' + o.state).join(', '),
    children: (n.children || []).map(Number),
  }));
  const names = tree.hypothesis_names || [];
  const trajectories = {};
  for (const t of tree.trajectories || []) trajectories[PTO.num(t.hypothesis)] = { solved: !!t.solved, cost: PTO.num(t.cost) };
  return { nodes, names, trajectories };
}

function showTooltip(tooltip, event, lines) {
  tooltip.replaceChildren(...lines.map((l) => PTO.el('div', { text: l })));
  tooltip.hidden = false;
  const box = tooltip.parentElement.getBoundingClientRect();
  tooltip.style.left = (event.clientX - box.left + 12) + 'px';
  tooltip.style.top = (event.clientY - box.top + 12) + 'px';
}

function costLine(tree, h) {
  const t = tree.trajectories[h];
  if (!t) return tree.names[h];
  return tree.names[h] + ': ' + (t.solved ? 'cost ' + t.cost.toFixed(2) : 'unsolved, ' + t.cost.toFixed(2) + ' so far');
}

function drawBranches(root, tree, t, tooltip) {
  const layer = svg('g', { class: 'tree' });
  const groups = tree.names.map((name, h) => {
    const traj = tree.trajectories[h] || { solved: false, cost: 0 };
    const g = svg('g', { class: 'branch', 'data-hypothesis': name, 'data-index': h, 'data-cost': traj.cost, 'data-solved': traj.solved });
    g.setAttribute('stroke', Draw.hypothesisColour(h));
    layer.append(g);
    return g;
  });
  tree.nodes.forEach((node, n) => {
    const points = withoutRepeats(node.path.map(t.px));
    if (points.length < 2) return;
    const hypotheses = node.belief;
    hypotheses.forEach((h, rank) => {
      if (!groups[h]) return;
      const d = (rank - (hypotheses.length - 1) / 2) * BRANCH_SPACING_PX;
      const line = svg('polyline', { points: pointsAttr(offsetPolyline(points, d)), 'data-node': n });
      line.addEventListener('mousemove', (event) => showTooltip(tooltip, event, [
        hypotheses.length + ' hypothes' + (hypotheses.length === 1 ? 'is' : 'es') + ' on this motion (p = ' + node.probability.toFixed(3) + '):',
        ...hypotheses.map((k) => costLine(tree, k)),
      ]));
      line.addEventListener('mouseleave', () => { tooltip.hidden = true; });
      groups[h].append(line);
    });
  });
  root.append(layer);
}

function drawNodes(root, model, tree, arm, t, onObservation) {
  const layer = svg('g', { class: 'nodes' });
  const armPoses = {};
  for (const p of (arm && arm.poses) || []) armPoses[PTO.num(p.node)] = p;
  tree.nodes.forEach((node, n) => {
    const [x, y] = t.px([node.pose.x, node.pose.y]);
    const armPose = armPoses[n];
    if (armPose) drawArm(layer, armPose, t);
    if (node.kind === 'OBSERVATION') {
      drawViews(layer, model, node, n, armPose, t);
      const c = svg('circle', { class: 'obs-node', 'data-node': n, cx: x, cy: y, r: 6, fill: '#fff', stroke: '#1d2330', 'stroke-width': 2 });
      c.addEventListener('click', () => onObservation(n));
      layer.append(c);
      layer.append(svg('polygon', { class: 'footprint', points: pointsAttr(robotOutline(model, node.pose).map(t.px)), fill: 'none', stroke: '#1d2330', 'stroke-opacity': 0.5 }));
    } else if (node.kind === 'GOAL') {
      layer.append(svg('rect', { class: 'goal-node', 'data-node': n, x: x - 5, y: y - 5, width: 10, height: 10, fill: '#12b76a', stroke: '#027a48' }));
      if (model.manipulator) layer.append(svg('polygon', { class: 'footprint', points: pointsAttr(robotOutline(model, node.pose).map(t.px)), fill: 'none', stroke: '#1d2330', 'stroke-opacity': 0.5 }));
    } else if (node.kind === 'UNSOLVED') {
      layer.append(svg('path', { class: 'unsolved-node', 'data-node': n, d: `M${x - 5},${y - 5}L${x + 5},${y + 5}M${x - 5},${y + 5}L${x + 5},${y - 5}`, stroke: '#b42318', 'stroke-width': 2 }));
    }
  });
  root.append(layer);
}

/** A mobile manipulator's arm at a node: link-to-link segments and the links' shapes, top-down. */
function drawArm(layer, pose, t) {
  const g = svg('g', { class: 'arm', 'data-node': PTO.num(pose.node) });
  for (const solid of pose.body || []) {
    const outline = Draw.solidOutline(solid);
    if (outline) g.append(svg('polygon', { points: pointsAttr(outline.map(t.px)), fill: '#98a2b3', 'fill-opacity': 0.35, stroke: '#475467', 'stroke-width': 0.5 }));
  }
  for (const [x0, y0, x1, y1] of pose.links || []) {
    const [a, b] = [t.px([x0, y0]), t.px([x1, y1])];
    g.append(svg('line', { x1: a[0], y1: a[1], x2: b[0], y2: b[1], stroke: '#1d2330', 'stroke-width': 2 }));
  }
  layer.append(g);
}

/**
 * Draws the scene and, if given, the tree (a pto.v1.PathTree) and the arm poses into `root` (an
 * <svg>). onObservation(nodeIndex) is called when an observation node is clicked.
 */
Draw.render = (root, model, tree, arm, tooltip, onObservation) => {
  const t = transformFor(model.bounds);
  root.setAttribute('viewBox', `0 0 ${t.width} ${t.height}`);
  root.replaceChildren();
  drawScene(root, model, t);
  if (!tree) return null;
  const tm = treeModel(tree, model);
  drawBranches(root, tm, t, tooltip);
  drawNodes(root, model, tm, arm, t, onObservation);
  return tm;
};

Draw.treeModel = treeModel;

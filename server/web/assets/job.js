// The job page (/jobs/JOB_ID): the scene and the best path tree, updated live from the job's
// event stream; progress counters, the cost and solved share against time, cancel.
'use strict';

const JOB_ID = decodeURIComponent(location.pathname.split('/').pop());
const page = {
  model: null, tree: null, treeModel: null, arm: null, job: null, final: null,
  improvements: 0, points: [], progress: {}, selected: -1,
};

const base = () => '/api/jobs/' + encodeURIComponent(JOB_ID);

const FINAL_STATES = ['done', 'cancelled', 'failed'];

function setState(job) {
  // A reply that was overtaken by the stream (cancel answers before the planner stops) must not
  // take a finished job back to running.
  if (page.job && FINAL_STATES.includes(PTO.stateName(page.job.state)) && !FINAL_STATES.includes(PTO.stateName(job.state))) return;
  page.job = job;
  const state = PTO.stateName(job.state);
  const e = document.getElementById('state');
  e.textContent = state;
  e.className = 'state ' + state;
  document.body.dataset.state = state;
  document.getElementById('cancel').disabled = FINAL_STATES.includes(state);
  const scene = job.scene ? job.scene.scene_id + ' v' + PTO.num(job.scene.version) : 'inline scene';
  document.getElementById('title').textContent = JOB_ID + ' · ' + scene + (job.label ? ' · ' + job.label : '');
}

function counters() {
  const p = page.progress;
  const rows = [
    ['elapsed (s)', PTO.fixed(PTO.num(p.elapsed), 1)], ['samples', PTO.num(p.iterations)],
    ['roadmap vertices', PTO.num(p.vertices)], ['roadmap edges', PTO.num(p.edges)],
    ['belief nodes', PTO.num(p.belief_nodes)], ['observation edges', PTO.num(p.observation_edges)],
    ['better trees seen', page.improvements],
    ['expected cost', page.tree ? PTO.fixed(PTO.num(page.tree.expected_cost)) : '–'],
    ['solved share', page.tree ? PTO.percent(PTO.num(page.tree.tree.solved_probability)) : '–'],
  ];
  if (page.final) rows.push(['final status', (page.final.status || '').replace('PLAN_STATUS_', '').toLowerCase()]);
  document.querySelector('#counters tbody').replaceChildren(...rows.map(([k, v]) =>
    PTO.el('tr', { 'data-counter': k }, [PTO.el('td', { text: k }), PTO.el('td', { text: String(v) })])));
}

function hypothesisList() {
  const costs = (page.tree && page.tree.hypothesis_costs) || [];
  const list = document.getElementById('hypotheses');
  list.replaceChildren(...costs.map((c, h) => {
    const swatch = PTO.el('span', { class: 'swatch' });
    swatch.style.background = PTO.draw.hypothesisColour(h);
    const cost = PTO.num(c.cost);
    const li = PTO.el('li', { class: c.solved ? 'solved' : 'unsolved', 'data-hypothesis': c.hypothesis, 'data-cost': cost }, [
      swatch, PTO.el('span', { class: 'hyp-name', text: c.hypothesis }),
      PTO.el('span', { class: 'hyp-cost', text: c.solved ? cost.toFixed(2) : 'unsolved' }),
    ]);
    const branch = () => document.querySelector(`#map .branch[data-index="${h}"]`);
    li.addEventListener('mouseenter', () => { const b = branch(); if (b) b.classList.add('highlight'); });
    li.addEventListener('mouseleave', () => { const b = branch(); if (b) b.classList.remove('highlight'); });
    return li;
  }));
}

function observationInfo(n) {
  page.selected = n;
  const tm = page.treeModel;
  if (!tm || !tm.nodes[n]) return;
  const node = tm.nodes[n];
  document.querySelectorAll('#map .obs-node').forEach((c) => c.classList.toggle('selected', Number(c.dataset.node) === n));
  document.querySelectorAll('#map .view').forEach((v) => v.setAttribute('fill-opacity', Number(v.dataset.node) === n ? 0.2 : 0.06));
  const names = (list) => list.map((h) => tm.names[h]).join(', ');
  const where = `at x ${node.pose.x.toFixed(2)}, y ${node.pose.y.toFixed(2)}` + (node.pose.yaw !== null ? `, yaw ${node.pose.yaw.toFixed(2)}` : '');
  const outcomes = node.children.map((c) => {
    const child = tm.nodes[c];
    return PTO.el('li', { class: 'outcome', 'data-node': c, text: `sees ${child.outcome || '(nothing new)'} → ${names(child.belief)} (p = ${child.probability.toFixed(3)})` });
  });
  document.getElementById('node-info').replaceChildren(
    PTO.el('p', { text: `Node ${n}, ${where}; belief: ${names(node.belief)} (p = ${node.probability.toFixed(3)}).` }),
    PTO.el('p', { text: 'What is seen here and the branch each outcome leads to:' }),
    PTO.el('ul', {}, outcomes));
  document.getElementById('node-card').hidden = false;
}

function redraw() {
  const map = document.getElementById('map');
  const tree = page.tree ? page.tree.tree : null;
  page.treeModel = PTO.draw.render(map, page.model, tree, page.arm, document.getElementById('tooltip'), observationInfo);
  map.dataset.improvements = String(page.improvements);
  map.dataset.expectedCost = page.tree ? String(PTO.num(page.tree.expected_cost)) : '';
  if (page.selected >= 0 && page.treeModel && page.treeModel.nodes[page.selected] && page.treeModel.nodes[page.selected].kind === 'OBSERVATION') observationInfo(page.selected);
  else document.getElementById('node-card').hidden = true;
  hypothesisList();
  counters();
}

async function improvement(best) {
  page.tree = best;
  page.improvements += 1;
  page.points.push({ t: PTO.num(best.elapsed), cost: PTO.num(best.expected_cost), solved: PTO.num(best.tree.solved_probability) });
  if (page.model.manipulator && !page.polled) {
    try { page.arm = await PTO.api(base() + '/arm'); } catch (e) { PTO.showError(e); }
  }
  redraw();
  plot();
}

function progress(p) {
  page.progress = p;
  if (PTO.num(p.best_solved_probability) > 0) {
    page.points.push({ t: PTO.num(p.elapsed), cost: PTO.num(p.best_expected_cost), solved: PTO.num(p.best_solved_probability) });
  }
  counters();
  plot();
}

function plot() {
  const svgPlot = document.getElementById('plot');
  const w = 360, h = 200, left = 44, right = 36, top = 22, bottom = 26;
  svgPlot.setAttribute('viewBox', `0 0 ${w} ${h}`);
  const ns = 'http://www.w3.org/2000/svg';
  const make = (tag, a) => { const e = document.createElementNS(ns, tag); for (const [k, v] of Object.entries(a)) e.setAttribute(k, v); return e; };
  const text = (x, y, s, anchor = 'middle') => { const e = make('text', { x, y, 'font-size': 11, 'text-anchor': anchor, fill: '#475467' }); e.textContent = s; return e; };
  const pts = page.points.slice().sort((a, b) => a.t - b.t);
  const tMax = Math.max(1, PTO.num(page.progress.elapsed), ...pts.map((p) => p.t));
  const costs = pts.map((p) => p.cost);
  const cMax = costs.length ? Math.max(...costs) * 1.05 : 1, cMin = costs.length ? Math.min(...costs) * 0.95 : 0;
  const x = (t) => left + (t / tMax) * (w - left - right);
  const yc = (c) => top + (cMax === cMin ? 0.5 : (cMax - c) / (cMax - cMin)) * (h - top - bottom);
  const ys = (s) => top + (1 - s) * (h - top - bottom);
  const children = [make('rect', { x: left, y: top, width: w - left - right, height: h - top - bottom, fill: '#fbfbfc', stroke: '#d0d5dd' })];
  children.push(text((left + w - right) / 2, h - 6, 'planning time (s), 0 – ' + tMax.toFixed(1)));
  children.push(text(left - 6, top + 10, cMax.toFixed(2), 'end'), text(left - 6, h - bottom, cMin.toFixed(2), 'end'));
  children.push(text(w - right + 6, top + 10, '100%', 'start'), text(w - right + 6, h - bottom, '0%', 'start'));
  const step = (value) => pts.map((p, i) => (i ? 'H' : 'M') + x(p.t).toFixed(1) + (i ? 'V' : ',') + value(p).toFixed(1)).join('') + (pts.length ? 'H' + x(tMax).toFixed(1) : '');
  if (pts.length) {
    children.push(make('path', { class: 'plot-cost', d: step((p) => yc(p.cost)), fill: 'none', stroke: '#2c5fa8', 'stroke-width': 2 }));
    children.push(make('path', { class: 'plot-solved', d: step((p) => ys(p.solved)), fill: 'none', stroke: '#12b76a', 'stroke-width': 2, 'stroke-dasharray': '5 3' }));
    const last = pts[pts.length - 1];
    children.push(make('circle', { class: 'plot-latest', cx: x(last.t), cy: yc(last.cost), r: 3, fill: '#2c5fa8' }));
  }
  children.push(text(left, 12, '— expected cost', 'start'), text(w - right, 12, '- - solved share', 'end'));
  svgPlot.replaceChildren(...children);
  svgPlot.dataset.points = String(pts.length);
}

async function follow() {
  for (;;) {
    try {
      await PTO.stream(base() + '/events', (name, data) => {
        if (name === 'job') setState(data);
        else if (data.improvement) improvement(data.improvement);
        else if (data.progress) progress(data.progress);
        else if (data.final) { page.final = data.final; progress(data.final.progress || page.progress); }
      });
    } catch (e) {
      if (e.unauthenticated) return;
      // With replicas, another replica may run the job: its events are served there, and this
      // page follows the job's shared row instead.
      if (e.status === 404) return poll();
      PTO.showError(e);
    }
    if (page.final) return;
    await new Promise((r) => setTimeout(r, 1000));
  }
}

// The job's record (GET /api/jobs/ID with its best tree), read every second until it ends.
async function poll() {
  page.polled = true;
  document.body.dataset.follow = 'poll';
  let shown = null;
  while (!page.final) {
    try {
      const job = await PTO.api(base());
      setState(job);
      const best = job.best && job.best.tree ? job.best : null;
      if (best && (!shown || PTO.num(best.elapsed) !== PTO.num(shown.elapsed))) {
        shown = best;
        improvement(best);
      }
      if (job.progress) progress(job.progress);
      if (FINAL_STATES.includes(PTO.stateName(job.state))) {
        page.final = job.final || {};
        counters();
      }
    } catch (e) {
      if (e.unauthenticated) return;
      PTO.showError(e);
    }
    if (!page.final) await new Promise((r) => setTimeout(r, 1000));
  }
  document.body.dataset.follow = 'ended';
}

async function cancelJob() {
  const button = document.getElementById('cancel');
  button.disabled = true;
  try {
    setState(await PTO.api(base() + '/cancel', { method: 'POST' }));
  } catch (e) {
    PTO.showError(e);
    button.disabled = false;
  }
}

PTO.boot(async () => {
  document.getElementById('cancel').addEventListener('click', cancelJob);
  const scene = await PTO.api(base() + '/scene');
  page.model = PTO.draw.sceneModel(scene.scene || {});
  const job = await PTO.api(base());
  setState(job);
  page.progress = job.progress || {};
  redraw();
  plot();
  follow();
});

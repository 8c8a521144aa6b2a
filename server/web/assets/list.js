// The list page (/): stored scenes, jobs with filters, and a form that starts a plan.
'use strict';

const LIST_REFRESH_MS = 2000;

function jobRow(job) {
  const id = job.job_id;
  const progress = job.progress || {};
  const scene = job.scene ? job.scene.scene_id + ' v' + PTO.num(job.scene.version) : 'inline';
  const link = PTO.el('a', { href: '/jobs/' + encodeURIComponent(id), text: id });
  const state = PTO.stateName(job.state);
  const cost = progress.best_solved_probability ? PTO.fixed(PTO.num(progress.best_expected_cost)) : '–';
  return PTO.el('tr', { 'data-job': id, 'data-state': state }, [
    PTO.el('td', {}, [link]), PTO.el('td', { class: 'state ' + state, text: state }),
    PTO.el('td', { text: job.label || '' }), PTO.el('td', { text: scene }),
    PTO.el('td', { text: PTO.fixed(PTO.elapsed(job), 1) }), PTO.el('td', { text: cost }),
    PTO.el('td', { text: PTO.percent(PTO.num(progress.best_solved_probability)) }),
  ]);
}

function sceneRow(info) {
  const created = new Date(PTO.num(info.created_unix_ms)).toISOString().replace('T', ' ').slice(0, 19);
  return PTO.el('tr', { 'data-scene': info.scene_id }, [
    PTO.el('td', { text: info.scene_id }), PTO.el('td', { text: String(PTO.num(info.version)) }),
    PTO.el('td', { class: 'digest', text: info.digest || '' }), PTO.el('td', { text: created }),
  ]);
}

async function refreshJobs() {
  const query = new URLSearchParams();
  for (const [name, id] of [['state', 'filter-state'], ['label', 'filter-label'], ['scene', 'filter-scene']]) {
    const value = document.getElementById(id).value.trim();
    if (value) query.set(name, value);
  }
  const list = await PTO.api('/api/jobs' + (query.toString() ? '?' + query : ''));
  document.querySelector('#jobs tbody').replaceChildren(...(list.jobs || []).map(jobRow));
}

async function refreshScenes() {
  const list = await PTO.api('/api/scenes');
  const scenes = list.scenes || [];
  document.querySelector('#scenes tbody').replaceChildren(...scenes.map(sceneRow));
  const select = document.getElementById('start-scene');
  const chosen = select.value;
  select.replaceChildren(...scenes.map((s) => PTO.el('option', { value: s.scene_id, text: s.scene_id + ' (v' + PTO.num(s.version) + ')' })));
  if (chosen) select.value = chosen;
}

async function startPlan(event) {
  event.preventDefault();
  const error = document.getElementById('start-error');
  error.textContent = '';
  const request = {
    stored: { scene_id: document.getElementById('start-scene').value },
    overrides: { time_budget: Number(document.getElementById('start-budget').value) },
    label: document.getElementById('start-label').value,
  };
  try {
    const job = await PTO.api('/api/jobs', { method: 'POST', body: JSON.stringify(request), headers: { 'Content-Type': 'application/json' } });
    location.href = '/jobs/' + encodeURIComponent(job.job_id);
  } catch (e) {
    error.textContent = e.message;
  }
}

PTO.boot(async () => {
  document.getElementById('start').addEventListener('submit', startPlan);
  document.getElementById('filters').addEventListener('input', () => refreshJobs().catch(PTO.showError));
  document.getElementById('filters').addEventListener('submit', (e) => e.preventDefault());
  await refreshScenes();
  await refreshJobs();
  setInterval(() => {
    refreshJobs().then(() => PTO.showError(null)).catch((e) => { if (!e.unauthenticated) PTO.showError(e); });
  }, LIST_REFRESH_MS);
});

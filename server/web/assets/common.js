// Shared by the pages: the token (kept in this tab's sessionStorage, sent as a bearer header),
// calls to the JSON endpoints, the event stream read with fetch(), and small formatting helpers.
'use strict';

const PTO = {};

PTO.TOKEN_KEY = 'pto-token';

PTO.token = () => sessionStorage.getItem(PTO.TOKEN_KEY) || '';

PTO.headers = () => {
  const token = PTO.token();
  return token ? { Authorization: 'Bearer ' + token } : {};
};

/** An endpoint's answer as JSON; throws an Error with the server's message ("field: ..."). */
PTO.api = async (path, options = {}) => {
  const init = Object.assign({}, options, { headers: Object.assign(PTO.headers(), options.headers || {}) });
  const response = await fetch(path, init);
  const text = await response.text();
  let body = {};
  try { body = text ? JSON.parse(text) : {}; } catch (e) { body = { message: text }; }
  if (response.status === 401) {
    PTO.showLogin(body.message || 'unauthenticated');
    const error = new Error(body.message || 'unauthenticated');
    error.unauthenticated = true;
    throw error;
  }
  if (!response.ok) throw new Error(body.message || ('HTTP ' + response.status));
  return body;
};

/** Shows the token form instead of the page's content. */
PTO.showLogin = (message) => {
  document.getElementById('content').hidden = true;
  const form = document.getElementById('login');
  form.hidden = false;
  document.getElementById('login-error').textContent = PTO.token() ? message : '';
};

/** The token form (hidden), before the page's content. */
PTO.loginForm = () => {
  const input = PTO.el('input', { id: 'login-token', type: 'password', autocomplete: 'off', maxlength: '4096', placeholder: 'token', required: '' });
  const form = PTO.el('form', { id: 'login', class: 'card' }, [
    PTO.el('h2', { text: 'Token' }),
    PTO.el('p', { text: 'This server requires a bearer token. It is kept in this tab only (sessionStorage).' }),
    input, PTO.el('button', { type: 'submit', text: 'Sign in' }), PTO.el('p', { id: 'login-error', class: 'error' }),
  ]);
  form.hidden = true;
  document.getElementById('content').before(form);
  return form;
};

/** Runs `start` once the page may show data; a 401 shows the token form instead. */
PTO.boot = (start) => {
  const form = PTO.loginForm();
  form.addEventListener('submit', (event) => {
    event.preventDefault();
    sessionStorage.setItem(PTO.TOKEN_KEY, document.getElementById('login-token').value.trim());
    location.reload();
  });
  document.getElementById('content').hidden = false;
  start().catch((error) => {
    if (!error.unauthenticated) PTO.showError(error);
  });
};

PTO.showError = (error) => {
  const p = document.getElementById('error');
  if (p) p.textContent = error ? String(error.message || error) : '';
};

/**
 * Reads Server-Sent Events with fetch() so that the token goes in a header, never in the URL.
 * Calls onEvent(name, data) per message; resolves when the stream ends, rejects on errors.
 */
PTO.stream = async (path, onEvent, signal) => {
  const response = await fetch(path, { headers: PTO.headers(), signal });
  if (response.status === 401) {
    PTO.showLogin('unauthenticated');
    const error = new Error('unauthenticated');
    error.unauthenticated = true;
    throw error;
  }
  if (!response.ok) {
    const text = await response.text();
    let message = 'HTTP ' + response.status;
    try { message = JSON.parse(text).message || message; } catch (e) { /* not JSON */ }
    const error = new Error(message);
    error.status = response.status;
    throw error;
  }
  const reader = response.body.getReader();
  const decoder = new TextDecoder();
  let buffer = '';
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer += decoder.decode(value, { stream: true });
    let end;
    while ((end = buffer.indexOf('\n\n')) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let name = 'message';
      const data = [];
      for (const line of block.split('\n')) {
        if (line.startsWith('event: ')) name = line.slice(7);
        else if (line.startsWith('data: ')) data.push(line.slice(6));
      }
      if (data.length) onEvent(name, JSON.parse(data.join('\n')));
    }
  }
};

/** Numbers of the JSON mapping: 64-bit integers come as strings, absent ones as undefined. */
PTO.num = (v) => (v === undefined || v === null ? 0 : Number(v));

PTO.fixed = (v, digits = 2) => (Number.isFinite(v) ? v.toFixed(digits) : '–');

PTO.percent = (v) => (Number.isFinite(v) ? Math.round(v * 100) + '%' : '–');

PTO.stateName = (s) => (s || 'JOB_STATE_UNSPECIFIED').replace('JOB_STATE_', '').toLowerCase();

/** Seconds the job has run: to its end, or to now while it runs. */
PTO.elapsed = (job) => {
  const started = PTO.num(job.started_unix_ms);
  if (!started) return 0;
  const finished = PTO.num(job.finished_unix_ms) || Date.now();
  return (finished - started) / 1000;
};

/** An element with attributes and children (strings become text). */
PTO.el = (tag, attributes = {}, children = []) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes)) {
    if (k === 'text') e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
};

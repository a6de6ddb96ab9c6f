// mantafsi viewer: a single-page app with hash routes (#/signin, #/jobs, #/new, #/job/ID, #/sweep/ID).
import * as api from './api.js';
import { el, clear, fmtNum, fmtDuration, fmtTime, statusBadge, progressBar, downloadArtifact } from './ui.js';
import { lineChart } from './charts.js';
import { planformPreview } from './preview.js';

const view = document.getElementById('view');
const signout = document.getElementById('signout');
const FINAL = ['successful', 'failed', 'dismissed'];

// Everything a page starts (event streams, timers) is cancelled through this when the route changes.
let page = new AbortController();

api.setUnauthorizedHandler(() => {
  api.token.clear();
  sessionStorage.setItem('mantafsi.signinMessage', 'Your token was refused (401); sign in again.');
  location.hash = '#/signin';
});

const routes = [
  [/^#\/signin$/, signinPage],
  [/^#\/jobs$/, jobsPage],
  [/^#\/new$/, newCasePage],
  [/^#\/job\/([\w-]+)$/, jobPage],
  [/^#\/sweep\/([\w-]+)$/, sweepPage],
];

function route() {
  page.abort();
  page = new AbortController();
  const hash = location.hash || '#/jobs';
  if (!api.token.get() && hash !== '#/signin') {
    location.hash = '#/signin';
    return;
  }
  signout.hidden = !api.token.get();
  for (const a of document.querySelectorAll('[data-nav]')) a.hidden = !api.token.get();
  for (const a of document.querySelectorAll('[data-nav]')) {
    a.toggleAttribute('aria-current', hash.startsWith(`#/${a.dataset.nav}`));
  }
  clear(view);
  for (const [re, fn] of routes) {
    const m = hash.match(re);
    if (m) {
      fn(page.signal, ...m.slice(1)).catch((e) => showError(e));
      return;
    }
  }
  location.hash = '#/jobs';
}

function showError(e) {
  if (e.name === 'AbortError') return;
  view.append(el('p', { class: 'error', role: 'alert' }, e.message || String(e)));
}

signout.addEventListener('click', () => {
  api.token.clear();
  location.hash = '#/signin';
});
window.addEventListener('hashchange', route);
route();

// ---------------------------------------------------------------------------------------------
// Sign-in

async function signinPage() {
  document.title = 'Sign in · mantafsi';
  const message = sessionStorage.getItem('mantafsi.signinMessage') || '';
  sessionStorage.removeItem('mantafsi.signinMessage');
  const input = el('input', { id: 'token', name: 'token', type: 'password', autocomplete: 'off', required: true, spellcheck: 'false' });
  const status = el('p', { id: 'signin-status', class: message ? 'error' : 'hint', role: 'status' },
    message || 'The admin token is in DATA_DIR/token; `mantafsi token create NAME` issues more.');
  const form = el('form', { class: 'card narrow', 'aria-labelledby': 'signin-title' },
    el('h1', { id: 'signin-title' }, 'Sign in'),
    el('label', { for: 'token' }, 'API token'),
    input,
    el('button', { type: 'submit' }, 'Sign in'),
    status);
  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    const t = input.value.trim();
    status.className = 'hint';
    status.textContent = 'Checking…';
    try {
      await api.get('/jobs?limit=1', { tok: t });
      api.token.set(t);
      location.hash = '#/jobs';
    } catch (e) {
      status.className = 'error';
      status.textContent = e.status === 401
        ? 'This token is not valid (401 Unauthorized). Check that you pasted the whole token.'
        : `Sign-in failed: ${e.message}`;
    }
  });
  view.append(form);
  input.focus();
}

// ---------------------------------------------------------------------------------------------
// Jobs

async function jobsPage(signal) {
  document.title = 'Jobs · mantafsi';
  const params = new URLSearchParams(location.search);
  let cursorUrl = '/jobs?limit=20';
  const heading = el('div', { class: 'row' },
    el('h1', {}, 'Jobs'),
    el('a', { class: 'button', href: '#/new' }, 'New case'));
  const filter = el('select', { id: 'status-filter' },
    ...['', 'accepted,running', 'successful', 'failed', 'dismissed'].map((v) =>
      el('option', { value: v }, v ? v.replace(',', ' or ') : 'any status')));
  const tbody = el('tbody');
  const table = el('table', { class: 'jobs', id: 'jobs-table' },
    el('caption', { class: 'sr-only' }, 'Your jobs, newest first'),
    el('thead', {}, el('tr', {},
      ...['Case', 'Job', 'Sweep', 'Status', 'Progress', 'Queue', 'Duration', 'Created', ''].map((h) =>
        el('th', { scope: 'col', class: h === 'Sweep' || h === 'Created' ? 'wide-only' : undefined }, h)))),
    tbody);
  const sweepsBox = el('section', { id: 'sweeps', 'aria-labelledby': 'sweeps-title', hidden: true },
    el('h2', { id: 'sweeps-title' }, 'Sweeps'), el('ul'));
  const more = el('button', { type: 'button', id: 'more', hidden: true }, 'Older jobs');
  const empty = el('p', { class: 'hint', hidden: true }, 'No jobs yet. Start one from “New case”.');
  view.append(heading,
    el('div', { class: 'filters' }, el('label', { for: 'status-filter' }, 'Status'), filter),
    el('div', { class: 'scroll' }, table), empty, more, sweepsBox);
  const sweeps = new Set();
  let streams = 0;

  function renderRow(job) {
    const id = job.jobID;
    let tr = tbody.querySelector(`tr[data-job="${id}"]`);
    const cancel = el('button', { type: 'button', class: 'small danger', 'aria-label': `Cancel job ${id.slice(0, 8)}` }, 'Cancel');
    cancel.addEventListener('click', async () => {
      cancel.disabled = true;
      try { renderRow(await api.del(`/jobs/${id}`)); } catch (e) { cancel.disabled = false; showError(e); }
    });
    const duration = job.started
      ? fmtDuration((Date.parse(job.finished || job.updated || job.started) - Date.parse(job.started)) / 1000)
      : '';
    const cells = [
      el('td', { class: 'case-name' }, el('a', { href: `#/job/${id}` }, job.caseName || '(unnamed)')),
      el('td', {}, el('a', { href: `#/job/${id}`, 'aria-label': `Job ${id.slice(0, 8)}` }, id.slice(0, 8))),
      el('td', { class: 'wide-only' }, job.sweepID ? el('a', { href: `#/sweep/${job.sweepID}` }, job.sweepID.slice(0, 8)) : ''),
      el('td', {}, statusBadge(job.status)),
      el('td', {}, progressBar(job.progress, `Progress of job ${id.slice(0, 8)}`)),
      el('td', { class: 'num' }, job.status === 'accepted' && job.queuePosition !== undefined ? `#${job.queuePosition + 1}` : ''),
      el('td', { class: 'num' }, duration),
      el('td', { class: 'wide-only' }, fmtTime(job.created)),
      el('td', {}, FINAL.includes(job.status) ? '' : cancel),
    ];
    if (!tr) {
      tbody.append(el('tr', { 'data-job': id, 'data-status': job.status }, ...cells));
    } else {
      // The row and a live job's Cancel button stay in place (see jobPage): only the cells change.
      tr.dataset.status = job.status;
      const keep = !FINAL.includes(job.status) && tr.lastElementChild.firstElementChild ? 1 : 0;
      cells.slice(0, cells.length - keep).forEach((td, i) => tr.children[i].replaceWith(td));
    }
    if (job.sweepID && !sweeps.has(job.sweepID)) {
      sweeps.add(job.sweepID);
      sweepsBox.hidden = false;
      sweepsBox.querySelector('ul').append(el('li', {}, el('a', { href: `#/sweep/${job.sweepID}` }, `Sweep ${job.sweepID.slice(0, 8)}`)));
    }
  }

  function follow(job) {
    // Browsers allow six connections per host; keep event streams to four and poll the rest.
    if (streams >= 4) {
      const timer = setInterval(async () => {
        try {
          const doc = await api.get(`/jobs/${job.jobID}`, { signal });
          renderRow(doc);
          if (FINAL.includes(doc.status)) clearInterval(timer);
        } catch { clearInterval(timer); }
      }, 2000);
      signal.addEventListener('abort', () => clearInterval(timer));
      return;
    }
    streams++;
    api.followEvents(job.jobID, renderRow, signal).catch(() => {}).finally(() => { streams--; });
  }

  async function load(url, append) {
    const doc = await api.get(url, { signal });
    if (!append) clear(tbody);
    for (const job of doc.jobs) {
      renderRow(job);
      if (!FINAL.includes(job.status)) follow(job);
    }
    const next = (doc.links || []).find((l) => l.rel === 'next');
    cursorUrl = next ? next.href : '';
    more.hidden = !next;
    empty.hidden = tbody.children.length > 0;
  }

  filter.addEventListener('change', () => {
    page.abort();
    page = new AbortController();
    signal = page.signal;
    streams = 0;
    const s = filter.value;
    load(`/jobs?limit=20${s ? `&status=${encodeURIComponent(s)}` : ''}`, false).catch(showError);
  });
  more.addEventListener('click', () => load(cursorUrl, true).catch(showError));
  if (params.get('status')) filter.value = params.get('status');
  await load(cursorUrl, false);
}

// ---------------------------------------------------------------------------------------------
// New case

const FIELDS = [
  { pointer: '/flow/freeStream/0', label: 'Speed U', unit: 'm/s' },
  { pointer: '/motion/frequency', label: 'Frequency f', unit: 'Hz' },
  { pointer: '/motion/amplitude', label: 'Amplitude φ₀', unit: 'rad' },
  { pointer: '/motion/waveform', label: 'Waveform K_s', unit: '' },
  { pointer: '/structure/stiffnessFactor', label: 'Stiffness factor K_e', unit: '' },
  { pointer: '/structure/bodyFreedom', label: 'Body', options: [['fixed', 'fixed (clamped)'], ['free-z', 'free to heave (z)']] },
  { pointer: '/structure/finMassScale', label: 'Fin mass ratio', unit: '' },
  { pointer: '/numerics/endTime', label: 'Duration', unit: 's' },
  { pointer: '/geometry/mesh/chordwise', label: 'Panels chordwise', unit: '', integer: true },
  { pointer: '/geometry/mesh/spanwise', label: 'Panels spanwise', unit: '', integer: true },
];

function pointerParts(p) { return p.split('/').slice(1).map((s) => s.replace(/~1/g, '/').replace(/~0/g, '~')); }
function getAt(doc, p) { return pointerParts(p).reduce((o, k) => (o == null ? undefined : o[k]), doc); }
function setAt(doc, p, v) {
  const parts = pointerParts(p);
  let o = doc;
  for (const k of parts.slice(0, -1)) {
    if (o[k] == null || typeof o[k] !== 'object') o[k] = {};
    o = o[k];
  }
  o[parts[parts.length - 1]] = v;
}
function fieldId(p) { return `f${p.replace(/\//g, '-')}`; }

async function newCasePage(signal) {
  document.title = 'New case · mantafsi';
  const { presets } = await api.get('/presets', { signal });
  let doc = null;
  const presetSel = el('select', { id: 'preset' }, ...presets.map((p) => el('option', { value: p.name }, p.name)));
  const presetDesc = el('p', { class: 'hint', id: 'preset-desc' });
  const nameInput = el('input', { id: 'case-name', type: 'text', required: true });
  const modeForm = el('input', { type: 'radio', name: 'mode', id: 'mode-form', value: 'form', checked: true });
  const modeJson = el('input', { type: 'radio', name: 'mode', id: 'mode-json', value: 'json' });
  const grid = el('div', { class: 'fields' });
  for (const f of FIELDS) {
    const id = fieldId(f.pointer);
    const input = f.options
      ? el('select', { id, 'data-pointer': f.pointer }, ...f.options.map(([v, t]) => el('option', { value: v }, t)))
      : el('input', { id, type: 'number', step: f.integer ? '1' : 'any', 'data-pointer': f.pointer, inputmode: 'decimal' });
    grid.append(el('div', { class: 'field', 'data-field': f.pointer },
      el('label', { for: id }, f.label, f.unit ? el('span', { class: 'unit' }, ` (${f.unit})`) : ''),
      input,
      el('p', { class: 'field-error', id: `${id}-error`, role: 'alert' })));
  }
  const cycles = el('p', { class: 'hint', id: 'cycles' });
  const formBox = el('fieldset', { id: 'form-box' }, el('legend', {}, 'Main parameters'), grid, cycles);
  const jsonArea = el('textarea', { id: 'case-json', rows: 24, spellcheck: 'false', 'aria-describedby': 'json-errors' });
  const jsonBox = el('div', { id: 'json-box', hidden: true },
    el('label', { for: 'case-json' }, 'Case document (JSON)'), jsonArea,
    el('ul', { class: 'errors', id: 'json-errors' }));
  const estimate = el('p', { id: 'estimate', class: 'hint', role: 'status' });
  const preview = planformPreview();
  // Files the case names (/geometry/surfaceMesh/file, /geometry/airfoils/N/file): picked here
  // and sent beside the case as multipart/form-data.
  const picked = new Map();
  const filesBox = el('fieldset', { id: 'case-files', hidden: true },
    el('legend', {}, 'Files the case names'),
    el('p', { class: 'hint' }, 'Sent with the case; each replaces its file field (its errors point there).'));
  const otherErrors = el('ul', { class: 'errors', id: 'other-errors', role: 'alert' });
  const submit = el('button', { type: 'submit', id: 'submit' }, 'Submit');
  const check = el('button', { type: 'button', id: 'check', class: 'secondary' }, 'Check and estimate');
  const sweepPointer = el('select', { id: 'sweep-pointer' }, ...FIELDS.map((f) => el('option', { value: f.pointer }, f.label)));
  const sweepValues = el('input', { id: 'sweep-values', type: 'text', placeholder: '0.25, 0.5, 0.75' });
  const sweepFree = el('input', { id: 'sweep-free', type: 'checkbox' });
  const sweepBtn = el('button', { type: 'button', id: 'submit-sweep', class: 'secondary' }, 'Submit sweep');
  const form = el('form', { class: 'card', id: 'case-form', novalidate: true },
    el('h1', {}, 'New case'),
    el('div', { class: 'field' }, el('label', { for: 'preset' }, 'Preset'), presetSel, presetDesc),
    el('div', { class: 'field' }, el('label', { for: 'case-name' }, 'Case name'), nameInput,
      el('p', { class: 'field-error', id: `${fieldId('/name')}-error`, role: 'alert' })),
    el('fieldset', { class: 'mode' }, el('legend', {}, 'Edit as'),
      modeForm, el('label', { for: 'mode-form' }, 'form'), modeJson, el('label', { for: 'mode-json' }, 'full JSON')),
    formBox, jsonBox, filesBox, otherErrors, estimate, preview.element,
    el('div', { class: 'actions' }, check, submit),
    el('details', { id: 'sweep-box' }, el('summary', {}, 'Sweep one parameter'),
      el('div', { class: 'fields' },
        el('div', { class: 'field' }, el('label', { for: 'sweep-pointer' }, 'Parameter'), sweepPointer),
        el('div', { class: 'field' }, el('label', { for: 'sweep-values' }, 'Values (comma separated)'), sweepValues),
        el('div', { class: 'field check' }, sweepFree, el('label', { for: 'sweep-free' }, 'Run both fixed and free body'))),
      sweepBtn));
  nameInput.dataset.pointer = '/name';
  nameInput.id = 'case-name';
  view.append(form);

  function fillForm() {
    nameInput.value = doc.name || '';
    for (const f of FIELDS) {
      const input = document.getElementById(fieldId(f.pointer));
      const v = getAt(doc, f.pointer);
      input.value = v === undefined ? (f.options ? f.options[0][0] : '') : String(v);
      if (!f.options) input.placeholder = v === undefined ? 'default' : '';
    }
    updateCycles();
  }
  function updateCycles() {
    const T = Number(document.getElementById(fieldId('/numerics/endTime')).value);
    const f = Number(document.getElementById(fieldId('/motion/frequency')).value);
    cycles.textContent = T > 0 && f > 0 ? `Duration = ${fmtNum(T * f, 3)} flapping cycles` : '';
  }
  function fromForm() {
    const d = structuredClone(doc);
    d.name = nameInput.value;
    for (const f of FIELDS) {
      const input = document.getElementById(fieldId(f.pointer));
      let v = input.value;
      // A field the document leaves to its default (e.g. N_y of a section table, whose regions
      // give the strips) stays out of the case while it is left empty.
      if (v.trim() === '' && getAt(doc, f.pointer) === undefined) continue;
      if (!f.options) v = v.trim() === '' ? v : Number(v);
      setAt(d, f.pointer, v);
    }
    return d;
  }
  function current() {
    if (modeJson.checked) {
      try { return JSON.parse(jsonArea.value); } catch (e) {
        throw Object.assign(new Error(`The JSON does not parse: ${e.message}`), { local: true });
      }
    }
    return fromForm();
  }
  function clearErrors() {
    for (const p of form.querySelectorAll('.field-error')) p.textContent = '';
    for (const i of form.querySelectorAll('[aria-invalid]')) i.removeAttribute('aria-invalid');
    clear(otherErrors);
    clear(jsonBox.querySelector('#json-errors'));
  }
  function showErrors(errors) {
    clearErrors();
    for (const err of errors) {
      const input = !modeJson.checked && [...form.querySelectorAll('[data-pointer]')]
        .find((i) => i.dataset.pointer === err.pointer);
      if (input) {
        input.setAttribute('aria-invalid', 'true');
        input.setAttribute('aria-describedby', `${input.id}-error`);
        const p = document.getElementById(`${input.id}-error`);
        p.textContent = p.textContent ? `${p.textContent} ${err.message}` : err.message;
      } else {
        const list = modeJson.checked ? jsonBox.querySelector('#json-errors') : otherErrors;
        list.append(el('li', {}, el('code', {}, err.pointer || '/'), ' ', err.message));
      }
    }
  }
  function showEstimate(e) {
    if (!e) { estimate.textContent = ''; return; }
    estimate.textContent = `Estimated cost: ${fmtNum(e.coreSeconds, 3)} core-seconds (${fmtNum(e.coreHours, 3)} core-hours), ` +
      `${e.steps} steps, ${e.panels} panels, ${fmtNum(e.memoryBytes / 2 ** 20, 3)} MiB memory`;
  }
  function namedFiles(d) {
    const g = (d && d.geometry) || {};
    const names = [];
    if (g.surfaceMesh && typeof g.surfaceMesh.file === 'string') names.push(g.surfaceMesh.file);
    for (const a of Array.isArray(g.airfoils) ? g.airfoils : []) if (a && typeof a.file === 'string') names.push(a.file);
    return [...new Set(names)];
  }
  // One file input per name the case gives; a picked file stays while its name is named.
  function showFiles(names) {
    const shown = [...filesBox.querySelectorAll('input[type=file]')].map((i) => i.dataset.file);
    if (shown.join('\n') === names.join('\n')) return;
    for (const n of [...picked.keys()]) if (!names.includes(n)) picked.delete(n);
    for (const f of filesBox.querySelectorAll('.field')) f.remove();
    names.forEach((name, i) => {
      const id = `case-file-${i}`;
      const input = el('input', { type: 'file', id, 'data-file': name });
      const hint = el('p', { class: 'hint' }, picked.has(name) ? `sending ${picked.get(name).name}` : 'no file picked yet');
      input.addEventListener('change', () => {
        if (input.files[0]) picked.set(name, input.files[0]); else picked.delete(name);
        hint.textContent = picked.has(name) ? `sending ${picked.get(name).name}` : 'no file picked yet';
        validate().catch(showError);
      });
      filesBox.append(el('div', { class: 'field' }, el('label', { for: id }, name), input, hint));
    });
    filesBox.hidden = names.length === 0;
  }
  // The body of a request for case d: JSON, or a form with the files it names.
  function caseBody(d) {
    const names = namedFiles(d);
    showFiles(names);
    return names.length ? api.caseForm(d, [...picked].filter(([n]) => names.includes(n))) : d;
  }
  // Answers of overlapping checks may arrive out of order: only the latest one is shown.
  let checks = 0;
  async function validate() {
    const check = ++checks;
    let d;
    try { d = current(); } catch (e) { clearErrors(); otherErrors.append(el('li', {}, e.message)); preview.stale(); return null; }
    const res = await api.post('/validation', caseBody(d), { signal });
    if (check !== checks) return res.valid ? d : null;
    showEstimate(res.estimate);
    if (!res.valid) { showErrors(res.errors || []); preview.stale(); return null; }
    clearErrors();
    refreshPreview(d, check).catch(showError);
    return d;
  }
  async function refreshPreview(d, check) {
    const p = await api.post('/preview', caseBody(d), { signal });
    if (check === checks) preview.show(p);
  }
  async function loadPreset(name) {
    doc = await api.get(`/presets/${encodeURIComponent(name)}`, { signal });
    presetDesc.textContent = doc.description || '';
    jsonArea.value = JSON.stringify(doc, null, 2);
    fillForm();
    clearErrors();
    validate().catch(showError);
  }
  function switchMode() {
    if (modeJson.checked) {
      jsonArea.value = JSON.stringify(fromForm(), null, 2);
    } else {
      try { doc = JSON.parse(jsonArea.value); fillForm(); } catch (e) {
        modeJson.checked = true;
        otherErrors.append(el('li', {}, `The JSON does not parse: ${e.message}`));
        return;
      }
    }
    formBox.hidden = modeJson.checked;
    jsonBox.hidden = !modeJson.checked;
  }
  let timer = 0;
  const validateSoon = () => {
    clearTimeout(timer);
    timer = setTimeout(() => validate().catch(showError), 600);
  };
  grid.addEventListener('input', () => {
    updateCycles();
    validateSoon();
  });
  jsonArea.addEventListener('input', validateSoon);
  modeForm.addEventListener('change', switchMode);
  modeJson.addEventListener('change', switchMode);
  presetSel.addEventListener('change', () => loadPreset(presetSel.value).catch(showError));
  check.addEventListener('click', () => validate().catch(showError));
  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    submit.disabled = true;
    try {
      const d = await validate();
      if (!d) return;
      const job = await api.post('/jobs', caseBody(d), { extraHeaders: { 'Idempotency-Key': api.newKey() } });
      location.hash = `#/job/${job.jobID}`;
    } catch (e) {
      if (e.status === 422 && e.problem.errors) showErrors(e.problem.errors); else showError(e);
    } finally {
      submit.disabled = false;
    }
  });
  sweepBtn.addEventListener('click', async () => {
    sweepBtn.disabled = true;
    try {
      const d = await validate();
      if (!d) return;
      const f = FIELDS.find((x) => x.pointer === sweepPointer.value);
      const values = sweepValues.value.split(',').map((s) => s.trim()).filter(Boolean)
        .map((s) => (f.options ? s : Number(s)));
      if (!values.length) { otherErrors.append(el('li', {}, 'Give at least one value for the sweep.')); return; }
      const vary = { [f.pointer]: values };
      if (sweepFree.checked && f.pointer !== '/structure/bodyFreedom') vary['/structure/bodyFreedom'] = ['fixed', 'free-z'];
      const sweep = await api.post('/sweeps', { base: d, vary, maxParallel: 2 },
        { extraHeaders: { 'Idempotency-Key': api.newKey() } });
      location.hash = `#/sweep/${sweep.sweepID}`;
    } catch (e) {
      if (e.status === 422 && e.problem.errors) showErrors(e.problem.errors); else showError(e);
    } finally {
      sweepBtn.disabled = false;
    }
  });
  const initial = presets.find((p) => p.name === 'smoke') ? 'smoke' : presets[0].name;
  presetSel.value = initial;
  await loadPreset(initial);
}

// ---------------------------------------------------------------------------------------------
// Job result

async function jobPage(signal, id) {
  document.title = `Job ${id.slice(0, 8)} · mantafsi`;
  const head = el('div', { class: 'row' }, el('h1', {}, `Job ${id.slice(0, 8)}`));
  const details = el('div');
  // One Cancel button for the page's life: were it rebuilt on every progress event, a press and
  // its release could land on different buttons and the browser would drop the click.
  const cancel = el('button', { type: 'button', class: 'danger small', id: 'cancel', hidden: true }, 'Cancel');
  const statusBox = el('section', { class: 'card', id: 'job-status', 'aria-label': 'Status' }, details, cancel);
  const results = el('div', { id: 'results' });
  view.append(head, statusBox, results);
  let shownFinal = false;
  cancel.addEventListener('click', async () => {
    cancel.disabled = true;
    try { renderStatus(await api.del(`/jobs/${id}`)); } catch (e) { cancel.disabled = false; showError(e); }
  });

  function renderStatus(job) {
    clear(details);
    const dl = el('dl', { class: 'kv' },
      el('dt', {}, 'Status'), el('dd', {}, statusBadge(job.status), job.incomplete ? ' (incomplete)' : ''),
      el('dt', {}, 'Message'), el('dd', {}, job.message || ''),
      el('dt', {}, 'Created'), el('dd', {}, fmtTime(job.created)));
    if (job.status === 'accepted' && job.queuePosition !== undefined) dl.append(el('dt', {}, 'Queue position'), el('dd', {}, String(job.queuePosition + 1)));
    if (job.started) {
      dl.append(el('dt', {}, 'Duration'),
        el('dd', {}, fmtDuration((Date.parse(job.finished || job.updated) - Date.parse(job.started)) / 1000)));
    }
    if (job.sweepID) dl.append(el('dt', {}, 'Sweep'), el('dd', {}, el('a', { href: `#/sweep/${job.sweepID}` }, job.sweepID.slice(0, 8))));
    details.append(progressBar(job.progress, 'Job progress', 'job-progress'), dl);
    if (job.failure) {
      details.append(el('div', { class: 'error', id: 'failure', role: 'alert' },
        el('strong', {}, `Failed: ${job.failure.kind || 'error'}`), ' ', job.failure.message || '',
        job.failure.step !== undefined ? ` (at step ${job.failure.step})` : ''));
    }
    cancel.hidden = FINAL.includes(job.status);
    if (FINAL.includes(job.status) && !shownFinal) {
      shownFinal = true;
      showResults(signal, id, results).catch((e) => {
        if (e.status === 404) results.append(el('p', { class: 'hint' }, 'This job has no results.'));
        else showError(e);
      });
    }
  }

  const job = await api.get(`/jobs/${id}`, { signal });
  if (job.caseName) {
    head.firstChild.textContent = `${job.caseName} · job ${id.slice(0, 8)}`;
    document.title = `${job.caseName} · job ${id.slice(0, 8)} · mantafsi`;
  }
  renderStatus(job);
  if (!FINAL.includes(job.status)) await api.followEvents(id, renderStatus, signal);
}

const SUMMARY_ROWS = [
  ['thrustCoefficient', 'Thrust coefficient C_T', 4],
  ['efficiency', 'Propulsive efficiency η', 4],
  ['heaveAmplitude', 'Heave amplitude (m)', 4],
  ['steps', 'Time steps', 0],
  ['fsi.iterationsTotal', 'FSI iterations (total)', 0],
  ['fsi.iterationsMean', 'FSI iterations per step (mean)', 3],
  ['fsi.iterationsMax', 'FSI iterations per step (max)', 0],
  ['fsi.unconvergedSteps', 'Unconverged steps', 0],
  ['cavitation.stepsBelowVapour', 'Steps with suction below the vapour pressure', 0],
  ['cavitation.lastCycleThrustShare', 'Share of thrust from those panels (last cycle)', 3],
  ['cavitation.lowestAbsolutePressure', 'Lowest absolute pressure (Pa)', 0],
  ['wallTime.total', 'Wall time (s)', 3],
  ['particlesAtEnd', 'Wake particles at the end', 0],
];

async function showResults(signal, id, box) {
  const res = await api.get(`/jobs/${id}/results`, { signal });
  const s = (res.summary && res.summary.value) || {};
  if (!(res.artifacts || []).length && !Object.keys(s).length) {
    box.append(el('p', { class: 'hint', id: 'no-results' }, 'The run stopped before it wrote any results.'));
    return;
  }
  const pick = (k) => k.split('.').reduce((o, p) => (o == null ? undefined : o[p]), s);
  const summary = el('section', { class: 'card', id: 'summary', 'aria-labelledby': 'summary-title' },
    el('h2', { id: 'summary-title' }, `Summary${s.caseName ? ` · ${s.caseName}` : ''}`),
    el('dl', { class: 'kv' }, ...SUMMARY_ROWS.flatMap(([k, label, d]) => [
      el('dt', {}, label), el('dd', { 'data-key': k }, fmtNum(pick(k), d))])));
  if (typeof s.tipRootAmplitudeRatio === 'number') {
    summary.querySelector('dl.kv').append(
      el('dt', {}, 'Tip/root amplitude ratio'), el('dd', { 'data-key': 'tipRootAmplitudeRatio' }, fmtNum(s.tipRootAmplitudeRatio, 3)),
      el('dt', {}, 'Tip phase lag (°)'), el('dd', { 'data-key': 'tipPhaseLagDeg' }, fmtNum(s.tipPhaseLagDeg, 1)));
  }
  const per = s.periodicity;
  if (per && typeof per === 'object') {
    const pct = (v) => (typeof v === 'number' ? `${fmtNum(100 * v, 2)} %` : 'n/a');
    summary.append(el('p', { id: 'periodicity', class: per.reached ? 'hint' : 'warning' }, per.reached
      ? `Periodic after ${per.cycles} cycles: C_T changed ${pct(per.thrustChange)}, input power ${pct(per.powerChange)} from the cycle before (tolerance ${pct(per.tolerance)}).`
      : `Not periodic after ${per.cycles} cycles (at most ${per.maxCycles}): C_T changed ${pct(per.thrustChange)}, input power ${pct(per.powerChange)} from the cycle before (tolerance ${pct(per.tolerance)}).`));
  }
  const warnings = Array.isArray(s.fsi?.warnings) ? s.fsi.warnings : [];
  if (warnings.length) {
    summary.append(el('details', { id: 'fsi-warnings', class: 'warning' },
      el('summary', {}, `${warnings.length} ${warnings.length === 1 ? 'step' : 'steps'} accepted with the coupling unconverged`),
      el('ul', {}, ...warnings.map((w) => el('li', {}, `step ${w.step} (t = ${fmtNum(w.time, 4)} s): ${w.message}`)))));
  }
  const cyc = s.lastCycle || s.allCycles;
  if (cyc && typeof cyc === 'object') {
    summary.append(el('h3', {}, s.lastCycle ? 'Last cycle' : 'All cycles'),
      el('dl', { class: 'kv' }, ...Object.entries(cyc).filter(([, v]) => typeof v === 'number')
        .flatMap(([k, v]) => [el('dt', {}, k), el('dd', {}, fmtNum(v, 4))])));
  }
  for (const [key, title] of [['tracked', 'Tracked points'], ['ribPitch', 'Rib pitch']]) {
    const rows = Array.isArray(s[key]) ? s[key] : [];
    if (!rows.length) continue;
    const cols = [...new Set(rows.flatMap((r) => Object.keys(r)))];
    summary.append(el('h3', {}, `${title}: amplitudes and phases`), el('div', { class: 'scroll' },
      el('table', { id: `summary-${key}` }, el('thead', {}, el('tr', {}, ...cols.map((c) => el('th', { scope: 'col' }, c)))),
        el('tbody', {}, ...rows.map((r) => el('tr', {}, ...cols.map((c) => el('td', { class: typeof r[c] === 'number' ? 'num' : '' },
          typeof r[c] === 'number' ? fmtNum(r[c], 4) : String(r[c] ?? '')))))))));
  }
  box.append(summary);

  const artifacts = res.artifacts || [];
  const ts = artifacts.find((a) => a.name === 'timeseries.json');
  if (ts) {
    const plots = el('section', { class: 'card', id: 'plots', 'aria-labelledby': 'plots-title' }, el('h2', { id: 'plots-title' }, 'Time series'));
    const grid = el('div', { class: 'plots' });
    plots.append(grid);
    box.append(plots);
    const data = await api.get(ts.href, { signal });
    const t = data.t || [];
    const u = data.units || {};
    // Quantity names and units as the validation report (docs/validation.md) labels its axes.
    const groups = [
      ['ct', 'Thrust coefficient C_T(t)', { C_T: data.CT }, 'C_T(t)', u.CT],
      ['fz', 'Vertical force F_z', { F_z: data.Fz }, 'F_z', u.Fz],
      ['heave', 'Body heave z', { z: data.bodyZ }, 'body heave z', u.bodyZ],
      ['tracked', 'Tracked point heave', data.tracked || {}, 'heave', u.tracked],
      ['ribpitch', 'Rib pitch angles', data.ribPitch || {}, 'pitch', u.ribPitch],
      ['fsi', 'FSI iterations per step', { iterations: data.fsiIterations }, 'iterations', '1'],
    ];
    for (const [key, title, series, quantity, unit] of groups) {
      const named = Object.entries(series).filter(([, v]) => Array.isArray(v));
      if (!named.length) continue;
      const yLabel = axisLabel(quantity, unit);
      const fig = el('figure', { class: 'plot', id: `plot-${key}`, 'data-series': String(named.length) },
        el('figcaption', {}, title));
      grid.append(fig);
      lineChart(fig, { x: t, xLabel: axisLabel('t', u.t || 's'), yLabel, series: named, title, signal });
    }
  }

  const images = artifacts.filter((a) => a.role === 'image' || a.role === 'render' || a.type === 'image/png');
  const renders = await api.get(`/jobs/${id}/renders`, { signal }).catch(() => ({ snapshots: [] }));
  if (images.length || (renders.snapshots || []).length) {
    const gallery = el('section', { class: 'card', id: 'gallery', 'aria-labelledby': 'gallery-title' },
      el('h2', { id: 'gallery-title' }, 'Snapshots'));
    const grid = el('div', { class: 'gallery' });
    gallery.append(grid);
    box.append(gallery);
    for (const group of imageGroups(images)) {
      grid.append(group.frames.length > 1 ? animationFigure(group.name, group.frames) : shotFigure(group.frames[0].name, group.frames[0].href));
    }
    if ((renders.snapshots || []).length) gallery.append(renderForm(id, renders.snapshots, grid));
  }

  const files = el('section', { class: 'card', id: 'artifacts', 'aria-labelledby': 'artifacts-title' },
    el('h2', { id: 'artifacts-title' }, 'Files'),
    el('ul', { class: 'files' }, ...artifacts.map((a) => {
      const link = el('a', { href: a.href, download: a.name }, a.name);
      link.addEventListener('click', (ev) => { ev.preventDefault(); downloadArtifact(a.href, a.name).catch(showError); });
      return el('li', {}, link, el('span', { class: 'hint' }, ` ${a.type}, ${fmtBytes(a.size)}`));
    })));
  box.append(files);
}

// "quantity [unit]", with "-" for a dimensionless one (the report's convention).
function axisLabel(quantity, unit) {
  return `${quantity} [${!unit || unit === '1' ? '-' : unit}]`;
}

// The pictures of a run grouped by the case's image name: image-NAME-tT.png at each snapshot
// time T becomes one group with its frames in time order; other pictures stay on their own.
function imageGroups(images) {
  const groups = new Map();
  for (const a of images) {
    const m = /^image-(.+)-t(\d+(?:\.\d+)?)\.png$/.exec(a.name);
    const key = m && a.role === 'image' ? m[1] : `\u0000${a.name}`;
    if (!groups.has(key)) groups.set(key, { name: m ? m[1] : a.name, frames: [] });
    groups.get(key).frames.push({ ...a, time: m ? Number(m[2]) : null });
  }
  for (const g of groups.values()) g.frames.sort((p, q) => (p.time ?? 0) - (q.time ?? 0));
  return [...groups.values()];
}

// The snapshots of one picture as an animation: a frame slider (keyboard and pointer) and a
// play button that steps through the frames; each frame is fetched once, when first shown.
function animationFigure(name, frames) {
  const canvas = el('canvas', { role: 'img', 'data-name': name, 'data-frames': String(frames.length), width: 0, height: 0 });
  const slider = el('input', { type: 'range', min: '0', max: String(frames.length - 1), step: '1', value: String(frames.length - 1),
    class: 'frame-slider', 'aria-label': `${name}: snapshot` });
  const play = el('button', { type: 'button', class: 'small', 'aria-pressed': 'false' }, 'Play');
  const caption = el('figcaption', { 'aria-live': 'polite' });
  const fig = el('figure', { class: 'shot animation', 'data-animation': name }, canvas, el('div', { class: 'row' }, play, slider), caption);
  const bitmaps = new Map();
  let shown = -1;
  let timer = null;
  const show = async (i) => {
    const f = frames[i];
    caption.textContent = `${name}, t = ${fmtNum(f.time, 4)} s (snapshot ${i + 1} of ${frames.length})`;
    canvas.setAttribute('aria-label', caption.textContent);
    if (!bitmaps.has(i)) bitmaps.set(i, api.blob(f.href).then((b) => createImageBitmap(b)));
    try {
      const bmp = await bitmaps.get(i);
      if (Number(slider.value) !== i) return;  // a later frame was asked for meanwhile
      canvas.width = bmp.width;
      canvas.height = bmp.height;
      canvas.getContext('2d').drawImage(bmp, 0, 0);
      shown = i;
      canvas.dataset.frame = String(i);
      canvas.dataset.loaded = 'true';
    } catch (e) {
      caption.textContent = `${f.name}: ${e.message}`;
    }
  };
  slider.addEventListener('input', () => show(Number(slider.value)));
  const stop = () => { clearInterval(timer); timer = null; play.textContent = 'Play'; play.setAttribute('aria-pressed', 'false'); };
  play.addEventListener('click', () => {
    if (timer) { stop(); return; }
    play.textContent = 'Pause';
    play.setAttribute('aria-pressed', 'true');
    timer = setInterval(() => {
      if (!fig.isConnected) { stop(); return; }
      if (shown !== Number(slider.value)) return;  // wait for the frame being fetched
      slider.value = String((Number(slider.value) + 1) % frames.length);
      show(Number(slider.value));
    }, 700);
  });
  show(frames.length - 1);
  return fig;
}

// A picture from the job's results. The server's CSP (default-src 'self') refuses blob: images,
// and <img> cannot send the bearer token: the picture is fetched with the token and drawn onto
// a canvas.
function shotFigure(name, href, caption = name) {
  const canvas = el('canvas', { role: 'img', 'aria-label': caption, 'data-name': name, width: 0, height: 0 });
  const fig = el('figure', { class: 'shot' }, canvas, el('figcaption', {}, caption));
  api.blob(href).then((b) => createImageBitmap(b)).then((bmp) => {
    canvas.width = bmp.width;
    canvas.height = bmp.height;
    canvas.getContext('2d').drawImage(bmp, 0, 0);
    canvas.dataset.loaded = 'true';
  }).catch((e) => { canvas.replaceWith(el('p', { class: 'error' }, `${name}: ${e.message}`)); });
  return fig;
}

const RENDER_LAYERS = [['surface', 'Body surface'], ['particles', 'Wake particles'], ['q', 'Q-criterion isosurface'], ['slice', 'Vorticity slice']];

// The on-demand render form: POST /jobs/{id}/renders, then follow the render until its picture
// is made; a picture already made with the same parameters comes back at once.
function renderForm(id, snapshots, grid) {
  const form = el('form', { id: 'render-form', class: 'render-form', novalidate: true, 'aria-labelledby': 'render-title' },
    el('h3', { id: 'render-title' }, 'Render a snapshot'));
  const errorFor = {};
  const field = (pointer, label, input) => {
    input.id = `render-${pointer.slice(1)}`;
    input.dataset.pointer = pointer;
    errorFor[pointer] = el('p', { class: 'field-error', id: `${input.id}-error`, role: 'alert' });
    input.setAttribute('aria-describedby', errorFor[pointer].id);
    return el('div', { class: 'field' }, el('label', { for: input.id }, label), input, errorFor[pointer]);
  };
  const time = el('select', {}, ...snapshots.map((s) => el('option', { value: String(s.time) }, `t = ${fmtNum(s.time, 4)} s`)));
  time.value = String(snapshots[snapshots.length - 1].time);
  const viewSel = el('select', {}, ...['iso', 'side', 'top', 'back'].map((v) => el('option', { value: v }, v)));
  // Empty: the server's renderer takes the level from the sampled field (and says which).
  const q = el('input', { type: 'number', step: 'any', min: '0', value: '', placeholder: 'auto' });
  const width = el('input', { type: 'number', step: '1', min: '64', max: '2048', value: '1024' });
  const height = el('input', { type: 'number', step: '1', min: '64', max: '2048', value: '768' });
  const layerBoxes = RENDER_LAYERS.map(([name, label]) => {
    const box = el('input', { type: 'checkbox', id: `render-layer-${name}`, value: name, checked: name === 'surface' || name === 'particles' });
    return el('label', { for: box.id }, box, ` ${label}`);
  });
  errorFor['/layers'] = el('p', { class: 'field-error', id: 'render-layers-error', role: 'alert' });
  const layers = el('fieldset', { class: 'mode', id: 'render-layers', 'aria-describedby': 'render-layers-error' },
    el('legend', {}, 'Layers'), ...layerBoxes, errorFor['/layers']);
  const otherErrors = el('ul', { class: 'errors', id: 'render-errors', role: 'alert' });
  const state = el('p', { class: 'hint', id: 'render-state', role: 'status' });
  const submit = el('button', { type: 'submit', id: 'render-submit' }, 'Render');
  form.append(el('div', { class: 'fields' },
    field('/time', 'Snapshot', time), field('/view', 'View', viewSel), field('/q', 'Q isovalue (1/s²)', q),
    field('/width', 'Width (px)', width), field('/height', 'Height (px)', height)),
  layers, otherErrors, el('div', { class: 'row' }, submit, state));

  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    for (const p of Object.values(errorFor)) p.textContent = '';
    for (const i of form.querySelectorAll('[aria-invalid]')) i.removeAttribute('aria-invalid');
    clear(otherErrors);
    // Bounds the browser can check are checked here (the server checks everything again), so an
    // out-of-range size never becomes a failed request.
    let local = false;
    for (const input of [q, width, height]) {
      if (input.checkValidity() && (input.value.trim() !== '' || input === q)) continue;
      const range = input.max ? `a whole number from ${input.min} to ${input.max}` : `a number above ${input.min}`;
      errorFor[input.dataset.pointer].textContent = `found "${input.value}"; expected ${range}`;
      input.setAttribute('aria-invalid', 'true');
      local = true;
    }
    if (local) return;
    const body = {
      time: Number(time.value), view: viewSel.value, width: Number(width.value), height: Number(height.value),
      layers: layerBoxes.map((l) => l.querySelector('input')).filter((b) => b.checked).map((b) => b.value),
    };
    if (q.value.trim() !== '') body.q = Number(q.value);
    submit.disabled = true;
    state.textContent = 'Queued…';
    try {
      let doc = await api.post(`/jobs/${id}/renders`, body);
      const self = (doc.links || []).find((l) => l.rel === 'self').href;
      while (doc.status === 'accepted' || doc.status === 'running') {
        state.textContent = doc.status === 'running' ? 'Rendering…' : 'Queued…';
        await new Promise((r) => setTimeout(r, 400));
        doc = await api.get(self);
      }
      if (doc.status !== 'successful') {
        state.textContent = '';
        otherErrors.append(el('li', {}, `The render failed: ${doc.message}`));
        return;
      }
      const image = doc.links.find((l) => l.rel === 'image');
      const p = doc.parameters;
      const caption = `${p.layers.join(' + ')}, ${p.view}, t = ${fmtNum(p.time, 4)} s${p.layers.includes('q') ? `, Q = ${p.q === null ? 'auto' : fmtNum(p.q, 3)}` : ''}`;
      const old = grid.querySelector(`canvas[data-name="${doc.artifact}"]`);
      const fig = shotFigure(doc.artifact, image.href, caption);
      fig.dataset.render = doc.renderID;
      if (old) old.closest('figure').replaceWith(fig); else grid.prepend(fig);
      state.textContent = `Done: ${caption}`;
    } catch (e) {
      state.textContent = '';
      if (e.status === 422 && e.problem && e.problem.errors) {
        for (const err of e.problem.errors) {
          const top = `/${(err.pointer || '').split('/')[1] || ''}`;
          const target = errorFor[top];
          if (target) {
            target.textContent = err.message;
            const input = form.querySelector(`[data-pointer="${top}"]`);
            if (input) input.setAttribute('aria-invalid', 'true');
          } else {
            otherErrors.append(el('li', {}, err.pointer ? `${err.pointer}: ${err.message}` : err.message));
          }
        }
      } else {
        otherErrors.append(el('li', {}, e.message));
      }
    } finally {
      submit.disabled = false;
    }
  });
  return form;
}

function fmtBytes(n) {
  if (n < 1024) return `${n} B`;
  if (n < 2 ** 20) return `${fmtNum(n / 1024, 3)} KiB`;
  return `${fmtNum(n / 2 ** 20, 3)} MiB`;
}

// ---------------------------------------------------------------------------------------------
// Sweep

async function sweepPage(signal, id) {
  document.title = `Sweep ${id.slice(0, 8)} · mantafsi`;
  const head = el('div', { class: 'row' }, el('h1', {}, `Sweep ${id.slice(0, 8)}`));
  const csv = el('a', { class: 'button', href: `/sweeps/${id}/results.csv`, id: 'csv' }, 'Download CSV');
  csv.addEventListener('click', (ev) => { ev.preventDefault(); downloadArtifact(`/sweeps/${id}/results.csv`, `sweep-${id.slice(0, 8)}.csv`).catch(showError); });
  const cancel = el('button', { type: 'button', class: 'danger', id: 'cancel-sweep' }, 'Cancel unfinished');
  head.append(csv, cancel);
  const info = el('p', { class: 'hint', id: 'sweep-info', role: 'status' });
  const tableBox = el('div', { class: 'scroll' });
  const plots = el('div', { class: 'plots', id: 'sweep-plots' });
  view.append(head, info, el('section', { class: 'card' }, el('h2', {}, 'Cases'), tableBox),
    el('section', { class: 'card' }, el('h2', {}, 'C_T and η against the varied parameter'), plots));
  cancel.addEventListener('click', async () => {
    cancel.disabled = true;
    try { render(await api.del(`/sweeps/${id}`)); } catch (e) { showError(e); }
  });
  let lastKey = '';

  function render(doc) {
    const pointers = Object.keys(doc.vary || {});
    const c = doc.counts || {};
    info.textContent = `${doc.total} cases: ${c.successful || 0} successful, ${c.running || 0} running, ` +
      `${c.accepted || 0} queued, ${c.failed || 0} failed, ${c.dismissed || 0} dismissed · ${doc.status}`;
    cancel.hidden = doc.status === 'finished';
    const metric = (row, k) => (row.summary ? row.summary[k] : undefined);
    clear(tableBox);
    tableBox.append(el('table', { id: 'sweep-table' },
      el('thead', {}, el('tr', {}, ...['#', ...pointers, 'Status', 'Progress', 'C_T', 'η', 'Job']
        .map((h) => el('th', { scope: 'col' }, h)))),
      el('tbody', {}, ...doc.jobs.map((row) => el('tr', {},
        el('td', { class: 'num' }, String(row.index)),
        ...pointers.map((p) => el('td', {}, String(row.values[p]))),
        el('td', {}, statusBadge(row.status)),
        el('td', {}, progressBar(row.progress, `Progress of case ${row.index}`)),
        el('td', { class: 'num' }, fmtNum(metric(row, 'thrustCoefficient'), 4)),
        el('td', { class: 'num' }, fmtNum(metric(row, 'efficiency'), 4)),
        el('td', {}, el('a', { href: `#/job/${row.jobID}` }, row.jobID.slice(0, 8))))))));
    const key = JSON.stringify(doc.jobs.map((r) => [r.status, r.summary && r.summary.thrustCoefficient]));
    if (key === lastKey) return;
    lastKey = key;
    clear(plots);
    const xp = pointers.find((p) => doc.jobs.every((r) => typeof r.values[p] === 'number')) || pointers[0];
    const gp = pointers.find((p) => p !== xp);
    const groups = new Map();
    for (const row of doc.jobs) {
      const g = gp ? String(row.values[gp]) : 'cases';
      if (!groups.has(g)) groups.set(g, []);
      groups.get(g).push(row);
    }
    const xs = [...new Set(doc.jobs.map((r) => r.values[xp]))].sort((a, b) => (typeof a === 'number' ? a - b : String(a).localeCompare(String(b))));
    const xnum = xs.map((v, i) => (typeof v === 'number' ? v : i));
    for (const [m, label] of [['thrustCoefficient', 'C_T'], ['efficiency', 'η']]) {
      const series = [...groups.entries()].map(([g, rows]) => [gp ? `${gp.split('/').pop()} = ${g}` : label,
        xs.map((x) => { const r = rows.find((row) => row.values[xp] === x); const v = r && metric(r, m); return typeof v === 'number' ? v : null; })]);
      const fig = el('figure', { class: 'plot', id: `sweep-plot-${m}`, 'data-series': String(series.length) },
        el('figcaption', {}, `${label} against ${xp}`));
      plots.append(fig);
      lineChart(fig, { x: xnum, xLabel: xp, yLabel: axisLabel(`${label}, last cycle`, '1'), series, title: label, points: true, signal });
      if (series.every(([, v]) => v.every((y) => y === null))) {
        fig.append(el('p', { class: 'hint' }, `No ${label} values yet: the summary has them once a case has run at least one full flapping cycle.`));
      }
    }
  }

  for (;;) {
    const doc = await api.get(`/sweeps/${id}`, { signal });
    render(doc);
    if (doc.status === 'finished') break;
    await new Promise((r) => setTimeout(r, 2000));
    if (signal.aborted) break;
  }
}

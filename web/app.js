// The imucal dashboard: devices, a device's runs, drift and flags, a run with its
// lab record, and uploads, each at an address of its own, over the /v1 API. Keys
// are kept for the browser session (sessionStorage): a reload or a link keeps
// them, closing the browser forgets them.
'use strict';

const state = { key: sessionStorage.getItem('imucal.key') || '',
                adminKey: sessionStorage.getItem('imucal.adminKey') || '' };
// Display units, the same on every page: accelerometer bias mg, scale factors
// ppm, misalignment mrad, gyroscope bias deg/h.
const MG = 1000 / 9.80665, PPM = 1e6, MRAD = 1000, DEG_H = 180 / Math.PI * 3600;

function setKey(name, value) {
  state[name] = value;
  if (value) sessionStorage.setItem(`imucal.${name}`, value);
  else sessionStorage.removeItem(`imucal.${name}`);
  showKeyState();
}

function showKeyState() {
  const s = document.getElementById('key-state');
  if (s) s.textContent = state.key ? 'key in use for this browser session' : 'no key';
}

const main = () => document.getElementById('main');

function h(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else if (v !== false && v !== null && v !== undefined) e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat(Infinity)) e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return e;
}

const link = (href, label) => h('a', { href }, label);
const alertBox = (message) => h('div', { class: 'alert', role: 'alert' }, message);

// The API's answer as JSON (or text), or an Error carrying the problem's detail.
async function api(path, options = {}) {
  const headers = Object.assign({}, options.headers || {});
  const key = options.key !== undefined ? options.key : state.key;
  if (key) headers.Authorization = `Bearer ${key}`;
  const response = await fetch(path, Object.assign({}, options, { headers }));
  const type = response.headers.get('Content-Type') || '';
  const body = type.includes('json') ? await response.json() : await response.text();
  if (!response.ok) {
    let detail = typeof body === 'object' && body.detail ? body.detail : String(body);
    if (response.status === 401) detail += ' (enter a key at the top of the page)';
    if (response.status === 403) detail += ' (this needs a key of a wider scope)';
    const e = new Error(`${response.status}: ${detail}`);
    e.status = response.status;
    throw e;
  }
  return body;
}

function show(...nodes) {
  main().replaceChildren(...nodes.flat(Infinity));
}

function date(rfc3339) {
  return rfc3339 ? rfc3339.replace('T', ' ').replace('Z', ' UTC') : '';
}

// --- Key -------------------------------------------------------------------------

// What a first visit without a key sees instead of a 401 error.
function keyView(message) {
  document.title = 'API key - imucal';
  const input = h('input', { id: 'key-page-input', type: 'password', autocomplete: 'off', size: 40,
                             placeholder: 'imk_…', required: true });
  show(h('h1', {}, 'An API key is needed'),
    h('p', {}, 'This imucal service shows its devices to holders of a key. Enter yours (a read key is ',
      'enough to look; releasing or rejecting a run asks for an admin key once). It is kept until ',
      'you close the browser.'),
    h('p', { id: 'key-source' }, 'A key comes from whoever runs this service: ',
      h('code', {}, 'imucald keys add --db DB --scope read'), ' (or ', h('code', {}, '--scope write'),
      ' to upload, ', h('code', {}, '--scope admin'), ' to release) prints a new one; after ',
      h('code', {}, 'make run'), ' an admin key is in ', h('code', {}, 'var/admin.key'), '.'),
    message ? h('p', { class: 'muted' }, message) : '',
    h('form', {
      id: 'key-page',
      onsubmit: (e) => {
        e.preventDefault();
        setKey('key', input.value.trim());
        route();
      },
    }, h('label', { for: 'key-page-input' }, 'API key '), input, ' ', h('button', { type: 'submit' }, 'Use this key')));
  input.focus();
}

// --- Devices -----------------------------------------------------------------

const STATUS_TEXT = {
  failed: 'failed: out of tolerance with what it applies now',
  overdue: 'overdue',
  uncalibrated: 'not yet released',
  current: 'current',
};

function dueText(d) {
  const status = STATUS_TEXT[d.calibration_status] || d.calibration_status;
  return d.due_at ? `${status}; due ${date(d.due_at).slice(0, 10)}` : status;
}

async function devicesView() {
  document.title = 'Devices - imucal';
  const started = performance.now();
  const filter = h('input', { id: 'filter', type: 'search', placeholder: 'part of a serial' });
  const body = h('tbody');
  const table = h('table', { id: 'devices' }, h('thead', {}, h('tr', {},
    ['Serial', 'Runs', 'Latest run', 'Recorded', 'Released', 'Calibration', 'Drift flags'].map((c) => h('th', { scope: 'col' }, c)))), body);
  const fleet = await api('/v1/fleet');
  const devices = fleet.devices;
  show(h('h1', {}, `Devices (${devices.length})`), h('label', { for: 'filter' }, 'Filter by serial '), filter, table);
  const render = () => {
    const f = filter.value.trim().toLowerCase();
    body.replaceChildren(...devices.filter((d) => d.serial.toLowerCase().includes(f)).map((d) => {
      const enc = encodeURIComponent(d.serial);
      const released = Object.keys(d.released_runs || {});
      return h('tr', {},
        h('td', {}, link(`/devices/${enc}`, d.serial)),
        h('td', { class: 'num' }, d.runs),
        h('td', {}, d.latest_run ? link(`/devices/${enc}/runs/${d.latest_run.run_id}`,
                                        `${d.latest_run.run_id} (${d.latest_run.kind})`) : 'none accepted'),
        h('td', {}, d.latest_run ? date(d.latest_run.recorded_at) : ''),
        h('td', {}, released.length ? released.join(', ') : 'no'),
        h('td', { class: d.calibration_status === 'failed' || d.calibration_status === 'overdue' ? 'flag' : '' }, dueText(d)),
        h('td', {}, d.flags ? h('a', { href: `/devices/${enc}/flags`, class: 'flag' }, `⚠ ${d.flags} flags`) : 'none'));
    }));
  };
  filter.addEventListener('input', render);
  render();
  window.imucalDevicesMs = performance.now() - started;  // read by the browser test
  if (!devices.length) main().append(h('p', {}, 'No device has a run yet: ', link('/upload', 'upload one'), '.'));
}

// --- Flags ---------------------------------------------------------------------

const FLAG_UNITS = {
  'accelerometer.bias': ['accelerometer bias', 'mg', MG],
  'accelerometer.scale_factor': ['accelerometer scale factor', 'ppm', PPM],
  'gyroscope.bias': ['gyroscope bias', 'deg/h', DEG_H],
  'gyroscope.scale_factor': ['gyroscope scale factor', 'ppm', PPM],
};

// Which parameters of which runs the drift flagged, and why.
async function flagsView(serial) {
  document.title = `Flags of ${serial} - imucal`;
  const enc = encodeURIComponent(serial);
  const drift = await api(`/v1/devices/${enc}/drift`);
  const flags = drift.flags || [];
  const rows = flags.map((f) => {
    const [name, unit, scale] = FLAG_UNITS[f.parameter] || [f.parameter, '(SI)', 1];
    return h('tr', {},
      h('td', {}, link(`/devices/${enc}/runs/${f.run_id}`, f.run_id)),
      h('td', {}, `${name} ${f.axis}`),
      h('td', { class: 'num' }, `${Charts.fmt(f.deviation * scale)} ${unit}`),
      h('td', { class: 'num' }, `${Charts.fmt(f.tolerance * scale)} ${unit}`),
      h('td', {}, `its ${f.axis} value is ${Charts.fmt(Math.abs(f.deviation * scale))} ${unit} from the median of the ` +
                  `device's other runs, more than the tolerance of ${Charts.fmt(f.tolerance * scale)} ${unit}`));
  });
  show(h('h1', {}, `Drift flags of `, link(`/devices/${enc}`, serial)),
    flags.length
      ? h('table', { id: 'flags' }, h('thead', {}, h('tr', {},
          ['Run', 'Parameter', 'Deviation', 'Tolerance', 'Why'].map((c) => h('th', { scope: 'col' }, c)))), h('tbody', {}, rows))
      : h('p', {}, drift.note || 'No run of this device is flagged.'));
}

// --- Device --------------------------------------------------------------------

function axesOf(runs, pick) {
  const out = { x: [], y: [], z: [] };
  for (const r of runs) {
    const v = pick(r);
    ['x', 'y', 'z'].forEach((a, i) => out[a].push(v && v[i] !== null && v[i] !== undefined ? v[i] : null));
  }
  return out;
}

function band(rep, meanKey, stdKey, scale) {
  if (!rep || !rep[meanKey] || !rep[stdKey]) return null;
  const b = {};
  ['x', 'y', 'z'].forEach((a, i) => {
    b[a] = [(rep[meanKey][i] - rep[stdKey][i]) * scale, (rep[meanKey][i] + rep[stdKey][i]) * scale];
  });
  return b;
}

async function adminAction(serial, runId, action) {
  const box = document.getElementById('action-result');
  if (!state.adminKey) {
    const input = h('input', { id: 'admin-key', type: 'password', autocomplete: 'off', 'aria-label': 'admin key' });
    const form = h('form', {
      onsubmit: (e) => {
        e.preventDefault();
        setKey('adminKey', input.value.trim());
        adminAction(serial, runId, action);
      },
    }, h('label', { for: 'admin-key' }, `${action} run ${runId} needs an admin key: `), input,
       h('button', { type: 'submit' }, `${action[0].toUpperCase()}${action.slice(1)}`));
    box.replaceChildren(form);
    input.focus();
    return;
  }
  let body = '';
  if (action === 'reject') {
    const reason = window.prompt(`Why is run ${runId} rejected?`);
    if (reason === null) return;
    body = JSON.stringify({ reason });
  }
  try {
    await api(`/v1/devices/${encodeURIComponent(serial)}/runs/${runId}/${action}`,
              { method: 'POST', key: state.adminKey, body, headers: { 'Content-Type': 'application/json' } });
    await deviceView(serial);
    document.getElementById('action-result').replaceChildren(
      h('div', { class: 'ok', role: 'status' }, `Run ${runId}: ${action === 'reject' ? 'rejected' : 'released'}.`));
  } catch (e) {
    if (e.status === 401 || e.status === 403) setKey('adminKey', '');
    box.replaceChildren(alertBox(e.message));
  }
}

// The device's biases against the temperature of each run, with the straight
// line across runs, and the share of their spread the thermal model explains.
function temperatureNodes(thermal) {
  const nodes = [h('h2', {}, 'Biases against run temperature')];
  if (!thermal.runs.length) {
    return nodes.concat(h('p', {}, 'No accepted run has a temperature (files without a Temperature column).'));
  }
  const trend = thermal.trend;
  const figure = (title, unit, pick, line, scale) => {
    const points = {}, curves = {};
    ['x', 'y', 'z'].forEach((a, i) => {
      points[a] = thermal.runs.map((r) => [r.temperature_c, pick(r)[i] * scale]);
      if (line) {
        curves[a] = trend.temperature_range_c.map((t) => [t, (line.at_mean_temperature[i] +
          line.slope_per_c[i] * (t - trend.mean_temperature_c)) * scale]);
      }
    });
    return Charts.xy({ title, xlabel: 'run temperature (°C)', unit, points, curves });
  };
  nodes.push(h('div', { class: 'charts' },
    figure('Accelerometer bias', 'mg', (r) => r.accelerometer.bias, trend && trend.accelerometer.bias, MG),
    figure('Gyroscope bias', 'deg/h', (r) => r.gyroscope.bias, trend && trend.gyroscope.bias, DEG_H)));
  const rows = [];
  if (trend) {
    rows.push(['straight line across runs (R²)', ...trend.accelerometer.bias.explained_fraction,
               ...trend.gyroscope.bias.explained_fraction]);
  }
  const explains = thermal.thermal_model && thermal.thermal_model.explains;
  if (explains) {
    rows.push([`thermal run ${thermal.thermal_model.run_id}'s model`, ...explains.accel_bias_fraction,
               ...explains.gyro_bias_fraction]);
  }
  if (rows.length) {
    nodes.push(h('p', {}, 'Share of the run-to-run spread of the biases that temperature explains:'),
      Charts.table(['by', 'accel x', 'y', 'z', 'gyro x', 'y', 'z'], rows));
  }
  if (thermal.notes.length) nodes.push(h('p', { class: 'muted' }, thermal.notes.join('; ')));
  return nodes;
}

async function deviceView(serial) {
  document.title = `${serial} - imucal`;
  const enc = encodeURIComponent(serial);
  const [device, drift, thermal] = await Promise.all([api(`/v1/devices/${enc}`), api(`/v1/devices/${enc}/drift`),
                                                      api(`/v1/devices/${enc}/thermal`)]);
  let runs = [];
  let cursor = null;
  do {
    const page = await api(`/v1/devices/${enc}/runs?limit=100${cursor ? `&cursor=${encodeURIComponent(cursor)}` : ''}`);
    runs = runs.concat(page.runs);
    cursor = page.next_cursor;
  } while (cursor && runs.length < 1000);

  const history = h('table', {}, h('thead', {}, h('tr', {},
    ['Run', 'Kind', 'Recorded', 'Status', 'Released', 'Operator', 'Actions'].map((c) => h('th', { scope: 'col' }, c)))),
  h('tbody', {}, runs.map((r) => h('tr', {},
    h('td', {}, link(`/devices/${enc}/runs/${r.run_id}`, r.run_id)),
    h('td', {}, r.kind), h('td', {}, date(r.recorded_at)),
    h('td', {}, r.status + (r.reject_reason ? `: ${r.reject_reason}` : '')),
    h('td', {}, r.released ? 'yes' : ''), h('td', {}, r.operator || ''),
    h('td', {}, r.status === 'accepted' ? [
      h('button', { type: 'button', onclick: () => adminAction(serial, r.run_id, 'release') }, `Release ${r.run_id}`), ' ',
      h('button', { type: 'button', onclick: () => adminAction(serial, r.run_id, 'reject') }, `Reject ${r.run_id}`)] : '')))));

  // The runs the drift compares (those that calibrate the accelerometer, in SI), oldest first.
  const compared = new Set(drift.runs || []);
  const six = runs.filter((r) => compared.has(r.run_id)).reverse();
  const labels = six.map((r) => r.run_id);
  const times = six.map((r) => Date.parse(r.recorded_at));
  const rep = drift.repeatability || {};
  const charts = h('div', { class: 'charts' },
    Charts.overTime({ title: 'Accelerometer bias', unit: 'mg', labels, times,
      series: axesOf(six, (r) => r.accelerometer.bias.map((v) => v * MG)),
      bands: band(rep.accelerometer, 'bias_mean', 'bias_std', MG) }),
    Charts.overTime({ title: 'Accelerometer scale factor', unit: 'ppm', labels, times,
      series: axesOf(six, (r) => r.accelerometer.scale_factor.map((v) => v * PPM)),
      bands: band(rep.accelerometer, 'scale_factor_mean', 'scale_factor_std', PPM) }),
    Charts.overTime({ title: 'Gyroscope bias', unit: 'deg/h', labels, times,
      series: axesOf(six, (r) => r.gyroscope.bias.map((v) => v * DEG_H)),
      bands: band(rep.gyroscope, 'bias_mean', 'bias_std', DEG_H) }));

  const diffs = (drift.differences || []).map((d) => [`${d.from_run} → ${d.to_run}`,
    ...d.accelerometer.bias.map((v) => v * MG), ...d.accelerometer.scale_factor.map((v) => v * PPM),
    ...d.gyroscope.bias.map((v) => v * DEG_H)]);
  const diffTable = Charts.table(['runs', 'Δ accel bias x (mg)', 'y', 'z', 'Δ accel scale x (ppm)', 'y', 'z',
                                  'Δ gyro bias x (deg/h)', 'y', 'z'], diffs);

  const noise = drift.noise || [];
  const noiseNodes = [];
  if (noise.length) {
    const nl = noise.map((n) => n.run_id);
    const nt = noise.map((n) => Date.parse(n.recorded_at));
    const pick = (term, scale) => {
      const out = { x: [], y: [], z: [] };
      for (const n of noise) ['X', 'Y', 'Z'].forEach((a) => {
        const v = n.channels[`Gyr_${a}`] && n.channels[`Gyr_${a}`][term];
        out[a.toLowerCase()].push(v === null || v === undefined ? null : v * scale);
      });
      return out;
    };
    noiseNodes.push(h('h2', {}, 'Noise over time (Allan runs)'), h('div', { class: 'charts' },
      Charts.overTime({ title: 'Gyroscope angle random walk N', unit: 'deg/√h', labels: nl, times: nt,
                        series: pick('random_walk', 180 / Math.PI * 60) }),
      Charts.overTime({ title: 'Gyroscope bias instability B', unit: 'deg/h', labels: nl, times: nt,
                        series: pick('bias_instability', DEG_H) })));
  }
  const flags = (drift.flags || []).length;
  show(h('h1', {}, `Device ${serial}`),
    h('p', {}, `${device.runs} runs; released: ${Object.entries(device.released_runs || {}).map(([k, v]) => `${k} run ${v}`).join(', ') || 'none'}.`),
    h('p', { id: 'calibration-status' }, `Calibration: ${dueText(device)}`,
      device.calibration_interval_days ? ` (interval ${device.calibration_interval_days} days)` : ' (no interval: the device has no profile with one)',
      '. ', flags ? link(`/devices/${enc}/flags`, `${flags} drift flags`) : 'No drift flags.'),
    h('div', { id: 'action-result', 'aria-live': 'polite' }),
    h('h2', {}, 'History'), history,
    h('h2', {}, 'Drift over the runs that calibrate the accelerometer'),
    six.length ? charts : h('p', {}, 'No accepted run calibrates the accelerometer.'),
    h('p', { class: 'muted' }, 'Bands: mean ± 1σ run-to-run repeatability, one per axis in its colour (edges: x long dashes, y dots, z dash-dot).'),
    h('h2', {}, 'Run-to-run differences'), diffs.length ? diffTable : h('p', {}, drift.note || 'None.'),
    temperatureNodes(thermal), noiseNodes);
}

// --- Run -----------------------------------------------------------------------

async function samplesFigure(serial, runId, file, target) {
  target.replaceChildren(h('p', {}, `Loading ${file}…`));
  try {
    const s = await api(`/v1/devices/${encodeURIComponent(serial)}/runs/${runId}/samples?file=${encodeURIComponent(file)}`);
    const temperature = s.temperature_c ? [Charts.samples({ title: 'Temperature reading', unit: '°C',
      values: s.temperature_c, kept: s.temperature_c.map(() => true), stride: s.stride })] : [];
    target.replaceChildren(h('p', {}, `${s.samples} samples, every ${s.stride} shown; outlier threshold ${s.threshold} σ (red: removed).`),
      h('div', { class: 'charts' }, temperature, Object.entries(s.channels).map(([name, c]) =>
        Charts.samples({ title: `${name}: before and after outlier removal (${c.outliers} removed)`,
                         unit: c.unit, values: c.values, kept: c.kept, stride: s.stride }))));
  } catch (e) {
    // 422: this kind's recordings are not Xsens exports (the API says which).
    target.replaceChildren(e.status === 422 ? h('p', { class: 'muted' }, e.message) : alertBox(e.message));
  }
}

// A thermal run: per sensor, the bins' bias change (aligned on the fit by their
// mean offset, the bins weighted equally as in the fit) with the fitted curve, and
// the residuals; the coefficients with their standard errors.
function thermalNodes(r) {
  const nodes = [h('h2', {}, `Bias against temperature (${r.bins.length} bins of ${r.bin_width_c} °C; reading's lag ${Charts.fmt(r.temperature_lag_s)} s, ${r.lag_source})`)];
  for (const [sensor, key, unit, scale] of [['accelerometer', 'accel_m_s2', 'mg', MG], ['gyroscope', 'gyro_rad_s', 'deg/h', DEG_H]]) {
    const m = r[sensor].thermal;
    const [lo, hi] = m.temperature_range_c;
    const change = (t, i) => {
      let p = 1, sum = 0;
      for (const c of m.coefficients[i]) {
        p *= Math.min(Math.max(t, lo), hi) - m.reference_temperature_c;
        sum += c * p;
      }
      return sum;
    };
    const points = {}, curves = {}, residuals = {};
    ['x', 'y', 'z'].forEach((a, i) => {
      const offset = r.bins.reduce((s, b) => s + (b[key][i] - change(b.temperature_c, i)) / r.bins.length, 0);
      points[a] = r.bins.map((b) => [b.temperature_c, (b[key][i] - offset) * scale]);
      residuals[a] = r.bins.map((b) => [b.temperature_c, (b[key][i] - offset - change(b.temperature_c, i)) * scale]);
      curves[a] = Array.from({ length: 101 }, (_, k) => lo + (hi - lo) * k / 100).map((t) => [t, change(t, i) * scale]);
    });
    const name = `${sensor[0].toUpperCase()}${sensor.slice(1)}`;
    nodes.push(h('div', { class: 'charts' },
      Charts.xy({ title: `${name} bias change: bins and the order ${m.order} fit about ${Charts.fmt(m.reference_temperature_c)} °C`,
                  xlabel: 'temperature (°C)', unit, points, curves }),
      Charts.xy({ title: `${name} residuals of the bins`, xlabel: 'temperature (°C)', unit, points: residuals })),
    Charts.table(['axis', ...m.coefficients[0].map((_, k) => `c${k + 1} (${m.unit}/°C^${k + 1})`), 'residual rms'],
      ['x', 'y', 'z'].map((a, i) => [a, ...m.coefficients[i].map((c, k) => `${Charts.fmt(c)} ± ${Charts.fmt(m.coefficient_std_errors[i][k])}`),
                                     m.residual_rms[i]])));
  }
  return nodes;
}

// The parameters a lab record lists, in display units: [label, unit, scale, pick(block)];
// a rate table's are the gyroscope's, with its scale factors and misalignment.
const AXES = ['x', 'y', 'z'];
const OFF_DIAGONAL = [[0, 1], [0, 2], [1, 0], [1, 2], [2, 0], [2, 1]];
// The lab record's parameters: each with the id its conformity statement uses
// (sensor.field.axis, as the document writes it), its label, the unit and scale
// shown, and where its value is in a block (as_found, as_left, expanded).
function labParameters(kind) {
  const row = (sensor, field, axis, unit, scale, pick) =>
    ({ id: `${sensor}.${field}.${axis}`, label: `${sensor} ${field.replace('_', ' ')} ${axis}`, unit, scale, pick });
  const gyroBias = AXES.map((a, i) => row('gyroscope', 'bias', a, 'deg/h', DEG_H, (b) => b.gyroscope.bias[i]));
  const offDiagonal = (sensor) => OFF_DIAGONAL.map(([i, j]) =>
    row(sensor, 'misalignment', `${AXES[i]}${AXES[j]}`, 'mrad', MRAD, (b) => b[sensor].misalignment[i][j]));
  if (kind === 'rate_table') {
    return [].concat(gyroBias,
      AXES.map((a, i) => row('gyroscope', 'scale_factor', a, 'ppm', PPM, (b) => b.gyroscope.scale_factor[i])),
      offDiagonal('gyroscope'));
  }
  return [].concat(
    AXES.map((a, i) => row('accelerometer', 'bias', a, 'mg', MG, (b) => b.accelerometer.bias[i])),
    AXES.map((a, i) => row('accelerometer', 'scale_factor', a, 'ppm', PPM, (b) => b.accelerometer.scale_factor[i])),
    offDiagonal('accelerometer'),
    gyroBias);
}

function verdictOf(block, id) {
  const p = block.conformity && block.conformity.parameters.find((q) => q.parameter === id);
  return p ? h('span', { class: p.verdict }, p.verdict) : '-';
}

// Uncertainty, as found and as left with their verdicts, and the certificate.
function labNodes(serial, runId, r) {
  const value = (block, pick, scale) => {
    if (!block || block.error) return '-';
    const v = pick(block);
    return v === null || v === undefined ? '-' : Charts.fmt(v * scale);
  };
  const U = r.uncertainty && r.uncertainty.expanded;
  const rows = labParameters(r.kind).map(({ id, label, unit, scale, pick }) => h('tr', {},
    h('td', {}, label), h('td', {}, unit),
    h('td', { class: 'num' }, value(r.as_found, pick, scale)), h('td', {}, verdictOf(r.as_found, id)),
    h('td', { class: 'num' }, value(r.as_left, pick, scale)), h('td', {}, verdictOf(r.as_left, id)),
    h('td', { class: 'num' }, U ? value(U, pick, scale) : '-')));
  const conformity = r.as_found.conformity || r.as_left.conformity;
  const nodes = [h('h2', {}, 'Lab record: as found and as left'),
    h('p', {}, `As found ${r.as_found.basis}; as left ${r.as_left.basis}. `,
      conformity ? `Decision rule: ${conformity.rule_text}.` : 'No conformity statement: the device has no profile with tolerances.'),
    r.as_found.error ? alertBox(`As found: ${r.as_found.error}`) : '',
    h('table', { id: 'lab-record' }, h('thead', {}, h('tr', {},
      ['Parameter', 'Unit', 'As found', 'Verdict', 'As left', 'Verdict', 'U (k = 2)'].map((c) => h('th', { scope: 'col' }, c)))),
      h('tbody', {}, rows)),
    r.uncertainty ? h('p', { class: 'muted' }, 'Uncertainty budget: ',
      r.uncertainty.budget.map((b) => `${b.source}: ${b.basis}`).join('; '), '.')
      : h('p', { class: 'muted' }, `No uncertainty budget: ${r.uncertainty_note}`)];
  const target = h('div', { id: 'certificate' });
  const path = `/v1/devices/${encodeURIComponent(serial)}/runs/${runId}/certificate`;
  if (!r.certificate) {
    nodes.push(h('h2', {}, 'Certificate'), h('p', {}, 'The certificate is issued when the run is released (an admin key).'));
    return nodes;
  }
  const fetchCertificate = async (accept) => {
    const headers = { Accept: accept };
    if (state.key) headers.Authorization = `Bearer ${state.key}`;
    const response = await fetch(path, { headers });
    // 410: the certificate is withdrawn, and its document says why.
    if (!response.ok && response.status !== 410) throw new Error(`${response.status}: ${(await response.json()).detail}`);
    return response;
  };
  nodes.push(h('h2', {}, `Certificate ${r.certificate.number}`),
    h('p', {},
      h('button', { type: 'button', id: 'certificate-html', onclick: async () => {
        try {
          const html = await (await fetchCertificate('text/html')).text();
          target.replaceChildren(h('iframe', { class: 'certificate', title: `certificate ${r.certificate.number}`, sandbox: '', srcdoc: html }));
        } catch (e) { target.replaceChildren(alertBox(e.message)); }
      } }, 'Show the printable certificate'), ' ',
      h('button', { type: 'button', id: 'certificate-pdf', onclick: async () => {
        try {
          const blob = await (await fetchCertificate('application/pdf')).blob();
          const a = h('a', { href: URL.createObjectURL(blob), download: `${r.certificate.number}.pdf`, id: 'certificate-download' },
            `Download ${r.certificate.number}.pdf (${Math.round(blob.size / 1024)} KiB)`);
          target.replaceChildren(a);
          a.click();
        } catch (e) { target.replaceChildren(alertBox(e.message)); }
      } }, 'Download the PDF')), target);
  return nodes;
}

async function runView(serial, runId) {
  document.title = `Run ${runId} of ${serial} - imucal`;
  const r = await api(`/v1/devices/${encodeURIComponent(serial)}/runs/${runId}`);
  const nodes = [h('h1', {}, `Run ${runId} of `, link(`/devices/${encodeURIComponent(serial)}`, serial)),
    h('p', {}, `${r.kind}, ${r.mode}; recorded ${date(r.recorded_at)}, uploaded ${date(r.uploaded_at)}; ${r.status}${r.released ? ', released' : ''}.`)];
  if (r.positions) {
    nodes.push(h('h2', {}, 'Positions'), Charts.table(
      ['file', 'orientation', 'samples', 'outliers (ax ay az gx gy gz)', 'tilt (deg)', 'residual (m/s²)'],
      r.positions.map((p) => [p.file, p.orientation, p.samples,
        Object.values(p.outliers_removed || {}).join(' '), p.tilt_deg,
        p.accel_residual_m_s2 ? p.accel_residual_m_s2.map((v) => Charts.fmt(v)).join(' ') : ''])));
  }
  if (r.kind === 'thermal') nodes.push(...thermalNodes(r));
  if (r.as_found) nodes.push(...labNodes(serial, runId, r));
  if (r.channels) {
    const series = {};
    for (const [name, c] of Object.entries(r.channels)) {
      if (name.startsWith('Gyr')) series[name] = c.points.map((p) => ({ x: p.tau_s, y: p.deviation, lo: p.low, hi: p.high }));
    }
    nodes.push(h('h2', {}, 'Allan deviation'), Charts.logLog({ title: 'Gyroscope overlapping Allan deviation', xlabel: 'τ (s)', unit: 'rad/s', series }));
    // Each term against its limit in the device's profile, where one is set, in the
    // datasheet unit its value is shown in (the limit is SI).
    const judged = (name, term, t) => {
      const id = `${name.startsWith('Acc') ? 'accelerometer' : 'gyroscope'}.${term}.${name.slice(-1).toLowerCase()}`;
      const p = r.conformity && r.conformity.parameters.find((q) => q.parameter === id);
      if (!p || !t.resolved) return ['-', '-', '-'];
      const k = t.value ? t.in.value / t.value : 1;
      return [`${Charts.fmt(p.tolerance * k)} ${t.in.unit}`, `${Charts.fmt(p.expanded_uncertainty * k)} ${t.in.unit}`, p.verdict];
    };
    const rows = [];
    for (const [name, c] of Object.entries(r.channels)) {
      for (const [term, t] of Object.entries(c.noise_terms)) {
        rows.push([name, term, t.resolved ? `${Charts.fmt(t.in.value)} ${t.in.unit}` : `not resolved: ${t.reason}`,
                   ...(r.conformity ? judged(name, term, t) : [])]);
      }
    }
    const noise = Charts.table(['channel', 'term', 'value', ...(r.conformity ? ['limit', 'U (k = 2)', 'verdict'] : [])], rows);
    noise.id = 'noise-terms';
    nodes.push(noise, h('p', { class: 'muted' }, r.conformity
      ? `Noise terms judged against the device's profile: ${r.conformity.verdict}. Decision rule: ${r.conformity.rule_text}.`
      : 'No noise limits in the device\'s profile: the terms are not judged.'));
  }
  for (const sensor of ['accelerometer', 'gyroscope']) {
    const c = r[sensor] && r[sensor].correction;
    if (c) {
      nodes.push(h('h2', {}, `${sensor[0].toUpperCase()}${sensor.slice(1)} correction (x = C (raw − b))`),
        Charts.table(['', 'C x', 'C y', 'C z', `b (${c.unit})`], c.matrix.map((row, i) => [['x', 'y', 'z'][i], ...row, c.offset[i]])));
    }
  }
  const files = ((r.inputs && r.inputs.files) || []).map((f) => f.name);
  if (files.length) {
    const target = h('div', { id: 'samples' });
    const select = h('select', { id: 'file-select', onchange: () => samplesFigure(serial, runId, select.value, target) },
      files.map((f) => h('option', { value: f }, f)));
    nodes.push(h('h2', {}, 'Samples before and after outlier removal'),
      h('label', { for: 'file-select' }, 'Recording '), select, target);
    show(...nodes);
    samplesFigure(serial, runId, files[0], target);
  } else {
    show(...nodes);
  }
  const exports = h('div', {});
  main().append(h('h2', {}, 'Exported parameters of the device (its current calibration)'),
    h('div', {}, ['px4', 'ardupilot', 'kalibr'].map((f) => h('button', {
      type: 'button',
      onclick: async () => {
        try {
          exports.replaceChildren(h('pre', {}, await api(`/v1/devices/${encodeURIComponent(serial)}/calibration?format=${f}`)));
        } catch (e) {
          exports.replaceChildren(alertBox(e.message));
        }
      },
    }, `Show ${f}`))), exports);
}

// --- Upload --------------------------------------------------------------------

function uploadView() {
  document.title = 'Upload - imucal';
  const result = h('div', { id: 'upload-result', 'aria-live': 'polite' });
  const field = (label, input) => [h('label', { for: input.id }, label), input];
  const serial = h('input', { id: 'serial', name: 'serial', required: true, pattern: '[A-Za-z0-9._-]{1,64}' });
  // The kinds the API takes, as its spec lists them.
  const kind = h('select', { id: 'kind', name: 'kind' }, h('option', { value: 'six_position' }, 'six_position'));
  api('/openapi.json').then((spec) => {
    kind.replaceChildren(...spec.components.schemas.UploadForm.properties.kind.enum.map((k) => h('option', { value: k }, k)));
  }).catch(() => {});
  const files = h('input', { id: 'files', name: 'files', type: 'file', multiple: true, required: true });
  const TEXTS = [
    ['latitude_deg', 'Latitude of the rig (degrees; default 52.239, the seed report\'s: give yours)', '52.239'],
    ['recorded_at', 'Recorded at (UTC, RFC 3339; default: the time of the upload)', '2024-03-14T10:00:00Z'],
    ['operator', 'Operator (who ran the test)', ''],
    ['rig', 'Rig and reference equipment (for the certificate)', ''],
    ['fixture_uncertainty_deg', 'Fixture (or rate-table mounting) orientation uncertainty (degrees, 1σ per axis; default 0.05)', '0.05'],
    ['reference_rate_uncertainty_ppm', 'Rate-table reference rate uncertainty (ppm, 1σ; default 57.7, ±0.01 % rectangular)', '57.7'],
    ['gyro_misalignment_mrad', 'Six-position: bound of the gyroscope misalignment (mrad; default 2, a datasheet\'s alignment)', '2'],
    ['notes', 'Notes', '']];
  const texts = TEXTS.map(([n, , placeholder]) => h('input', { id: n, name: n, placeholder }));
  const manifest = h('textarea', { id: 'manifest', name: 'manifest', rows: 3, cols: 60,
    placeholder: '[{"file": "step1.txt", "axis": "+z", "rate_deg_s": 30}]' });
  const key = h('input', { id: 'write-key', type: 'password', autocomplete: 'off' });
  const form = h('form', {
    class: 'upload',
    onsubmit: async (e) => {
      e.preventDefault();
      const data = new FormData();
      for (const f of files.files) data.append('recording', f, f.name);
      if (kind.value !== 'six_position') data.append('kind', kind.value);
      for (const t of texts) if (t.value.trim()) data.append(t.name, t.value.trim());
      if (manifest.value.trim()) data.append('manifest', manifest.value.trim());
      result.replaceChildren(h('p', {}, 'Uploading…'));
      try {
        const run = await api(`/v1/devices/${encodeURIComponent(serial.value.trim())}/runs`,
                              { method: 'POST', body: data, key: key.value.trim() || state.key });
        const href = `/devices/${encodeURIComponent(run.device)}/runs/${run.run_id}`;
        result.replaceChildren(h('div', { class: 'ok', role: 'status' },
          `Stored run ${run.run_id} of device ${run.device}: `, link(href, 'see the run'), ', ',
          link(`/devices/${encodeURIComponent(run.device)}`, 'the device')));
      } catch (err) {
        result.replaceChildren(alertBox(`The upload was refused. ${err.message}`));
      }
    },
  }, field('Device serial (as in the recordings\' DeviceId)', serial),
     field('Kind of run (default six_position)', kind), field('Recordings (one file per pose or step)', files),
     texts.map((t, i) => field(TEXTS[i][1], t)), field('Manifest of a rate-table run (JSON: file, axis, rate_deg_s)', manifest),
     field('Write key (default: the key in use)', key), h('p', {}, h('button', { type: 'submit' }, 'Upload')));
  show(h('h1', {}, 'Upload a run'), form, result);
}

// --- Routing -------------------------------------------------------------------

async function route() {
  const path = decodeURIComponent(location.pathname);
  let m;
  try {
    if (path === '/' || path === '') await devicesView();
    else if (path === '/upload') uploadView();
    else if ((m = path.match(/^\/devices\/([^/]+)\/runs\/([^/]+)$/))) await runView(m[1], m[2]);
    else if ((m = path.match(/^\/devices\/([^/]+)\/flags$/))) await flagsView(m[1]);
    else if ((m = path.match(/^\/devices\/([^/]+)$/))) await deviceView(m[1]);
    else show(h('h1', {}, 'Not found'), h('p', {}, 'No such page: ', link('/', 'the devices')));
  } catch (e) {
    if (e.status === 401) keyView(state.key ? `The key in use was refused (${e.message}).` : '');
    else show(h('h1', {}, 'Could not load this page'), alertBox(e.message));
  }
}

document.addEventListener('click', (e) => {
  const a = e.target.closest('a');
  if (!a || a.origin !== location.origin || a.target || a.hasAttribute('download') ||
      e.ctrlKey || e.metaKey || e.shiftKey) return;
  if (a.pathname.startsWith('/v1/') || a.pathname.startsWith('/web/') || a.hash) return;
  e.preventDefault();
  history.pushState(null, '', a.pathname);
  route().then(() => main().focus());
});
window.addEventListener('popstate', route);
document.addEventListener('DOMContentLoaded', () => {
  document.getElementById('key-form').addEventListener('submit', (e) => {
    e.preventDefault();
    setKey('key', document.getElementById('api-key').value.trim());
    route();
  });
  document.getElementById('forget-keys').addEventListener('click', () => {
    setKey('key', '');
    setKey('adminKey', '');
    route();
  });
  showKeyState();
  route();
});

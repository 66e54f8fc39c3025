// The API against its spec: a real imucald on loopback, every route called with
// runs of every kind, in success and in error, and each real response (status,
// media type, body) validated against http/openapi.json with a JSON Schema 2020-12
// validator (ajv). Responses refused on their head (no route) are validated against
// the spec's ClientError and ServerError responses.
// Usage: node --test tests/e2e/openapi.test.mjs   (IMUCAL_BUILD=build)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, readdirSync } from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import Ajv2020 from 'ajv/dist/2020.js';
import addFormats from 'ajv-formats';
import { root, startImucald } from './imucald.mjs';

const spec = JSON.parse(readFileSync(path.join(root, 'http/openapi.json'), 'utf8'));
const ajv = new Ajv2020({ strict: false, allErrors: true });
addFormats(ajv);
ajv.addSchema(spec, 'openapi.json');
let imucald, keys, work, base, port;
const checked = new Map();  // "METHOD path status media" -> count, for the summary

// The spec's path template that a concrete path matches.
function templateOf(p) {
  for (const template of Object.keys(spec.paths)) {
    const re = new RegExp('^' + template.replace(/\{[a-z_]+\}/g, '[^/]+') + '$');
    if (re.test(p)) return template;
  }
  return null;
}

const pointer = (parts) => '#/' + parts.map((s) => String(s).replace(/~/g, '~0').replace(/\//g, '~1')).join('/');

// Fields of any HTTP answer's framing, which the spec need not list.
const framing = new Set(['content-type', 'content-length', 'connection', 'keep-alive',
                         'content-encoding', 'transfer-encoding', 'date']);

// Validates a response against the operation's response for its status (exact,
// else 4XX/5XX): its header fields (each one declared) and its body, by its media type.
function validate(method, p, status, type, body, headers) {
  const template = templateOf(p);
  let where, response;
  if (template && spec.paths[template][method.toLowerCase()]) {
    const responses = spec.paths[template][method.toLowerCase()].responses;
    const code = String(status) in responses ? String(status) : `${String(status)[0]}XX`;
    assert.ok(code in responses, `${method} ${template}: ${status} is not documented`);
    where = ['paths', template, method.toLowerCase(), 'responses', code];
    response = responses[code];
  } else {
    const name = status >= 500 ? 'ServerError' : 'ClientError';
    where = ['components', 'responses', name];
    response = spec.components.responses[name];
  }
  if (response.$ref) {
    where = response.$ref.slice(2).split('/');
    response = where.reduce((o, k) => o[k], spec);
  }
  const media = (type || '').split(';')[0].trim();
  const key = `${method} ${template || p} ${status} ${media || '-'}`;
  checked.set(key, (checked.get(key) || 0) + 1);
  const declared = new Set(Object.keys(response.headers || {}).map((h) => h.toLowerCase()));
  for (const name of headers.keys()) {
    assert.ok(framing.has(name) || declared.has(name), `${key}: header ${name} is not declared`);
  }
  if (!response.content) {
    assert.equal(body.length, 0, `${key}: the spec says no body`);
    return;
  }
  assert.ok(media in response.content, `${key}: media type ${media} is not documented`);
  const schema = response.content[media].schema;
  if (media.endsWith('json')) {
    const validator = ajv.getSchema(`openapi.json${pointer([...where, 'content', media, 'schema'])}`) ||
      ajv.compile({ $ref: `openapi.json${pointer([...where, 'content', media, 'schema'])}` });
    const ok = validator(JSON.parse(body));
    assert.ok(ok, `${key}: ${ajv.errorsText(validator.errors, { separator: '\n' })}\n${body.slice(0, 2000)}`);
  } else {
    assert.equal(schema.type, 'string', key);
  }
}

// A request through fetch, its response validated; the parsed response.
// Every call comes from an allowed origin and carries a trace: the CORS and trace
// fields of every answer are validated too.
const origin = 'https://lab.example';
const traceparent = '00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01';

async function call(method, p, { key, json, form, headers = {} } = {}) {
  const h = { Origin: origin, traceparent, ...headers };
  if (key) h.Authorization = `Bearer ${key}`;
  let body;
  if (json !== undefined) {
    h['Content-Type'] = 'application/json';
    body = typeof json === 'string' ? json : JSON.stringify(json);
  } else if (form) {
    body = form;
  }
  const r = await fetch(base + p, { method, headers: h, body });
  const text = await r.text();
  validate(method, p.split('?')[0], r.status, r.headers.get('content-type'), text, r.headers);
  return { status: r.status, headers: r.headers, text,
           json: (r.headers.get('content-type') || '').includes('json') ? JSON.parse(text) : null };
}

// Raw bytes on a new connection: the first response's status, type and body.
function raw(bytes) {
  return new Promise((resolve, reject) => {
    const socket = net.connect(port, '127.0.0.1');
    let data = Buffer.alloc(0);
    socket.on('data', (d) => { data = Buffer.concat([data, d]); });
    socket.on('error', reject);
    socket.on('close', () => {
      const text = data.toString('latin1');
      const head = text.slice(0, text.indexOf('\r\n\r\n'));
      const status = Number(head.slice(9, 12));
      const type = (head.match(/\r\nContent-Type: ([^\r]*)/i) || [])[1];
      const length = Number((head.match(/\r\nContent-Length: (\d+)/i) || [])[1] || 0);
      const headers = new Map(head.split('\r\n').slice(1).map((line) => {
        const colon = line.indexOf(':');
        return [line.slice(0, colon).toLowerCase(), line.slice(colon + 1).trim()];
      }));
      resolve({ status, type, headers, body: Buffer.from(text.slice(head.length + 4), 'latin1').subarray(0, length).toString() });
    });
    socket.write(bytes);
    setTimeout(() => socket.end(), 200);
  });
}

const simulate = (name, ...args) => imucald.simulate(name, ...args).dir;

function formOf(dir, fields = {}, filter = (f) => f.endsWith('.txt')) {
  const form = new FormData();
  for (const f of readdirSync(dir).filter(filter)) {
    form.append('recording', new Blob([readFileSync(path.join(dir, f))]), f);
  }
  for (const [k, v] of Object.entries(fields)) form.append(k, v);
  return form;
}

before(async () => {
  imucald = await startImucald('openapi', ['--max-upload-mb', '32', '--cors-origins', origin]);
  ({ keys, work, base, port } = imucald);
});

after(() => {
  imucald.stop();
  const lines = [...checked.entries()].map(([k, n]) => `  ${k}${n > 1 ? ` (x${n})` : ''}`);
  console.log(`responses validated against http/openapi.json (${lines.length} kinds):\n${lines.join('\n')}`);
});

test('runs of every kind, through every route, match the spec', async () => {
  const w = keys.write, r = keys.read, a = keys.admin;
  const six = simulate('six', '--seed', '1', '--seconds', '20');
  const fixed = { recorded_at: '2024-01-01T00:00:00Z', latitude_deg: '48.1' };
  const up = await call('POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, fixed) });
  assert.equal(up.status, 201, up.text);
  assert.equal((await call('POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, fixed) })).status, 200);
  const seed = await call('POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, { mode: 'seed' }) });
  assert.equal(seed.status, 201, seed.text);
  const poses = { recorded_at: '2024-01-02T00:00:00Z',
                  positions: up.json.positions.map((p) => ({ file: p.file, accel_mean: p.accel_mean,
                                                             gyro_mean: p.gyro_mean, accel_std: p.accel_std,
                                                             gyro_std: p.gyro_std, samples: p.samples })) };
  const summaries = await call('POST', '/v1/devices/SIM00001/runs', { key: w, json: poses });
  assert.equal(summaries.status, 201, summaries.text);
  const stat = simulate('static', '--kind', 'allan', '--seconds', '600');
  const allan = await call('POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(stat, { kind: 'allan' }) });
  assert.equal(allan.status, 201, allan.text);
  const rt = simulate('rt', '--kind', 'rate_table', '--seconds', '10');
  const table = await call('POST', '/v1/devices/SIM00001/runs', {
    key: w, form: formOf(rt, { kind: 'rate_table', manifest: readFileSync(path.join(rt, 'manifest.json'), 'utf8') }) });
  assert.equal(table.status, 201, table.text);
  const mp = simulate('mp', '--kind', 'multi_position');
  const multi = await call('POST', '/v1/devices/SIM00001/runs', {
    key: w, form: formOf(mp, { kind: 'multi_position', accel_file: 'acc.txt', gyro_file: 'gyro.txt' }) });
  assert.equal(multi.status, 201, multi.text);
  const mpc = simulate('mpc', '--kind', 'multi_position', '--counts');
  const counts = await call('POST', '/v1/devices/SIM00002/runs', {
    key: w, form: formOf(mpc, { kind: 'multi_position', accel_file: 'acc.txt', gyro_file: 'gyro.txt',
                                accel_unit: 'counts', gyro_unit: 'counts' }) });
  assert.equal(counts.status, 201, counts.text);
  // SIM00003: six-position runs at three temperatures and a thermal run.
  for (const [i, t] of ['5', '20', '35'].entries()) {
    const hot = simulate(`six${t}`, '--unit', '3', '--seed', String(10 + i), '--seconds', '20',
                         '--temperature-c', t, '--device-id', 'SIM00003');
    const run = await call('POST', '/v1/devices/SIM00003/runs', { key: w, form: formOf(hot) });
    assert.equal(run.status, 201, run.text);
  }
  const warmup = simulate('warmup', '--kind', 'thermal', '--unit', '3', '--seconds', '1800', '--rate-hz', '10',
                          '--device-id', 'SIM00003');
  const thermal = await call('POST', '/v1/devices/SIM00003/runs', { key: w, form: formOf(warmup, { kind: 'thermal' }) });
  assert.equal(thermal.status, 201, thermal.text);
  assert.equal((await call('POST', '/v1/calibrate', { key: w, form: formOf(warmup, { kind: 'thermal', order: 'auto' }) })).status, 200);

  for (const form of [formOf(six), formOf(stat, { kind: 'allan' })]) {
    assert.equal((await call('POST', '/v1/calibrate', { key: w, form })).status, 200);
  }
  assert.equal((await call('POST', '/v1/calibrate', { key: w, json: poses })).status, 200);

  for (const run of [up, seed, summaries, allan, table, multi]) {
    assert.equal((await call('GET', `/v1/devices/SIM00001/runs/${run.json.run_id}`, { key: r })).status, 200);
  }
  assert.equal((await call('GET', `/v1/devices/SIM00003/runs/${thermal.json.run_id}`, { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices/SIM00003/runs', { key: r })).status, 200);
  assert.equal((await call('GET', `/v1/devices/SIM00002/runs/${counts.json.run_id}`, { key: r })).status, 200);
  const page = await call('GET', '/v1/devices/SIM00001/runs?limit=3', { key: r });
  assert.equal(page.status, 200);
  assert.equal((await call('GET', `/v1/devices/SIM00001/runs?cursor=${page.json.next_cursor}`, { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices', { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices?limit=1', { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices/SIM00001', { key: r })).status, 200);
  for (const device of ['SIM00001', 'SIM00002', 'SIM00003']) {
    const lookup = await call('GET', `/v1/devices/${device}/calibration`, { key: r });
    assert.equal(lookup.status, 200);
    const etag = lookup.headers.get('etag');
    assert.equal((await call('GET', `/v1/devices/${device}/calibration`, { key: r, headers: { 'If-None-Match': etag } })).status, 304);
    assert.equal((await call('GET', `/v1/devices/${device}/drift`, { key: r })).status, 200);
    assert.equal((await call('GET', `/v1/devices/${device}/thermal`, { key: r })).status, 200);
  }
  const trend = await call('GET', '/v1/devices/SIM00003/thermal', { key: r });
  assert.notEqual(trend.json.trend, null, trend.text);
  assert.notEqual(trend.json.thermal_model.explains, null, trend.text);
  for (const format of ['px4', 'ardupilot']) {
    const e = await call('GET', `/v1/devices/SIM00003/calibration?format=${format}`, { key: r });
    assert.equal(e.status, 200, `${format}: ${e.text}`);
    assert.match(e.text, format === 'px4' ? /TC_A0_X3_2/ : /INS_TCAL1_GYR3_Z/);
  }
  for (const format of ['json', 'px4', 'ardupilot', 'kalibr', 'csv']) {
    const e = await call('GET', `/v1/devices/SIM00001/calibration?format=${format}`, { key: r });
    assert.ok([200, 422].includes(e.status), `${format}: ${e.status} ${e.text}`);
  }
  // A calibration in counts cannot be an autopilot's (422); an unknown format is a 400.
  assert.equal((await call('GET', '/v1/devices/SIM00002/calibration?format=px4', { key: r })).status, 422);
  assert.equal((await call('GET', '/v1/devices/SIM00001/calibration?format=mavlink', { key: r })).status, 400);
  const file = up.json.inputs.files[0].name;
  assert.equal((await call('GET', `/v1/devices/SIM00001/runs/${up.json.run_id}/samples?file=${file}`, { key: r })).status, 200);

  assert.equal((await call('POST', `/v1/devices/SIM00001/runs/${up.json.run_id}/release`, { key: a })).status, 200);
  assert.equal((await call('POST', `/v1/devices/SIM00001/runs/${seed.json.run_id}/reject`,
                           { key: a, json: { reason: 'seed mode' } })).status, 200);
  assert.equal((await call('POST', `/v1/devices/SIM00001/runs/${seed.json.run_id}/release`, { key: a })).status, 409);
  assert.equal((await call('POST', `/v1/devices/SIM00001/runs/${seed.json.run_id}/reject`,
                           { key: a, json: { reason: 'again' } })).status, 409);

  // Lab records: profiles and their versions, the fleet and its filters, certificates.
  const profile = { decision_rule: 'guarded', calibration_interval_days: 365, owner: 'Lab',
                    tolerances: { accelerometer: { bias_m_s2: 0.05, scale_factor: 0.01, misalignment_rad: 0.02 },
                                  gyroscope: { bias_rad_s: 0.01 } },
                    temperature_coefficients: { accelerometer_bias_m_s2_per_c: 1e-3, gyroscope_bias_rad_s_per_c: 1e-5 } };
  assert.equal((await call('POST', '/v1/models/MTi-630/profile', { key: a, json: profile })).status, 201);
  assert.equal((await call('GET', '/v1/models/MTi-630/profile', { key: r })).status, 200);
  assert.equal((await call('POST', '/v1/devices/SIM00001/profile', { key: a, json: { model: 'MTi-630', notes: 'bench 2' } })).status, 201);
  const judged = await call('POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(simulate('judged', '--seed', '4', '--seconds', '20')) });
  assert.equal(judged.status, 201, judged.text);
  assert.ok(judged.json.as_found.conformity, judged.text);
  assert.equal((await call('GET', '/v1/devices/SIM00001/profile', { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices/SIM00002/profile', { key: r })).status, 200);
  assert.equal((await call('POST', '/v1/models/MTi-630/profile', { key: a, json: { tolerances: { x: 1 } } })).status, 400);
  assert.equal((await call('GET', '/v1/fleet', { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices?status=current', { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices?due_before=2030-01-01T00:00:00Z&limit=1', { key: r })).status, 200);
  assert.equal((await call('GET', '/v1/devices?status=someday', { key: r })).status, 400);
  const certificate = `/v1/devices/SIM00001/runs/${up.json.run_id}/certificate`;
  const pdf = await call('GET', certificate, { key: r });
  assert.equal(pdf.status, 200, pdf.text);
  assert.equal(pdf.headers.get('content-type'), 'application/pdf');
  const html = await call('GET', certificate, { key: r, headers: { Accept: 'text/html' } });
  assert.equal(html.status, 200);
  assert.match(html.text, /IMUCAL-\d{6}/);
  assert.equal((await call('GET', `/v1/devices/SIM00001/runs/${judged.json.run_id}/certificate`, { key: r })).status, 409);
  assert.equal((await call('GET', `/v1/devices/SIM00001/runs/${allan.json.run_id}/certificate`, { key: r })).status, 409);

  for (const p of ['/livez', '/readyz', '/metrics', '/openapi.json', '/', '/devices/SIM00001', '/devices/SIM00001/flags',
                   '/web/favicon.svg',
                   `/devices/SIM00001/runs/${up.json.run_id}`, '/upload', '/web/app.js', '/web/style.css']) {
    assert.equal((await call('GET', p)).status, 200, p);
  }
});

test('errors of every kind match the spec', async () => {
  const w = keys.write, r = keys.read;
  const six = path.join(work, 'six');
  const cases = [
    ['GET', '/v1/devices', {}, 401],
    ['GET', '/v1/devices', { key: 'imk_000000000000_' + '0'.repeat(64) }, 401],
    ['POST', '/v1/devices/SIM00001/runs', { key: r, form: formOf(six) }, 403],
    ['GET', '/v1/devices/NOPE', { key: r }, 404],
    ['GET', '/v1/devices/NOPE/calibration', { key: r }, 404],
    ['GET', '/v1/devices/NOPE/drift', { key: r }, 404],
    ['GET', '/v1/devices/NOPE/thermal', { key: r }, 404],
    ['POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, { kind: 'thermal' }, (f) => f.endsWith('1.txt')) }, 422],
    ['POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, { kind: 'thermal', order: '7' }, (f) => f.endsWith('1.txt')) }, 400],
    ['GET', '/v1/devices/SIM00001/runs/999', { key: r }, 404],
    ['GET', '/v1/devices/SIM00001/runs/1/samples?file=nope.txt', { key: r }, 404],
    ['GET', '/v1/devices/SIM00001/runs/1/samples', { key: r }, 400],
    ['GET', '/v1/devices/.../calibration', { key: r }, 400],
    ['GET', '/v1/devices?limit=0', { key: r }, 400],
    ['GET', '/v1/devices?colour=blue', { key: r }, 400],
    ['GET', '/v1/devices/SIM00001/runs?cursor=xyz', { key: r }, 400],
    ['POST', '/v1/devices/SIM00001/runs', { key: w, json: '{"positions": [' }, 400],
    ['POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, { lattitude_deg: '1' }) }, 400],
    ['POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, { latitude_deg: '95' }) }, 422],
    ['POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, {}, (f) => f.endsWith('1.txt')) }, 422],
    ['POST', '/v1/devices/SIM00001/runs', { key: w, json: 'x', headers: { 'Content-Encoding': 'gzip' } }, 415],
    ['POST', '/v1/devices/SIM00001/runs/1/reject', { key: keys.admin, json: {} }, 400],
    ['POST', '/v1/devices/OTHER/runs', { key: w, form: formOf(six) }, 422],
    ['DELETE', '/v1/devices', { key: r }, 405],
    ['GET', '/v2/nothing', {}, 404],
  ];
  for (const [method, p, options, status] of cases) {
    const res = await call(method, p, options);
    assert.equal(res.status, status, `${method} ${p}: ${res.text}`);
    assert.equal(res.headers.get('content-type'), 'application/problem+json', `${method} ${p}`);
    assert.equal(res.json.instance, p.split('?')[0], `${method} ${p}`);
    assert.equal(res.json.request_id, res.headers.get('x-request-id'), `${method} ${p}`);
    assert.match(res.headers.get('traceresponse'), /^00-4bf92f3577b34da6a3ce929d0e0e4736-[0-9a-f]{16}-01$/);
    assert.equal(res.headers.get('access-control-allow-origin'), origin, `${method} ${p}`);
    // The problem's type is a page that says what it means.
    const page = await call('GET', res.json.type);
    assert.equal(page.status, 200, res.json.type);
    assert.ok(page.text.startsWith(`${res.json.type}: ${status} ${res.json.title}\n`), page.text);
  }
  // A field out of bounds is pointed at.
  const bounds = await call('POST', '/v1/devices/SIM00001/runs', { key: w, form: formOf(six, { latitude_deg: '95' }) });
  assert.deepEqual(bounds.json.errors, [{ detail: bounds.json.detail, pointer: '#/latitude_deg' }]);
  // Refused on the head: no route to document them, the spec's error responses do.
  const rawCases = [
    ['POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n', 411],
    ['FOO / HTTP/1.1\r\nHost: x\r\n\r\n', 501],
    ['GET / HTTP/2.0\r\nHost: x\r\n\r\n', 505],
    ['GET / HTTP/1.1\r\nHost: x\n\n', 400],
    [`GET /${'a'.repeat(9000)} HTTP/1.1\r\nHost: x\r\n\r\n`, 414],
    [`GET / HTTP/1.1\r\nHost: x\r\nX-A: ${'a'.repeat(9000)}\r\n\r\n`, 431],
    ['POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nExpect: 200-ok\r\nContent-Length: 1\r\n\r\nx', 417],
    ['POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999999\r\n\r\n', 413],
  ];
  for (const [bytes, status] of rawCases) {
    const res = await raw(bytes);
    assert.equal(res.status, status, bytes.slice(0, 60));
    validate('RAW', '/-', res.status, res.type, res.body, res.headers);
  }
});

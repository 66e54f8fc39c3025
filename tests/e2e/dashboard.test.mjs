// The dashboard end to end: Debian's chromium, driven by playwright-core, against a
// real imucald on a loopback port with a real SQLite file. Each test saves a
// screenshot in $IMUCAL_SCREENSHOTS (default build/e2e-screenshots).
// Usage: node --test tests/e2e/dashboard.test.mjs   (IMUCAL_BUILD=build)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readdirSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { build, root, startImucald } from './imucald.mjs';

const shots = path.resolve(root, process.env.IMUCAL_SCREENSHOTS || path.join(build, 'e2e-screenshots'));
let imucald, keys, base, browser, page;

function simulate(name, seed) {
  const { dir, files } = imucald.simulate(name, '--seed', String(seed), '--seconds', '20');
  return files.map((f) => path.join(dir, f));
}

async function shot(name) {
  await page.screenshot({ path: path.join(shots, `${name}.png`), fullPage: true });
}

// Enters a key in the header (kept for the browser session) and waits until the
// page has loaded again with it.
async function useKey(key) {
  await page.fill('#api-key', key);
  await page.click('#key-form button[type=submit]');
  await page.waitForLoadState('networkidle');
}

before(async () => {
  mkdirSync(shots, { recursive: true });
  imucald = await startImucald('e2e');
  ({ keys, base } = imucald);
  browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
                                    args: ['--no-sandbox'] });
  page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
});

after(async () => {
  if (browser) await browser.close();
  imucald.stop();
});

test('an upload through the form shows the stored run, and the device page its charts', async () => {
  await page.goto(`${base}/upload`);
  await page.fill('#serial', 'SIM00001');
  await page.setInputFiles('#files', simulate('run1', 1));
  await page.fill('#recorded_at', '2024-01-01T00:00:00Z');
  await page.fill('#write-key', keys.write);
  await page.click('form.upload button[type=submit]');
  await page.waitForSelector('#upload-result .ok');
  assert.match(await page.textContent('#upload-result'), /Stored run 1 of device SIM00001/);
  await shot('upload-stored');

  // Two more runs through the form, then the device page: three points per axis.
  for (const [n, seed] of [[2, 2], [3, 3]]) {
    await page.goto(`${base}/upload`);
    await page.fill('#serial', 'SIM00001');
    await page.setInputFiles('#files', simulate(`run${n}`, seed));
    await page.fill('#recorded_at', `2024-0${n}-01T00:00:00Z`);
    await page.fill('#write-key', keys.write);
    await page.click('form.upload button[type=submit]');
    await page.waitForSelector('#upload-result .ok');
  }
  await page.click('#upload-result a:text("the device")');
  await useKey(keys.read);
  await page.waitForSelector('figure svg');
  const figures = await page.$$('figure');
  assert.equal(figures.length, 3, 'accelerometer bias, scale factor, gyroscope bias');
  for (const f of figures) {
    for (const axis of ['x', 'y', 'z']) {
      assert.equal((await f.$$(`circle.point[data-axis=${axis}]`)).length, 3, `three runs on axis ${axis}`);
    }
    assert.ok(await f.$('rect.band'), 'the repeatability band is drawn');
    assert.ok(await f.$('details table'), 'the chart has a data table');
  }
  assert.equal((await page.$$('h2:text("Run-to-run differences") + table tbody tr')).length, 2);
  await shot('device-charts');
});

test('releasing a run asks for an admin key, and the lookup then serves it', async () => {
  await page.goto(`${base}/devices/SIM00001`);
  await useKey(keys.read);
  await page.click('button:text("Release 1")');
  await page.fill('#admin-key', keys.admin);
  await page.click('#action-result button[type=submit]');
  await page.waitForSelector('#action-result .ok');
  assert.match(await page.textContent('#action-result'), /Run 1: released/);
  await shot('device-released');
  const lookup = await (await fetch(`${base}/v1/devices/SIM00001/calibration`,
                                    { headers: { Authorization: `Bearer ${keys.read}` } })).json();
  assert.equal(lookup.run_id, '1');
  assert.equal(lookup.source, 'released');
});

test('the run page shows the positions and each channel before and after outlier removal', async () => {
  await page.goto(`${base}/devices/SIM00001/runs/1`);
  await useKey(keys.read);
  await page.waitForSelector('#samples figure');
  assert.equal((await page.$$('h2:text("Positions") + table tbody tr')).length, 6);
  assert.equal((await page.$$('#samples figure')).length, 6, 'one chart per channel');
  assert.ok((await page.$$('#samples polyline')).length >= 12);
  await shot('run-samples');
});

// Uploads the .txt files of `dir` as one run of SIM00009 through the API.
async function uploadDir(dir, fields = {}) {
  const form = new FormData();
  for (const f of readdirSync(dir).filter((n) => n.endsWith('.txt'))) {
    form.append('recording', new Blob([readFileSync(path.join(dir, f))]), f);
  }
  for (const [k, v] of Object.entries(fields)) form.append(k, v);
  const res = await fetch(`${base}/v1/devices/SIM00009/runs`,
                          { method: 'POST', body: form, headers: { Authorization: `Bearer ${keys.write}` } });
  const text = await res.text();
  assert.equal(res.status, 201, text);
  return JSON.parse(text).run_id;
}

test('a thermal run shows its bias against temperature, and the device its biases against run temperature', async () => {
  for (const t of ['5', '20', '35']) {
    const { dir } = imucald.simulate(`hot${t}`, '--unit', '9', '--seed', t, '--seconds', '20',
                                     '--temperature-c', t, '--device-id', 'SIM00009');
    await uploadDir(dir);
  }
  const { dir: warm } = imucald.simulate('warm', '--kind', 'thermal', '--unit', '9', '--seconds', '1800',
                                         '--rate-hz', '10', '--device-id', 'SIM00009');
  const thermal = await uploadDir(warm, { kind: 'thermal' });

  await page.goto(`${base}/devices/SIM00009`);
  await useKey(keys.read);
  await page.waitForSelector('h2:text("Biases against run temperature")');
  const againstTemperature = await page.$$('h2:text("Biases against run temperature") + div.charts figure');
  assert.equal(againstTemperature.length, 2, 'accelerometer and gyroscope bias');
  for (const f of againstTemperature) {
    assert.equal((await f.$$('circle.point[data-axis=x]')).length, 3, 'one point per run');
    assert.equal((await f.$$('polyline')).length, 3, 'the line across runs, per axis');
  }
  assert.match(await page.textContent('main'), new RegExp(`thermal run ${thermal}'s model`));
  await shot('device-temperature');

  await page.goto(`${base}/devices/SIM00009/runs/${thermal}`);
  await useKey(keys.read);
  await page.waitForSelector('#samples figure');
  const fits = await page.$$('h2:text-matches("Bias against temperature") ~ div.charts figure');
  assert.equal(fits.length, 4, 'bias change and residuals, per sensor');
  assert.ok((await fits[0].$$('circle.point[data-axis=z]')).length > 20, 'the bins');
  assert.equal((await fits[0].$$('polyline')).length, 3, 'the fitted curve, per axis');
  assert.ok(await page.$('#samples figcaption:text("Temperature reading")'), 'the temperature trace');
  await shot('run-thermal');
});

test('an error from the API appears on the page in words a user can act on', async () => {
  await page.goto(`${base}/upload`);
  await page.fill('#serial', 'SIM00001');
  await page.setInputFiles('#files', simulate('five', 9).slice(0, 5));
  await page.fill('#write-key', keys.write);
  await page.click('form.upload button[type=submit]');
  await page.waitForSelector('#upload-result .alert');
  const message = await page.textContent('#upload-result .alert');
  assert.match(message, /422/);
  assert.match(message, /six recordings/);
  await page.fill('#write-key', 'imk_000000000000_' + '0'.repeat(64));
  await page.click('form.upload button[type=submit]');
  await page.waitForFunction(() => /401/.test(document.querySelector('#upload-result').textContent));
  assert.match(await page.textContent('#upload-result'), /API key is not valid/);
  await shot('upload-error');
});

test('the pages work with the keyboard alone', async () => {
  await page.goto(`${base}/`);
  await page.focus('#api-key');
  await page.keyboard.type(keys.read);
  await page.keyboard.press('Enter');
  await page.waitForSelector('a[href="/devices/SIM00001"]');
  await page.focus('a[href="/devices/SIM00001"]');
  await page.keyboard.press('Enter');
  await page.waitForSelector('figure svg');
  assert.equal(new URL(page.url()).pathname, '/devices/SIM00001');
  // Every chart is an image with a name, and its data table opens from the keyboard.
  for (const svg of await page.$$('figure svg')) {
    assert.equal(await svg.getAttribute('role'), 'img');
    assert.ok((await svg.getAttribute('aria-label')).length > 10);
  }
  await page.focus('figure summary');
  await page.keyboard.press('Enter');
  assert.ok(await page.isVisible('figure details[open] table'));
  await shot('keyboard');
});

// A six-position run as pose summaries (a lab that already averages): the
// accelerometer's bias `bias` (m/s²) on a level fixture, noise from `seed`.
function summaries(seed, bias = [0.01, -0.02, 0.015], recordedAt = '2025-01-01T00:00:00Z') {
  let s = seed;
  const noise = () => { s = (s * 16807) % 2147483647; return (s / 2147483647 - 0.5) * 2e-4; };
  const positions = [];
  for (let axis = 0; axis < 3; axis++) {
    for (const sign of [1, -1]) {
      const accel = bias.map((b) => b + noise());
      accel[axis] += sign * 9.8127;
      positions.push({ accel_mean: accel, gyro_mean: [1e-3 + noise(), -2e-3 + noise(), 5e-4 + noise()],
                       accel_std: [0.006, 0.006, 0.006], gyro_std: [0.0017, 0.0017, 0.0017], samples: 2000 });
    }
  }
  return JSON.stringify({ positions, recorded_at: recordedAt, operator: 'E2E', rig: 'cube C-1' });
}

async function post(pathname, body, key) {
  const res = await fetch(`${base}${pathname}`, { method: 'POST', body,
    headers: { Authorization: `Bearer ${key}`, 'Content-Type': 'application/json' } });
  const text = await res.text();
  assert.ok(res.status === 200 || res.status === 201, `${pathname}: ${res.status} ${text}`);
  return JSON.parse(text);
}

test('a first visit without a key gets a key page, and the key lasts for the browser session', async () => {
  const context = await browser.newContext();
  const fresh = await context.newPage();
  await fresh.goto(`${base}/devices/SIM00001`);
  await fresh.waitForSelector('#key-page');
  assert.match(await fresh.textContent('h1'), /An API key is needed/);
  assert.match(await fresh.textContent('#key-source'), /imucald keys add --db DB --scope read.*var\/admin\.key/s);
  assert.doesNotMatch(await fresh.textContent('main'), /401/);
  await fresh.screenshot({ path: path.join(shots, 'key-page.png'), fullPage: true });
  await fresh.fill('#key-page-input', keys.read);
  await fresh.click('#key-page button');
  await fresh.waitForSelector('figure svg');
  assert.equal(await fresh.textContent('h1'), 'Device SIM00001');
  await fresh.reload();  // a reload keeps the key
  await fresh.waitForSelector('figure svg');
  await fresh.goto(`${base}/`);  // and so does a link typed in
  await fresh.waitForSelector('#devices tbody tr');
  // An admin key entered once serves release and reject.
  await fresh.goto(`${base}/devices/SIM00001`);
  await fresh.waitForSelector('button:text("Release 2")');
  await fresh.click('button:text("Release 2")');
  await fresh.fill('#admin-key', keys.admin);
  await fresh.click('#action-result button[type=submit]');
  await fresh.waitForSelector('#action-result .ok');
  fresh.once('dialog', (d) => d.accept('bad fixture'));
  await fresh.click('button:text("Reject 3")');
  await fresh.waitForFunction(() => /Run 3: rejected/.test(document.querySelector('#action-result').textContent));
  assert.equal(await fresh.$('#admin-key'), null, 'no second prompt for the admin key');
  await context.close();
});

test('the drift flags on the device list link to which parameters of which runs were flagged and why', async () => {
  const runs = [];
  for (let i = 0; i < 4; i++) {
    const bias = i === 2 ? [0.06, -0.02, 0.015] : [0.01, -0.02, 0.015];  // run 3 jumped 50 mg on x
    runs.push((await post('/v1/devices/FLAGS1/runs', summaries(100 + i, bias, `2025-0${i + 1}-01T00:00:00Z`), keys.write)).run_id);
  }
  await page.goto(`${base}/`);
  await page.waitForSelector('a[href="/devices/FLAGS1/flags"]');
  await page.click('a[href="/devices/FLAGS1/flags"]');
  await page.waitForSelector('#flags tbody tr');
  const rows = await page.$$eval('#flags tbody tr', (trs) => trs.map((tr) => tr.textContent));
  assert.ok(rows.some((r) => r.includes(runs[2]) && r.includes('accelerometer bias x') && /median/.test(r)), rows.join('\n'));
  await shot('flags');
});

test('history charts put the runs at their dates', async () => {
  for (const [i, at] of ['2025-01-01T00:00:00Z', '2025-01-11T00:00:00Z', '2025-06-30T00:00:00Z'].entries()) {
    await post('/v1/devices/TIME1/runs', summaries(200 + i, undefined, at), keys.write);
  }
  await page.goto(`${base}/devices/TIME1`);
  await page.waitForSelector('figure svg');
  const xs = await page.$$eval('figure:first-of-type circle.point[data-axis=x]', (cs) => cs.map((c) => +c.getAttribute('cx')));
  assert.equal(xs.length, 3);
  // 10 days, then 170: on a time axis the second gap is 17 times the first.
  assert.ok(Math.abs((xs[2] - xs[1]) / (xs[1] - xs[0]) - 17) < 0.5, `x positions ${xs}`);
  const ticks = await page.$$eval('figure:first-of-type svg text', (ts) => ts.map((t) => t.textContent));
  assert.ok(ticks.some((t) => /^2025-\d\d-\d\d$/.test(t)), `dates on the x axis: ${ticks}`);
  assert.equal((await page.$$('figure:first-of-type line.band-edge')).length, 6, 'two edges per axis band');
  await shot('device-time-axis');
});

test('the run page shows the lab record and the certificate, printable and as PDF', async () => {
  await post('/v1/devices/CERT1/profile', JSON.stringify({ decision_rule: 'guarded', calibration_interval_days: 365,
    tolerances: { accelerometer: { bias_m_s2: 0.05, scale_factor: 0.01, misalignment_rad: 0.02 } } }), keys.admin);
  const run = await post('/v1/devices/CERT1/runs', summaries(300), keys.write);
  await post(`/v1/devices/CERT1/runs/${run.run_id}/release`, '', keys.admin);
  await page.goto(`${base}/devices/CERT1/runs/${run.run_id}`);
  await useKey(keys.read);
  await page.waitForSelector('#lab-record');
  assert.equal((await page.$$('#lab-record tbody tr')).length, 15);
  assert.ok((await page.$$('#lab-record span.pass')).length >= 12, 'verdicts shown');
  await page.click('#certificate-html');
  const iframe = await page.waitForSelector('iframe.certificate');
  assert.equal(await iframe.getAttribute('sandbox'), '', 'the certificate is framed with no rights');
  const frame = await iframe.contentFrame();
  await frame.waitForSelector('h1');
  const text = await frame.textContent('body');
  assert.match(text, /Calibration certificate/);
  assert.match(text, /IMUCAL-\d{6}/);
  assert.match(text, /The results relate only to the item calibrated/);
  await shot('run-certificate');
  await page.click('#certificate-pdf');
  const link = await page.waitForSelector('#certificate-download');
  // The PDF was fetched with the key and offered as a download: its name and size.
  const [, kib] = (await link.textContent()).match(/IMUCAL-\d{6}\.pdf \((\d+) KiB\)/);
  assert.ok(Number(kib) > 5, `a PDF of ${kib} KiB`);
  assert.match(await link.getAttribute('href'), /^blob:/);
});

test('a rate-table run shows the gyroscope\'s lab record, with the uncertainty of each parameter', async () => {
  const { dir } = imucald.simulate('table', '--kind', 'rate_table', '--unit', '9', '--seconds', '12',
                                   '--rate-hz', '50', '--device-id', 'SIM00009');
  const manifest = readFileSync(path.join(dir, 'manifest.json'), 'utf8');
  const run = await uploadDir(dir, { kind: 'rate_table', manifest });
  await page.goto(`${base}/devices/SIM00009/runs/${run}`);
  await useKey(keys.read);
  await page.waitForSelector('#lab-record');
  const labels = await page.$$eval('#lab-record tbody tr td:first-child', (tds) => tds.map((t) => t.textContent));
  assert.equal(labels.length, 12, labels.join());
  assert.ok(labels.includes('gyroscope misalignment xy'), labels.join());
  assert.ok(!labels.some((l) => l.startsWith('accelerometer')), labels.join());
  const U = await page.$$eval('#lab-record tbody tr td:last-child', (tds) => tds.map((t) => t.textContent));
  assert.ok(U.every((u) => u !== '-'), `U of every parameter: ${U}`);
  assert.match(await page.textContent('main'), /reference_rate: the table's rates/);
  await shot('run-rate-table');
});

test('an Allan run shows its noise terms against the limits of the device\'s profile', async () => {
  await post('/v1/devices/SIM00009/profile', JSON.stringify({ decision_rule: 'simple',
    tolerances: { gyroscope: { random_walk: 1e-2 }, accelerometer: { random_walk: 1e-6 } } }), keys.admin);
  const { dir } = imucald.simulate('static', '--kind', 'allan', '--unit', '9', '--seconds', '1200',
                                   '--rate-hz', '10', '--device-id', 'SIM00009');
  const run = await uploadDir(dir, { kind: 'allan' });
  await page.goto(`${base}/devices/SIM00009/runs/${run}`);
  await useKey(keys.read);
  await page.waitForSelector('#noise-terms');
  const rows = await page.$$eval('#noise-terms tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
  const walks = rows.filter((r) => r[1] === 'random_walk');
  assert.equal(walks.length, 6, rows.join('\n'));
  // MEMS densities: the gyroscope's far below 1e-2 rad/s/sqrt(Hz), the accelerometer's far above 1e-6.
  for (const r of walks) {
    assert.equal(r[5], r[0].startsWith('Gyr') ? 'pass' : 'fail', r.join(' | '));
    // The limit in the unit the value is shown in: 1e-2 rad/s/sqrt(Hz) is 34.38 deg/sqrt(h).
    if (r[0].startsWith('Gyr')) assert.match(r[3], /^34\.38 deg\/sqrt\(h\)$/, r.join(' | '));
  }
  assert.match(await page.textContent('main'), /Noise terms judged against the device's profile: fail/);
  await shot('run-allan-limits');
});

test('the device list of 1000 devices comes in one request', async (t) => {
  const body = (i) => summaries(1000 + i, [0.01, -0.02, 0.015], `2025-${String(1 + (i % 12)).padStart(2, '0')}-01T00:00:00Z`);
  for (let i = 0; i < 1000; i += 8) {
    await Promise.all(Array.from({ length: 8 }, (_, k) =>
      post(`/v1/devices/FLEET${String(i + k).padStart(4, '0')}/runs`, body(i + k), keys.write)));
  }
  const requests = [];
  page.on('request', (r) => { if (new URL(r.url()).pathname.startsWith('/v1/')) requests.push(new URL(r.url()).pathname); });
  for (const which of ['first load', 'second load', 'third load']) {
    const started = Date.now();
    await page.goto(`${base}/`);
    await page.waitForFunction(() => document.querySelectorAll('#devices tbody tr').length > 1000);
    const ms = Date.now() - started;
    const inPage = await page.evaluate(() => window.imucalDevicesMs);
    t.diagnostic(`device list of ${await page.$$eval('#devices tbody tr', (r) => r.length)} devices, ${which}: ` +
                 `${ms} ms from navigation to the last row, ${Math.round(inPage)} ms in the page's script`);
  }
  assert.deepEqual([...new Set(requests)], ['/v1/fleet'], 'one request for the whole list');
  assert.equal(requests.length, 3, 'one per load');
  await shot('devices-1000');
});

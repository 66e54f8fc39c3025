// The dashboard end to end: Debian's chromium, driven by playwright-core, against a
// real imucald on a loopback port with a real SQLite file. Each test saves a
// screenshot in $IMUCAL_SCREENSHOTS (default build/e2e-screenshots).
// Usage: node --test tests/e2e/dashboard.test.mjs   (IMUCAL_BUILD=build)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, mkdirSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';

const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
const build = path.resolve(root, process.env.IMUCAL_BUILD || 'build');
const shots = path.resolve(root, process.env.IMUCAL_SCREENSHOTS || path.join(build, 'e2e-screenshots'));
const imucald = path.join(build, 'server/imucald');
const imucal = path.join(build, 'cli/imucal');
const work = mkdtempSync(path.join(tmpdir(), 'imucal-e2e-'));
const db = path.join(work, 'imucal.db');
let server, base, browser, page;
const keys = {};

function simulate(name, seed) {
  const dir = path.join(work, name);
  execFileSync(imucal, ['simulate', '--out', dir, '--seed', String(seed), '--seconds', '20']);
  return readdirSync(dir).filter((f) => f.endsWith('.txt')).map((f) => path.join(dir, f));
}

async function shot(name) {
  await page.screenshot({ path: path.join(shots, `${name}.png`), fullPage: true });
}

async function useKey(key) {
  await page.fill('#api-key', key);
  await page.click('#key-form button');
}

before(async () => {
  mkdirSync(shots, { recursive: true });
  for (const scope of ['read', 'write', 'admin']) {
    keys[scope] = execFileSync(imucald, ['keys', 'add', '--db', db, '--scope', scope]).toString().trim();
  }
  server = spawn(imucald, ['serve', '--db', db, '--listen', '127.0.0.1:0'], { stdio: ['ignore', 'ignore', 'pipe'] });
  base = await new Promise((resolve, reject) => {
    let seen = '';
    const timer = setTimeout(() => reject(new Error(`imucald did not start: ${seen}`)), 10000);
    server.stderr.on('data', (d) => {
      seen += d;
      const m = seen.match(/http:\/\/127\.0\.0\.1:\d+/);
      if (m) { clearTimeout(timer); resolve(m[0]); }
    });
  });
  browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
                                    args: ['--no-sandbox'] });
  page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
});

after(async () => {
  if (browser) await browser.close();
  if (server) server.kill('SIGTERM');
  rmSync(work, { recursive: true, force: true });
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
    const dir = path.join(work, `hot${t}`);
    execFileSync(imucal, ['simulate', '--out', dir, '--unit', '9', '--seed', t, '--seconds', '20',
                          '--temperature-c', t, '--device-id', 'SIM00009']);
    await uploadDir(dir);
  }
  const warm = path.join(work, 'warm');
  execFileSync(imucal, ['simulate', '--kind', 'thermal', '--out', warm, '--unit', '9', '--seconds', '1800',
                        '--rate-hz', '10', '--device-id', 'SIM00009']);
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

// Browsers on other origins: Debian's chromium (playwright-core) loads a page from
// one of two small loopback servers, and the page's script calls a real imucald
// with a key. imucald allows the first page's origin (--cors-origins): its calls
// succeed, preflight included, and it can read the exposed ETag. The second page's
// origin is not allowed: the browser refuses the answer ("Failed to fetch").
// Usage: node --test tests/e2e/cors.test.mjs   (IMUCAL_BUILD=build)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import http from 'node:http';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { startImucald } from './imucald.mjs';

let imucald, browser, allowedPage, otherPage;
const pages = [];

// A server of one empty page on a free loopback port; its origin.
async function pageServer() {
  const server = http.createServer((req, res) => {
    res.writeHead(200, { 'Content-Type': 'text/html; charset=utf-8' });
    res.end('<!doctype html><title>another origin</title>');
  });
  await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
  pages.push(server);
  return `http://127.0.0.1:${server.address().port}`;
}

before(async () => {
  allowedPage = await pageServer();
  otherPage = await pageServer();
  imucald = await startImucald('cors', ['--cors-origins', allowedPage]);
  const six = imucald.simulate('six', '--seed', '1', '--seconds', '20');
  const form = new FormData();
  for (const f of six.files) form.append('recording', new Blob([readFileSync(path.join(six.dir, f))]), f);
  const up = await fetch(`${imucald.base}/v1/devices/SIM00001/runs`,
                         { method: 'POST', headers: { Authorization: `Bearer ${imucald.keys.write}` }, body: form });
  assert.equal(up.status, 201, await up.text());
  browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
                                    args: ['--no-sandbox'] });
});

after(async () => {
  if (browser) await browser.close();
  for (const server of pages) server.close();
  imucald.stop();
});

// What a script on `origin` gets from the lookup, with the read key.
async function lookupFrom(origin) {
  const page = await browser.newPage();
  await page.goto(origin);
  const seen = await page.evaluate(async ({ base, key }) => {
    try {
      const r = await fetch(`${base}/v1/devices/SIM00001/calibration`,
                            { headers: { Authorization: `Bearer ${key}` } });
      const body = await r.json();
      return { status: r.status, etag: r.headers.get('ETag'), device: body.device };
    } catch (e) {
      return { error: String(e) };
    }
  }, { base: imucald.base, key: imucald.keys.read });
  await page.close();
  return seen;
}

test('a page on an allowed origin calls the API with a key', async () => {
  const seen = await lookupFrom(allowedPage);
  assert.equal(seen.error, undefined, seen.error);
  assert.equal(seen.status, 200);
  assert.equal(seen.device, 'SIM00001');
  assert.match(seen.etag, /^"[0-9a-f]+"$/, 'the ETag is exposed to the script');
});

test('a page on another origin is refused by the browser', async () => {
  const seen = await lookupFrom(otherPage);
  assert.match(seen.error || '', /Failed to fetch/, JSON.stringify(seen));
});

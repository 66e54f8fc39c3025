// A real imucald for the end-to-end tests: a fresh SQLite file in a temporary
// directory, a key of each scope, the server on a free loopback port.
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readdirSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';

export const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
export const build = path.resolve(root, process.env.IMUCAL_BUILD || 'build');
const imucald = path.join(build, 'server/imucald');
const imucal = path.join(build, 'cli/imucal');

// Starts imucald with `args` after its --db and --listen; resolves once it listens.
// `work` is the directory it owns; stop() ends the server and removes it.
export async function startImucald(name, args = []) {
  const work = mkdtempSync(path.join(tmpdir(), `imucal-${name}-`));
  const db = path.join(work, 'imucal.db');
  const keys = {};
  for (const scope of ['read', 'write', 'admin']) {
    keys[scope] = execFileSync(imucald, ['keys', 'add', '--db', db, '--scope', scope]).toString().trim();
  }
  const server = spawn(imucald, ['serve', '--db', db, '--listen', '127.0.0.1:0', ...args],
                       { stdio: ['ignore', 'ignore', 'pipe'] });
  const base = await new Promise((resolve, reject) => {
    let seen = '';
    const timer = setTimeout(() => reject(new Error(`imucald did not start: ${seen}`)), 10000);
    server.stderr.on('data', (d) => {
      seen += d;
      const m = seen.match(/http:\/\/127\.0\.0\.1:\d+/);
      if (m) { clearTimeout(timer); resolve(m[0]); }
    });
  });
  return {
    base, work, db, keys, port: Number(base.split(':')[2]),
    // `imucal simulate --out WORK/dir ARGS...`: the directory, and its .txt recordings.
    simulate(dir, ...simulateArgs) {
      const out = path.join(work, dir);
      execFileSync(imucal, ['simulate', '--out', out, ...simulateArgs]);
      return { dir: out, files: readdirSync(out).filter((f) => f.endsWith('.txt')).sort() };
    },
    stop() {
      server.kill('SIGTERM');
      rmSync(work, { recursive: true, force: true });
    },
  };
}

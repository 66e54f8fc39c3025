// The spec as a generated client sees it: TypeScript types generated from the spec
// a real imucald serves (openapi-typescript, pinned in package.json, its documented
// Node API with `format: binary` as Blob), an integrator's program
// (typed_client/exercise.ts, openapi-fetch) type-checked by `tsc --strict` without
// a cast, then run against the same imucald.
// Usage: node --test tests/e2e/typed_client.test.mjs   (IMUCAL_BUILD=build)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { copyFileSync, mkdirSync, readFileSync, symlinkSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import openapiTS, { astToString } from 'openapi-typescript';
import ts from 'typescript';
import { root, startImucald } from './imucald.mjs';

const here = path.join(root, 'tests/e2e');

// Every assertion the type checker would take on trust: `x as T`, `<T>x`, `x!`,
// and `any` written out.
function castsIn(file) {
  const source = ts.createSourceFile(file, readFileSync(file, 'utf8'), ts.ScriptTarget.ES2022, true);
  const found = [];
  const visit = (node) => {
    if (ts.isAsExpression(node) || ts.isTypeAssertionExpression(node) || ts.isNonNullExpression(node) ||
        node.kind === ts.SyntaxKind.AnyKeyword) {
      found.push(`${source.getLineAndCharacterOfPosition(node.getStart()).line + 1}: ${node.getText()}`);
    }
    ts.forEachChild(node, visit);
  };
  visit(source);
  return found;
}
let imucald;

before(async () => { imucald = await startImucald('typed-client'); });
after(() => imucald.stop());

test('a client generated from the served spec compiles strictly and works', async () => {
  const dir = path.join(imucald.work, 'client');
  mkdirSync(dir);
  const blob = ts.factory.createTypeReferenceNode(ts.factory.createIdentifier('Blob'));
  const ast = await openapiTS(new URL(`${imucald.base}/openapi.json`), {
    transform(schema) { return schema.format === 'binary' ? blob : undefined; },
  });
  writeFileSync(path.join(dir, 'api.d.ts'), astToString(ast));
  copyFileSync(path.join(here, 'typed_client/exercise.ts'), path.join(dir, 'exercise.ts'));
  symlinkSync(path.join(here, 'node_modules'), path.join(dir, 'node_modules'));
  writeFileSync(path.join(dir, 'package.json'), '{"type": "module"}\n');
  writeFileSync(path.join(dir, 'tsconfig.json'), JSON.stringify({
    compilerOptions: {
      strict: true, noUncheckedIndexedAccess: true, exactOptionalPropertyTypes: true,
      target: 'es2022', module: 'es2022', moduleResolution: 'bundler', lib: ['es2022', 'dom'],
      skipLibCheck: true, outDir: 'out',
    },
    files: ['exercise.ts'],
  }));
  try {
    execFileSync(process.execPath, [path.join(here, 'node_modules/typescript/bin/tsc'), '-p', dir],
                 { cwd: dir, encoding: 'utf8' });
  } catch (e) {
    assert.fail(`tsc --strict refused the program:\n${e.stdout}${e.stderr}`);
  }
  assert.deepEqual(castsIn(path.join(dir, 'exercise.ts')), [], 'the program casts');

  const six = imucald.simulate('six', '--seed', '1', '--seconds', '20');
  const recordings = six.files.map((f) => ({ name: f, text: readFileSync(path.join(six.dir, f), 'utf8') }));
  const { exercise } = await import(path.join(dir, 'out/exercise.js'));
  const seen = await exercise(imucald.base, imucald.keys.write, imucald.keys.read, recordings);
  assert.equal(seen.run_id, '1');
  assert.equal(seen.summaries_run_id, '2');
  assert.deepEqual(seen.devices, ['SIM00001']);
  assert.match(seen.etag, /^"[0-9a-f]+"$/);
  assert.equal(seen.not_modified, 304);
  assert.equal(seen.history, 2);
  assert.deepEqual(seen.drift_runs, 2);
  assert.match(seen.px4_first_line, /^# imucal calibration of device SIM00001/);
  assert.equal(seen.pointer, '#/latitude_deg');
  assert.equal(seen.problem_type, '/problems/invalid-input');
  assert.match(seen.spec_version, /^3\.1\./);
});

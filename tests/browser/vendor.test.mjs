// The uPlot files the server sends are exactly those of the version package-lock.json pins.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { vendorDiff } from './vendor.mjs';
import { ROOT } from './harness.mjs';

test('static/vendor/ is the uplot of package-lock.json', () => {
  const lock = JSON.parse(readFileSync(path.join(ROOT, 'package-lock.json'), 'utf8'));
  const installed = JSON.parse(readFileSync(path.join(ROOT, 'node_modules', 'uplot', 'package.json'), 'utf8'));
  assert.equal(installed.version, lock.packages['node_modules/uplot'].version, 'node_modules matches the lock file (npm ci)');
  assert.deepEqual(vendorDiff(), [], 'run `node tests/browser/vendor.mjs` to refresh static/vendor/');
  const head = readFileSync(path.join(ROOT, 'static', 'vendor', 'uPlot.iife.min.js'), 'utf8').slice(0, 80);
  assert.ok(head.includes(`v${installed.version}`), head);
});

// The chart library served by phevlife: static/vendor/ holds a copy of the files of the uplot
// package that package-lock.json pins (committed, so that `phevlife serve` needs no Node.js or
// network at run time). `node tests/browser/vendor.mjs` refreshes the copy after `npm ci` (run it
// after changing the uplot version); `--check` exits 1 when the copy differs from node_modules.
import { readFileSync, writeFileSync, mkdirSync, existsSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
export const VENDOR_FILES = ['uPlot.iife.min.js', 'uPlot.min.css'];
const SRC = path.join(ROOT, 'node_modules', 'uplot', 'dist');
const DST = path.join(ROOT, 'static', 'vendor');

export function vendorDiff() {
  const diff = [];
  for (const f of VENDOR_FILES) {
    const src = path.join(SRC, f);
    const dst = path.join(DST, f);
    if (!existsSync(src)) diff.push(`${src} is missing (run npm ci)`);
    else if (!existsSync(dst) || !readFileSync(src).equals(readFileSync(dst))) diff.push(`static/vendor/${f} differs from node_modules/uplot/dist/${f}`);
  }
  return diff;
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  if (process.argv.includes('--check')) {
    const d = vendorDiff();
    for (const line of d) console.error(line);
    process.exit(d.length ? 1 : 0);
  }
  mkdirSync(DST, { recursive: true });
  for (const f of VENDOR_FILES) writeFileSync(path.join(DST, f), readFileSync(path.join(SRC, f)));
  console.log(`static/vendor/: ${VENDOR_FILES.join(', ')} from uplot ${JSON.parse(readFileSync(path.join(ROOT, 'node_modules', 'uplot', 'package.json'), 'utf8')).version}`);
}

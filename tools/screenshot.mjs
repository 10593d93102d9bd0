// Screenshots of dashboard views for the documentation (docs/figures/), in Debian's Chromium:
//   node tools/screenshot.mjs URL OUT.png [--ready SELECTOR] [--click SELECTOR] [--width 1440]
// URL is the dashboard's, optionally with the token first: http://127.0.0.1:8080/#token=T#/view?..;
// the page is opened at the token's URL (which stores it), then at the view, and shot full-page
// once SELECTOR (default body) is present and, after an optional click, the network is idle.
import { chromium } from 'playwright-core';
import { CHROMIUM, CHROMIUM_ARGS } from '../tests/browser/harness.mjs';

const [url, out, ...rest] = process.argv.slice(2);
if (!url || !out) {
  console.error('usage: node tools/screenshot.mjs URL OUT.png [--ready SEL] [--click SEL] [--width W]');
  process.exit(2);
}
const opt = { ready: 'body', click: null, width: 1440 };
for (let i = 0; i < rest.length; i += 2) opt[rest[i].replace(/^--/, '')] = rest[i + 1];

const cut = url.indexOf('#');
const origin = cut < 0 ? url : url.slice(0, cut);
const fragment = cut < 0 ? '' : url.slice(cut + 1);
const token = /^token=([^&#]+)/.exec(fragment);
const view = /#(\/.*)$/.exec(fragment) || /^(\/.*)$/.exec(fragment);
const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
try {
  const page = await browser.newPage({ viewport: { width: Number(opt.width), height: 900 } });
  if (token) await page.goto(`${origin}#token=${token[1]}`);
  await page.goto(`${origin}#${view ? view[1] : '/runs'}`);
  await page.waitForSelector(opt.ready, { timeout: 60000 });
  if (opt.click) await page.click(opt.click);
  await page.waitForLoadState('networkidle');
  await page.waitForTimeout(300);
  await page.screenshot({ path: out, fullPage: true });
  console.log(`wrote ${out}`);
} finally {
  await browser.close();
}

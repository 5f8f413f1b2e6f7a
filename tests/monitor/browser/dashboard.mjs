// Loads hil-monitor serve's page in Debian's headless Chromium (never a downloaded browser) while a
// run is going, and checks what a person would see: the plots draw and advance, the participants
// are RUNNING. Also checks the JSON endpoints the page uses.
//   node dashboard.mjs --url http://127.0.0.1:PORT/ | --url-file FILE  --out DIR --expect clock,...
//                      [--ready FILE] [--profile DIR] [--scenario NAME] [--wait-s 30]
//                      [--figure PATH] [--figure-at-t S]
// --ready FILE: written once the browser is up (the caller starts the run then); --url-file FILE:
// where the URL will be written once the server listens.
// --profile DIR: Chromium's user data folder, fresh (default: a new temporary folder).
// Writes DIR/dashboard-1.png and DIR/dashboard-2.png (and, with --figure, PATH: the second one):
// the second once the page has moved on from the first (a newer step, a redraw, new pixels in every
// plot), however long the loop takes for that, up to --wait-s.
// Exit 0 and a "PASS" line, or 1 and "FAIL: why". Every wait is for a condition, bounded by
// --wait-s; none is a fixed pause standing in for one.
import { chromium } from 'playwright-core';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, copyFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((pairs, a, i, all) => {
    if (a.startsWith('--')) pairs.push([a.slice(2), all[i + 1]]);
    return pairs;
  }, []));
let url = args.url;
const out = args.out;
const expect = (args.expect || '').split(',').filter(Boolean);
const waitS = Number(args['wait-s'] || 30);
const figureAtT = Number(args['figure-at-t'] || 0);
if ((!url && !args['url-file']) || !out) {
  console.error('usage: node dashboard.mjs --url URL|--url-file FILE --out DIR [--expect a,b] ...');
  process.exit(2);
}
let origin = url ? new URL(url).origin : null;
const started = Date.now();
const log = (msg) => console.error(`[${((Date.now() - started) / 1000).toFixed(1)} s] ${msg}`);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
let context = null;
let userDataDir = null;

async function fail(why) {
  console.log(`FAIL: ${why}`);
  if (context) await context.close().catch(() => {});
  if (userDataDir) rmSync(userDataDir, { recursive: true, force: true });
  process.exit(1);
}

// waitFor(what, seconds, fn[, describe]): polls fn every 100 ms until it returns truthy; on a
// timeout, fails with describe()'s account of what there was.
async function waitFor(what, seconds, fn, describe) {
  const end = Date.now() + seconds * 1000;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) {
      const seen = describe ? ` (seen: ${await describe()})` : '';
      await fail(`timed out after ${seconds} s waiting for ${what}${seen}`);
    }
    await sleep(100);
  }
}

async function getJson(path) {
  const r = await fetch(origin + path, { signal: AbortSignal.timeout(5000) });
  if (!r.ok) await fail(`${path}: HTTP ${r.status}`);
  return r.json();
}

// --- The page, in headless Chromium -----------------------------------------------------------
// A fresh profile: --profile DIR (made here; must not exist) or a new temporary folder.
if (args.profile) {
  mkdirSync(args.profile);
  userDataDir = args.profile;
} else {
  userDataDir = mkdtempSync(join(tmpdir(), 'hil-dashboard-chromium-'));
}
context = await chromium.launchPersistentContext(userDataDir, {
  executablePath: '/usr/bin/chromium',
  headless: true,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  viewport: { width: 1280, height: 900 },
  deviceScaleFactor: 1,
  timeout: 30000,
});
const page = context.pages()[0] || (await context.newPage());
const problems = [];
page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
page.on('request', (r) => {
  // Everything the page loads must come from hil-monitor itself (no CDN, no other host).
  if (!r.url().startsWith(origin + '/') && !r.url().startsWith('data:')) {
    problems.push(`request to another origin: ${r.url()}`);
  }
});
page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
// The browser is up before the run starts (the shell test waits for this file): Chromium's
// start-up is the heaviest moment, and on two cores it must not take the CPU from a running loop.
if (args.ready) writeFileSync(args.ready, 'ready\n');
log('browser up');
if (!url) {
  // The server comes later (it joins the running loop): its URL, when it is listening.
  url = await waitFor(`a URL in ${args['url-file']}`, waitS, () => {
    try {
      const text = readFileSync(args['url-file'], 'utf8').trim();
      return /^http:\/\/127\.0\.0\.1:\d+\/$/.test(text) ? text : null;
    } catch (e) {
      return null;
    }
  });
  origin = new URL(url).origin;
}
await page.goto(url, { waitUntil: 'load', timeout: 15000 });
log(`page loaded from ${url}`);
const state = () => page.evaluate(() => ({
  lastStep: window.hilDashboard.lastStep, lastT: window.hilDashboard.lastT,
  points: window.hilDashboard.points, updates: window.hilDashboard.updates,
  errors: window.hilDashboard.errors, plots: window.hilDashboard.plots,
  participants: window.hilDashboard.participants,
}));
await waitFor('the page to plot data and list the participants', waitS, async () => {
  const s = await state();
  const running = new Set(s.participants.filter((p) => p.state === 'RUNNING').map((p) => p.name));
  return s.points >= 20 && s.plots.every((p) => p.drawn) && expect.every((n) => running.has(n)) &&
    s.lastT >= figureAtT;
}, async () => {
  await page.screenshot({ path: join(out, 'dashboard-timeout.png') }).catch(() => {});
  return JSON.stringify(await state()) + (problems.length ? ' problems: ' + problems.join('; ') : '');
});

// --- The JSON endpoints, from Node, while the page runs ----------------------------------------
const first = await waitFor('points in /api/series', waitS, async () => {
  const s = await getJson('/api/series?since=0&epoch=0');
  return s.count >= 20 ? s : null;
});
const columns = Object.keys(first.columns);
for (const c of columns) {
  if (first.columns[c].length !== first.count) {
    await fail(`/api/series: column ${c} has ${first.columns[c].length} values, count ${first.count}`);
  }
}
for (const c of ['seq', 'step', 't_s', 'gamma_rad', 'gamma_d_rad', 'e_rad', 'u_rad', 'delta_rad',
  'theta_rad', 'q_radps', 'zeta', 'nussbaum', 'delta_hat1', 'w1_norm']) {
  if (!columns.includes(c)) await fail(`/api/series: no column ${c} (has ${columns})`);
}
if (!first.reset) await fail('/api/series with epoch 0 must be a reset');
// The points after first.next: asked for until there are some (the loop may be slow), and each
// answer must hold only newer points (never a reset, never an older one).
const newer = (s) => {
  if (s.reset || s.from !== first.next) {
    return `expected only new points, got from ${s.from} reset ${s.reset}`;
  }
  if (s.count > 0 && !(s.columns.step[0] > first.columns.step[first.count - 1])) {
    return `point of step ${s.columns.step[0]} not newer than step ${first.columns.step[first.count - 1]}`;
  }
  return null;
};
let lastSeries = null;
const more = await waitFor(`points after ${first.next} in /api/series`, waitS, async () => {
  lastSeries = await getJson(`/api/series?since=${first.next}&epoch=${first.epoch}`);
  const wrong = newer(lastSeries);
  if (wrong) await fail(`/api/series?since=${first.next}: ${wrong}`);
  return lastSeries.count > 0 ? lastSeries : null;
}, async () => JSON.stringify({ from: lastSeries?.from, count: lastSeries?.count, reset: lastSeries?.reset }));
const status = await getJson('/api/status');
for (const key of ['server', 'run', 'loop', 'participants', 'clock_overruns', 'metrics']) {
  if (!(key in status)) await fail(`/api/status: no key ${key}`);
}
if (args.scenario && (!status.run || status.run.scenario !== args.scenario)) {
  await fail(`/api/status: scenario ${status.run && status.run.scenario}, expected ${args.scenario}`);
}
const notFound = await fetch(origin + '/no/such', { signal: AbortSignal.timeout(5000) });
if (notFound.status !== 404) await fail(`/no/such: HTTP ${notFound.status}, expected 404`);
log(`endpoints: ${first.count} points, then ${more.count} newer ones; ${status.participants.length} participants`);

// Read-only: assigning to the view must not change it.
const readOnly = await page.evaluate(() => {
  const before = window.hilDashboard.lastStep;
  try { window.hilDashboard.lastStep = -1; } catch (e) { /* strict mode: a TypeError */ }
  return window.hilDashboard.lastStep === before;
});
if (!readOnly) await fail('window.hilDashboard can be written');

const plotIds = (await state()).plots.map((p) => p.id);
// The pixels of every plot: its dygraph canvases, read in the page (a PNG data URL each).
const canvasPixels = () => page.evaluate((ids) => Object.fromEntries(ids.map((id) => [id,
  Array.from(document.querySelectorAll(`#plot-${id} canvas`)).map((c) => c.toDataURL()).join('|')])),
plotIds);
// The screenshot first, then what the page holds: the state and pixels read are those of the
// picture or newer, so a page that moved on from the first snapshot's also moved on from its picture.
async function snapshot(n) {
  await page.screenshot({ path: join(out, `dashboard-${n}.png`), timeout: 20000 });
  const s = await state();
  const canvases = await canvasPixels();
  const table = await page.locator('#participants tbody').innerText({ timeout: 10000 });
  return { s, canvases, table };
}
const a = await snapshot(1);
// The second picture once the page has moved on from the first: a newer step, a redraw, and new
// pixels in every plot (a condition, however fast the loop is; not a fixed pause).
const t1 = Date.now();
await waitFor('the page to move on from the first screenshot (newer step, redraw, every plot new)',
  waitS, async () => {
    const s = await state();
    if (!(s.lastStep > a.s.lastStep && s.updates > a.s.updates)) return false;
    const canvases = await canvasPixels();
    return plotIds.every((id) => canvases[id] !== a.canvases[id]);
  }, async () => {
    const s = await state();
    const canvases = await canvasPixels();
    const same = plotIds.filter((id) => canvases[id] === a.canvases[id]);
    return `lastStep ${a.s.lastStep} -> ${s.lastStep}, updates ${a.s.updates} -> ${s.updates}, ` +
      `plots unchanged: ${same}`;
  });
const gapS = (Date.now() - t1) / 1000;
const b = await snapshot(2);

if (!(b.s.lastStep > a.s.lastStep)) await fail(`lastStep did not grow: ${a.s.lastStep} -> ${b.s.lastStep}`);
if (!(b.s.updates > a.s.updates)) await fail(`no redraw: updates ${a.s.updates} -> ${b.s.updates}`);
const unchanged = plotIds.filter((id) => a.canvases[id] === b.canvases[id]);
const blank = plotIds.filter((id) => a.canvases[id].length < 1000);
if (blank.length > 0) await fail(`plots without a canvas or with an empty one: ${blank}`);
if (unchanged.length > 0) await fail(`plots whose pixels did not change: ${unchanged}`);
for (const name of expect) {
  const line = b.table.split('\n').find((l) => l.split(/\s+/)[0] === name);
  if (!line || !/\bRUNNING\b/.test(line)) {
    await fail(`participant table: no RUNNING ${name}:\n${b.table}`);
  }
}
if (b.s.errors > 0) await fail(`the page saw ${b.s.errors} failed polls`);
if (problems.length > 0) await fail(problems.join('; '));
if (args.figure) copyFileSync(join(out, 'dashboard-2.png'), args.figure);
await context.close();
rmSync(userDataDir, { recursive: true, force: true });
console.log(`PASS: dashboard: lastStep ${a.s.lastStep} -> ${b.s.lastStep} (moved on in ${gapS.toFixed(1)} s), ` +
  `updates ${a.s.updates} -> ${b.s.updates}, ${b.s.points} points, ${plotIds.length} plots redrawn, ` +
  `participants RUNNING: ${expect.join(' ')}`);

// spray-dashboard in a real browser: Debian's chromium, headless, driven by playwright-core.
// Starts spray-rigd --sim --time real (DDS on loopback, commands enabled) and the
// dashboard, opens the page and checks what an operator relies on:
//   the pressure figure and the charts update; without the token a command is refused and the
//   page says so; with it, a section toggle and a target-rate change reach the daemon and show in
//   Status, on one command line; the job totals from Status grow while spraying and freeze when
//   spraying stops; the applied rate is neither shown nor charted below the daemon's minimum
//   speed; stopping the daemon shows "stale", restarting it recovers without a reload;
//   with --task/--nmea/--job, the field map follows spray-task (gpsd fed by gpsfake).
// Saves screenshots in --out. With --doc-screenshot FILE it only waits until the field pass is
// at --doc-at seconds (default 33, after the headland), saves FILE and exits. --attach URL
// --hold S only holds a page on a running dashboard for S seconds (tools/bench/dashboard_figures.sh).
import { spawn, execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const k of ['daemon', 'dashboard', 'config', 'scenario', 'npm-dir'])
  if (!args[k]) { console.error(`missing --${k}`); process.exit(2); }
const require = createRequire(path.resolve(args['npm-dir'], 'package.json'));
const { chromium } = require('playwright-core');
const CHROMIUM = process.env.SPRAY_CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(CHROMIUM)) { console.error(`FAIL: no browser at ${CHROMIUM} (apt-get install chromium)`); process.exit(1); }

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'spray-dashboard-test-'));
const out = args.out || tmp;
fs.mkdirSync(out, { recursive: true });
const domain = 200 + (process.pid % 30);  // tests/dds uses 0 and 100-199
const token = 'browser-test-token-' + Math.random().toString(36).slice(2, 12);
fs.writeFileSync(path.join(tmp, 'token'), token + '\n', { mode: 0o600 });
const children = new Set();
let browser = null;
let passed = 0;

function start(name, cmd, argv) {
  const log = fs.openSync(path.join(tmp, name + '.log'), 'a');
  const p = spawn(cmd, argv, { stdio: ['ignore', log, log] });
  children.add(p);
  p.on('exit', () => children.delete(p));
  return p;
}
async function stop(p) {
  if (p.exitCode !== null || p.signalCode !== null) return;
  const done = new Promise((r) => p.once('exit', r));
  p.kill('SIGTERM');
  await done;
}
async function cleanup() {
  if (browser) await browser.close().catch(() => {});
  for (const p of children) p.kill('SIGKILL');
}
async function fail(msg) {
  console.log('FAIL: ' + msg);
  for (const f of fs.readdirSync(tmp).filter((f) => f.endsWith('.log')))
    console.log(`--- ${f}\n` + fs.readFileSync(path.join(tmp, f), 'utf8').split('\n').slice(-15).join('\n'));
  await cleanup();
  process.exit(1);
}
const tStart = Date.now();
function ok(msg) { passed++; console.log(`ok (${((Date.now() - tStart) / 1000).toFixed(1)} s): ` + msg); }
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function until(what, pred, timeoutMs) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await pred().catch(() => false);
    if (v) return v;
    if (Date.now() > end) await fail(what + ` (not within ${timeoutMs / 1000} s)`);
    await sleep(100);
  }
}
function freePort() {
  return new Promise((resolve) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

// The checks run at the simulated rig's steady 2 m/s (no scenario): a scenario's own events, or
// its 2.8 m/s leg near the pressure limit (where closing a section trips the hard over-pressure
// fault), would decide what the commands show. The screenshot for docs/ is of the field pass.
const daemonArgs = ['--config', args.config, '--sim', '--time', 'real', '--duration', '120', '--quiet',
  '--set', 'dds.enabled=true', '--set', 'dds.commands_enabled=true', '--set', `dds.domain=${domain}`]
  .concat(args['doc-screenshot'] ? ['--scenario', args.scenario] : []);
const startDaemon = () => start('daemon', args.daemon, daemonArgs);

try {
  // --attach URL: only the browser, on a dashboard someone else started (the figures script).
  let daemon = args.attach ? null : startDaemon();
  const port = await freePort();
  if (!args.attach)
    start('dashboard', args.dashboard, ['--listen', `127.0.0.1:${port}`, '--domain', String(domain),
      '--stream-hz', '50', '--commands-enabled', '--token-file', path.join(tmp, 'token')]
      .concat(args.job ? ['--job', args.job] : []));
  const url = args.attach || `http://127.0.0.1:${port}/`;
  await until('the dashboard has the daemon\'s Status', async () => (await fetch(url + 'api/status')).status === 200, 15000);
  const t0 = Date.now();  // about the field pass' t = 0

  browser = await chromium.launchPersistentContext(fs.mkdtempSync(path.join(tmp, 'profile-')), {
    executablePath: CHROMIUM, headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    viewport: { width: 1280, height: 800 }, deviceScaleFactor: 1,
  });
  const page = browser.pages()[0] || await browser.newPage();
  console.log(`browser up after ${((Date.now() - tStart) / 1000).toFixed(1)} s`);
  const external = [];
  page.on('request', (r) => { if (!r.url().startsWith(url)) external.push(r.url()); });
  const consoleErrors = [];
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(url);
  await page.evaluate(() => { window.__loadedOnce = true; });

  if (args.hold) {  // tools/bench/dashboard_figures.sh: one browser on the stream for S seconds
    await until('first frame', async () => page.evaluate(() => window.sprayDashboard.frames > 0), 10000);
    const f0 = await page.evaluate(() => window.sprayDashboard.frames);
    const start = Date.now();
    console.log('HOLD_START');
    await sleep(Number(args.hold) * 1000);
    const f1 = await page.evaluate(() => window.sprayDashboard.frames);
    const seconds = (Date.now() - start) / 1000;
    console.log(`HOLD_END frames=${f1 - f0} seconds=${seconds.toFixed(3)} hz=${((f1 - f0) / seconds).toFixed(2)}`);
    await cleanup();
    process.exit(0);
  }
  if (args['doc-screenshot']) {
    const at = Number(args['doc-at'] || 33);
    const wait = at * 1000 - (Date.now() - t0);
    if (wait > 0) await sleep(wait);
    await page.screenshot({ path: args['doc-screenshot'] });
    console.log(`saved ${args['doc-screenshot']} at field-pass t = ${((Date.now() - t0) / 1000).toFixed(1)} s`);
    await cleanup();
    process.exit(0);
  }

  // 1. The pressure figure and the charts update.
  await until('a numeric pressure figure', async () => /^\d+\.\d\d$/.test(await page.textContent('#pressure-value')), 10000);
  const chartState = () => page.$$eval('.chart', (els) => els.map((e) => [Number(e.dataset.points || 0), Number(e.dataset.lastT || 0)]));
  const before = await chartState();
  // The figure is the newest sample's, and the samples keep coming (6 looks over 1.5 s).
  const seen = new Set();
  let lastT = 0;
  for (let i = 0; i < 6; i++) {
    // Each look waits for the next sample (up to 3 s: a loaded machine can hold the stream back).
    let look = null;
    await until(`a new sample after t ${lastT}`, async () => {
      look = await page.evaluate(() => {
        const f = window.sprayDashboard.lastFrame;
        return [document.getElementById('pressure-value').textContent, f.p.toFixed(2), f.t];
      });
      return look[2] > lastT;
    }, 3000);
    const [text, expected, t] = look;
    if (text !== expected) await fail(`pressure figure ${text}, newest sample ${expected}`);
    lastT = t;
    seen.add(text);
    await sleep(250);
  }
  const after = await chartState();
  for (let i = 0; i < after.length; i++)
    if (!(after[i][1] > before[i][1] + 1 && after[i][0] > 50))  // six looks 250 ms apart
      await fail(`chart ${i} did not advance: ${before[i]} -> ${after[i]}`);
  ok(`pressure figure follows the newest sample (${[...seen].join(', ')} bar), all 4 charts advance (${after[0][0]} points)`);
  if (await page.getAttribute('#conn', 'class') !== 'badge conn-live') await fail('not shown as live');

  // 2. Without the token, a command is refused and the page says so.
  await page.click('#section-3');
  await until('the refusal shown', async () => (await page.getAttribute('#command-result', 'data-status')) === '401', 5000);
  const refusal = await page.textContent('#command-result');
  if (!/refused \(401\)/.test(refusal)) await fail(`refusal text: ${refusal}`);
  if (await page.getAttribute('#section-3', 'data-on') !== '1') await fail('section 4 changed without a token');
  ok(`command without token refused: "${refusal}"`);

  // 3. With the token: a section toggle reaches the daemon (its telemetry and Status show it).
  await page.fill('#token-input', token);
  await page.dispatchEvent('#token-input', 'change');
  await page.click('#section-3');
  await until('the daemon\'s acceptance', async () => (await page.getAttribute('#command-result', 'data-status')) === '200', 5000);
  await until('section 4 shown closed', async () => (await page.getAttribute('#section-3', 'data-on')) === '0', 5000);
  for (let i = 0; i < 3; i++)
    if (await page.getAttribute(`#section-${i}`, 'data-on') !== '1') await fail(`section ${i + 1} closed too`);
  let s = await (await fetch(url + 'api/status')).json();
  if (!s.last_command.accepted || s.last_command.sequence === 0) await fail(`Status last_command ${JSON.stringify(s.last_command)}`);
  await until('the daemon\'s answer on the page', async () => (await page.textContent('#command-result')).includes('accepted by spray-rigd'), 5000);
  if (await page.$('#last-command')) await fail('a second command status line is on the page');
  ok(`section toggle accepted by spray-rigd (Status: #${s.last_command.sequence} ${s.last_command.reason}), telemetry shows S4 closed`);

  // 4. A target-rate change.
  const setBefore = Number(await page.textContent('#pressure-set'));
  await page.fill('#target-rate-input', '250');
  await page.click('#target-rate-send');
  await until('target 250 shown', async () => (await page.textContent('#rate-target')) === '250', 5000);
  s = await (await fetch(url + 'api/status')).json();
  if (s.operating_point.target_rate_lpha !== 250) await fail(`Status target ${s.operating_point.target_rate_lpha}`);
  // The higher rate needs a higher pressure: the figure follows the rig there.
  await until('the pressure figure following the new set point', async () => {
    const [p, set] = await page.evaluate(() => [Number(document.getElementById('pressure-value').textContent),
      Number(document.getElementById('pressure-set').textContent)]);
    return set > setBefore + 0.5 && Math.abs(p - set) < 0.3;
  }, 10000);
  ok(`target rate 250 L/ha reaches the daemon: Status and the page show it; set point ${setBefore} -> ` +
     `${await page.textContent('#pressure-set')} bar, pressure ${await page.textContent('#pressure-value')} bar`);

  // 5. A value out of range: the daemon's reason is shown.
  await page.fill('#target-rate-input', '5000');
  await page.click('#target-rate-send');
  await until('the rejection shown', async () => (await page.getAttribute('#command-result', 'data-status')) === '422', 5000);
  const rejection = await page.textContent('#command-result');
  if (!rejection.includes('5000')) await fail(`rejection text without the value: ${rejection}`);
  ok(`out-of-range rate rejected by the daemon, reason shown: "${rejection}"`);
  await page.screenshot({ path: path.join(out, 'dashboard-live.png') });

  // 5b. Job totals (from the daemon's Status, counted from measured pressure, speed and section
  // feedback): they grow while spraying and freeze when spraying stops.
  const job = () => page.evaluate(() => ['job-area', 'job-volume', 'job-time'].map(
    (id) => Number(document.getElementById(id).dataset.value)));
  await until('job totals on the page', async () => (await job()).every((v) => v > 0), 5000);
  const j0 = await job();
  await sleep(1500);
  await until('job totals growing while spraying', async () => {
    const j = await job();
    return j.every((v, i) => v > j0[i]);
  }, 5000);
  const j1 = await job();
  const sApi = await (await fetch(url + 'api/status')).json();
  if (!(sApi.job && sApi.job.volume_l > 0)) await fail(`Status job totals ${JSON.stringify(sApi.job)}`);
  await page.click('#spray-toggle');  // spray off
  await until('spray off shown', async () => (await page.getAttribute('#spray-toggle', 'data-on')) === '0', 5000);
  // The section valves close and the pressure's last flow is counted; then nothing moves.
  let jStop = null;
  await until('job totals settled after spray off', async () => {
    const a = await job();
    await sleep(1200);
    const b = await job();
    jStop = b;
    return a.every((v, i) => v === b[i]);
  }, 8000);
  await sleep(2000);
  const jFrozen = await job();
  if (!jFrozen.every((v, i) => v === jStop[i])) await fail(`job totals moved after spraying stopped: ${jStop} -> ${jFrozen}`);
  const mean = jFrozen[1] / (jFrozen[0] * 1);
  ok(`job totals grew while spraying (${j0.map((v) => v.toFixed(4))} -> ${j1.map((v) => v.toFixed(4))}: ha, L, s) ` +
     `and froze after spray off at ${jFrozen.map((v) => v.toFixed(4))} (mean ${mean.toFixed(0)} L/ha)`);
  await page.click('#spray-toggle');  // spray on again
  await until('spray on again', async () => (await page.getAttribute('#spray-toggle', 'data-on')) === '1', 5000);

  // 5c. The applied rate is not charted (null) below the daemon's minimum speed, and is above it.
  const rateCheck = await page.evaluate(() => {
    const d = window.sprayDashboard, min = d.lastStatus.job.rate_min_speed_mps;
    let below = 0, shownBelow = 0, above = 0, shownAbove = 0;
    for (let i = 0; i < d.buf.t.length; i++) {
      if (d.buf.v[i] === null) continue;
      if (d.buf.v[i] < min) { below++; if (d.buf.rate[i] !== null) shownBelow++; } else { above++; if (d.buf.rate[i] !== null) shownAbove++; }
    }
    return { min, below, shownBelow, above, shownAbove };
  });
  if (rateCheck.shownBelow > 0 || rateCheck.shownAbove === 0) await fail(`applied rate chart: ${JSON.stringify(rateCheck)}`);
  ok(`applied rate charted only at or above ${rateCheck.min} m/s (${rateCheck.shownAbove} samples above, ` +
     `${rateCheck.below} below it and not charted)`);

  // 5d. Section valves panel: the learnt dead time beside the switching times and the return
  // valve's delay, rendered from the daemon's Status (the page's last one, read with the table).
  const valves = await until('the section valves panel with dead times', async () => {
    const r = await page.evaluate(() => {
      const v = window.sprayDashboard.lastStatus.section_valves;
      const cells = (c) => [...document.querySelectorAll('#valves-table tbody td.' + c)].map((td) => td.textContent);
      return { v, open: cells('dead-open'), close: cells('dead-close'), visible: !document.getElementById('valves-panel').hidden,
        lower: document.getElementById('return-delay-lower').textContent,
        raise: document.getElementById('return-delay-raise').textContent,
        line: !document.getElementById('return-delay-line').hidden };
    });
    return r.visible && r.v && r.v.sections.length > 0 && r.open.length === r.v.sections.length ? r : false;
  }, 5000);
  {
    const v = valves.v;
    const f3 = (x) => Number(x).toFixed(3);
    for (const [i, x] of v.sections.entries()) {
      for (const [d, text] of [['open', valves.open[i]], ['close', valves.close[i]]]) {
        const onsets = x[d + '_dead_onsets'];
        if (!(d + '_dead_hi_s' in x) || typeof onsets !== 'number') await fail(`Status section ${i + 1} has no ${d} dead time: ${JSON.stringify(x)}`);
        const want = v.dead_told ? f3(x[d + '_dead_s']) + ' told'
          : onsets === 0 ? '≤ ' + f3(x[d + '_dead_hi_s']) + ' prior'
            : f3(x[d + '_dead_s']) + ' [' + f3(x[d + '_dead_lo_s']) + '–' + f3(x[d + '_dead_hi_s']) + '] ×' + onsets;
        if (text !== want) await fail(`section ${i + 1} ${d} dead time shown "${text}", Status says "${want}"`);
      }
    }
    const rd = v.return_delay;
    if (!rd || !valves.line || !(rd.lower.identified_s > 0) || !(rd.raise.identified_s > 0))
      await fail(`return valve delay not on Status/page: ${JSON.stringify(rd)}`);
    for (const [d, text] of [['lower', valves.lower], ['raise', valves.raise]])
      if (!text.includes('identified ' + f3(rd[d].identified_s)) ||
          (rd[d].learnt_s !== null && !text.includes(f3(rd[d].learnt_s))) || (rd[d].learnt_s === null && !text.startsWith('not learnt')))
        await fail(`return valve ${d} delay shown "${text}", Status ${JSON.stringify(rd[d])}`);
    ok(`section valves: dead times shown for ${v.sections.length} sections (S1 "${valves.open[0]}" / "${valves.close[0]}"), ` +
       `return valve delay lowering "${valves.lower}", raising "${valves.raise}"`);
  }

  // 6. The daemon stops: "stale". It comes back: live again, same page.
  await stop(daemon);
  await until('"stale" shown after the daemon stopped', async () =>
    (await page.evaluate(() => document.body.classList.contains('stale'))) &&
    (await page.textContent('#conn')) === 'STALE' && await page.isVisible('#stale-banner'), 6000);
  await page.screenshot({ path: path.join(out, 'dashboard-stale.png') });
  ok('daemon stopped: the page shows STALE');
  daemon = startDaemon();
  await until('live again after the daemon restarted', async () =>
    !(await page.evaluate(() => document.body.classList.contains('stale'))) && (await page.textContent('#conn')) === 'LIVE', 20000);
  if (!(await page.evaluate(() => window.__loadedOnce === true))) await fail('the page was reloaded');
  await until('new data after the restart', async () => /^\d+\.\d\d$/.test(await page.textContent('#pressure-value')), 5000);
  ok('daemon restarted: live again without a reload');

  // 7. Field job map (with --task/--nmea/--job): spray-task on gpsfake's replay of the job's route
  // publishes TaskState; the map shows the field, and the vehicle, boom and totals move.
  if (args.task && args.nmea && args.job) {
    execFileSync(args.nmea, ['--job', args.job, '--out', path.join(tmp, 'route.nmea'), '--lead-in', '1']);
    const gport = await freePort();
    const gpsfake = spawn('gpsfake', ['-q', '-1', '-c', '0.025', '-P', String(gport), path.join(tmp, 'route.nmea')],
      { stdio: 'ignore', detached: true, env: { ...process.env, PATH: process.env.PATH + ':/usr/sbin' } });
    const killGpsfake = () => { try { process.kill(-gpsfake.pid, 'SIGKILL'); } catch (e) { /* gone */ } };
    process.on('exit', killGpsfake);
    start('task', args.task, ['--job', args.job, '--gpsd', `127.0.0.1:${gport}`, '--domain', String(domain)]);
    await until('the field panel shown', async () => page.isVisible('#field-panel'), 10000);
    const view = () => page.evaluate(() => ({ n: window.fieldMapUpdates.task, ...window.fieldMapLast }));
    const a = await until('a vehicle position on the map', async () => { const v = await view(); return v.n > 0 && v.lat ? v : false; }, 20000);
    const b = await until('the vehicle moving on the map', async () => {
      const v = await view();
      return v.n > a.n + 5 && (v.lat !== a.lat || v.lon !== a.lon) ? v : false;
    }, 15000);
    const mode = await page.textContent('#field-mode');
    if (mode !== 'AUTO') await fail(`mode shown ${mode}`);
    if (!/^GNSS/.test(await page.textContent('#field-gnss'))) await fail('no GNSS state shown');
    if (!/^\d+\.\d\d$/.test(await page.textContent('#field-left'))) await fail('no area left shown');
    if (!(b.zones >= 3 && b.boomSegments === 4)) await fail(`map layers: ${b.zones} zones, ${b.boomSegments} boom segments`);
    await page.screenshot({ path: path.join(out, 'dashboard-field-map.png') });
    ok(`field map updates: ${b.n - a.n} TaskState updates, vehicle ${a.lat.toFixed(6)},${a.lon.toFixed(6)} -> ` +
       `${b.lat.toFixed(6)},${b.lon.toFixed(6)}, ${b.zones} zones, 4 boom sections, mode ${mode}`);
    // The operator takes section 1 (off by hand, as the section buttons send it): the map shows
    // MANUAL, and spray-task, which still switches the other sections, keeps section 1 off.
    const post = (mask) => page.evaluate(async ([m, tok]) => (await fetch('api/command', {
      method: 'POST', headers: { 'Content-Type': 'application/json', Authorization: 'Bearer ' + tok },
      body: JSON.stringify({ sections_mask: m }) })).status, [mask, token]);
    const code = await post('0xe');
    if (code !== 200) await fail(`section 1 off by hand: HTTP ${code}`);
    await until('MANUAL shown with section 1 off by hand', async () => (await page.textContent('#field-mode')) === 'MANUAL', 5000);
    const n0 = (await view()).n;
    await until('TaskState updates after the hand switch', async () => (await view()).n > n0 + 5, 10000);
    const ts = await (await fetch(url + 'api/task')).json();
    if (ts.mode !== 'manual' || ts.sections[0].cmd) await fail(`after section 1 off by hand: ${JSON.stringify(ts.sections)}, mode ${ts.mode}`);
    if (await post('0xf') !== 200) await fail('sections given back: not accepted');
    await until('AUTO shown with every section given back', async () => (await page.textContent('#field-mode')) === 'AUTO', 5000);
    ok('section 1 off by hand: MANUAL shown, spray-task keeps it off; given back: AUTO');
    killGpsfake();
  }

  if (external.length) await fail(`requests to other hosts: ${external.join(', ')}`);
  if (consoleErrors.length) await fail(`page errors: ${consoleErrors.join('; ')}`);
  ok('no request left this server, no page errors');
  await cleanup();
  console.log(`dashboard.browser: ${passed} passed, 0 failed (screenshots in ${out})`);
  process.exit(0);
} catch (e) {
  await fail(e.stack || String(e));
}

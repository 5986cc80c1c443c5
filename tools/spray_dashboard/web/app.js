// spray-dashboard page: one EventSource for telemetry/status/ping, uPlot charts of the last 30 s,
// commands by POST /api/command. No framework, nothing loaded from anywhere but this server.
'use strict';
(function () {
  const WINDOW_S = 30;          // charts show the last 30 s
  const KEEP_S = 40;            // and keep a little more
  const STALE_AFTER_S = 1.0;    // no telemetry for this long: "stale"
  const GAP_S = 0.5;            // a hole in the data this long is drawn as a gap
  const STATE_NAMES = ['starting', 'spraying', 'holding', 'safe', 'fault', 'stopped'];
  // Telemetry/Status setpoint_status: the pressure the rate needs is outside the nozzles' window.
  const SP_TEXT = { 1: 'Too slow for the nozzles: the rate cannot be held',
    2: 'Too fast for the nozzles: the rate cannot be held', 3: 'No ground speed: the rate cannot be set' };
  const $ = (id) => document.getElementById(id);
  // Below this speed the applied rate is not shown nor charted: near standstill the rate of the
  // flow the nozzles still pass is a huge, meaningless number. The daemon says the speed in
  // Status (job.rate_min_speed_mps, its supervisor's speed_resume_mps); until then the shipped one.
  const RATE_MIN_SPEED_DEFAULT = 0.4;

  let sections = 4;
  let commandsEnabled = false;
  let lastFrame = null, lastFrameAt = 0, lastStatus = null, es = null, esOpenedAt = 0, frames = 0;
  const rateMinSpeed = () => (lastStatus && lastStatus.job && isFinite(lastStatus.job.rate_min_speed_mps)
    ? lastStatus.job.rate_min_speed_mps : RATE_MIN_SPEED_DEFAULT);
  const rateOf = (f) => (f.v !== null && f.v !== undefined && f.v >= rateMinSpeed() ? f.rate : null);
  const buf = { t: [], p: [], p_set: [], rate: [], rate_target: [], v: [], u: [] };

  // --- charts ------------------------------------------------------------------------------------
  // Each plot fills its grid cell; the cell's size follows the window.
  const plotSize = (el) => ({ width: Math.max(200, el.clientWidth), height: Math.max(120, el.clientHeight) });
  function chart(id, series, range) {
    const el = $(id).querySelector('.plot');
    const opts = {
      ...plotSize(el), legend: { show: false },
      cursor: { show: false }, pxAlign: 1,
      scales: { x: { time: false }, y: range ? { range } : { auto: true } },
      axes: [
        { stroke: '#000', grid: { stroke: '#ccc' }, font: '600 15px DejaVu Sans, sans-serif',
          // Ticks every 5 s counted back from the newest sample: "-30 s" … "0 s".
          splits: () => (lastFrame ? [30, 25, 20, 15, 10, 5, 0].map((d) => lastFrame.t - d) : []),
          values: (u, splits) => splits.map((v) => (lastFrame ? Math.round(v - lastFrame.t) + ' s' : '')) },
        { stroke: '#000', grid: { stroke: '#ccc' }, font: '600 15px DejaVu Sans, sans-serif', size: 56 },
      ],
      series: [{}].concat(series.map((s) => ({ stroke: s.color, width: s.width || 3, spanGaps: false,
        points: { show: false } }))),
    };
    const u = new uPlot(opts, [[]].concat(series.map(() => [])), el);
    new ResizeObserver(() => u.setSize(plotSize(el))).observe(el);
    return { el: $(id), u, keys: series.map((s) => s.key) };
  }
  const charts = [
    chart('chart-pressure', [{ key: 'p_set', color: '#0040d0' }, { key: 'p', color: '#c40000' }]),
    chart('chart-rate', [{ key: 'rate_target', color: '#0040d0' }, { key: 'rate', color: '#c40000' }]),
    chart('chart-speed', [{ key: 'v', color: '#000' }]),
    chart('chart-valve', [{ key: 'u', color: '#6a00a8' }]),
  ];

  function pushFrame(f) {
    const n = buf.t.length;
    if (n > 0 && f.t <= buf.t[n - 1]) {
      // A reconnect replays the server's recent history: drop what is already here. Far behind
      // is a new run in simulated time: start over.
      if (f.t > buf.t[n - 1] - 60) return false;
      for (const k in buf) buf[k].length = 0;
    } else if (n > 0 && f.t - buf.t[n - 1] > GAP_S) {  // an outage: a gap, not a straight line
      buf.t.push(buf.t[n - 1] + 0.001);
      for (const k in buf) if (k !== 't') buf[k].push(null);
    }
    buf.t.push(f.t);
    for (const k in buf) if (k !== 't') buf[k].push(k === 'rate' ? rateOf(f) : (f[k] === undefined ? null : f[k]));
    let drop = 0;
    while (drop < buf.t.length && buf.t[drop] < f.t - KEEP_S) drop++;
    if (drop > 0) for (const k in buf) buf[k].splice(0, drop);
    return true;
  }

  function drawCharts() {
    if (!lastFrame) return;
    for (const c of charts) {
      c.u.batch(() => {
        c.u.setData([buf.t].concat(c.keys.map((k) => buf[k])), false);
        c.u.setScale('x', { min: lastFrame.t - WINDOW_S, max: lastFrame.t });
      });
      c.el.dataset.points = String(buf.t.length);
      c.el.dataset.lastT = String(lastFrame.t);
    }
  }
  setInterval(drawCharts, 100);

  // --- numbers and state -----------------------------------------------------------------------
  const fmt = (x, d) => (x === null || x === undefined || !isFinite(x) ? '–' : Number(x).toFixed(d));

  function renderFrame(f) {
    $('rate-value').textContent = fmt(rateOf(f), 0);
    $('rate-target').textContent = fmt(f.rate_target, 0);
    $('pressure-value').textContent = fmt(f.p, 2);
    $('pressure-set').textContent = fmt(f.p_set, 2);
    $('speed-value').textContent = fmt(f.v, 2);
    $('speed-kmh').textContent = fmt(f.v * 3.6, 1);
    $('dose-value').textContent = f.dose_err_pct === null ? '–' : (f.dose_err_pct >= 0 ? '+' : '') + fmt(f.dose_err_pct, 1) + ' %';
    $('controller').textContent = f.ctl;
    renderSections(f.sections, f.sections_fb);
    if (!lastStatus) renderState(STATE_NAMES[f.state] || 'unknown');
    renderSetpoint(f.sp_status, lastStatus && lastStatus.setpoint);
  }

  function renderState(name) {
    const el = $('state');
    el.textContent = name.toUpperCase();
    el.className = 'badge state-' + (STATE_NAMES.includes(name) ? name : 'unknown');
  }

  function renderSetpoint(code, sp) {
    const el = $('setpoint-banner');
    if (sp && sp.status !== undefined) code = sp.status;
    if (!code) { el.hidden = true; return; }
    let text = SP_TEXT[code] || ('Set point status ' + code + ': the rate cannot be held');
    if (sp && isFinite(sp.hold_speed_min_mps) && isFinite(sp.hold_speed_max_mps))
      text += '; hold it between ' + fmt(sp.hold_speed_min_mps, 1) + ' and ' + fmt(sp.hold_speed_max_mps, 1) + ' m/s';
    el.textContent = text;
    el.hidden = false;
  }

  const sectionButtons = [];
  function buildSections(n) {
    const box = $('sections');
    box.textContent = '';
    sectionButtons.length = 0;
    for (let i = 0; i < n; i++) {
      const b = document.createElement('button');
      b.id = 'section-' + i;
      b.textContent = 'S' + (i + 1);
      b.addEventListener('click', () => {
        if (!lastFrame) return;
        // Masks are hex strings: 64 sections do not fit a JavaScript number.
        send({ sections_mask: '0x' + (BigInt(lastFrame.sections) ^ (1n << BigInt(i))).toString(16) }, 'section ' + (i + 1));
      });
      box.appendChild(b);
      sectionButtons.push(b);
    }
    box.style.gridTemplateColumns = 'repeat(' + Math.min(n, 6) + ', 1fr)';
  }
  function renderSections(cmdHex, fbHex) {
    const cmd = BigInt(cmdHex), fb = BigInt(fbHex);
    sectionButtons.forEach((b, i) => {
      const bit = BigInt(i);
      const on = ((cmd >> bit) & 1n) === 1n;
      b.className = (on ? 'on' : 'off') + ((((fb >> bit) & 1n) === 1n) !== on ? ' mismatch' : '');
      b.setAttribute('aria-pressed', on ? 'true' : 'false');
      b.dataset.on = on ? '1' : '0';
    });
  }

  // Speed fusion: which sources feed the speed, the slip estimate, and the two warnings.
  function renderSpeedFusion(f) {
    const box = $('speed-sources');
    if (!f) return;
    box.textContent = '';
    const chip = (text, bad) => {
      const c = document.createElement('span');
      c.className = 'chip' + (bad ? ' bad' : ' ok');
      c.textContent = text;
      box.appendChild(c);
    };
    if (!f.active) {
      chip('wheel only', false);
      $('speed-slip').textContent = '–';
      $('speed-fused').textContent = '–';
      return;
    }
    chip('wheel + ' + f.ground_source, false);
    if (f.ground_dropout) chip(f.ground_source + ' lost ' + fmt(f.ground_age_s, 0) + ' s', true);
    if (f.sources_disagree) chip('wheel and ' + f.ground_source + ' disagree', true);
    $('speed-slip').textContent = fmt(100 * f.slip, 1) + ' ± ' + fmt(100 * f.slip_sigma, 1) + ' %';
    $('speed-fused').textContent = fmt(f.fused_mps, 2) + ' ± ' + fmt(f.fused_sigma_mps, 2) + ' m/s';
  }

  // speed fusion: supervisor rows that only warn (state unchanged), shown amber
  const SPEED_WARNINGS = new Set(['speed_ground_dropout', 'speed_sources_disagree']);

  function renderStatus(s) {
    lastStatus = s;
    renderSpeedFusion(s.speed_fusion);
    $('rig-id').textContent = s.rig_id;
    renderState(s.state);
    const op = s.operating_point;
    const spray = $('spray-toggle');
    spray.textContent = op.spray_on ? 'SPRAY ON: tap to stop' : 'SPRAY OFF: tap to start';
    spray.className = 'big ' + (op.spray_on ? 'on' : 'off');
    spray.dataset.on = op.spray_on ? '1' : '0';
    renderDaemonCommand(s.last_command);
    renderJob(s.job);
    const active = s.faults.filter((f) => f.active);
    const chips = $('active-faults');
    chips.textContent = '';
    if (active.length === 0) chips.appendChild(chip('none', 'ok'));
    active.forEach((f) => chips.appendChild(chip(f.name, SPEED_WARNINGS.has(f.name) ? 'warn' : 'bad')));
    const d = s.dashboard || {};
    if (d.sections && d.sections !== sections) { sections = d.sections; buildSections(sections); }
    setCommandsEnabled(!!d.commands_enabled);
    const hist = $('fault-history');
    hist.textContent = '';
    (d.fault_history || []).slice().reverse().forEach((e) => {
      const li = document.createElement('li');
      li.className = e.raised ? 'raised' : 'cleared';
      const when = e.wall_s ? new Date(e.wall_s * 1000).toLocaleTimeString([], { hour12: false }) : fmt(e.t_s, 1) + ' s';
      li.textContent = when + '  ' + e.name + (e.name === 'daemon restarted' ? '' : (e.raised ? ' raised' : ' cleared'));
      hist.appendChild(li);
    });
    const l = s.loop, c = s.can;
    $('loop-info').textContent = 'loop ' + l.cycles + ' cycles, ' + l.overruns + ' overruns, p99 ' + fmt(l.latency_p99_us, 0) +
      ' µs, heap ' + l.heap_allocations + ' · CAN rx ' + c.rx + ' tx ' + c.tx + ' errors ' + c.error_frames +
      ' · ' + s.version + ' · ' + s.config_identity;
    renderSetpoint(lastFrame ? lastFrame.sp_status : 0, s.setpoint);
    renderValves(s.section_valves);
  }
  // Section valves' learnt timing and maintenance warnings ("section 3 closes in 0.71 s, was 0.42 s",
  // against the job's first measured switch).
  function renderValves(v) {
    const panel = $('valves-panel');
    if (!v || !v.sections) { panel.hidden = true; return; }
    panel.hidden = false;
    const body = $('valves-table').tBodies[0];
    body.textContent = '';
    const warn = [];
    v.sections.forEach((x) => {
      const tr = document.createElement('tr');
      if (x.slowed) tr.className = 'slowed';
      [String(x.section), fmt(x.open_s, 2) + ' ± ' + fmt(x.open_unc_s, 2), fmt(x.close_s, 2) + ' ± ' + fmt(x.close_unc_s, 2)]
        .forEach((t) => { const td = document.createElement('td'); td.textContent = t; tr.appendChild(td); });
      // learnt dead time beside the switching times
      if ('open_dead_onsets' in x) {
        [['dead-open', 'open'], ['dead-close', 'close']].forEach(([cls, d]) => {
          const td = document.createElement('td');
          td.className = cls;
          td.textContent = deadText(x[d + '_dead_s'], x[d + '_dead_lo_s'], x[d + '_dead_hi_s'], x[d + '_dead_onsets'], v.dead_told);
          tr.appendChild(td);
        });
      }
      body.appendChild(tr);
      const f = { open_s: x.open_first_s, close_s: x.close_first_s };
      if (x.slowed) {
        const closing = x.close_s - f.close_s >= x.open_s - f.open_s;
        warn.push('section ' + x.section + (closing ? ' closes in ' + fmt(x.close_s, 2) + ' s, was ' + fmt(f.close_s, 2)
                                                     : ' opens in ' + fmt(x.open_s, 2) + ' s, was ' + fmt(f.open_s, 2)) + ' s');
      }
      if (x.deadline_short) warn.push('section ' + x.section + ' is slower than section_mismatch_ms');
    });
    $('valves-warn').textContent = warn.join(' · ');
    $('lead-open').textContent = fmt(v.lead_open_s, 2);
    $('lead-close').textContent = fmt(v.lead_close_s, 2);
    const rd = v.return_delay;
    $('return-delay-line').hidden = !rd;
    if (rd) {
      $('return-delay-lower').textContent = delayText(rd.lower);
      $('return-delay-raise').textContent = delayText(rd.raise);
    }
  }
  // A dead time: told; or the prior window [0, hi] before any pressure onset; or the estimate with
  // the window the plans take and the onsets it came from.
  function deadText(s, lo, hi, onsets, told) {
    // One valve told ([section_valves] close_dead_s / open_dead_s): its window has no width.
    if (told || (!onsets && lo === hi)) return fmt(s, 3) + ' told';
    if (!onsets) return '≤ ' + fmt(hi, 3) + ' prior';
    return fmt(s, 3) + ' [' + fmt(lo, 3) + '–' + fmt(hi, 3) + '] ×' + onsets;
  }
  // The return valve's learnt delay in one direction, against the identified one.
  function delayText(d) {
    const id = ' (identified ' + fmt(d.identified_s, 3) + ')';
    if (d.learnt_s === null || d.learnt_s === undefined) return 'not learnt' + id;
    if (!d.samples) return '≥ ' + fmt(d.learnt_s, 3) + ' bound' + id;
    return fmt(d.learnt_s, 3) + ' ×' + d.samples + id;
  }
  // One command line: this page's last command with the daemon's answer, or, when another
  // client (a second tablet, the task controller) commanded since, that command's answer.
  let shownSequence = 0, sending = false;
  function renderDaemonCommand(lc) {
    const r = $('command-result');
    r.dataset.sequence = String(lc.sequence);
    if (sending || !lc.sequence || lc.sequence === shownSequence) return;
    shownSequence = lc.sequence;
    r.textContent = 'Command #' + lc.sequence + ' (another client): ' + (lc.accepted ? 'accepted' : 'rejected') +
      ' by spray-rigd: ' + lc.reason;
    r.className = 'result ' + (lc.accepted ? 'ok' : 'bad');
  }

  const hms = (s) => {
    if (!isFinite(s)) return '–';
    const t = Math.floor(s), h = Math.floor(t / 3600), m = Math.floor((t % 3600) / 60), sec = t % 60;
    return h + ':' + String(m).padStart(2, '0') + ':' + String(sec).padStart(2, '0');
  };
  function renderJob(j) {
    if (!j) return;
    const set = (id, text, v) => { $(id).textContent = text; $(id).dataset.value = String(v); };
    set('job-area', fmt(j.area_ha, 3), j.area_ha);
    set('job-volume', fmt(j.volume_l, 1), j.volume_l);
    set('job-time', hms(j.spraying_s), j.spraying_s);
  }

  function chip(text, cls) {
    const s = document.createElement('span');
    s.className = 'chip ' + cls;
    s.textContent = text;
    return s;
  }

  // --- commands ---------------------------------------------------------------------------------
  const tokenInput = $('token-input');
  tokenInput.value = sessionStorage.getItem('spray-token') || '';
  tokenInput.addEventListener('change', () => sessionStorage.setItem('spray-token', tokenInput.value.trim()));

  function setCommandsEnabled(on) {
    commandsEnabled = on;
    $('commands-note').textContent = on ? 'Commands go to spray-rigd, which range-checks each one.'
      : 'Commands are disabled on this dashboard (read only).';
  }

  function showResult(text, ok) {
    const r = $('command-result');
    r.textContent = text;
    r.className = 'result ' + (ok ? 'ok' : 'bad');
  }

  async function send(body, what) {
    sending = true;
    showResult(what + ': sending…', true);
    const headers = { 'Content-Type': 'application/json' };
    const token = tokenInput.value.trim();
    if (token) headers.Authorization = 'Bearer ' + token;
    try {
      const res = await fetch('api/command', { method: 'POST', headers, body: JSON.stringify(body) });
      let j = {};
      try { j = await res.json(); } catch (e) { /* not JSON: the status line says enough */ }
      if (j.sequence) shownSequence = j.sequence;  // the daemon's answer to it is this line
      if (res.status === 200) showResult(what + ': accepted by spray-rigd: ' + j.reason, true);
      else if (res.status === 422) showResult(what + ': rejected by spray-rigd: ' + j.reason, false);
      else if (res.status === 401) {
        showResult(what + ': refused (401): ' + (j.error || 'no valid token') + '. Enter the token.', false);
        $('more').open = true;
        tokenInput.focus();
      }
      else if (res.status === 403) showResult(what + ': refused (403): ' + (j.error || 'commands disabled'), false);
      else showResult(what + ': failed (' + res.status + '): ' + (j.error || res.statusText), false);
      $('command-result').dataset.status = String(res.status);
    } catch (e) {
      showResult(what + ': dashboard unreachable', false);
      $('command-result').dataset.status = '0';
    }
    sending = false;
  }

  const rateInput = $('target-rate-input');
  $('rate-minus').addEventListener('click', () => { rateInput.value = Math.max(0, Number(rateInput.value) - 10); });
  $('rate-plus').addEventListener('click', () => { rateInput.value = Number(rateInput.value) + 10; });
  $('target-rate-send').addEventListener('click', () => send({ target_rate_lpha: Number(rateInput.value) }, 'target rate ' + rateInput.value));
  $('spray-toggle').addEventListener('click', () => {
    const on = lastStatus ? lastStatus.operating_point.spray_on : false;
    send({ spray_on: !on }, on ? 'spray off' : 'spray on');
  });
  $('manual-send').addEventListener('click', () => send({ manual_pressure_bar: Number($('manual-input').value) }, 'manual ' + $('manual-input').value + ' bar'));
  $('auto-send').addEventListener('click', () => send({ auto_rate: true }, 'auto rate'));
  $('controller-send').addEventListener('click', () => send({ controller: $('controller-select').value }, 'controller ' + $('controller-select').value));

  // --- stream, staleness and reconnect ---------------------------------------------------------
  function connect() {
    if (es) es.close();
    es = new EventSource('api/telemetry');
    esOpenedAt = performance.now();
    es.addEventListener('telemetry', (ev) => {
      const f = JSON.parse(ev.data);
      if (!pushFrame(f)) return;
      lastFrame = f;
      lastFrameAt = performance.now();
      frames++;
      renderFrame(f);
    });
    // On connect the server first replays its recent history: charts only, never "live".
    es.addEventListener('history', (ev) => {
      const f = JSON.parse(ev.data);
      if (pushFrame(f) && (!lastFrame || f.t > lastFrame.t)) lastFrame = f;
    });
    es.addEventListener('status', (ev) => renderStatus(JSON.parse(ev.data)));
    // EventSource retries by itself after an error, except when the server answered with an
    // error status (it is then CLOSED): the staleness timer below opens a new one.
  }

  function checkStale() {
    const age = lastFrameAt ? (performance.now() - lastFrameAt) / 1000 : Infinity;
    const stale = age > STALE_AFTER_S;
    document.body.classList.toggle('stale', stale);
    const conn = $('conn');
    conn.textContent = stale ? 'STALE' : 'LIVE';
    conn.className = 'badge ' + (stale ? 'conn-stale' : 'conn-live');
    $('stale-banner').textContent = !lastFrameAt ? 'STALE: waiting for data from the rig…'
      : 'STALE: no data from the rig for ' + age.toFixed(0) + ' s, reconnecting…';
    const since = (performance.now() - esOpenedAt) / 1000;
    if (es && (es.readyState === EventSource.CLOSED || (stale && age > 5 && since > 5))) connect();
  }
  setInterval(checkStale, 250);

  buildSections(sections);
  setCommandsEnabled(false);
  checkStale();
  connect();
  window.sprayDashboard = { buf, charts, get lastFrame() { return lastFrame; }, get lastStatus() { return lastStatus; }, get frames() { return frames; } };
})();

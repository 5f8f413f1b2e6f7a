// The live dashboard (docs/monitor-dashboard.md). Polls /api/status and /api/series (only the
// points newer than the last one it has) a few times a second and redraws six dygraphs. Angles
// and rates arrive in rad and rad/s (the wire units) and are shown in degrees and deg/s.
// window.hilDashboard is a read-only view for tests and for the curious (lastStep, points,
// updates, ...).
(function () {
  'use strict';
  const DEG = 180 / Math.PI;
  const POLL_MS = 250;

  // Each plot: its series as functions of the columns c and the row index i.
  const PLOTS = [
    { id: 'gamma', title: 'Flight-path angle: \u03b3 and \u03b3_d', ylabel: 'deg',
      labels: ['\u03b3_d', '\u03b3'], colors: ['#8a93a5', '#1f5fbf'],
      series: [(c, i) => c.gamma_d_rad[i] * DEG, (c, i) => c.gamma_rad[i] * DEG] },
    { id: 'error', title: 'Tracking error e = \u03b3 \u2212 \u03b3_d', ylabel: 'deg',
      labels: ['e'], colors: ['#c0392b'], series: [(c, i) => c.e_rad[i] * DEG] },
    { id: 'control', title: 'Command u and elevator deflection \u03b4', ylabel: 'deg',
      labels: ['u', '\u03b4'], colors: ['#8e44ad', '#16a085'],
      series: [(c, i) => c.u_rad[i] * DEG, (c, i) => c.delta_rad[i] * DEG] },
    { id: 'attitude', title: 'Pitch angle \u03b8 [deg] and pitch rate q [deg/s, right]',
      ylabel: '\u03b8 [deg]', y2label: 'q [deg/s]', labels: ['\u03b8', 'q'],
      colors: ['#d35400', '#2c3e50'], y2: ['q'],
      series: [(c, i) => c.theta_rad[i] * DEG, (c, i) => c.q_radps[i] * DEG] },
    { id: 'nussbaum', title: 'Nussbaum gain: \u03b6 and N(\u03b6) [right]', ylabel: '\u03b6',
      y2label: 'N(\u03b6)', labels: ['\u03b6', 'N(\u03b6)'], colors: ['#1f5fbf', '#c0392b'],
      y2: ['N(\u03b6)'], series: [(c, i) => c.zeta[i], (c, i) => c.nussbaum[i]] },
    { id: 'adaptive', title: 'Adaptive estimates: \u03b4\u0302 1..3 and \u2016W 1..3\u2016',
      ylabel: '-', labels: ['\u03b4\u03021', '\u03b4\u03022', '\u03b4\u03023', '\u2016W1\u2016',
        '\u2016W2\u2016', '\u2016W3\u2016'],
      colors: ['#1f5fbf', '#16a085', '#d35400', '#7f8c8d', '#8e44ad', '#c0392b'],
      series: [(c, i) => c.delta_hat1[i], (c, i) => c.delta_hat2[i], (c, i) => c.delta_hat3[i],
        (c, i) => c.w1_norm[i], (c, i) => c.w2_norm[i], (c, i) => c.w3_norm[i]] },
  ];

  const view = {
    lastStep: 0, lastT: 0, points: 0, updates: 0, polls: 0, errors: 0, epoch: 0, next: 0,
    runId: null, scenario: null, participants: [], stepsPerSecond: 0, lastError: '',
  };
  // A frozen object of getters: a test can read the dashboard's state, nothing can change it.
  window.hilDashboard = Object.freeze({
    get lastStep() { return view.lastStep; },
    get lastT() { return view.lastT; },
    get points() { return view.points; },
    get updates() { return view.updates; },
    get polls() { return view.polls; },
    get errors() { return view.errors; },
    get epoch() { return view.epoch; },
    get runId() { return view.runId; },
    get scenario() { return view.scenario; },
    get stepsPerSecond() { return view.stepsPerSecond; },
    get lastError() { return view.lastError; },
    get participants() { return view.participants.map((p) => Object.assign({}, p)); },
    get plots() { return PLOTS.map((p) => ({ id: p.id, rows: p.rows.length, drawn: !!p.graph })); },
  });

  let historyS = 60;
  const plotsEl = document.getElementById('plots');
  for (const p of PLOTS) {
    p.rows = [];
    p.graph = null;
    const box = document.createElement('div');
    box.className = 'plot';
    box.id = 'plot-' + p.id;
    box.innerHTML = '<div class="title"></div><div class="legend"></div>' +
      '<div class="graph"><div class="empty">waiting for data</div></div>';
    box.querySelector('.title').textContent = p.title;
    plotsEl.appendChild(box);
    p.box = box;
    p.graphEl = box.querySelector('.graph');
    p.legendEl = box.querySelector('.legend');
  }

  function makeGraph(p) {
    p.graphEl.textContent = '';
    const series = {};
    for (const name of p.y2 || []) series[name] = { axis: 'y2' };
    p.graph = new Dygraph(p.graphEl, p.rows, {
      labels: ['t'].concat(p.labels),
      colors: p.colors,
      ylabel: p.ylabel,
      y2label: p.y2label,
      series: series,
      xlabel: 't [s]',
      labelsDiv: p.legendEl,
      legend: 'always',
      strokeWidth: 1.3,
      animatedZooms: false,
      axisLabelFontSize: 11,
      xLabelHeight: 14,
      yLabelWidth: 14,
      rightGap: 6,
      digitsAfterDecimal: 3,
      axes: { x: { valueFormatter: (t) => 't ' + t.toFixed(3) + ' s' } },
    });
  }

  function clearPlots() {
    for (const p of PLOTS) p.rows = [];
    view.points = 0;
  }

  function addSeries(s) {
    if (s.reset) clearPlots();
    view.epoch = s.epoch;
    view.next = s.next;
    const c = s.columns;
    const n = c.t_s.length;
    if (n === 0) return false;
    for (const p of PLOTS) {
      for (let i = 0; i < n; i++) {
        const row = [c.t_s[i]];
        for (const f of p.series) {
          const v = f(c, i);
          row.push(Number.isFinite(v) ? v : null);
        }
        p.rows.push(row);
      }
      // Keep what the server keeps: the last history_s seconds of loop time.
      const tMin = c.t_s[n - 1] - historyS;
      let drop = 0;
      while (drop < p.rows.length && p.rows[drop][0] < tMin) drop++;
      if (drop > 0) p.rows.splice(0, drop);
    }
    view.points = PLOTS[0].rows.length;
    view.lastStep = c.step[n - 1];
    view.lastT = c.t_s[n - 1];
    return true;
  }

  function redraw() {
    for (const p of PLOTS) {
      if (p.rows.length < 2) continue;
      if (!p.graph) makeGraph(p);
      else p.graph.updateOptions({ file: p.rows });
    }
  }

  const fmt = (v, d) => (v === null || v === undefined || !Number.isFinite(v) ? '-' : v.toFixed(d));
  function cell(tr, text, cls) {
    const td = document.createElement('td');
    td.textContent = text;
    if (cls) td.className = cls;
    tr.appendChild(td);
  }
  function fact(parent, label, value) {
    const span = document.createElement('span');
    span.textContent = label + ' ';
    const b = document.createElement('b');
    b.textContent = value;
    span.appendChild(b);
    parent.appendChild(span);
  }

  function showStatus(st) {
    historyS = st.server.history_s;
    const run = st.run;
    const loop = st.loop;
    view.runId = run ? run.run_id : null;
    view.scenario = run ? run.scenario : null;
    view.stepsPerSecond = loop.steps_per_s;
    view.participants = st.participants.map((p) => ({
      name: p.name, state: p.state, mode: p.mode, lastStep: p.last_step, overruns: p.overruns,
      silentS: p.silent_s,
    }));
    if (!run && view.points === 0) view.lastStep = loop.last_step;

    const runEl = document.getElementById('run');
    runEl.textContent = '';
    if (run) {
      fact(runEl, 'scenario', run.scenario);
      fact(runEl, 'run', run.run_id);
      fact(runEl, 'mode', run.mode + (run.mode === 'lockstep' && run.pacing_rtf > 0
        ? ' (paced \u00d7' + run.pacing_rtf + ')' : ''));
      fact(runEl, 'dt', (run.dt_s * 1000).toFixed(3) + ' ms');
      fact(runEl, 'step', loop.last_step + ' / ' + run.steps);
      fact(runEl, 't', fmt(loop.t_s, 2) + ' / ' + fmt(run.duration_s, 1) + ' s');
      fact(runEl, 'rate', fmt(loop.steps_per_s, 0) + ' steps/s');
      fact(runEl, 'rtf', fmt(loop.real_time_factor, 2));
      fact(runEl, 'clock overruns', String(st.clock_overruns));
    } else {
      const span = document.createElement('span');
      span.className = 'muted';
      span.textContent = 'waiting for a run on the DDS domain\u2026';
      runEl.appendChild(span);
    }

    const tbody = document.querySelector('#participants tbody');
    tbody.textContent = '';
    for (const p of st.participants) {
      const tr = document.createElement('tr');
      tr.dataset.name = p.name;
      cell(tr, p.name);
      const silent = p.silent_s > 1.0 && p.state !== 'FINISHED';
      cell(tr, p.state + (silent ? ' (silent ' + p.silent_s.toFixed(0) + ' s)' : ''),
        'state state-' + p.state + (silent ? ' silent' : ''));
      cell(tr, p.mode);
      cell(tr, String(p.last_step), 'num');
      cell(tr, String(p.overruns), 'num');
      if (p.state === 'ERROR' && p.message) tr.title = p.message;
      tbody.appendChild(tr);
    }
    if (st.participants.length === 0) {
      const tr = document.createElement('tr');
      cell(tr, 'none seen yet', 'muted');
      tbody.appendChild(tr);
    }

    const loopBody = document.querySelector('#loop tbody');
    loopBody.textContent = '';
    const rows = [
      ['steps joined by the monitor', String(loop.steps_joined)],
      ['steps dropped (incomplete)', String(loop.steps_dropped)],
      ['points plotted', view.points + ' (' + st.server.rate_hz + '/s of loop time, ' +
        st.server.history_s + ' s)'],
    ];
    for (const [k, v] of rows) {
      const tr = document.createElement('tr');
      cell(tr, k);
      cell(tr, v);
      loopBody.appendChild(tr);
    }
    document.getElementById('metrics-window').textContent =
      '(last ' + st.server.metrics_window_s + ' s)';
    showMetrics(st.metrics);
  }

  // The metrics' keys are whatever hil::monitor::to_json_text writes: shown generically, angles
  // (keys ending in _rad) in degrees, fractions in percent, nested objects flattened.
  function showMetrics(m) {
    const body = document.querySelector('#metrics tbody');
    body.textContent = '';
    const entries = [];
    (function walk(obj, prefix) {
      for (const [k, v] of Object.entries(obj || {})) {
        if (v !== null && typeof v === 'object' && !Array.isArray(v)) walk(v, prefix + k + '.');
        else entries.push([prefix + k, v]);
      }
    })(m, '');
    if (entries.length === 0) {
      const tr = document.createElement('tr');
      cell(tr, 'no metrics yet', 'muted');
      body.appendChild(tr);
      return;
    }
    for (const [k, v] of entries) {
      if (k.endsWith('_deg') && entries.some(([o]) => o === k.slice(0, -4) + '_rad')) continue;
      let label = k;
      let text = String(v);
      if (typeof v === 'number') {
        if (k.endsWith('_rad')) { label = k.slice(0, -4) + ' [deg]'; text = fmt(v * DEG, 3); }
        else if (k.endsWith('_deg')) { label = k.slice(0, -4) + ' [deg]'; text = fmt(v, 3); }
        else if (k.endsWith('_fraction')) { label = k.slice(0, -9) + ' [%]'; text = fmt(v * 100, 1); }
        else if (k.endsWith('_s')) { label = k.slice(0, -2) + ' [s]'; text = fmt(v, 3); }
        else if (!Number.isInteger(v)) text = fmt(v, 4);
      }
      const tr = document.createElement('tr');
      cell(tr, label.replace(/_/g, ' '));
      cell(tr, text);
      body.appendChild(tr);
    }
  }

  const connection = document.getElementById('connection');
  async function getJson(url) {
    const r = await fetch(url, { cache: 'no-store' });
    if (!r.ok) throw new Error(url + ': HTTP ' + r.status);
    return r.json();
  }
  async function poll() {
    try {
      const [st, s] = await Promise.all([
        getJson('/api/status'),
        getJson('/api/series?since=' + view.next + '&epoch=' + view.epoch),
      ]);
      view.polls++;
      const grew = addSeries(s);
      if (grew || s.reset) {
        redraw();
        view.updates++;
      }
      showStatus(st);
      connection.textContent = 'live';
      connection.className = 'connection live';
    } catch (e) {
      view.errors++;
      view.lastError = String(e);
      connection.textContent = 'no answer from hil-monitor';
      connection.className = 'connection lost';
    }
    setTimeout(poll, POLL_MS);
  }
  poll();
})();

// SVG charts of the imucal dashboard: a series chart over the runs' dates (points,
// optional bands), a line chart of samples, points and curves against a quantity, and a
// log-log chart; each comes with a data table, its text alternative.
'use strict';

const Charts = (() => {
  const NS = 'http://www.w3.org/2000/svg';
  const W = 520, H = 240, M = { left: 70, right: 14, top: 12, bottom: 40 };

  function el(name, attrs, parent) {
    const e = document.createElementNS(NS, name);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  }

  function text(parent, x, y, s, anchor, extra) {
    const t = el('text', Object.assign({ x, y, 'text-anchor': anchor || 'middle' }, extra || {}), parent);
    t.textContent = s;
    return t;
  }

  // Round tick positions covering [lo, hi].
  function ticks(lo, hi, count) {
    if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
    const step0 = (hi - lo) / count;
    const mag = Math.pow(10, Math.floor(Math.log10(step0)));
    const step = [1, 2, 5, 10].map((f) => f * mag).find((s) => s >= step0);
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) {
      out.push(Math.abs(v) < step * 1e-9 ? 0 : +v.toPrecision(12));
    }
    return out;
  }

  function fmt(v) {
    if (v === 0) return '0';
    const a = Math.abs(v);
    return a >= 1e4 || a < 1e-3 ? v.toExponential(1) : +v.toPrecision(4) + '';
  }

  function frame(title, xlabel, ylabel) {
    const svg = el('svg', { width: W, height: H, viewBox: `0 0 ${W} ${H}`, role: 'img' });
    svg.setAttribute('aria-label', `${title}: chart; the data table follows`);
    text(svg, M.left + (W - M.left - M.right) / 2, H - 6, xlabel);
    text(svg, 14, M.top + (H - M.top - M.bottom) / 2, ylabel, 'middle',
         { transform: `rotate(-90 14 ${M.top + (H - M.top - M.bottom) / 2})` });
    return svg;
  }

  function axes(svg, xs, ys, xtickLabels) {
    const px = (x) => M.left + (x - xs[0]) / (xs[1] - xs[0] || 1) * (W - M.left - M.right);
    const py = (y) => H - M.bottom - (y - ys[0]) / (ys[1] - ys[0] || 1) * (H - M.top - M.bottom);
    for (const t of ticks(ys[0], ys[1], 5)) {
      if (t < ys[0] || t > ys[1]) continue;
      el('line', { x1: M.left, x2: W - M.right, y1: py(t), y2: py(t), class: 'grid' }, svg);
      text(svg, M.left - 6, py(t) + 4, fmt(t), 'end');
    }
    for (const [x, label] of xtickLabels) text(svg, px(x), H - M.bottom + 14, label);
    el('line', { x1: M.left, x2: M.left, y1: M.top, y2: H - M.bottom, class: 'axis' }, svg);
    el('line', { x1: M.left, x2: W - M.right, y1: H - M.bottom, y2: H - M.bottom, class: 'axis' }, svg);
    return { px, py };
  }

  function range(values) {
    const v = values.filter((x) => x !== null && Number.isFinite(x));
    if (!v.length) return [0, 1];
    let lo = Math.min(...v), hi = Math.max(...v);
    const pad = (hi - lo) * 0.08 || Math.abs(hi) * 0.1 || 1;
    return [lo - pad, hi + pad];
  }

  function table(columns, rows) {
    const t = document.createElement('table');
    const head = t.createTHead().insertRow();
    for (const c of columns) {
      const th = document.createElement('th');
      th.scope = 'col';
      th.textContent = c;
      head.appendChild(th);
    }
    const body = t.createTBody();
    for (const r of rows) {
      const tr = body.insertRow();
      for (const v of r) {
        const td = tr.insertCell();
        td.textContent = typeof v === 'number' ? fmt(v) : v;
        if (typeof v === 'number') td.className = 'num';
      }
    }
    return t;
  }

  function figure(title, svg, columns, rows) {
    const f = document.createElement('figure');
    const cap = document.createElement('figcaption');
    cap.textContent = title;
    f.append(cap, svg);
    const d = document.createElement('details');
    const s = document.createElement('summary');
    s.textContent = `Data table: ${title}`;
    d.append(s, table(columns, rows));
    f.appendChild(d);
    return f;
  }

  const AXES = ['x', 'y', 'z'];

  // One value per run and axis against the date of the run: times[i] in ms since
  // 1970 and labels[i] its run; series[axis] = [v per run]; bands[axis] = [lo, hi],
  // each edged in its axis's colour and dash pattern so that overlapping bands
  // stay apart.
  function overTime({ title, unit, times, labels, series, bands }) {
    const all = [].concat(...AXES.map((a) => series[a] || []),
                          ...AXES.map((a) => (bands && bands[a]) || []));
    const ys = range(all);
    const day = 86400e3;
    let ts = range(times);
    if (times.length === 1) ts = [times[0] - day, times[0] + day];
    const svg = frame(title, 'date of the run (UTC)', unit);
    const long = ts[1] - ts[0] > 2 * 365 * day;
    const xt = [0, 1, 2, 3, 4].map((k) => {
      const t = ts[0] + (ts[1] - ts[0]) * (k + 0.5) / 5;
      return [t, new Date(t).toISOString().slice(0, long ? 7 : 10)];
    });
    const { px, py } = axes(svg, ts, ys, xt);
    for (const a of AXES) {
      const b = bands && bands[a];
      if (!b) continue;
      el('rect', { x: px(ts[0]), width: px(ts[1]) - px(ts[0]), y: py(b[1]),
                   height: Math.max(1, py(b[0]) - py(b[1])), class: `band s${a}`, 'data-axis': a }, svg);
      for (const v of b) el('line', { x1: px(ts[0]), x2: px(ts[1]), y1: py(v), y2: py(v), class: `band-edge s${a}` }, svg);
    }
    AXES.forEach((a, k) => {
      const pts = (series[a] || []).map((v, i) => [times[i], v]).filter(([, v]) => v !== null);
      if (pts.length > 1) {
        el('polyline', { points: pts.map(([t, v]) => `${px(t)},${py(v)}`).join(' '), class: `s${a}` }, svg);
      }
      for (const [t, v] of pts) {
        el('circle', { cx: px(t), cy: py(v), r: 3.5, class: `s${a} point`, 'data-axis': a, 'data-time': t }, svg);
      }
      const lx = W - M.right - 90 + k * 30;
      el('circle', { cx: lx, cy: M.top + 6, r: 4, class: `s${a}` }, svg);
      text(svg, lx + 10, M.top + 10, a, 'start');
    });
    const rows = labels.map((l, i) => [l, new Date(times[i]).toISOString().slice(0, 10),
                                       ...AXES.map((a) => (series[a] || [])[i] ?? '')]);
    return figure(title, svg, ['run', 'date', `x (${unit})`, `y (${unit})`, `z (${unit})`], rows);
  }

  // Samples of one channel: all (grey), kept (colour), removed (red).
  function samples({ title, unit, values, kept, stride, rateHz }) {
    const ys = range(values);
    const n = values.length;
    const svg = frame(title, rateHz ? 'time (s)' : 'sample', unit);
    const xt = ticks(0, n - 1, 5).filter((t) => t >= 0 && t <= n - 1)
      .map((t) => [t, rateHz ? fmt(t * stride / rateHz) : fmt(t * stride)]);
    const { px, py } = axes(svg, [0, Math.max(1, n - 1)], ys, xt);
    const line = (cls, pick) => {
      const pts = [];
      values.forEach((v, i) => { if (v !== null && pick(i)) pts.push(`${px(i).toFixed(1)},${py(v).toFixed(1)}`); });
      el('polyline', { points: pts.join(' '), class: cls }, svg);
    };
    line('sgrey', () => true);
    line('sz', (i) => kept[i]);
    let removed = 0;
    values.forEach((v, i) => {
      if (v !== null && !kept[i]) {
        removed++;
        el('circle', { cx: px(i), cy: py(v), r: 2.5, class: 'sred removed' }, svg);
      }
    });
    const rows = [['samples shown', n], ['removed as outliers', removed],
                  ['mean after removal', values.filter((v, i) => v !== null && kept[i]).reduce((s, v, _, a) => s + v / a.length, 0)]];
    return figure(title, svg, ['', unit], rows);
  }

  // Points and curves against a quantity (temperature): points[axis] = [[x, y]],
  // curves[axis] = [[x, y]] drawn as lines (a fitted model).
  function xy({ title, xlabel, unit, points, curves }) {
    const all = (key) => [].concat(...AXES.map((a) => [].concat(points[a] || [], (curves && curves[a]) || []).map((p) => p[key])));
    const xs = range(all(0)), ys = range(all(1));
    const svg = frame(title, xlabel, unit);
    const xt = ticks(xs[0], xs[1], 6).filter((t) => t >= xs[0] && t <= xs[1]).map((t) => [t, fmt(t)]);
    const { px, py } = axes(svg, xs, ys, xt);
    AXES.forEach((a, k) => {
      const c = curves && curves[a];
      if (c && c.length > 1) el('polyline', { points: c.map(([x, y]) => `${px(x)},${py(y)}`).join(' '), class: `s${a}` }, svg);
      for (const [x, y] of points[a] || []) el('circle', { cx: px(x), cy: py(y), r: 2.5, class: `s${a} point`, 'data-axis': a }, svg);
      const lx = W - M.right - 90 + k * 30;
      el('circle', { cx: lx, cy: M.top + 6, r: 4, class: `s${a}` }, svg);
      text(svg, lx + 10, M.top + 10, a, 'start');
    });
    const rows = (points.x || []).map(([x], i) => [x, ...AXES.map((a) => ((points[a] || [])[i] || [])[1] ?? '')]);
    return figure(title, svg, [xlabel, `x (${unit})`, `y (${unit})`, `z (${unit})`], rows);
  }

  // log-log: series[name] = [{x, y, lo, hi}].
  function logLog({ title, xlabel, unit, series }) {
    const names = Object.keys(series);
    const pts = [].concat(...names.map((s) => series[s]));
    const lx = range(pts.map((p) => Math.log10(p.x)));
    const ly = range(pts.map((p) => Math.log10(p.lo)).concat(pts.map((p) => Math.log10(p.hi))));
    const svg = frame(title, xlabel, `${unit} (log)`);
    const xt = ticks(Math.ceil(lx[0]), Math.floor(lx[1]), 6).filter((t) => Number.isInteger(t)).map((t) => [t, `1e${t}`]);
    const { px, py } = axes(svg, lx, ly, xt);
    const classes = ['sx', 'sy', 'sz'];
    names.forEach((s, k) => {
      const cls = classes[k % 3];
      el('polyline', { points: series[s].map((p) => `${px(Math.log10(p.x))},${py(Math.log10(p.y))}`).join(' '), class: cls }, svg);
      for (const p of series[s]) {
        el('line', { x1: px(Math.log10(p.x)), x2: px(Math.log10(p.x)), y1: py(Math.log10(p.lo)), y2: py(Math.log10(p.hi)), class: cls }, svg);
        el('circle', { cx: px(Math.log10(p.x)), cy: py(Math.log10(p.y)), r: 2, class: `${cls} point` }, svg);
      }
      const lxp = W - M.right - 150 + k * 50;
      el('circle', { cx: lxp, cy: M.top + 6, r: 4, class: cls }, svg);
      text(svg, lxp + 8, M.top + 10, s, 'start');
    });
    const rows = [];
    for (const s of names) for (const p of series[s]) rows.push([s, p.x, p.y, p.lo, p.hi]);
    return figure(title, svg, ['channel', xlabel, unit, '68 % low', '68 % high'], rows);
  }

  return { overTime, samples, xy, logLog, table, fmt };
})();

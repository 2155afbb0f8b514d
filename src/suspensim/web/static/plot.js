// suspensim line plots: a small SVG plotter (no dependencies, no network).
"use strict";

const SuspPlot = (() => {
  const NS = "http://www.w3.org/2000/svg";

  function el(name, attrs, text) {
    const node = document.createElementNS(NS, name);
    for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
    if (text !== undefined) node.textContent = text;
    return node;
  }

  // Ticks at 1, 2 or 5 times a power of ten, about `count` of them over [lo, hi].
  function niceTicks(lo, hi, count) {
    if (!(hi > lo)) { const d = Math.abs(lo) || 1; lo -= d / 2; hi += d / 2; }
    const raw = (hi - lo) / Math.max(count, 1);
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
    const first = Math.ceil(lo / step - 1e-9) * step;
    const ticks = [];
    for (let v = first; v <= hi + step * 1e-9; v += step) ticks.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return { ticks, step, lo: Math.floor(lo / step + 1e-9) * step, hi: Math.ceil(hi / step - 1e-9) * step };
  }

  // Log axes work on log10 of the values: ticks at 1, 2, 5 of each decade (1 alone over
  // many decades), labelled with the value itself.
  function logTicks(lo, hi) {
    if (!(hi > lo)) { lo -= 0.5; hi += 0.5; }
    const mult = hi - lo > 3 ? [1] : [1, 2, 5];
    const ticks = [];
    for (let d = Math.floor(lo); d <= Math.ceil(hi); d++) {
      for (const k of mult) { const v = d + Math.log10(k); if (v >= lo - 1e-9 && v <= hi + 1e-9) ticks.push(v); }
    }
    return { ticks, step: 1, lo, hi, log: true };
  }

  function fmtLog(v) {
    const x = Math.pow(10, v);
    return (x >= 1e5 || x < 1e-3) ? x.toExponential(0) : Number(x.toPrecision(2)).toString();
  }

  function fmt(v, step) {
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    if (Math.abs(v) >= 1e5 || (v !== 0 && Math.abs(v) < 1e-3)) return v.toExponential(1);
    return v.toFixed(Math.min(digits, 6));
  }

  // Keep the min and max of each pixel column: the trace looks the same, far fewer points.
  function decimate(x, y, x0, x1, width) {
    const n = x.length;
    if (n <= 4 * width) return x.map((xi, i) => [xi, y[i]]);
    const out = [];
    const bucket = (x1 - x0) / width;
    let start = 0;
    while (start < n) {
      const col = Math.floor((x[start] - x0) / bucket);
      let end = start, iMin = start, iMax = start;
      while (end < n && Math.floor((x[end] - x0) / bucket) === col) {
        if (y[end] < y[iMin]) iMin = end;
        if (y[end] > y[iMax]) iMax = end;
        end++;
      }
      const pair = iMin < iMax ? [iMin, iMax] : [iMax, iMin];
      out.push([x[pair[0]], y[pair[0]]]);
      if (pair[1] !== pair[0]) out.push([x[pair[1]], y[pair[1]]]);
      start = end;
    }
    return out;
  }

  /**
   * Draw a line chart into `container` (replacing its content).
   * opts: {title, xLabel, yLabel, width, height, logX, logY, series: [{name, color, x, y}]}
   */
  function lineChart(container, opts) {
    const log = (on, values) => (on ? values.map((v) => (v > 0 ? Math.log10(v) : null)) : values);
    const series = opts.series.map((s) => ({ ...s, x: log(opts.logX, s.x), y: log(opts.logY, s.y) }));
    const W = opts.width || 560, H = opts.height || 250;
    const m = { l: 64, r: 12, t: 34, b: 40 };
    const pw = W - m.l - m.r, ph = H - m.t - m.b;
    let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    for (const s of series) {
      for (let i = 0; i < s.x.length; i++) {
        const yi = s.y[i];
        if (yi === null || !isFinite(yi)) continue;
        xmin = Math.min(xmin, s.x[i]); xmax = Math.max(xmax, s.x[i]);
        ymin = Math.min(ymin, yi); ymax = Math.max(ymax, yi);
      }
    }
    if (!isFinite(xmin)) { xmin = 0; xmax = 1; ymin = -1; ymax = 1; }
    const xt = opts.logX ? logTicks(xmin, xmax) : niceTicks(xmin, xmax, 8);
    const yt = opts.logY ? logTicks(ymin, ymax) : niceTicks(ymin, ymax, 5);
    const label = (t, v) => (t.log ? fmtLog(v) : fmt(v, t.step));
    const X = (v) => m.l + ((v - xmin) / (xmax - xmin || 1)) * pw;
    const Y = (v) => m.t + ph - ((v - yt.lo) / (yt.hi - yt.lo || 1)) * ph;

    const svg = el("svg", { viewBox: `0 0 ${W} ${H}`, width: "100%", role: "img",
                            "aria-label": `${opts.title}: ${opts.yLabel} against ${opts.xLabel}`,
                            class: "chart" });
    svg.appendChild(el("text", { x: 8, y: 14, class: "chart-title" }, opts.title));
    const grid = el("g", { class: "grid" });
    for (const v of xt.ticks) {
      if (v < xmin - 1e-12 || v > xmax + 1e-12) continue;
      grid.appendChild(el("line", { x1: X(v), x2: X(v), y1: m.t, y2: m.t + ph }));
      svg.appendChild(el("text", { x: X(v), y: m.t + ph + 15, class: "tick", "text-anchor": "middle" }, label(xt, v)));
    }
    for (const v of yt.ticks) {
      grid.appendChild(el("line", { x1: m.l, x2: m.l + pw, y1: Y(v), y2: Y(v), class: !yt.log && v === 0 ? "zero" : "" }));
      svg.appendChild(el("text", { x: m.l - 6, y: Y(v) + 4, class: "tick", "text-anchor": "end" }, label(yt, v)));
    }
    svg.insertBefore(grid, svg.firstChild);
    svg.appendChild(el("rect", { x: m.l, y: m.t, width: pw, height: ph, class: "frame" }));
    svg.appendChild(el("text", { x: m.l + pw / 2, y: H - 6, class: "axis-label", "text-anchor": "middle" }, opts.xLabel));
    svg.appendChild(el("text", { x: 14, y: m.t + ph / 2, class: "axis-label", "text-anchor": "middle",
                                 transform: `rotate(-90 14 ${m.t + ph / 2})` }, opts.yLabel));

    const clipId = `clip-${Math.random().toString(36).slice(2)}`;
    const defs = el("defs");
    const clip = el("clipPath", { id: clipId });
    clip.appendChild(el("rect", { x: m.l, y: m.t, width: pw, height: ph }));
    defs.appendChild(clip);
    svg.appendChild(defs);
    const traces = el("g", { "clip-path": `url(#${clipId})` });
    for (const s of series) {
      const pts = decimate(s.x, s.y.map((v) => (v === null ? NaN : v)), xmin, xmax, pw);
      let d = "", pen = "M";
      for (const [xi, yi] of pts) {
        if (!isFinite(yi)) { pen = "M"; continue; }
        d += `${pen}${X(xi).toFixed(1)},${Y(yi).toFixed(1)}`;
        pen = "L";
      }
      traces.appendChild(el("path", { d, stroke: s.color, class: "trace", "data-name": s.name }));
    }
    svg.appendChild(traces);

    const legend = el("g", { class: "legend" });
    // one row under the title, from the right edge leftwards
    let lx = m.l + pw;
    for (const s of [...opts.series].reverse()) {
      legend.appendChild(el("text", { x: lx, y: 29, "text-anchor": "end", class: "legend-text" }, s.name));
      lx -= 6.5 * s.name.length + 6;
      legend.appendChild(el("line", { x1: lx - 16, x2: lx - 2, y1: 25, y2: 25, stroke: s.color, class: "legend-line" }));
      lx -= 26;
    }
    svg.appendChild(legend);
    container.replaceChildren(svg);
    return svg;
  }

  return { lineChart, niceTicks };
})();

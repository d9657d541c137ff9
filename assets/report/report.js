/* blocksim report.html: the signal inspector.
 *
 * Reads the JSON of #report-data (written by src/output/report/page.rs):
 *   { title,
 *     diagram: { blocks: [{path, block_type, family, colour, inputs, outputs}],
 *                wires: [{from_block, from_port, to_block, to_port, signal, direct}],
 *                subsystems: [{path, file, variant}] },
 *     runs: [{ label, summary, samples, stride, t, columns: [{name, unit, data}], colour, dash,
 *              figures: [{name, title, xlabel, ylabel, xy, lines: [{label, x, y}],
 *                         gates: [{x_start, x_end, y_left, y_right}],
 *                         footprints: null | {label, corners: [[[x, y] × 4]], clearance_m}}] }],
 *     sweep: null | { columns: [name], rows: [[text]] },
 *     course_margin_m: [before the first gate, past the last],
 *     blobs: [ {f: 32 | 64, b: base64 of little-endian floats} | {c: value, n: count} ] }
 * `t`, `data`, `x` and `y` are indices into `blobs`, decoded when first plotted.
 *
 * The URL hash takes `select=NAME,…` (signals or tree nodes to plot), `cases=0,2` (the cases
 * shown), `open=PATH` (a subsystem to open), `zoom=T0,T1` (the time window), `cursor=T` (the
 * plots' cursor time) and `selftest` (checks the page and writes "SELFTEST OK …" or
 * "SELFTEST FAIL …" into the title and #selftest), joined by `&`.
 *
 * Every text from the data reaches the page through textContent or setAttribute, never as HTML.
 */
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const SVG_NS = "http://www.w3.org/2000/svg";
  /** Matplotlib's tab10, as in the SVG figures of src/output/plot.rs. */
  const PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
  /** Line dashes that tell the cases of a sweep apart. */
  const DASHES = [[], [7, 4], [2, 3], [10, 3, 2, 3]];
  const CONE = "#e66e00";
  /** Footprint outlines, as in the SVG figures. */
  const FOOTPRINT = "#464646";

  function el(tag, props, ...kids) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(props || {})) {
      if (k === "text") e.textContent = v;
      else if (k === "class") e.className = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v);
    }
    for (const kid of kids) if (kid != null) e.append(kid);
    return e;
  }

  function svg(tag, attrs, text) {
    const e = document.createElementNS(SVG_NS, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text != null) e.textContent = text;
    return e;
  }

  /** A number with 6 significant digits; other values as text. */
  function fmt(v) {
    if (typeof v !== "number") return v == null ? "" : String(v);
    if (!Number.isFinite(v)) return String(v);
    if (Number.isInteger(v) && Math.abs(v) < 1e15) return String(v);
    return String(Number(v.toPrecision(6)));
  }

  /** An axis tick: compact, with an exponent for very large or small values. */
  function tick(v) {
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(2).replace(/\.?0+e/, "e");
    return fmt(v);
  }

  /** A short line in a case's or series' style, for legends. */
  function swatch(colour, dash) {
    const s = svg("svg", { width: 22, height: 8, class: "swatch-line" });
    s.append(svg("line", { x1: 1, y1: 4, x2: 21, y2: 4, stroke: colour, "stroke-width": 2, "stroke-dasharray": dash.join(" ") }));
    return s;
  }

  const D = JSON.parse($("report-data").textContent);
  if (D.error) {
    $("title").textContent = "report data missing: " + D.error;
    return;
  }
  const RUNS = D.runs;

  // ---- numbers ---------------------------------------------------------------------------
  const decoded = new Map();
  /** The series stored as blob `i` (one Float64Array per blob, so equal series are identical). */
  function series(i) {
    let out = decoded.get(i);
    if (out) return out;
    const blob = D.blobs[i];
    if ("c" in blob) {
      out = new Float64Array(blob.n).fill(blob.c);
    } else {
      const text = atob(blob.b);
      const bytes = new Uint8Array(text.length);
      for (let k = 0; k < text.length; k++) bytes[k] = text.charCodeAt(k);
      const view = new DataView(bytes.buffer);
      const size = blob.f / 8;
      out = new Float64Array(bytes.length / size);
      for (let k = 0; k < out.length; k++) {
        out[k] = size === 4 ? view.getFloat32(k * 4, true) : view.getFloat64(k * 8, true);
      }
    }
    decoded.set(i, out);
    return out;
  }

  /** y at time t, linearly interpolated; NaN outside the samples. */
  function interp(ts, ys, t) {
    const n = ts.length;
    if (!n || t < ts[0] || t > ts[n - 1]) return NaN;
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    const span = ts[hi] - ts[lo];
    return span > 0 ? ys[lo] + (ys[hi] - ys[lo]) * (t - ts[lo]) / span : ys[lo];
  }

  // ---- signals and state -------------------------------------------------------------------
  const UNITS = new Map();
  const NAMES = [];
  const columnsOf = RUNS.map((run) => {
    const map = new Map();
    for (const c of run.columns) {
      map.set(c.name, c);
      if (!UNITS.has(c.name)) {
        UNITS.set(c.name, c.unit);
        NAMES.push(c.name);
      }
    }
    return map;
  });

  const state = {
    /** Selected signal → its colour slot, in selection order. */
    selected: new Map(),
    nextColour: 0,
    /** Indices of the shown cases. */
    cases: new Set(RUNS.map((_, i) => i)),
    /** The shared time window of the time plots, or null for all. */
    xRange: null,
  };
  const shownCases = () => [...state.cases].sort((a, b) => a - b);

  /** Colour and dash of a series of colour slot `keyColour` (of `keys` signals or lines in the
   *  plot) in case `c` (of `cases` shown). With one signal, the case's own colour and dash (its
   *  suspension, say), as in the case selector and the SVG overlays; with several, the colour
   *  tells the signal and the dash the case. */
  function style(keyColour, keys, c, cases) {
    if (keys === 1) return caseStyle(c, cases);
    return {
      colour: PALETTE[keyColour % PALETTE.length],
      dash: cases > 1 ? DASHES[c % DASHES.length] : [],
    };
  }

  /** Case `c`'s colour and dash (of `cases` shown). */
  function caseStyle(c, cases) {
    return { colour: RUNS[c].colour, dash: cases > 1 ? DASHES[RUNS[c].dash % DASHES.length] : [] };
  }

  function unitLabel(unit) {
    return !unit || unit === "-" ? "[-]" : "[" + unit + "]";
  }

  // ---- header: title and case selector ---------------------------------------------------
  $("title").textContent = D.title;
  document.title = D.title + " · blocksim";
  const caseBoxes = [];
  if (RUNS.length > 1) {
    $("cases").append(el("span", { text: "Cases:" }));
    RUNS.forEach((run, i) => {
      const box = el("input", { type: "checkbox" });
      box.addEventListener("change", () => setCase(i, box.checked));
      caseBoxes.push(box);
      $("cases").append(el("label", { title: run.label }, box, swatch(run.colour, DASHES[run.dash % DASHES.length]), run.label));
    });
  }

  function setCase(i, on) {
    if (on) state.cases.add(i); else state.cases.delete(i);
    refreshCases();
    renderPlots();
    renderFigures();
  }

  function refreshCases() {
    caseBoxes.forEach((box, i) => { box.checked = state.cases.has(i); });
    for (const tr of document.querySelectorAll("#sweep tbody tr")) {
      tr.classList.toggle("shown", state.cases.has(Number(tr.dataset.run)));
    }
  }

  // ---- signal tree -------------------------------------------------------------------------
  /** `chassis.euler[0]` → chassis, euler, [0]. */
  function parts(name) {
    const segs = name.split(".");
    const last = segs.pop();
    const m = /^(.+?)(\[\d+\])$/.exec(last);
    if (m) segs.push(m[1], m[2]); else segs.push(last);
    return segs;
  }

  const root = { label: "", path: "", kids: new Map(), leaf: null, open: true };
  const nodeByPath = new Map();
  for (const name of NAMES) {
    let node = root;
    for (const seg of parts(name)) {
      let kid = node.kids.get(seg);
      if (!kid) {
        const path = node.path ? node.path + (seg.startsWith("[") ? "" : ".") + seg : seg;
        kid = { label: seg, path, kids: new Map(), leaf: null, open: false, parent: node };
        node.kids.set(seg, kid);
        nodeByPath.set(path, kid);
      }
      node = kid;
    }
    node.leaf = name;
  }
  const treeNodes = [];
  (function collect(node) {
    node.leaves = node.leaf ? [node.leaf] : [];
    for (const kid of node.kids.values()) {
      collect(kid);
      node.leaves.push(...kid.leaves);
    }
    if (node !== root) treeNodes.push(node);
  })(root);

  let query = [];
  const matches = (name) => query.every((w) => name.toLowerCase().includes(w));

  function renderTree(node, parentEl) {
    for (const kid of node.kids.values()) {
      const hasKids = kid.kids.size > 0;
      const twisty = el("span", { class: "twisty" });
      const box = el("input", { type: "checkbox" });
      const label = el("span", { class: "label", text: kid.label, title: kid.leaf || kid.path });
      const row = el("div", { class: "row" }, twisty, box, label,
        kid.leaf ? el("span", { class: "unit", text: UNITS.get(kid.leaf) })
          : el("span", { class: "count", text: String(kid.leaves.length) }));
      const kids = el("div", { class: "kids" });
      const wrap = el("div", { class: "tnode" }, row, kids);
      kid.el = wrap; kid.row = row; kid.box = box; kid.twisty = twisty;
      const toggleOpen = () => { kid.open = !kid.open; refreshTree(); };
      if (hasKids) twisty.addEventListener("click", toggleOpen);
      box.addEventListener("change", () => toggleNode(kid));
      label.addEventListener("click", () => (hasKids && !kid.leaf ? toggleOpen() : toggleNode(kid)));
      renderTree(kid, kids);
      parentEl.append(wrap);
    }
  }

  function toggleNode(node) {
    const names = node.leaves.filter(matches);
    setSelected(names, !names.every((n) => state.selected.has(n)));
  }

  function refreshTree() {
    let shown = 0;
    for (const node of treeNodes) {
      const visible = node.leaves.some(matches);
      if (node.leaf && visible) shown++;
      node.el.classList.toggle("hidden", !visible);
      const open = query.length ? true : node.open;
      node.el.classList.toggle("closed", !open);
      node.twisty.textContent = node.kids.size ? (open ? "▾" : "▸") : "";
      node.row.classList.toggle("hit", query.length > 0 && !!node.leaf && visible);
    }
    $("tree-count").textContent = query.length ? shown + " of " + NAMES.length + " signals" : NAMES.length + " signals";
  }

  function refreshChecks() {
    for (const node of treeNodes) {
      const n = node.leaves.reduce((k, name) => k + (state.selected.has(name) ? 1 : 0), 0);
      node.box.checked = n > 0 && n === node.leaves.length;
      node.box.indeterminate = n > 0 && n < node.leaves.length;
    }
  }

  /** Opens the tree down to `path` and scrolls it into view. */
  function reveal(path) {
    const node = nodeByPath.get(path);
    if (!node) return;
    for (let p = node.parent; p && p !== root; p = p.parent) p.open = true;
    node.open = true;
    refreshTree();
    node.row.scrollIntoView({ block: "nearest" });
  }

  function setSelected(names, on) {
    for (const name of names) {
      if (on && !state.selected.has(name)) state.selected.set(name, state.nextColour++);
      if (!on) state.selected.delete(name);
    }
    refreshChecks();
    markBlocks();
    renderPlots();
  }

  /** The columns a hash entry, a wire's signal or a tree path names. */
  function resolve(name) {
    const node = nodeByPath.get(name);
    return node ? node.leaves : [];
  }

  renderTree(root, $("tree"));
  $("search").addEventListener("input", (e) => {
    query = e.target.value.toLowerCase().split(/\s+/).filter(Boolean);
    refreshTree();
  });
  $("clear").addEventListener("click", () => setSelected([...state.selected.keys()], false));

  // ---- diagram -------------------------------------------------------------------------
  const DG = D.diagram;
  const SUBS = new Map(DG.subsystems.map((s) => [s.path, s]));
  const lastSeg = (path) => path.slice(path.lastIndexOf(".") + 1);
  let viewPath = "";
  let drawnNodes = [];

  /** What `path` is at the level of subsystem `prefix`: one of its blocks or subsystems. */
  function childOf(path, prefix) {
    if (prefix && !path.startsWith(prefix + ".")) return null;
    const rest = prefix ? path.slice(prefix.length + 1) : path;
    const dot = rest.indexOf(".");
    return dot < 0 ? { id: path, leaf: true } : { id: (prefix ? prefix + "." : "") + rest.slice(0, dot), leaf: false };
  }

  function blockSignals(b) {
    return b.outputs.flatMap((port) => resolve(b.path + "." + port));
  }

  /** The nodes and wires seen inside `prefix`; wires crossing its border end at port nodes. */
  function viewGraph(prefix) {
    const nodes = new Map();
    for (const b of DG.blocks) {
      const c = childOf(b.path, prefix);
      if (!c) continue;
      if (c.leaf) {
        nodes.set(c.id, { id: c.id, kind: "block", label: lastSeg(b.path), type: b.block_type, colour: b.colour || "#fff", block: b,
          tip: b.path + " (" + b.block_type + ", " + (b.family || "?") + ")\ninputs: " + (b.inputs.join(", ") || "none") + "\noutputs: " + (b.outputs.join(", ") || "none") });
      } else if (!nodes.has(c.id)) {
        const s = SUBS.get(c.id);
        nodes.set(c.id, { id: c.id, kind: "sub", label: lastSeg(c.id), type: s && s.variant ? "variant: " + s.variant : "subsystem",
          tip: c.id + (s ? "\n" + s.file : "") + "\nclick to open" });
      }
    }
    const edges = new Map();
    for (const w of DG.wires) {
      const from = DG.blocks[w.from_block], to = DG.blocks[w.to_block];
      const a = childOf(from.path, prefix), b = childOf(to.path, prefix);
      if (!a && !b) continue;
      let src = a && a.id, dst = b && b.id;
      if (src === dst) continue;
      if (!src) {
        src = "in:" + w.signal;
        if (!nodes.has(src)) nodes.set(src, { id: src, kind: "port", label: w.signal, signal: w.signal, tip: "input " + w.signal });
      }
      if (!dst) {
        dst = "out:" + w.signal;
        if (!nodes.has(dst)) nodes.set(dst, { id: dst, kind: "port", label: w.signal, signal: w.signal, tip: "output " + w.signal });
      }
      const outKey = a && a.leaf ? w.from_port : w.signal.replace(/\[\d+\]$/, "");
      const inKey = b && b.leaf ? w.to_port : w.signal;
      const key = src + "\n" + dst + "\n" + inKey;
      const known = edges.get(key);
      if (known) known.delayed = known.delayed && !w.direct;
      else edges.set(key, { from: src, to: dst, signal: w.signal, outKey, inKey, delayed: !w.direct, tip: from.path + "." + w.from_port + " → " + to.path + "." + w.to_port + "\n" + w.signal });
    }
    return { nodes: [...nodes.values()], edges: [...edges.values()] };
  }

  /** Whether a block's ports are worth naming in the picture (not a lone `in` or `out`). */
  function portLabels(list) {
    return list.length > 1 || (list.length === 1 && list[0] !== "in" && list[0] !== "out");
  }

  /** Layered left-to-right layout. Feedback wires are chosen first among those leaving a state
   *  output (`direct: false`, an integrator's or the chassis' pose), then by a depth-first search
   *  for any loop left (a collapsed subsystem can close one); a state wire that closes no loop is
   *  drawn forwards. Layers by longest path, order within a layer by barycentres. */
  function layout(g) {
    const n = g.nodes.length;
    const index = new Map(g.nodes.map((v, i) => [v.id, i]));
    const es = g.edges.map((e) => Object.assign({}, e, { a: index.get(e.from), b: index.get(e.to), back: e.delayed }));
    const outs = g.nodes.map(() => []), ins = g.nodes.map(() => []);
    es.forEach((e, k) => { outs[e.a].push(k); ins[e.b].push(k); });
    const mark = new Uint8Array(n);
    const roots = [...Array(n).keys()].sort((p, q) => (ins[p].length ? 1 : 0) - (ins[q].length ? 1 : 0));
    for (const r of roots) {
      if (mark[r]) continue;
      mark[r] = 1;
      const stack = [[r, 0]];
      while (stack.length) {
        const top = stack[stack.length - 1];
        if (top[1] < outs[top[0]].length) {
          const e = es[outs[top[0]][top[1]++]];
          if (e.delayed) continue;
          if (mark[e.b] === 1) e.back = true;
          else if (mark[e.b] === 0) { mark[e.b] = 1; stack.push([e.b, 0]); }
        } else {
          mark[top[0]] = 2;
          stack.pop();
        }
      }
    }
    const reaches = (from, to) => {
      const seen = new Uint8Array(n), todo = [from];
      seen[from] = 1;
      while (todo.length) {
        const v = todo.pop();
        if (v === to) return true;
        for (const k of outs[v]) {
          const b = es[k].b;
          if (!es[k].back && !seen[b]) { seen[b] = 1; todo.push(b); }
        }
      }
      return false;
    };
    for (const e of es) if (e.delayed && !reaches(e.b, e.a)) e.back = false;
    const fwdIn = (v) => ins[v].filter((k) => !es[k].back);
    const fwdOut = (v) => outs[v].filter((k) => !es[k].back);
    const layer = new Array(n).fill(0);
    const indeg = g.nodes.map((_, v) => fwdIn(v).length);
    const queue = [...Array(n).keys()].filter((v) => indeg[v] === 0);
    const topo = [];
    while (queue.length) {
      const v = queue.shift();
      topo.push(v);
      for (const k of fwdOut(v)) {
        const b = es[k].b;
        layer[b] = Math.max(layer[b], layer[v] + 1);
        if (--indeg[b] === 0) queue.push(b);
      }
    }
    // a source sits just before its first consumer; the subsystem's outputs at the far right
    for (const v of topo.slice().reverse()) {
      if (fwdIn(v).length || g.nodes[v].id.startsWith("in:")) continue;
      const next = fwdOut(v).map((k) => layer[es[k].b]);
      if (next.length) layer[v] = Math.min(...next) - 1;
    }
    const inner = g.nodes.map((_, v) => v).filter((v) => !g.nodes[v].id.startsWith("out:"));
    const right = inner.length ? Math.max(...inner.map((v) => layer[v])) + 1 : 0;
    g.nodes.forEach((v, i) => { if (v.id.startsWith("out:")) layer[i] = right; });
    const layers = Array.from({ length: Math.max(0, ...layer) + 1 }, () => []);
    topo.forEach((v) => layers[layer[v]].push(v));
    const pos = new Float64Array(n);
    const place = () => layers.forEach((l) => l.forEach((v, i) => { pos[v] = i - (l.length - 1) / 2; }));
    place();
    for (let sweep = 0; sweep < 8; sweep++) {
      const down = sweep % 2 === 0;
      for (const l of down ? layers : layers.slice().reverse()) {
        const key = new Map(l.map((v) => {
          const nb = down ? fwdIn(v).map((k) => es[k].a) : fwdOut(v).map((k) => es[k].b);
          return [v, nb.length ? nb.reduce((s, u) => s + pos[u], 0) / nb.length : pos[v]];
        }));
        l.sort((p, q) => key.get(p) - key.get(q));
        place();
      }
    }
    // ports: a block's declared ports in order; a subsystem's in the order its wires come
    const portList = (v, dir) => {
      const node = g.nodes[v];
      const used = [...new Set((dir === "in" ? ins[v] : outs[v]).map((k) => (dir === "in" ? es[k].inKey : es[k].outKey)))];
      if (node.kind !== "block") return used;
      const declared = dir === "in" ? node.block.inputs : node.block.outputs;
      return declared.filter((p) => used.includes(p));
    };
    const GAP_X = 150, GAP_Y = 22, PORT = 15;
    g.nodes.forEach((node, v) => {
      node.inPorts = portList(v, "in");
      node.outPorts = portList(v, "out");
      const longest = (list) => (node.kind === "block" && portLabels(list) ? Math.max(...list.map((p) => p.length)) * 5 + 6 : 0);
      node.w = Math.min(280, Math.max(84, Math.max(6.6 * node.label.length, 5.4 * (node.type || "").length) + 20 + longest(node.inPorts) + longest(node.outPorts)));
      node.h = Math.max(36, PORT * Math.max(node.inPorts.length, node.outPorts.length) + 8);
    });
    const heights = layers.map((l) => l.reduce((s, v) => s + g.nodes[v].h, 0) + GAP_Y * Math.max(0, l.length - 1));
    const tallest = Math.max(0, ...heights);
    let x = 0;
    layers.forEach((l, i) => {
      let y = (tallest - heights[i]) / 2;
      const w = Math.max(0, ...l.map((v) => g.nodes[v].w));
      for (const v of l) {
        const node = g.nodes[v];
        node.x = x + (w - node.w) / 2;
        node.y = y;
        y += node.h + GAP_Y;
      }
      x += w + GAP_X;
    });
    const portY = (node, list, key) => node.y + node.h * (list.indexOf(key) + 1) / (list.length + 1);
    for (const e of es) {
      const a = g.nodes[e.a], b = g.nodes[e.b];
      e.x1 = a.x + a.w; e.y1 = portY(a, a.outPorts, e.outKey);
      e.x2 = b.x; e.y2 = portY(b, b.inPorts, e.inKey);
    }
    // feedback wires run below the diagram; those of one output share a lane (a branching bus),
    // and lanes that do not overlap share a height
    const buses = new Map();
    for (const e of es.filter((e) => e.back)) {
      const key = e.a + "\n" + e.outKey;
      if (!buses.has(key)) buses.set(key, { a: e.a, edges: [] });
      buses.get(key).edges.push(e);
    }
    const perSource = new Map(), perTarget = new Map();
    const nth = (map, v) => { const k = map.get(v) || 0; map.set(v, k + 1); return k; };
    const lanes = [];
    const list = [...buses.values()];
    for (const bus of list) {
      const out = bus.edges[0].x1 + 8 + 5 * (nth(perSource, bus.a) % 6);
      for (const e of bus.edges) { e.out = out; e.into = e.x2 - 10 - 4 * (nth(perTarget, e.b) % 5); }
      bus.lo = Math.min(...bus.edges.map((e) => e.into));
      bus.hi = out;
    }
    list.sort((p, q) => (p.hi - p.lo) - (q.hi - q.lo));
    for (const bus of list) {
      let lane = lanes.findIndex((used) => used.every(([lo, hi]) => bus.hi + 6 < lo || bus.lo - 6 > hi));
      if (lane < 0) { lane = lanes.length; lanes.push([]); }
      lanes[lane].push([bus.lo, bus.hi]);
      for (const e of bus.edges) e.lane = tallest + 16 + 8 * lane;
    }
    return { nodes: g.nodes, edges: es };
  }

  const diagram = $("diagram");
  const camera = { x: 0, y: 0, k: 1 };
  let viewport = null;

  function drawDiagram() {
    const g = layout(viewGraph(viewPath));
    diagram.replaceChildren();
    const defs = svg("defs");
    const marker = svg("marker", { id: "arrow", viewBox: "0 0 8 8", refX: 8, refY: 4, markerWidth: 7, markerHeight: 7, orient: "auto-start-reverse" });
    marker.append(svg("path", { d: "M0,0 L8,4 L0,8 z", fill: "#78909c" }));
    defs.append(marker);
    diagram.append(defs);
    viewport = svg("g");
    diagram.append(viewport);
    const strip = viewPath ? viewPath + "." : "";
    const short = (name) => (strip && name.startsWith(strip) ? name.slice(strip.length) : name);
    for (const e of g.edges) {
      let d;
      if (e.back) {
        d = `M${e.x1},${e.y1} H${e.out} V${e.lane} H${e.into} V${e.y2} H${e.x2}`;
      } else {
        const dx = Math.max(30, (e.x2 - e.x1) / 2);
        d = `M${e.x1},${e.y1} C${e.x1 + dx},${e.y1} ${e.x2 - dx},${e.y2} ${e.x2},${e.y2}`;
      }
      const path = svg("path", { d, class: "wire" + (e.back ? " back" : ""), "marker-end": "url(#arrow)" });
      path.append(svg("title", {}, e.tip));
      path.addEventListener("click", () => { if (!dragged) setSelected(resolve(e.signal), true); });
      viewport.append(path);
      viewport.append(svg("text", { x: e.x2 - 4, y: e.y2 - 3, "text-anchor": "end", class: "wlabel" }, short(e.signal)));
    }
    drawnNodes = [];
    for (const node of g.nodes) {
      const grp = svg("g", { class: "node " + node.kind, transform: `translate(${node.x},${node.y})` });
      grp.append(svg("title", {}, node.tip));
      if (node.kind === "sub") grp.append(svg("rect", { class: "back", x: 4, y: 4, width: node.w, height: node.h, rx: 3 }));
      grp.append(svg("rect", { class: "front", width: node.w, height: node.h, rx: node.kind === "port" ? node.h / 2 : 3, fill: node.kind === "block" ? node.colour : null }));
      const mid = node.h / 2;
      grp.append(svg("text", { x: node.w / 2, y: node.kind === "port" ? mid + 4 : mid - 2, "text-anchor": "middle" }, node.kind === "sub" ? node.label + " ▸" : short(node.label)));
      if (node.kind !== "port") grp.append(svg("text", { x: node.w / 2, y: mid + 11, "text-anchor": "middle", class: "type" }, node.type));
      if (node.kind === "block") {
        const ports = (list, x, anchor) => {
          if (!portLabels(list)) return;
          list.forEach((p, i) => grp.append(svg("text", { x, y: node.h * (i + 1) / (list.length + 1) + 3, "text-anchor": anchor, class: "type" }, p)));
        };
        ports(node.inPorts, 3, "start");
        ports(node.outPorts, node.w - 3, "end");
      }
      grp.addEventListener("click", () => {
        if (dragged) return;
        if (node.kind === "sub") openView(node.id);
        else if (node.kind === "block") toggleBlock(node);
        else setSelected(resolve(node.signal), true);
      });
      viewport.append(grp);
      drawnNodes.push({ node, grp });
    }
    markBlocks();
    fit();
    drawCrumbs();
  }

  function toggleBlock(node) {
    const names = blockSignals(node.block);
    if (!names.length) return;
    setSelected(names, !names.every((n) => state.selected.has(n)));
    reveal(node.block.path);
  }

  function markBlocks() {
    for (const { node, grp } of drawnNodes) {
      const names = node.kind === "block" ? blockSignals(node.block) : [];
      grp.classList.toggle("selected", names.length > 0 && names.every((n) => state.selected.has(n)));
    }
  }

  function applyCamera() {
    if (viewport) viewport.setAttribute("transform", `translate(${camera.x},${camera.y}) scale(${camera.k})`);
  }

  function fit() {
    if (!viewport) return;
    const w = diagram.clientWidth || 800, h = diagram.clientHeight || 360, pad = 10;
    const box = viewport.getBBox();
    const bw = Math.max(box.width, 1), bh = Math.max(box.height, 1);
    camera.k = Math.min((w - 2 * pad) / bw, (h - 2 * pad) / bh, 1.4);
    camera.x = (w - bw * camera.k) / 2 - box.x * camera.k;
    camera.y = (h - bh * camera.k) / 2 - box.y * camera.k;
    applyCamera();
  }

  function openView(path) {
    viewPath = path;
    drawDiagram();
  }

  function drawCrumbs() {
    const nav = $("crumbs");
    nav.replaceChildren(el("a", { text: "top level", onclick: () => openView("") }));
    const segs = viewPath ? viewPath.split(".") : [];
    segs.forEach((seg, i) => {
      const path = segs.slice(0, i + 1).join(".");
      nav.append(el("span", { class: "sep", text: "▸" }), el("a", { text: seg, onclick: () => openView(path) }));
    });
    const s = SUBS.get(viewPath);
    if (s) nav.append(el("span", { class: "where", text: s.file + (s.variant ? " (variant " + s.variant + ")" : "") }));
  }

  let dragged = false;
  diagram.addEventListener("mousedown", (e) => {
    if (e.button !== 0) return;
    const x0 = e.clientX, y0 = e.clientY, cx = camera.x, cy = camera.y;
    dragged = false;
    const move = (m) => {
      if (Math.abs(m.clientX - x0) + Math.abs(m.clientY - y0) > 3) dragged = true;
      camera.x = cx + m.clientX - x0;
      camera.y = cy + m.clientY - y0;
      applyCamera();
    };
    const up = () => {
      window.removeEventListener("mousemove", move);
      window.removeEventListener("mouseup", up);
    };
    window.addEventListener("mousemove", move);
    window.addEventListener("mouseup", up);
  });
  diagram.addEventListener("wheel", (e) => {
    e.preventDefault();
    const r = diagram.getBoundingClientRect();
    const px = e.clientX - r.left, py = e.clientY - r.top;
    const f = e.deltaY < 0 ? 1.15 : 1 / 1.15;
    camera.x = px - (px - camera.x) * f;
    camera.y = py - (py - camera.y) * f;
    camera.k *= f;
    applyCamera();
  }, { passive: false });
  diagram.addEventListener("dblclick", fit);

  // ---- time plots (uPlot) ----------------------------------------------------------------
  const timePlots = [];
  let syncing = false;

  /** A time plot of `spec.series` ([{label, caseLabel, unit, colour, dash, t, y}]) in `box`,
   *  with a read-out table of every series at the cursor time. */
  function timePlot(box, spec, group) {
    const tables = new Map();
    for (const s of spec.series) {
      if (!tables.has(s.t)) tables.set(s.t, []);
      tables.get(s.t).push(s);
    }
    const ordered = [...tables.values()].flat();
    const plain = (a) => Array.from(a, (v) => (Number.isFinite(v) ? v : null));
    const parts = [...tables.entries()].map(([t, list]) => [plain(t), ...list.map((s) => plain(s.y))]);
    const data = parts.length === 1 ? parts[0] : uPlot.join(parts);
    const holder = el("div");
    const readout = el("table", { class: "readout" });
    box.append(holder, readout);
    const tCell = el("th", { colspan: 5, text: "t = –" });
    readout.append(el("tr", {}, tCell));
    const cells = ordered.map((s, i) => {
      const v = el("td", { class: "v", text: "–" });
      const tr = el("tr", { title: "click to hide or show" }, el("td", {}, swatch(s.colour, s.dash)), el("td", { text: s.label }),
        el("td", { class: "case", text: s.caseLabel || "" }), v, el("td", { class: "case", text: s.unit || "" }));
      tr.addEventListener("click", () => {
        const show = !u.series[i + 1].show;
        u.setSeries(i + 1, { show });
        tr.classList.toggle("off", !show);
      });
      readout.append(tr);
      return v;
    });
    const update = (u) => {
      const left = u.cursor.left;
      const t = left != null && left >= 0 ? u.posToVal(left, "x") : null;
      tCell.textContent = t == null ? "t = –" : "t = " + fmt(t) + " s";
      ordered.forEach((s, i) => {
        const v = t == null ? NaN : interp(s.t, s.y, t);
        cells[i].textContent = Number.isNaN(v) ? "–" : fmt(v);
      });
    };
    const panning = (u) => {
      u.root.addEventListener("mousedown", (e) => {
        if (!e.shiftKey || !u.over.contains(e.target)) return;
        e.preventDefault();
        e.stopPropagation();
        const x0 = e.clientX, { min, max } = u.scales.x, per = (max - min) / u.over.clientWidth;
        const move = (m) => { const d = (m.clientX - x0) * per; u.setScale("x", { min: min - d, max: max - d }); };
        const up = () => { window.removeEventListener("mousemove", move); window.removeEventListener("mouseup", up); };
        window.addEventListener("mousemove", move);
        window.addEventListener("mouseup", up);
      }, true);
    };
    const onScale = (u, key) => {
      if (key !== "x" || syncing || building) return;
      const { min, max } = u.scales.x, xs = u.data[0];
      state.xRange = xs.length && min <= xs[0] && max >= xs[xs.length - 1] ? null : { min, max };
      syncing = true;
      for (const p of timePlots) if (p.u !== u) p.u.setScale("x", state.xRange || fullRange(p.u));
      syncing = false;
    };
    let building = true;
    const u = new uPlot({
      width: Math.max(320, box.clientWidth - 4),
      height: spec.height || 220,
      scales: { x: { time: false } },
      legend: { show: false },
      cursor: { sync: { key: "blocksim-t" }, drag: { x: true, y: false } },
      series: [{ label: "t" }, ...ordered.map((s) => ({ label: s.label, stroke: s.colour, dash: s.dash, width: 1.5, spanGaps: true, points: { show: false } }))],
      axes: [
        { label: spec.xlabel, size: 42, values: (_, splits) => splits.map(tick) },
        { label: spec.ylabel, values: (_, splits) => splits.map(tick), size: (_, values) => 30 + 7 * Math.max(3, ...(values || []).map((v) => v.length)) },
      ],
      hooks: { setCursor: [update], setScale: [onScale], ready: [panning] },
    }, data, holder);
    building = false;
    timePlots.push({ u, box, group });
    if (state.xRange) {
      syncing = true;
      u.setScale("x", state.xRange);
      syncing = false;
    }
    return u;
  }

  function fullRange(u) {
    const xs = u.data[0];
    return { min: xs[0], max: xs[xs.length - 1] };
  }

  function dropPlots(group) {
    for (let i = timePlots.length - 1; i >= 0; i--) {
      if (timePlots[i].group === group) {
        timePlots[i].u.destroy();
        timePlots.splice(i, 1);
      }
    }
  }

  function renderPlots() {
    dropPlots("signals");
    const box = $("plots");
    box.replaceChildren();
    if (!state.selected.size) {
      box.append(el("p", { class: "empty", text: "Select signals in the tree or click a block in the diagram." }));
      return;
    }
    const groups = new Map();
    for (const name of state.selected.keys()) {
      const unit = UNITS.get(name);
      if (!groups.has(unit)) groups.set(unit, []);
      groups.get(unit).push(name);
    }
    const cases = shownCases();
    for (const [unit, names] of groups) {
      const list = [];
      for (const name of names) {
        for (const c of cases) {
          const col = columnsOf[c].get(name);
          if (!col) continue;
          const { colour, dash } = style(state.selected.get(name), names.length, c, cases.length);
          list.push({ label: name, caseLabel: RUNS.length > 1 ? RUNS[c].label : "", unit, colour, dash, t: series(RUNS[c].t), y: series(col.data) });
        }
      }
      const plot = el("div", { class: "plot" });
      box.append(plot);
      if (!list.length) {
        plot.append(el("p", { class: "empty", text: names.join(", ") + ": not recorded in the shown cases" }));
        continue;
      }
      timePlot(plot, { xlabel: "t (s)", ylabel: unitLabel(unit), series: list }, "signals");
    }
  }

  // ---- x–y plots (canvas) ----------------------------------------------------------------
  const xyPlots = [];

  function niceStep(span, count) {
    const raw = span / Math.max(1, count), mag = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / mag;
    return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
  }

  /** An x–y plot of `spec.series` ([{label, caseLabel, colour, dash, x, y}]) with the cone lines
   *  of `spec.gates`; drag zooms to a box, shift+drag pans, double-click resets. */
  function xyPlot(box, spec) {
    const H = 380, M = { l: 66, r: 14, t: 10, b: 42 };
    const canvas = el("canvas");
    const pos = el("div", { class: "pos" });
    const legend = el("div", { class: "legend" });
    box.append(el("div", { class: "xy" }, canvas, pos, legend));
    const hidden = new Set();
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    const grow = (x, y) => {
      if (!Number.isFinite(x) || !Number.isFinite(y)) return;
      lo = [Math.min(lo[0], x), Math.min(lo[1], y)];
      hi = [Math.max(hi[0], x), Math.max(hi[1], y)];
    };
    // a course's view shows the course and a little either side (as the SVG figures), not
    // the whole run-up; zooming out or double-clicking does not reach past it either
    const first = spec.gates[0], last = spec.gates[spec.gates.length - 1];
    const [before, after] = D.course_margin_m || [Infinity, Infinity];
    const within = (x) => !first || (x >= first.x_start - before && x <= last.x_end + after);
    for (const s of spec.series) for (let k = 0; k < s.x.length; k++) if (within(s.x[k])) grow(s.x[k], s.y[k]);
    for (const g of spec.gates) { grow(g.x_start, g.y_left); grow(g.x_end, g.y_right); }
    if (spec.footprints) for (const quad of spec.footprints.corners) for (const [x, y] of quad) if (within(x)) grow(x, y);
    if (!Number.isFinite(lo[0])) { lo = [0, 0]; hi = [1, 1]; }
    const pad = (a, b) => (b > a ? 0.04 * (b - a) : 0.5 * Math.max(Math.abs(a), 1e-9));
    const full = { x0: lo[0] - pad(lo[0], hi[0]), x1: hi[0] + pad(lo[0], hi[0]), y0: lo[1] - pad(lo[1], hi[1]), y1: hi[1] + pad(lo[1], hi[1]) };
    let view = Object.assign({}, full), drag = null, width = 0;
    const ctx = canvas.getContext("2d");
    const pw = () => width - M.l - M.r, ph = H - M.t - M.b;
    const sx = (v) => M.l + (v - view.x0) / (view.x1 - view.x0) * pw();
    const sy = (v) => M.t + (view.y1 - v) / (view.y1 - view.y0) * ph;
    const vx = (px) => view.x0 + (px - M.l) / pw() * (view.x1 - view.x0);
    const vy = (py) => view.y1 - (py - M.t) / ph * (view.y1 - view.y0);

    function ticks(a, b, count) {
      const step = niceStep(b - a, count), out = [];
      for (let v = Math.ceil(a / step) * step; v <= b + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
      return out;
    }

    function draw() {
      const dpr = window.devicePixelRatio || 1;
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      ctx.clearRect(0, 0, width, H);
      ctx.font = "11px system-ui, sans-serif";
      ctx.lineWidth = 1;
      ctx.strokeStyle = "#e6e9eb";
      ctx.fillStyle = "#455a64";
      ctx.textAlign = "center";
      ctx.textBaseline = "top";
      for (const v of ticks(view.x0, view.x1, Math.max(2, pw() / 90))) {
        ctx.beginPath(); ctx.moveTo(sx(v), M.t); ctx.lineTo(sx(v), M.t + ph); ctx.stroke();
        ctx.fillText(tick(v), sx(v), M.t + ph + 4);
      }
      ctx.textAlign = "right";
      ctx.textBaseline = "middle";
      for (const v of ticks(view.y0, view.y1, Math.max(2, ph / 50))) {
        ctx.beginPath(); ctx.moveTo(M.l, sy(v)); ctx.lineTo(M.l + pw(), sy(v)); ctx.stroke();
        ctx.fillText(tick(v), M.l - 5, sy(v));
      }
      ctx.strokeStyle = "#90a4ae";
      ctx.strokeRect(M.l, M.t, pw(), ph);
      ctx.textAlign = "center";
      ctx.textBaseline = "bottom";
      ctx.fillText(spec.xlabel, M.l + pw() / 2, H - 2);
      ctx.save();
      ctx.translate(12, M.t + ph / 2);
      ctx.rotate(-Math.PI / 2);
      ctx.textBaseline = "middle";
      ctx.fillText(spec.ylabel, 0, 0);
      ctx.restore();
      ctx.save();
      ctx.beginPath();
      ctx.rect(M.l, M.t, pw(), ph);
      ctx.clip();
      ctx.strokeStyle = CONE;
      ctx.fillStyle = CONE;
      ctx.lineWidth = 2;
      for (const g of spec.gates) {
        for (const y of [g.y_left, g.y_right]) {
          ctx.beginPath(); ctx.moveTo(sx(g.x_start), sy(y)); ctx.lineTo(sx(g.x_end), sy(y)); ctx.stroke();
          const n = Math.max(1, Math.round((g.x_end - g.x_start) / 2.5));
          for (let k = 0; k <= n; k++) {
            const px = sx(g.x_start + (g.x_end - g.x_start) * k / n), py = sy(y);
            ctx.beginPath(); ctx.moveTo(px, py - 5); ctx.lineTo(px + 4, py + 3); ctx.lineTo(px - 4, py + 3); ctx.fill();
          }
        }
      }
      if (spec.footprints && !hidden.has("footprints")) {
        ctx.strokeStyle = FOOTPRINT;
        ctx.lineWidth = 1;
        for (const quad of spec.footprints.corners) {
          ctx.beginPath();
          quad.forEach(([x, y], k) => (k ? ctx.lineTo(sx(x), sy(y)) : ctx.moveTo(sx(x), sy(y))));
          ctx.closePath();
          ctx.stroke();
        }
      }
      ctx.lineWidth = 1.5;
      spec.series.forEach((s, i) => {
        if (hidden.has(i)) return;
        ctx.strokeStyle = s.colour;
        ctx.setLineDash(s.dash);
        ctx.beginPath();
        let pen = false;
        for (let k = 0; k < s.x.length; k++) {
          const x = s.x[k], y = s.y[k];
          if (!Number.isFinite(x) || !Number.isFinite(y)) { pen = false; continue; }
          if (pen) ctx.lineTo(sx(x), sy(y)); else ctx.moveTo(sx(x), sy(y));
          pen = true;
        }
        ctx.stroke();
      });
      ctx.setLineDash([]);
      if (drag && drag.box) {
        ctx.fillStyle = "rgba(21, 101, 192, 0.12)";
        ctx.strokeStyle = "rgba(21, 101, 192, 0.6)";
        ctx.lineWidth = 1;
        const { x0, y0, x1, y1 } = drag.box;
        ctx.fillRect(Math.min(x0, x1), Math.min(y0, y1), Math.abs(x1 - x0), Math.abs(y1 - y0));
        ctx.strokeRect(Math.min(x0, x1), Math.min(y0, y1), Math.abs(x1 - x0), Math.abs(y1 - y0));
      }
      ctx.restore();
    }

    function resize() {
      const dpr = window.devicePixelRatio || 1;
      width = Math.max(320, box.clientWidth - 4);
      canvas.width = Math.round(width * dpr);
      canvas.height = Math.round(H * dpr);
      canvas.style.width = width + "px";
      canvas.style.height = H + "px";
      draw();
    }

    const local = (e) => { const r = canvas.getBoundingClientRect(); return [e.clientX - r.left, e.clientY - r.top]; };
    canvas.addEventListener("mousedown", (e) => {
      if (e.button !== 0) return;
      e.preventDefault();
      const [x, y] = local(e);
      drag = { x, y, view: Object.assign({}, view), pan: e.shiftKey, box: null };
      const move = (m) => {
        const [mx, my] = local(m);
        if (drag.pan) {
          const dx = (mx - drag.x) / pw() * (drag.view.x1 - drag.view.x0), dy = (my - drag.y) / ph * (drag.view.y1 - drag.view.y0);
          view = { x0: drag.view.x0 - dx, x1: drag.view.x1 - dx, y0: drag.view.y0 + dy, y1: drag.view.y1 + dy };
        } else {
          drag.box = { x0: drag.x, y0: drag.y, x1: mx, y1: my };
        }
        draw();
      };
      const up = () => {
        window.removeEventListener("mousemove", move);
        window.removeEventListener("mouseup", up);
        const b = drag.box;
        if (b && Math.abs(b.x1 - b.x0) > 4 && Math.abs(b.y1 - b.y0) > 4) {
          view = { x0: vx(Math.min(b.x0, b.x1)), x1: vx(Math.max(b.x0, b.x1)), y0: vy(Math.max(b.y0, b.y1)), y1: vy(Math.min(b.y0, b.y1)) };
        }
        drag = null;
        draw();
      };
      window.addEventListener("mousemove", move);
      window.addEventListener("mouseup", up);
    });
    canvas.addEventListener("mousemove", (e) => {
      const [x, y] = local(e);
      pos.textContent = `${spec.xlabel} = ${fmt(vx(x))}, ${spec.ylabel} = ${fmt(vy(y))}`;
    });
    canvas.addEventListener("mouseleave", () => { pos.textContent = ""; });
    canvas.addEventListener("dblclick", () => { view = Object.assign({}, full); draw(); });
    spec.series.forEach((s, i) => {
      const item = el("span", { title: "click to hide or show" }, swatch(s.colour, s.dash), s.caseLabel ? s.label + " · " + s.caseLabel : s.label);
      item.addEventListener("click", () => {
        if (hidden.has(i)) hidden.delete(i); else hidden.add(i);
        item.classList.toggle("off", hidden.has(i));
        draw();
      });
      legend.append(item);
    });
    if (spec.footprints) {
      const item = el("span", { title: "click to hide or show" }, swatch(FOOTPRINT, []), spec.footprints.label);
      item.addEventListener("click", () => {
        if (hidden.has("footprints")) hidden.delete("footprints"); else hidden.add("footprints");
        item.classList.toggle("off", hidden.has("footprints"));
        draw();
      });
      legend.append(item);
    }
    const plot = { box, canvas, resize, footprints: spec.footprints ? spec.footprints.corners.length : 0, series: spec.series, view: () => Object.assign({}, view), points: () => spec.series.reduce((n, s) => n + s.x.length, 0) };
    xyPlots.push(plot);
    resize();
    return plot;
  }

  /** The footprints of the worst of `cases` ([[run, figure]]): the least clearance to the
   *  cones, a case that never reached a gate first; labelled with the case in a sweep. */
  function worstFootprints(cases) {
    let worst = null, least = Infinity;
    for (const [c, f] of cases) {
      if (!f.footprints) continue;
      const m = f.footprints.clearance_m === null ? -Infinity : f.footprints.clearance_m;
      if (worst === null || m < least) { worst = [c, f.footprints]; least = m; }
    }
    if (worst === null) return null;
    const [c, fp] = worst;
    // the label's lines: "footprint:", then the clearance
    const clearance = fp.label.split("\n").slice(1).join(" ");
    const label = cases.length > 1 ? "footprint of the worst case: " + RUNS[c].label + ", " + clearance : "footprint: " + clearance;
    return { label, corners: fp.corners };
  }

  // ---- the runs' figures -----------------------------------------------------------------
  function renderFigures() {
    dropPlots("figures");
    xyPlots.length = 0;
    const box = $("figures");
    box.replaceChildren();
    const cases = shownCases();
    const names = [];
    for (const run of RUNS) for (const f of run.figures) if (!names.includes(f.name)) names.push(f.name);
    if (!names.length) {
      box.append(el("p", { class: "empty", text: "The diagram declares no figures (plots:)." }));
      return;
    }
    for (const name of names) {
      const shown = cases.map((c) => [c, RUNS[c].figures.find((f) => f.name === name)]).filter(([, f]) => f);
      const first = shown.length ? shown[0][1] : RUNS.map((r) => r.figures.find((f) => f.name === name)).find(Boolean);
      const plot = el("div", { class: "plot" }, el("div", { class: "ptitle", text: first.title }));
      box.append(plot);
      if (!shown.length) {
        plot.append(el("p", { class: "empty", text: "no shown case has this figure" }));
        continue;
      }
      // a course overlaid over several cases keeps the first line (the CG) of each, in the
      // case's colour and dash, like the SVG overlay
      const course = first.xy && first.gates.length > 0 && shown.length > 1;
      const lines = (f) => (course ? f.lines.slice(0, 1) : f.lines);
      const labels = [...new Set(shown.flatMap(([, f]) => lines(f).map((l) => l.label)))];
      const list = shown.flatMap(([c, f]) => lines(f).map((l) => Object.assign({ label: course ? RUNS[c].label : l.label, caseLabel: RUNS.length > 1 && !course ? RUNS[c].label : "", run: c, x: series(l.x), y: series(l.y) },
        course ? caseStyle(c, shown.length) : style(labels.indexOf(l.label), labels.length, c, shown.length))));
      if (first.xy) {
        // cases on the same course share a plot; cases whose cones differ get one each
        const courses = new Map();
        for (const [c, f] of shown) {
          const key = JSON.stringify(f.gates);
          if (!courses.has(key)) courses.set(key, { gates: f.gates, cases: [] });
          courses.get(key).cases.push([c, f]);
        }
        for (const { gates, cases: same } of courses.values()) {
          if (courses.size > 1) plot.append(el("div", { class: "hint", text: "course of " + same.map(([c]) => RUNS[c].label).join(", ") }));
          const mine = list.filter((s) => same.some(([c]) => c === s.run));
          xyPlot(plot, { xlabel: first.xlabel, ylabel: first.ylabel, series: mine, gates, footprints: worstFootprints(same) });
        }
      } else {
        timePlot(plot, { xlabel: first.xlabel, ylabel: first.ylabel, height: 200, series: list.map((s) => Object.assign(s, { t: s.x })) }, "figures");
      }
    }
  }

  // ---- sweep table ----------------------------------------------------------------------
  function renderSweep() {
    if (!D.sweep) return;
    $("sweep-panel").hidden = false;
    const { columns, rows } = D.sweep;
    const numeric = columns.map((_, j) => rows.every((r) => r[j] === "" || Number.isFinite(Number(r[j]))));
    const order = rows.map((_, i) => i);
    const sort = { col: -1, dir: 1 };
    const table = $("sweep");
    const head = el("tr");
    const body = el("tbody");
    table.replaceChildren(el("thead", {}, head), body);
    table.className = "data";
    columns.forEach((name, j) => {
      const th = el("th", { text: name, title: "sort by " + name });
      th.addEventListener("click", () => {
        sort.dir = sort.col === j ? -sort.dir : 1;
        sort.col = j;
        order.sort((a, b) => {
          const p = rows[a][j], q = rows[b][j];
          if (p === "" || q === "") return (p === "") - (q === "");
          return sort.dir * (numeric[j] ? Number(p) - Number(q) : p.localeCompare(q));
        });
        for (const [k, cell] of [...head.children].entries()) cell.className = k === j ? (sort.dir > 0 ? "asc" : "desc") : "";
        fill();
      });
      head.append(th);
    });
    const linked = rows.length === RUNS.length;
    function fill() {
      body.replaceChildren(...order.map((i) => {
        const tr = el("tr", {}, ...rows[i].map((text, j) => el("td", numeric[j] && text !== "" ? { class: "num", text: fmt(Number(text)), title: text } : { text })));
        if (linked) {
          tr.dataset.run = String(i);
          tr.addEventListener("click", () => setCase(i, !state.cases.has(i)));
        }
        return tr;
      }));
      refreshCases();
    }
    fill();
  }

  // ---- summary ---------------------------------------------------------------------------
  function flatten(value, prefix, out) {
    if (value && typeof value === "object" && !Array.isArray(value)) {
      for (const [k, v] of Object.entries(value)) flatten(v, prefix ? prefix + "." + k : k, out);
    } else {
      const text = Array.isArray(value) ? JSON.stringify(value) : fmt(value);
      out.set(prefix, text.length > 90 ? text.slice(0, 87) + "…" : text);
    }
    return out;
  }

  function renderSummary() {
    const box = $("summary");
    const table = (rowNames, valueOf) => {
      const t = el("table", { class: "data" });
      t.append(el("tr", {}, el("th", { text: "" }), ...RUNS.map((r) => el("th", { text: r.label }))));
      for (const name of rowNames) {
        t.append(el("tr", {}, el("th", { text: name }), ...RUNS.map((r, i) => {
          const v = valueOf(r, i, name);
          return el("td", { class: typeof v === "number" ? "num" : name === "status" ? "status-" + v : "", text: fmt(v) });
        })));
      }
      return t;
    };
    const main = [["status", "status"], ["error", "error"], ["solver", "solver"], ["dt (s)", "dt"], ["t_end (s)", "t_end"],
      ["t reached (s)", "t_reached"], ["steps", "steps"], ["wall time (s)", "wall_s"], ["write time (s)", "write_s"]]
      .filter(([, key]) => key !== "error" || RUNS.some((r) => r.summary.error));
    const keyOf = new Map(main);
    box.append(table([...keyOf.keys(), "samples in this page"], (r, i, name) => {
      if (name === "samples in this page") {
        return r.stride > 1 ? `${series(r.t).length} of ${r.samples} (every ${r.stride}-th)` : r.samples;
      }
      const v = r.summary[keyOf.get(name)];
      return v == null ? "" : v;
    }));
    const section = (title, key, open) => {
      const flat = RUNS.map((r) => flatten(r.summary[key], "", new Map()));
      const names = [...new Set(flat.flatMap((m) => [...m.keys()]))];
      if (!names.length) return;
      const details = el("details", open ? { open: "" } : {}, el("summary", { text: title + " (" + names.length + ")" }));
      details.append(table(names, (r, i, name) => flat[i].get(name) ?? ""));
      box.append(details);
    };
    section("Metrics", "metrics", true);
    section("Parameters", "parameters", false);
    section("Final values", "final", false);
  }

  // ---- start -----------------------------------------------------------------------------
  function readHash() {
    const out = {};
    for (const part of location.hash.slice(1).split("&")) {
      if (!part) continue;
      const eq = part.indexOf("=");
      try {
        out[decodeURIComponent(eq < 0 ? part : part.slice(0, eq))] = eq < 0 ? "" : decodeURIComponent(part.slice(eq + 1));
      } catch (e) {
        // a malformed entry is ignored
      }
    }
    return out;
  }

  const hash = readHash();
  if (hash.cases != null) {
    const wanted = hash.cases.split(",").map(Number).filter((i) => Number.isInteger(i) && i >= 0 && i < RUNS.length);
    if (wanted.length) state.cases = new Set(wanted);
  }
  if (hash.open && [...SUBS.keys()].includes(hash.open)) viewPath = hash.open;
  const zoom = (hash.zoom || "").split(",").map(Number);
  if (zoom.length === 2 && zoom.every(Number.isFinite) && zoom[0] < zoom[1]) state.xRange = { min: zoom[0], max: zoom[1] };
  refreshTree();
  refreshCases();
  drawDiagram();
  renderSweep();
  renderSummary();
  renderFigures();
  const preselected = (hash.select || "").split(",").filter(Boolean).flatMap(resolve);
  setSelected(preselected, true);
  preselected.forEach((name) => reveal(name));
  const cursorAt = Number(hash.cursor);
  if (hash.cursor && Number.isFinite(cursorAt)) {
    // after uPlot's first commit, which sets the scales
    setTimeout(() => {
      for (const p of timePlots) p.u.setCursor({ left: p.u.valToPos(cursorAt, "x"), top: p.u.over.clientHeight / 2 });
    }, 0);
  }

  let resizeTimer = 0;
  window.addEventListener("resize", () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => {
      for (const p of timePlots) p.u.setSize({ width: Math.max(320, p.box.clientWidth - 4), height: p.u.height });
      for (const p of xyPlots) p.resize();
      fit();
    }, 150);
  });

  // ---- self-test (#selftest) -----------------------------------------------------------------
  // a timer, not requestAnimationFrame: headless Chromium's virtual time waits for timers only
  const frame = () => new Promise((resolveFrame) => setTimeout(resolveFrame, 30));

  async function selftest() {
    const checks = [];
    const need = (ok, what) => { if (!ok) throw new Error(what); };
    await frame();
    const blocks = document.querySelectorAll("#diagram .node").length;
    need(blocks > 0, "the diagram shows no block");
    checks.push(blocks + " diagram nodes");
    const sub = drawnNodes.find((d) => d.node.kind === "sub");
    if (sub) {
      sub.grp.dispatchEvent(new MouseEvent("click", { bubbles: true }));
      need(viewPath === sub.node.id && document.querySelectorAll("#diagram .node").length > 0, "subsystem " + sub.node.id + " does not open");
      openView("");
    }
    const block = drawnNodes.find((d) => d.node.kind === "block" && blockSignals(d.node.block).length);
    if (block) {
      block.grp.dispatchEvent(new MouseEvent("click", { bubbles: true }));
      need(blockSignals(block.node.block).every((n) => state.selected.has(n)), "clicking block " + block.node.id + " does not select its outputs");
    }
    setSelected([...state.selected.keys()], false);
    const name = NAMES.includes("chassis.euler[0]") ? "chassis.euler[0]" : NAMES[0];
    need(name, "no signal recorded");
    state.cases = new Set(RUNS.map((_, i) => i));
    refreshCases();
    const row = nodeByPath.get(name).row;
    row.querySelector("input").click();
    need(state.selected.has(name), "clicking " + name + " in the tree does not select it");
    await frame();
    await frame();
    const plot = timePlots.find((p) => p.group === "signals");
    need(plot, "no plot after selecting " + name);
    need(plot.box.querySelector("canvas"), "the plot has no canvas");
    const ys = plot.u.data.slice(1);
    const points = ys.reduce((n, y) => n + y.filter((v) => v != null).length, 0);
    need(points > 0, "the plot of " + name + " holds no data");
    const overlaid = ys.length;
    need(overlaid === RUNS.filter((_, c) => columnsOf[c].has(name)).length, "expected one series per case, found " + overlaid);
    if (RUNS.length > 1) {
      caseBoxes[0].click();
      need(timePlots.find((p) => p.group === "signals").u.data.length === overlaid, "hiding a case leaves " + overlaid + " series");
      caseBoxes[0].click();
      const th = document.querySelector("#sweep th:last-child");
      need(th, "no sweep table");
      th.click();
      th.click();
      checks.push(document.querySelectorAll("#sweep tbody tr").length + " sweep rows");
    }
    // the pointer handlers: zoom and pan the diagram, pan a plot (the others follow), reset it,
    // box-zoom an x–y plot and reset it
    const fire = (target, type, x, y, extra) => target.dispatchEvent(new MouseEvent(type,
      Object.assign({ bubbles: true, cancelable: true, clientX: x, clientY: y, button: 0 }, extra)));
    const r = diagram.getBoundingClientRect();
    const k0 = camera.k;
    diagram.dispatchEvent(new WheelEvent("wheel", { bubbles: true, cancelable: true, clientX: r.left + 50, clientY: r.top + 50, deltaY: -100 }));
    need(camera.k > k0, "the wheel does not zoom the diagram");
    fire(diagram, "mousedown", r.left + 40, r.top + 40);
    fire(window, "mousemove", r.left + 90, r.top + 60);
    fire(window, "mouseup", r.left + 90, r.top + 60);
    fire(diagram, "dblclick", r.left + 40, r.top + 40);
    await frame();
    const live = timePlots.find((p) => p.group === "signals"); // the case toggles above redrew it
    const o = live.u.over.getBoundingClientRect();
    const min0 = live.u.scales.x.min;
    fire(live.u.over, "mousedown", o.left + 100, o.top + 20, { shiftKey: true });
    fire(window, "mousemove", o.left + 60, o.top + 20, { shiftKey: true });
    fire(window, "mouseup", o.left + 60, o.top + 20, { shiftKey: true });
    await frame(); // uPlot applies scales in a microtask
    need(live.u.scales.x.min > min0, "shift+drag does not pan the plot");
    const follower = timePlots.find((p) => p !== live);
    need(!follower || Math.abs(follower.u.scales.x.min - live.u.scales.x.min) < 1e-9, "the other time plots do not follow the pan");
    fire(live.u.over, "dblclick", o.left + 60, o.top + 20);
    await frame();
    need(live.u.scales.x.min <= min0, "double-click does not reset the plot");
    for (const p of xyPlots) {
      const c = p.canvas.getBoundingClientRect(), v0 = p.view();
      fire(p.canvas, "mousedown", c.left + 120, c.top + 60);
      fire(window, "mousemove", c.left + 220, c.top + 160);
      fire(window, "mouseup", c.left + 220, c.top + 160);
      need(p.view().x0 > v0.x0, "dragging a box does not zoom the x–y plot");
      fire(p.canvas, "dblclick", c.left + 120, c.top + 60);
      need(p.view().x0 === v0.x0, "double-click does not reset the x–y plot");
    }
    const xy = xyPlots.reduce((n, p) => n + p.points(), 0);
    checks.push(xyPlots.length + " x–y plots with " + xy + " points");
    const outlines = xyPlots.reduce((n, p) => n + p.footprints, 0);
    checks.push(outlines + " footprint outlines");
    checks.push(xyPlots.reduce((n, p) => n + p.series.length, 0) + " x–y series");
    const styles = new Set(xyPlots.flatMap((p) => p.series.map((s) => s.colour + " " + s.dash.join(","))));
    checks.push(styles.size + " x–y styles");
    need(xyPlots.every((p) => p.points() > 0), "an x–y plot has no points");
    $("search").value = "euler";
    $("search").dispatchEvent(new Event("input"));
    $("search").value = "";
    $("search").dispatchEvent(new Event("input"));
    await frame();
    need(!window.reportErrors.length, "console errors: " + window.reportErrors.join(" | "));
    return `SELFTEST OK ${points} points, ${overlaid} series; ` + checks.join(", ");
  }

  if ("selftest" in hash) {
    const verdict = (text) => {
      document.title = text;
      const box = $("selftest");
      box.textContent = text;
      box.hidden = false;
    };
    selftest().then(verdict, (e) => verdict("SELFTEST FAIL " + (e && e.message ? e.message : e)));
  }
})();

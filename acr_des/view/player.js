// The acr-des trial player: draws one replicate from its change points on canvases.
// Hand-written, no library, no network. Data: the JSON in <script id="data"> (acr_des.view.player).
// Coordinates in cm: x along the tunnel (0 = home end, L = face), y across it (0 = wall of lane 0).
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("data").textContent);
  const G = D.geo;
  const DUR = D.duration;
  const HOME = new Set(["at_home", "resting"]);
  const FAULT = "#3b3b3b";
  const GOLD = "#f2c200";
  const PUSH = "#e31a1c";
  const FONT = "13px system-ui, sans-serif";
  const FONT_ID = "bold 15px system-ui, sans-serif";
  const $ = (id) => document.getElementById(id);
  const robotIds = Object.keys(D.robots).map(Number).sort((a, b) => a - b);
  const C = D.contacts;
  const NC = C.t.length;
  let t = 0;
  let speed = D.speed;
  let playing = false;
  let lastTs = null;
  let chosen = D.robot;
  let dirty = true;
  let L = null; // layout of the canvases, see layout()
  let labels = []; // text boxes drawn on the tunnel canvas this frame (for the test API)

  function mmss(s) {
    s = Math.max(0, Math.round(s));
    const m = Math.floor(s / 60);
    return String(m).padStart(2, "0") + ":" + String(s % 60).padStart(2, "0");
  }
  function bisect(a, v) { // index of the last element <= v, or -1
    let lo = 0, hi = a.length;
    while (lo < hi) { const m = (lo + hi) >> 1; if (a[m] <= v) lo = m + 1; else hi = m; }
    return lo - 1;
  }
  function laneY(lane) { return (lane + 0.5) * G.W / 2; }
  function stateColor(s) { return D.colors[s] || "#b15928"; }
  function label(s) { return s.replace(/_/g, " "); }

  // --- the scene at time tt: the same rules as acr_des.view.frames.scene ---------------------

  function robotAt(id, tt) {
    const r = D.robots[id];
    const i = bisect(r.t, tt);
    if (i < 0) return null;
    let x = r.x[i];
    let lane = r.lane[i];
    // a hop: the row is written as the robot takes the next cell; draw the move over one hop time
    if (i > 0 && r.lane[i - 1] === r.lane[i] && r.x[i] !== r.x[i - 1] && r.x[i - 1] > 0 &&
        Math.abs(r.x[i] - r.x[i - 1]) <= G.cell + 1e-6) {
      const f = (tt - r.t[i]) / G.hop_s;
      if (f < 1) x = r.x[i - 1] + (r.x[i] - r.x[i - 1]) * Math.max(0, f);
    }
    if (i + 1 < r.t.length && r.lane[i + 1] !== r.lane[i] && r.t[i + 1] > r.t[i]) {
      lane += (r.lane[i + 1] - r.lane[i]) * (tt - r.t[i]) / (r.t[i + 1] - r.t[i]);
    }
    return { x: x, xr: r.x[i], lane: lane, h: r.h[i], s: D.states[r.s[i]] };
  }

  function scene(tt) {
    const robots = [], home = [], entering = {};
    for (const id of robotIds) {
      const a = robotAt(id, tt);
      if (!a || a.s === "faulty" || a.s === "elsewhere") continue;
      if (HOME.has(a.s)) { home.push([id, a]); continue; }
      let x = a.x;
      if (x <= 0) { // at the entrance: a second robot queues behind the first
        const k = Math.round(a.lane), q = entering[k] || 0;
        entering[k] = q + 1;
        x = -G.rl * Math.min(q, 1);
      }
      robots.push({ id: id, x: x, xr: a.xr, y: laneY(a.lane), lane: a.lane, h: a.h, s: a.s, home: false, w: G.rw });
    }
    if (home.length) {
      const slot = G.W / home.length, w = Math.min(G.rw, 0.9 * slot);
      home.forEach(function (e, k) {
        robots.push({ id: e[0], x: -G.home / 2, xr: e[1].xr, y: (k + 0.5) * slot, lane: null, h: 1, s: e[1].s,
          home: true, w: w });
      });
    }
    const faults = [];
    for (const k of Object.keys(D.faults)) {
      const f = D.faults[k], i = bisect(f.t, tt);
      if (i < 0) continue;
      let outAt = null;
      for (let j = 0; j <= i; j++) if (f.lanes[j] === 0 || f.x[j] < 0) { outAt = f.t[j]; break; }
      faults.push({ id: Number(k), x: f.x[i], y: f.y[i], th: f.th[i], out: outAt !== null, outAt: outAt });
    }
    return { robots: robots, faults: faults };
  }

  // --- contacts and their responses --------------------------------------------------------

  let maxSpan = 0;
  for (let i = 0; i < NC; i++) maxSpan = Math.max(maxSpan, C.re[i] - C.t[i]);
  const EVENTS = (function () { // step targets: contacts, response starts, moves of a faulty body
    const s = new Set();
    for (let i = 0; i < NC; i++) { s.add(C.t[i]); if (C.rs[i] > C.t[i]) s.add(C.rs[i]); }
    for (const k of Object.keys(D.faults)) for (const x of D.faults[k].t) if (x > 0) s.add(x);
    return Array.from(s).sort((a, b) => a - b);
  })();

  function hold() { return D.hold_wall_s * speed; } // every mark stays >= hold_wall_s of playback

  function visible(tt) { // indices of the contacts on screen at tt, newest first
    const out = [];
    const h = hold();
    for (let i = bisect(C.t, tt); i >= 0; i--) {
      if (C.t[i] < tt - maxSpan - h - 1e-9) break;
      if (tt <= Math.max(C.t[i], C.re[i]) + h) out.push(i);
    }
    return out;
  }

  function phase(i, tt) {
    const resp = D.responses[C.resp[i]];
    if (resp === "passive") return "passive";
    if (!(C.re[i] > C.rs[i])) return "none"; // decided, but the timeline shows no such stretch
    if (tt < C.rs[i]) return "pending";
    if (tt < C.re[i]) return "now";
    return "ended";
  }

  function eventText(i, tt) {
    const resp = D.responses[C.resp[i]], ph = phase(i, tt);
    const sensed = D.kinds[C.sensed[i]], truth = D.kinds[C.truth[i]];
    const name = (k) => (k === "fault" ? "faulty robot" : k);
    let s = mmss(C.t[i]) + "  robot " + C.r[i] + " sensed a " + name(sensed);
    s += truth !== sensed ? " (it was a " + name(truth) + ")" : "";
    if (resp === "acr") {
      s += " \u2192 ACR push";
      if (ph === "pending") s += ", starting at " + mmss(C.rs[i]);
      else if (ph === "now") s += ": pushing now, until " + mmss(C.re[i]);
      else if (ph === "ended") s += ", pushed " + mmss(C.rs[i]) + "\u2013" + mmss(C.re[i]);
      else s += " (no push followed)";
    } else if (resp === "reversal") {
      s += " \u2192 reversal";
      if (ph === "pending") s += ", turning at " + mmss(C.rs[i]);
      else if (ph === "now") s += ": turning now";
      else if (ph === "ended") s += ", turned at " + mmss(C.rs[i]);
    } else {
      s += " \u2192 passive (default maneuver)";
    }
    return s;
  }

  // --- layout and drawing -------------------------------------------------------------------

  function fit(cv, cssH) {
    const w = cv.clientWidth, dpr = window.devicePixelRatio || 1;
    cv.style.height = cssH + "px";
    cv.width = Math.round(w * dpr);
    cv.height = Math.round(cssH * dpr);
    const ctx = cv.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    return ctx;
  }

  function layout() {
    const tv = $("tunnel");
    const w = tv.clientWidth;
    const left = 8, right = 84, top = 26, bottom = 48;
    const x0 = -G.home - 4, x1 = G.L;
    const s = (w - left - right) / (x1 - x0);
    const h = top + G.W * s + bottom;
    L = { w: w, s: s, x0: x0, left: left, top: top, h: h,
      X: (x) => left + (x - x0) * s, Y: (y) => top + (G.W - y) * s };
    L.tctx = fit(tv, Math.round(h));
    L.rctx = fit($("rc"), 150);
    L.pctx = fit($("pchart"), 150);
    dirty = true;
  }

  function poly(ctx, pts) {
    ctx.beginPath();
    pts.forEach(function (p, k) { if (k) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]); });
    ctx.closePath();
  }

  function rect(cx, cy, len, wid, thDeg) { // corners in px of a body centred at (cx, cy) cm
    const th = thDeg * Math.PI / 180, u = [Math.cos(th), Math.sin(th)], v = [-Math.sin(th), Math.cos(th)];
    const hl = len / 2, hw = wid / 2, out = [];
    for (const [a, b] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
      out.push([L.X(cx + a * hl * u[0] + b * hw * v[0]), L.Y(cy + a * hl * u[1] + b * hw * v[1])]);
    }
    return out;
  }

  function text(ctx, s, x, y, align, color) {
    ctx.font = FONT;
    ctx.fillStyle = color || "#333";
    ctx.textAlign = align || "center";
    ctx.textBaseline = "middle";
    ctx.fillText(s, x, y);
    const w = ctx.measureText(s).width, x0 = align === "left" ? x : align === "right" ? x - w : x - w / 2;
    labels.push({ text: s, x0: x0, x1: x0 + w, y0: y - 8, y1: y + 8 });
  }

  function star(ctx, x, y, r, fill, ring, lw) {
    ctx.beginPath();
    for (let k = 0; k < 10; k++) {
      const a = -Math.PI / 2 + k * Math.PI / 5, rr = k % 2 ? r * 0.45 : r;
      ctx.lineTo(x + rr * Math.cos(a), y + rr * Math.sin(a));
    }
    ctx.closePath();
    ctx.fillStyle = fill;
    ctx.fill();
    ctx.lineWidth = lw;
    ctx.strokeStyle = ring;
    ctx.stroke();
  }

  function arrow(ctx, x0, y0, x1, y1, color, dashed) {
    ctx.strokeStyle = color;
    ctx.fillStyle = color;
    ctx.lineWidth = 4;
    ctx.setLineDash(dashed ? [6, 4] : []);
    ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
    ctx.setLineDash([]);
    const d = Math.sign(x1 - x0) || 1;
    ctx.beginPath(); ctx.moveTo(x1 + d * 10, y1); ctx.lineTo(x1 - d * 4, y1 - 8); ctx.lineTo(x1 - d * 4, y1 + 8);
    ctx.closePath(); ctx.fill();
  }

  function drawTunnel(sc, vis) {
    const ctx = L.tctx, X = L.X, Y = L.Y;
    labels = [];
    ctx.clearRect(0, 0, L.w, L.h);
    ctx.fillStyle = "#fff3c4"; ctx.fillRect(X(-G.home), Y(G.W), G.home * L.s, G.W * L.s);
    ctx.fillStyle = "#f4f1ea"; ctx.fillRect(X(0), Y(G.W), G.L * L.s, G.W * L.s);
    ctx.fillStyle = "#e8dcc8"; ctx.fillRect(X(G.L - G.face), Y(G.W), G.face * L.s, G.W * L.s);
    ctx.strokeStyle = "#b9ad98"; ctx.lineWidth = 1; ctx.setLineDash([6, 5]);
    ctx.beginPath(); ctx.moveTo(X(0), Y(G.W / 2)); ctx.lineTo(X(G.L), Y(G.W / 2)); ctx.stroke();
    ctx.setLineDash([]);
    ctx.strokeStyle = "#5d4b37"; ctx.lineWidth = 3;
    for (const y of [0, G.W]) { ctx.beginPath(); ctx.moveTo(X(0), Y(y)); ctx.lineTo(X(G.L), Y(y)); ctx.stroke(); }
    ctx.lineWidth = 5;
    ctx.beginPath(); ctx.moveTo(X(G.L), Y(0)); ctx.lineTo(X(G.L), Y(G.W)); ctx.stroke();
    const above = L.top / 2;
    text(ctx, "home", X(-G.home / 2), above);
    text(ctx, "face zone", X(G.L - G.face / 2), above);
    text(ctx, "x = 0", X(0), above, "center", "#777");
    text(ctx, "x = " + G.L + " cm", X(G.L) + 4, above, "left", "#777");
    for (const lane of [0, 1]) text(ctx, "lane " + lane, X(G.L) + 8, Y(laneY(lane)), "left", "#8a7f6c");
    const below = Y(0) + 16;
    const out = sc.faults.filter((f) => f.out);
    for (const f of sc.faults) {
      if (f.out) continue;
      const body = rect(f.x, f.y, G.rl, G.rw, f.th);
      poly(ctx, body); ctx.fillStyle = FAULT; ctx.fill();
      ctx.strokeStyle = "#000"; ctx.lineWidth = 1.5; ctx.stroke();
      ctx.strokeStyle = "#9a9a9a"; ctx.lineWidth = 1.5; // a cross: the body is out of order
      ctx.beginPath(); ctx.moveTo(body[0][0], body[0][1]); ctx.lineTo(body[2][0], body[2][1]);
      ctx.moveTo(body[1][0], body[1][1]); ctx.lineTo(body[3][0], body[3][1]); ctx.stroke();
      text(ctx, "faulty " + f.id + ": " + Math.round(f.th) + "\u00b0", X(f.x), below, "center", "#222");
    }
    if (out.length) {
      const s = out.map((f) => "faulty " + f.id + " pushed out at " + mmss(f.outAt)).join(", ");
      text(ctx, s, X(-G.home), below + 18, "left", "#222");
    }
    for (const r of sc.robots) {
      poly(ctx, rect(r.x, r.y, G.rl, r.w, 0));
      ctx.fillStyle = stateColor(r.s); ctx.fill();
      const mine = r.id === chosen;
      ctx.strokeStyle = mine ? GOLD : "#000"; ctx.lineWidth = mine ? 4 : 1.5; ctx.stroke();
      const tip = r.x + r.h * G.rl / 2, base = tip - r.h * G.rl / 3; // the nose: where it heads
      poly(ctx, [[L.X(base), L.Y(r.y - r.w / 3)], [L.X(tip), L.Y(r.y)], [L.X(base), L.Y(r.y + r.w / 3)]]);
      ctx.fillStyle = "#111"; ctx.fill();
    }
    const h = hold();
    for (const i of vis) {
      const ph = phase(i, t), ended = ph === "ended" || ph === "none" || (ph === "passive" && t > C.t[i]);
      const faded = ended && t > Math.max(C.t[i], C.re[i]);
      const age = faded ? (t - Math.max(C.t[i], C.re[i])) / Math.max(h, 1e-9) : 0;
      ctx.globalAlpha = faded ? Math.max(0.15, 0.7 - 0.55 * age) : 1;
      const px = L.X(C.x[i]), py = L.Y(laneY(C.lane[i]));
      const acr = D.responses[C.resp[i]] === "acr";
      star(ctx, px, py, 11, D.sensed_colors[D.kinds[C.sensed[i]]] || "#000", acr ? PUSH : "#000", acr ? 2.5 : 1);
      if (acr && C.re[i] > C.rs[i] && t >= C.rs[i]) {
        const who = robotAt(C.r[i], C.rs[i]), d = who ? who.h : -1;
        arrow(ctx, px, py, px + d * 0.6 * G.rl * L.s, py, PUSH, ph !== "now");
      }
      ctx.globalAlpha = 1;
    }
    for (const r of sc.robots) { // last: nothing covers a robot's number
      ctx.font = FONT_ID; ctx.textAlign = "center"; ctx.textBaseline = "middle";
      ctx.lineWidth = 3; ctx.strokeStyle = "#000"; ctx.strokeText(String(r.id), L.X(r.x), L.Y(r.y));
      ctx.fillStyle = "#fff"; ctx.fillText(String(r.id), L.X(r.x), L.Y(r.y));
    }
  }

  function drawRc(sc) {
    const ctx = L.rctx, X = L.X, H = 150, top = 14, bot = 28, Y = (v) => top + (1.05 - v) / 1.05 * (H - top - bot);
    ctx.clearRect(0, 0, L.w, H);
    ctx.font = FONT; ctx.fillStyle = "#333"; ctx.textBaseline = "middle";
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(G.L), Y(0)); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(0), Y(1.05));
    ctx.stroke();
    ctx.textAlign = "right";
    for (const v of [0, 0.5, 1]) ctx.fillText(v.toFixed(1), X(0) - 6, Y(v));
    ctx.fillText("R_c", X(0) - 40, Y(0.75));
    ctx.textAlign = "center";
    for (let x = 0; x <= G.L + 1e-6; x += 50) ctx.fillText(String(x), X(x), H - bot + 12);
    ctx.fillText("x along the tunnel (cm; 0 = home)", X(G.L / 2), H - 6);
    ctx.setLineDash([3, 3]); ctx.strokeStyle = "#999";
    ctx.beginPath(); ctx.moveTo(X(0), Y(0.5)); ctx.lineTo(X(G.L), Y(0.5)); ctx.stroke(); ctx.setLineDash([]);
    for (const f of sc.faults) {
      if (f.out) continue;
      ctx.strokeStyle = FAULT; ctx.setLineDash([5, 4]); ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.moveTo(X(f.x), Y(0)); ctx.lineTo(X(f.x), Y(1.05)); ctx.stroke(); ctx.setLineDash([]);
    }
    $("rc-title").textContent = "R_c along the tunnel of robot " + chosen +
      " (outlined in gold above): the probability of an active push at a contact there";
    const m = D.maps && D.maps.robots[String(chosen)];
    if (!m || !m.t.length) {
      ctx.textAlign = "center";
      ctx.fillText(D.policy === "baseline" ? "no contact map (Baseline)" : "no map snapshots", X(G.L / 2), Y(0.5));
      return;
    }
    const k = bisect(m.t, t + 1e-9);
    if (k < 0) return;
    const row = m.rc[k], xs = D.maps.x;
    ctx.beginPath(); ctx.moveTo(X(xs[0]), Y(0));
    xs.forEach((x, j) => ctx.lineTo(X(x), Y(row[j] / 1000)));
    ctx.lineTo(X(xs[xs.length - 1]), Y(0)); ctx.closePath();
    ctx.fillStyle = "rgba(227,26,28,0.15)"; ctx.fill();
    ctx.beginPath();
    xs.forEach((x, j) => (j ? ctx.lineTo(X(x), Y(row[j] / 1000)) : ctx.moveTo(X(x), Y(row[j] / 1000))));
    ctx.strokeStyle = PUSH; ctx.lineWidth = 2; ctx.stroke();
    ctx.textAlign = "right"; ctx.fillStyle = "#555";
    ctx.fillText("map at t = " + mmss(m.t[k]), X(G.L), 8);
    for (const r of sc.robots) {
      if (r.id !== chosen || r.home) continue;
      ctx.strokeStyle = stateColor(r.s); ctx.lineWidth = 2.5;
      ctx.beginPath(); ctx.moveTo(X(r.x), Y(0)); ctx.lineTo(X(r.x), Y(1.05)); ctx.stroke();
    }
  }

  function drawPellets() {
    const cv = $("pchart"), ctx = L.pctx, W = cv.clientWidth, H = 150, l = 34, r = 10, top = 10, bot = 28;
    ctx.clearRect(0, 0, W, H);
    let ymax = 1;
    for (const s of D.series) if (s.cum.length) ymax = Math.max(ymax, s.cum[s.cum.length - 1]);
    const X = (x) => l + x / DUR * (W - l - r), Y = (v) => top + (1 - v / ymax) * (H - top - bot);
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(DUR), Y(0)); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(0), Y(ymax));
    ctx.stroke();
    ctx.font = FONT; ctx.fillStyle = "#333"; ctx.textBaseline = "middle"; ctx.textAlign = "right";
    ctx.fillText("0", X(0) - 4, Y(0)); ctx.fillText(String(ymax), X(0) - 4, Y(ymax));
    ctx.textAlign = "center";
    ctx.fillText("00:00", X(0) + 14, H - bot + 12); ctx.fillText(mmss(DUR), X(DUR) - 18, H - bot + 12);
    ctx.fillText("simulated time", X(DUR / 2), H - 6);
    D.series.forEach(function (s, k) {
      ctx.strokeStyle = s.color; ctx.lineWidth = 2.5; ctx.setLineDash(k ? [6, 3] : []);
      ctx.beginPath(); ctx.moveTo(X(0), Y(0));
      let v = 0;
      for (let j = 0; j < s.t.length; j++) { ctx.lineTo(X(s.t[j]), Y(v)); v = s.cum[j]; ctx.lineTo(X(s.t[j]), Y(v)); }
      ctx.lineTo(X(DUR), Y(v)); ctx.stroke(); ctx.setLineDash([]);
      const now = s.cum[bisect(s.t, t)] || 0;
      ctx.fillStyle = s.color; ctx.textAlign = "left";
      ctx.fillText(s.label + ": " + now, X(0) + 6, top + 8 + 16 * k);
    });
    ctx.strokeStyle = "#222"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X(t), Y(0)); ctx.lineTo(X(t), Y(ymax)); ctx.stroke();
  }

  function drawEvents(sc, vis) {
    const byId = {};
    for (const r of sc.robots) byId[r.id] = r;
    const box = $("events");
    box.textContent = "";
    if (!vis.length) { box.textContent = "contacts just now: none"; return; }
    const live = (i) => { const ph = phase(i, t); return ph === "now" || ph === "pending"; };
    const order = vis.filter(live).concat(vis.filter((i) => !live(i))); // ongoing first, then newest
    for (const i of order.slice(0, 4)) {
      const div = document.createElement("div");
      const ph = phase(i, t);
      div.className = "ev " + (ph === "now" || ph === "pending" || (ph === "passive" && t === C.t[i]) ? "now" : "ended");
      div.dataset.contact = String(i);
      div.dataset.phase = ph;
      div.appendChild(document.createTextNode(eventText(i, t) + ";  robot " + C.r[i] + " now "));
      const r = byId[C.r[i]], s = r ? r.s : "faulty";
      const sw = document.createElement("span");
      sw.className = "sw"; sw.style.background = stateColor(s);
      div.appendChild(sw);
      div.appendChild(document.createTextNode(label(s)));
      div.dataset.state = s;
      box.appendChild(div);
    }
  }

  function render() {
    const sc = scene(t), vis = visible(t);
    drawTunnel(sc, vis);
    drawRc(sc);
    drawPellets();
    drawEvents(sc, vis);
    $("clock").textContent = "t = " + mmss(t) + " / " + mmss(DUR);
    $("time").textContent = mmss(t) + " / " + mmss(DUR);
    const here = D.series[0], n = here.cum[bisect(here.t, t)] || 0;
    $("pellets").textContent = "pellets deposited: " + n;
    const sl = $("slider");
    sl.value = String(t);
    sl.setAttribute("aria-valuetext", mmss(t));
    return { sc: sc, vis: vis };
  }

  // --- controls ----------------------------------------------------------------------------

  function setPlaying(on) {
    playing = on;
    lastTs = null;
    $("play").innerHTML = on ? "&#10074;&#10074; Pause" : "&#9654; Play";
  }
  function seek(x) { t = Math.min(DUR, Math.max(0, Number(x))); dirty = true; }
  function step(dir) {
    setPlaying(false);
    if (dir > 0) { const k = bisect(EVENTS, t + 1e-6) + 1; if (k < EVENTS.length) seek(EVENTS[k]); }
    else { let k = bisect(EVENTS, t - 1e-6); if (k >= 0 && EVENTS[k] >= t - 1e-6) k -= 1; if (k >= 0) seek(EVENTS[k]); }
  }

  function setup() {
    $("note").textContent = (D.fallback ? "[fallback: sampled trajectory, lanes unknown] " : "") + (D.note || "");
    const sl = $("slider");
    sl.max = String(DUR);
    const ticks = $("ticks"), steps = [10, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200];
    const dt = steps.find((s) => DUR / s <= 6) || DUR;
    for (let x = 0; x <= DUR + 1e-9; x += dt) {
      const sp = document.createElement("span");
      sp.style.left = (100 * x / DUR) + "%";
      sp.textContent = mmss(x);
      ticks.appendChild(sp);
    }
    const sel = $("speed"), opts = [1, 2, 5, 10, 30, 60, 120, 300];
    if (opts.indexOf(speed) < 0) { opts.push(speed); opts.sort((a, b) => a - b); }
    for (const v of opts) {
      const o = document.createElement("option");
      o.value = String(v); o.textContent = v + "\u00d7"; o.selected = v === speed;
      sel.appendChild(o);
    }
    const rsel = $("robot");
    for (const id of robotIds) {
      const o = document.createElement("option");
      o.value = String(id); o.textContent = String(id); o.selected = id === chosen;
      rsel.appendChild(o);
    }
    const leg = $("legend");
    const add = (html) => { const s = document.createElement("span"); s.innerHTML = html; leg.appendChild(s); };
    for (const s of D.states) {
      if (s === "faulty" || !D.colors[s]) continue;
      add('<span class="sw" style="background:' + stateColor(s) + '"></span>' + label(s));
    }
    add('<span class="sw" style="background:' + FAULT + '"></span>faulty robot (true angle)');
    add('<span class="sw" style="background:#fff;border:3px solid ' + GOLD + '"></span>robot of the R_c strip');
    add('<span style="color:' + D.sensed_colors.robot + '">\u2605</span> contact sensed as a robot');
    add('<span style="color:' + D.sensed_colors.wall + '">\u2605</span> contact sensed as a wall');
    add('<span style="color:' + PUSH + '">\u2192</span> ACR push (dashed: ended)');
    $("play").addEventListener("click", () => { if (!playing && t >= DUR) seek(0); setPlaying(!playing); });
    $("next").addEventListener("click", () => step(1));
    $("prev").addEventListener("click", () => step(-1));
    sel.addEventListener("change", () => { speed = Number(sel.value); dirty = true; });
    rsel.addEventListener("change", () => { chosen = Number(rsel.value); dirty = true; });
    sl.addEventListener("input", () => { setPlaying(false); seek(sl.value); });
    window.addEventListener("resize", layout);
    document.addEventListener("keydown", function (e) {
      if (e.target && e.target.tagName === "SELECT") return;
      if (e.key === " ") { e.preventDefault(); $("play").click(); }
      else if (e.key === "ArrowRight" && e.target !== sl) step(1);
      else if (e.key === "ArrowLeft" && e.target !== sl) step(-1);
    });
    layout();
  }

  function frame(ts) {
    if (playing) {
      if (lastTs !== null) {
        t = Math.min(DUR, t + Math.min(0.25, (ts - lastTs) / 1000) * speed);
        dirty = true;
        if (t >= DUR) setPlaying(false);
      }
      lastTs = ts;
    }
    if (dirty) { dirty = false; render(); }
    window.requestAnimationFrame(frame);
  }

  setup();
  // a small API for tests and for pages that embed the player
  window.acrPlayer = {
    data: D,
    get time() { return t; },
    get playing() { return playing; },
    get speed() { return speed; },
    events: EVENTS,
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    seek: (x) => { setPlaying(false); seek(x); render(); dirty = false; },
    next: () => { step(1); render(); dirty = false; },
    prev: () => { step(-1); render(); dirty = false; },
    setSpeed: (v) => { speed = Number(v); $("speed").value = String(v); dirty = true; },
    setRobot: (id) => { chosen = Number(id); dirty = true; },
    state: function () {
      const r = render();
      dirty = false;
      const rect2 = (x, y, w, h) => ({ x0: L.X(x - w / 2), x1: L.X(x + w / 2), y0: L.Y(y + h / 2), y1: L.Y(y - h / 2) });
      return {
        time: t,
        robots: r.sc.robots.map((o) => Object.assign({}, o, { px: [L.X(o.x), L.Y(o.y)], box: rect2(o.x, o.y, G.rl, o.w) })),
        faults: r.sc.faults.map((f) => Object.assign({}, f, { px: [L.X(f.x), L.Y(f.y)] })),
        events: r.vis.map((i) => ({ i: i, t0: C.t[i], robot: C.r[i], response: D.responses[C.resp[i]], phase: phase(i, t),
          rs: C.rs[i], re: C.re[i], text: eventText(i, t) })),
        labels: labels.slice(),
        floor: [L.X(G.L / 2), L.Y(G.W - 1)],
        scale: L.s,
      };
    },
  };
  window.requestAnimationFrame(frame);
})();

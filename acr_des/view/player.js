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
  let marks = [];
  let shown = null; // the scene drawn last (a click picks from it)
  let picked = null; // {robot: id} or {fault: id}: what the inspector shows
  let axisText = []; // text boxes on the R_c and pellet plots (for the test API)
  let rcMarker = null; // where the chosen robot's marker is drawn in the R_c plot (for the test API)
  let pchart = null; // the pellet chart's axes in px and the x of the time shown (for the test API) // contact and push marks drawn this frame, with their boxes (for the test API)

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
    const robots = [], home = [], inside = [];
    for (const id of robotIds) {
      const a = robotAt(id, tt);
      if (!a || a.s === "faulty" || a.s === "elsewhere") continue;
      if (HOME.has(a.s)) home.push([id, a]); else inside.push([id, a]);
    }
    // waiting at the entrance (x is 0 until the body is in): front at the mouth, or a body length
    // behind the rearmost robot of its lane (frames.entrance_queue), so no two boxes overlap
    const rear = {};
    for (const [, a] of inside) if (a.x > 0) { const k = Math.round(a.lane); rear[k] = Math.min(rear[k] ?? Infinity, a.x); }
    for (const [id, a] of inside) {
      let x = a.x, lane = a.lane;
      if (x <= 0) { // outside the tunnel a lane change is drawn as a jump at its middle: no box across two queues
        lane = Math.round(a.lane);
        x = Math.min(-G.rl / 2, (rear[lane] ?? Infinity) - G.rl);
        rear[lane] = x;
      }
      robots.push({ id: id, x: x, xr: a.xr, y: laneY(lane), lane: lane, h: a.h, s: a.s, home: false, w: G.rw });
    }
    if (home.length) { // the home column, behind the entrance queue
      const slot = G.W / home.length, w = Math.min(G.rw, 0.9 * slot);
      home.forEach(function (e, k) {
        robots.push({ id: e[0], x: G.hx, xr: e[1].xr, y: (k + 0.5) * slot, lane: null, h: 1, s: e[1].s,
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

  function faultNear(i) { // the faulty body nearest to contact i when it happened (F0, F1, ...)
    let best = null, gap = Infinity;
    for (const k of Object.keys(D.faults)) {
      const f = D.faults[k], j = bisect(f.t, C.t[i]);
      if (j >= 0 && Math.abs(f.x[j] - C.x[i]) < gap) { gap = Math.abs(f.x[j] - C.x[i]); best = k; }
    }
    return best === null ? "" : "F" + best;
  }

  function eventText(i, tt) {
    const resp = D.responses[C.resp[i]], ph = phase(i, tt);
    const sensed = D.kinds[C.sensed[i]], truth = D.kinds[C.truth[i]];
    const name = (k) => (k === "fault" ? "the faulty " + faultNear(i) : "a " + k);
    let s = mmss(C.t[i]) + "  robot " + C.r[i] + " sensed " + name(sensed);
    s += truth !== sensed ? " (it was " + name(truth) + ")" : "";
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
    const left = 8, right = 84, top = 26, bottom = 42;
    const x0 = -G.home - 4, x1 = G.L;
    const s = (w - left - right) / (x1 - x0);
    const h = top + G.W * s + bottom;
    L = { w: w, s: s, x0: x0, left: left, top: top, h: h,
      X: (x) => left + (x - x0) * s, Y: (y) => top + (G.W - y) * s };
    L.tctx = fit(tv, Math.round(h));
    L.rctx = fit($("rc"), RC_H);
    L.pctx = fit($("pchart"), P_H);
    L.pw = $("pchart").clientWidth; // read here, not per frame: reading it after a DOM change forces a layout
    sliderTicks();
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

  function box(x0, x1, y0, y1) { return { x0: x0, x1: x1, y0: y0, y1: y1 }; }
  function hits(a, b) { return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1; }

  function text(ctx, s, x, y, align, color, kind) { // draws and records the box (the test API reads them)
    ctx.font = FONT;
    ctx.fillStyle = color || "#333";
    ctx.textAlign = align || "center";
    ctx.textBaseline = "middle";
    ctx.fillText(s, x, y);
    const w = ctx.measureText(s).width, x0 = align === "left" ? x : align === "right" ? x - w : x - w / 2;
    labels.push(Object.assign(box(x0, x0 + w, y - 8, y + 8), { text: s, kind: kind || "text", px: 13 }));
  }

  function put(ctx, canvas, s, x, y) { // fillText on a plot, its box recorded (the test API checks they do not touch)
    ctx.fillText(s, x, y);
    const w = ctx.measureText(s).width, al = ctx.textAlign;
    const x0 = al === "left" ? x : al === "right" ? x - w : x - w / 2;
    axisText.push(Object.assign(box(x0, x0 + w, y - 7, y + 7), { canvas: canvas, text: s }));
  }

  function placed(ctx, s, x, rows, align) { // a text on the first of ``rows`` (y) where it meets no other label
    ctx.font = FONT;
    const w = ctx.measureText(s).width, x0 = align === "left" ? x : x - w / 2;
    const y = rows.find((yy) => !labels.some((l) => hits(l, box(x0 - 4, x0 + w + 4, yy - 8, yy + 8)))) ?? rows[0];
    text(ctx, s, x, y, align, "#222");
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

  function faultName(id) { return "F" + id; }

  function numbered(r) { return !r.home || r.w * L.s >= 18; } // a number only where it fits in its box

  function idBox(r) { // the box of a robot's number, drawn at its centre in FONT_ID
    const w = 9 * String(r.id).length + 2;
    return box(L.X(r.x) - w / 2, L.X(r.x) + w / 2, L.Y(r.y) - 9, L.Y(r.y) + 9);
  }

  function markAlpha(i, h) { // 1 while its response is pending or under way; then fading out over the hold time
    const ph = phase(i, t);
    if (ph === "now" || ph === "pending" || t <= C.t[i]) return 1;
    const end = Math.max(C.t[i], C.re[i]);
    if (t <= end) return 1;
    const left = Math.max(0, 1 - (t - end) / Math.max(h, 1e-9));
    return 0.85 * left * left; // quick to pale, so that at high speed a paused picture is about the moment
  }

  function drawMarks(ctx, sc, vis) {
    // newest first; a mark meeting a newer one (the same place), a robot's number or a label is not drawn
    const h = hold(), taken = sc.robots.map(idBox).concat(labels.filter((l) => l.kind === "text"));
    marks = [];
    for (const i of vis) {
      const alpha = markAlpha(i, h);
      if (alpha < 0.05) continue;
      const px = L.X(C.x[i]), py = L.Y(laneY(C.lane[i])), R = 10;
      const acr = D.responses[C.resp[i]] === "acr";
      let b = box(px - R, px + R, py - R, py + R), tip = null;
      if (acr && C.re[i] > C.rs[i] && t >= C.rs[i]) { // the push: from the contact point, the way the robot heads
        const who = robotAt(C.r[i], C.rs[i]), d = who ? who.h : -1;
        tip = px + d * 0.6 * G.rl * L.s;
        b = box(Math.min(b.x0, tip - 12), Math.max(b.x1, tip + 12), b.y0, b.y1);
      }
      if (taken.some((o) => hits(o, b))) continue;
      taken.push(b);
      marks.push(Object.assign({ i: i, alpha: alpha, push: tip !== null, cx: px, cy: py }, b));
      ctx.globalAlpha = alpha;
      if (tip !== null) arrow(ctx, px, py, tip, py, PUSH, phase(i, t) !== "now"); // under the star: both show
      star(ctx, px, py, R, D.sensed_colors[D.kinds[C.sensed[i]]] || "#000", acr ? PUSH : "#000", acr ? 2.5 : 1);
      ctx.globalAlpha = 1;
    }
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
    const unnamed = sc.robots.filter((r) => !numbered(r)).length; // too many at home to number: a count
    text(ctx, unnamed ? "home: " + unnamed + " robots" : "home", X(G.hx), above);
    text(ctx, "face zone", X(G.L - G.face / 2), above);
    text(ctx, "x = 0", X(0), above, "center", "#777");
    text(ctx, "x = " + G.L + " cm", X(G.L) + 4, above, "left", "#777");
    for (const lane of [0, 1]) text(ctx, "lane " + lane, X(G.L) + 8, Y(laneY(lane)), "left", "#8a7f6c");
    const rows = [Y(0) + 14, Y(0) + 30];
    for (const f of sc.faults) {
      if (f.out) continue;
      const body = rect(f.x, f.y, G.rl, G.rw, f.th);
      poly(ctx, body); ctx.fillStyle = FAULT; ctx.fill();
      ctx.strokeStyle = "#000"; ctx.lineWidth = 1.5; ctx.stroke();
      ctx.strokeStyle = "#9a9a9a"; ctx.lineWidth = 1.5; // a cross: the body is out of order
      ctx.beginPath(); ctx.moveTo(body[0][0], body[0][1]); ctx.lineTo(body[2][0], body[2][1]);
      ctx.moveTo(body[1][0], body[1][1]); ctx.lineTo(body[3][0], body[3][1]); ctx.stroke();
      placed(ctx, faultName(f.id) + " " + Math.round(f.th) + "\u00b0", X(f.x), rows);
    }
    const out = sc.faults.filter((f) => f.out);
    if (out.length) placed(ctx, out.map((f) => faultName(f.id) + " pushed out at " + mmss(f.outAt)).join(", "),
      X(-G.home), rows.slice(1), "left");
    for (const r of sc.robots) {
      poly(ctx, rect(r.x, r.y, G.rl, r.w, 0));
      ctx.fillStyle = stateColor(r.s); ctx.fill();
      const mine = r.id === chosen;
      ctx.strokeStyle = mine ? GOLD : "#000"; ctx.lineWidth = mine ? 4 : 1.5; ctx.stroke();
      const tip = r.x + r.h * G.rl / 2, base = tip - r.h * G.rl / 3; // the nose: where it heads
      poly(ctx, [[L.X(base), L.Y(r.y - r.w / 3)], [L.X(tip), L.Y(r.y)], [L.X(base), L.Y(r.y + r.w / 3)]]);
      ctx.fillStyle = "#111"; ctx.fill();
    }
    drawMarks(ctx, sc, vis);
    for (const r of sc.robots) { // last: nothing covers a robot's number
      if (!numbered(r)) continue;
      ctx.font = FONT_ID; ctx.textAlign = "center"; ctx.textBaseline = "middle";
      ctx.lineWidth = 3; ctx.strokeStyle = "#000"; ctx.strokeText(String(r.id), L.X(r.x), L.Y(r.y));
      ctx.fillStyle = "#fff"; ctx.fillText(String(r.id), L.X(r.x), L.Y(r.y));
      labels.push(Object.assign(idBox(r), { text: String(r.id), kind: "id", robot: r.id, px: 15 }));
    }
  }

  const RC_H = 164, P_H = 164;

  function drawRc(sc) {
    const ctx = L.rctx, X = L.X, H = RC_H, top = 20, bot = 44, Y = (v) => top + (1.05 - v) / 1.05 * (H - top - bot);
    ctx.clearRect(0, 0, L.w, H);
    axisText = axisText.filter((o) => o.canvas !== "rc");
    ctx.font = FONT; ctx.fillStyle = "#333"; ctx.textBaseline = "middle";
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(G.L), Y(0)); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(0), Y(1.05));
    ctx.stroke();
    ctx.textAlign = "right";
    for (const v of [0, 0.5, 1]) put(ctx, "rc", v.toFixed(1), X(0) - 6, Y(v));
    put(ctx, "rc", "R_c", X(0) - 40, Y(0.75));
    ctx.textAlign = "center";
    for (let x = 0; x <= G.L + 1e-6; x += 50) put(ctx, "rc", String(x), X(x), H - bot + 16);
    put(ctx, "rc", "x along the tunnel (cm; 0 = home)", X(G.L / 2), H - 10);
    ctx.setLineDash([3, 3]); ctx.strokeStyle = "#999";
    ctx.beginPath(); ctx.moveTo(X(0), Y(0.5)); ctx.lineTo(X(G.L), Y(0.5)); ctx.stroke(); ctx.setLineDash([]);
    for (const f of sc.faults) {
      if (f.out) continue;
      ctx.strokeStyle = FAULT; ctx.setLineDash([5, 4]); ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.moveTo(X(f.x), Y(0)); ctx.lineTo(X(f.x), Y(1.05)); ctx.stroke(); ctx.setLineDash([]);
    }
    $("rc-title").textContent = "R_c along the tunnel of robot " + chosen +
      " (outlined in gold above; click a robot to pick it): the probability of an active push at a contact there";
    $("robot").value = String(chosen);
    rcMarker = null;
    const m = D.maps && D.maps.robots[String(chosen)];
    if (!m || !m.t.length) {
      ctx.textAlign = "center";
      put(ctx, "rc", D.policy === "baseline" ? "no contact map (Baseline)" : "no map snapshots", X(G.L / 2), Y(0.5));
    } else {
      const k = bisect(m.t, t + 1e-9);
      if (k >= 0) {
        const row = m.rc[k], xs = D.maps.x;
        ctx.beginPath(); ctx.moveTo(X(xs[0]), Y(0));
        xs.forEach((x, j) => ctx.lineTo(X(x), Y(row[j] / 1000)));
        ctx.lineTo(X(xs[xs.length - 1]), Y(0)); ctx.closePath();
        ctx.fillStyle = "rgba(227,26,28,0.15)"; ctx.fill();
        ctx.beginPath();
        xs.forEach((x, j) => (j ? ctx.lineTo(X(x), Y(row[j] / 1000)) : ctx.moveTo(X(x), Y(row[j] / 1000))));
        ctx.strokeStyle = PUSH; ctx.lineWidth = 2; ctx.stroke();
        $("rc-title").textContent += " (its map at t = " + mmss(m.t[k]) + ")";
      }
    }
    // where the chosen robot is: a marker inside the plot (x clamped to the tunnel), or a word when it is not in it
    const me = sc.robots.find((r) => r.id === chosen);
    ctx.font = FONT; ctx.textBaseline = "middle"; ctx.textAlign = "left";
    if (me && !me.home && me.x > 0) {
      const px = X(Math.min(G.L, me.x));
      ctx.strokeStyle = stateColor(me.s); ctx.lineWidth = 2.5;
      ctx.beginPath(); ctx.moveTo(px, Y(0)); ctx.lineTo(px, Y(1.05)); ctx.stroke();
      const w = ctx.measureText("robot " + chosen).width, x0 = Math.min(px + 4, X(G.L) - w);
      ctx.fillStyle = "#333"; put(ctx, "rc", "robot " + chosen, x0, 9);
      rcMarker = { x: px, x0: X(0), x1: X(G.L) };
    } else {
      ctx.fillStyle = "#555";
      const now = robotAt(chosen, t), away = now && now.s === "elsewhere";
      const where = me ? (me.home ? " is at home" : " is at the entrance") : away ? " is in another tunnel" : " is out of order";
      put(ctx, "rc", "robot " + chosen + where, X(0) + 4, 9);
    }
  }

  function niceStep(span, most) { // 1, 2 or 5 times a power of ten, with at most ``most`` steps over ``span``
    for (let p = 1; ; p *= 10) for (const m of [1, 2, 5]) if (span / (m * p) <= most) return m * p;
  }

  function drawPellets() {
    const ctx = L.pctx, W = L.pw, H = P_H, l = 52, r = 14, top = 12, bot = 44;
    ctx.clearRect(0, 0, W, H);
    axisText = axisText.filter((o) => o.canvas !== "pchart");
    let most = 1;
    for (const s of D.series) if (s.cum.length) most = Math.max(most, s.cum[s.cum.length - 1]);
    const ys = niceStep(most, 5), ymax = Math.ceil(most / ys) * ys;
    const X = (x) => l + x / DUR * (W - l - r), Y = (v) => top + (1 - v / ymax) * (H - top - bot);
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(DUR), Y(0)); ctx.moveTo(X(0), Y(0)); ctx.lineTo(X(0), Y(ymax));
    ctx.stroke();
    ctx.font = FONT; ctx.fillStyle = "#333"; ctx.textBaseline = "middle"; ctx.textAlign = "right";
    for (let v = 0; v <= ymax; v += ys) put(ctx, "pchart", String(v), X(0) - 5, Y(v));
    ctx.save(); ctx.translate(10, Y(ymax / 2)); ctx.rotate(-Math.PI / 2); ctx.textAlign = "center";
    ctx.fillText("pellets", 0, 0); ctx.restore();
    const pw = ctx.measureText("pellets").width; // turned a quarter: its box is tall and narrow
    axisText.push(Object.assign(box(2, 18, Y(ymax / 2) - pw / 2, Y(ymax / 2) + pw / 2), { canvas: "pchart", text: "pellets" }));
    ctx.textAlign = "center";
    const xs = timeStep(W - l - r);
    for (let x = 0; x <= DUR + 1e-9; x += xs) { // kept inside the canvas (the last one would be cut)
      const w = ctx.measureText(mmss(x)).width;
      put(ctx, "pchart", mmss(x), Math.min(X(x), W - 2 - w / 2), H - bot + 16);
    }
    put(ctx, "pchart", "simulated time (min:s)", X(DUR / 2), H - 10);
    const legend = $("pseries");
    legend.textContent = "";
    D.series.forEach(function (s, k) { // drawn up to the time shown only: the future is not on the page
      ctx.strokeStyle = s.color; ctx.lineWidth = 2.5; ctx.setLineDash(k ? [6, 3] : []);
      ctx.beginPath(); ctx.moveTo(X(0), Y(0));
      let v = 0;
      for (let j = 0; j < s.t.length && s.t[j] <= t; j++) { ctx.lineTo(X(s.t[j]), Y(v)); v = s.cum[j]; ctx.lineTo(X(s.t[j]), Y(v)); }
      ctx.lineTo(X(t), Y(v)); ctx.stroke(); ctx.setLineDash([]);
      const item = document.createElement("span");
      item.className = "series";
      item.innerHTML = '<span class="line" style="border-top:3px ' + (k ? "dashed " : "solid ") + s.color + '"></span>';
      item.appendChild(document.createTextNode(s.label + ": " + v));
      legend.appendChild(item);
    });
    ctx.strokeStyle = "#222"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(X(t), Y(0)); ctx.lineTo(X(t), Y(ymax)); ctx.stroke();
    pchart = { now: X(t), x0: X(0), x1: X(DUR), y0: Y(ymax), y1: Y(0), ymax: ymax, step: ys };
  }

  function timeStep(px) { // a tick step (s) for a time axis ``px`` wide: at least 64 px between tick labels
    const steps = [10, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200];
    return steps.find((s) => (px * s) / DUR >= 64) || DUR;
  }

  function drawEvents(sc, vis) {
    const byId = {};
    for (const r of sc.robots) byId[r.id] = r;
    const list = $("events");
    list.textContent = "";
    if (!vis.length) { list.textContent = "contacts just now: none"; return; }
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
      list.appendChild(div);
    }
  }

  function inspectText(sc) { // the inspector: what the page knows of the picked robot (or faulty body) now
    if (picked && picked.fault !== undefined) {
      const f = sc.faults.find((o) => o.id === picked.fault);
      if (f) {
        const fd = D.faults[String(f.id)], lanes = fd.lanes[bisect(fd.t, t)];
        return [faultName(f.id) + " (faulty robot)", f.out ? "pushed out at " + mmss(f.outAt) :
          "x = " + Math.round(f.x) + " cm, angle " + Math.round(f.th) + "\u00b0 (0 = along the tunnel, 90 = across)" +
          ", in " + lanes + " lane" + (lanes === 1 ? "" : "s")];
      }
    }
    const id = chosen, r = sc.robots.find((o) => o.id === id), tr = D.trips[String(id)];
    const parts = [];
    const a = robotAt(id, t), st = a ? a.s : "at_home";
    parts.push((st === "elsewhere" ? "in another tunnel" : label(st)) + (r && !r.home && r.x > 0 ? " at x = " + Math.round(r.x) + " cm, lane " + Math.round(r.lane) : ""));
    if (tr) {
      const k = bisect(tr.end, t), pe = k >= 0 ? tr.pe[k] : D.pe0;
      let ok = 0;
      for (let j = 0; j <= k; j++) ok += tr.ok[j];
      parts.push("P_e = " + pe.toFixed(2) + " (its chance to enter on a trip)");
      parts.push("trips begun " + (bisect(tr.begin, t) + 1) + ", " + ok + " brought pellets");
    }
    let n = 0;
    for (let i = 0; i <= bisect(C.t, t); i++) if (C.r[i] === id) n += 1;
    parts.push(n + (n === 1 ? " contact" : " contacts") + " so far");
    parts.push("its map: the R_c plot below");
    return ["robot " + id, parts.join(" \u00b7 ")];
  }

  function drawInspect(sc) {
    const [who, what] = inspectText(sc), el = $("inspect");
    el.textContent = "";
    const b = document.createElement("b");
    b.textContent = who + ": ";
    el.appendChild(b);
    el.appendChild(document.createTextNode(what));
  }

  function pick(px, py) { // a click on the tunnel at (px, py) CSS px: the robot (or faulty body) under it
    if (!shown) return null;
    for (const r of shown.robots) {
      const b = box(L.X(r.x - G.rl / 2), L.X(r.x + G.rl / 2), L.Y(r.y + r.w / 2), L.Y(r.y - r.w / 2));
      if (px >= b.x0 && px <= b.x1 && py >= b.y0 && py <= b.y1) return { robot: r.id };
    }
    for (const f of shown.faults) {
      if (!f.out && Math.hypot(px - L.X(f.x), py - L.Y(f.y)) <= G.rl / 2 * L.s) return { fault: f.id };
    }
    return null;
  }

  function render() {
    const sc = scene(t), vis = visible(t);
    shown = sc;
    drawTunnel(sc, vis);
    drawRc(sc);
    drawPellets();
    drawEvents(sc, vis);
    drawInspect(sc);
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

  function sliderTicks() { // as many as fit the track's width (at least 64 px apart)
    const ticks = $("ticks"), dt = timeStep(ticks.clientWidth);
    ticks.textContent = "";
    for (let x = 0; x <= DUR + 1e-9; x += dt) {
      const sp = document.createElement("span");
      sp.style.left = (100 * x / DUR) + "%";
      sp.textContent = mmss(x);
      ticks.appendChild(sp);
    }
  }

  function setup() {
    $("note").textContent = (D.fallback ? "[fallback: sampled trajectory, lanes unknown] " : "") + (D.note || "");
    const sl = $("slider");
    sl.max = String(DUR);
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
    add('<span class="sw" style="background:' + FAULT + '"></span>faulty robot F0, F1, ... (true angle)');
    add('<span class="sw" style="background:#fff;border:3px solid ' + GOLD + '"></span>robot picked (click one): the inspector and the R_c strip');
    add('<span style="color:' + D.sensed_colors.robot + '">\u2605</span> contact sensed as a robot');
    add('<span style="color:' + D.sensed_colors.wall + '">\u2605</span> contact sensed as a wall');
    add('<span style="color:' + PUSH + '">\u2192</span> ACR push (dashed: ended); marks fade out once over');
    $("play").addEventListener("click", () => { if (!playing && t >= DUR) seek(0); setPlaying(!playing); });
    $("next").addEventListener("click", () => step(1));
    $("prev").addEventListener("click", () => step(-1));
    sel.addEventListener("change", () => { speed = Number(sel.value); dirty = true; });
    rsel.addEventListener("change", () => { chosen = Number(rsel.value); picked = null; dirty = true; });
    $("tunnel").addEventListener("click", function (e) {
      const hit = pick(e.offsetX, e.offsetY);
      if (!hit) return;
      picked = hit;
      if (hit.robot !== undefined) chosen = hit.robot;
      dirty = true;
    });
    sl.addEventListener("input", () => { setPlaying(false); seek(sl.value); });
    window.addEventListener("resize", layout);
    // the page may be laid out before its frame has a size (an iframe in the app): lay out again
    // whenever the tunnel's width changes, not only on a window resize
    if (window.ResizeObserver) new ResizeObserver(() => { if ($("tunnel").clientWidth !== L.w) layout(); }).observe($("tunnel"));
    document.addEventListener("keydown", function (e) {
      if (e.target && e.target.tagName === "SELECT") return;
      if (e.key === " ") { e.preventDefault(); $("play").click(); }
      else if (e.key === "ArrowRight" && e.target !== sl) step(1);
      else if (e.key === "ArrowLeft" && e.target !== sl) step(-1);
    });
    layout();
  }

  function frame(ts) {
    window.requestAnimationFrame(frame); // first: an error in one frame must not stop every later one
    if (playing) {
      if (lastTs !== null) {
        t = Math.min(DUR, t + Math.min(0.25, (ts - lastTs) / 1000) * speed);
        dirty = true;
        if (t >= DUR) setPlaying(false);
      }
      lastTs = ts;
    }
    if (dirty) { dirty = false; render(); }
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
    setRobot: (id) => { chosen = Number(id); picked = null; dirty = true; },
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
        marks: marks.slice(),
        rcMarker: rcMarker,
        axisText: axisText.slice(),
        pchart: pchart,
        chosen: chosen,
        inspect: $("inspect").textContent,
        floor: [L.X(G.L / 2), L.Y(G.W - 1)],
        scale: L.s,
      };
    },
  };
  window.requestAnimationFrame(frame);
})();

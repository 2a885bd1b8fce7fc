// skyloc mission viewer: one canvas, world coordinates in metres (y up), no external resources.
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("skyloc-data").textContent);
  var canvas = document.getElementById("map"), ctx = canvas.getContext("2d");
  var tip = document.getElementById("tip");
  var COLORS = { area: "#e9efe4", path: "#7a8fa6", wp: "#1f5fa8", node: "#222", est: "#d2691e",
                 circle: "rgba(210,105,30,0.55)", bad: "#c62828" };
  var layers = { area: true, path: true, waypoints: true, nodes: true, estimates: true, circles: true, bad: true };
  var W = D.waypoints || [], P = D.polyline || [], N = D.nodes, E = D.estimates, B = D.bound, R = D.reason;
  var nW = W.length / 2, nN = N ? N.length / 2 : (E ? E.length / 2 : 0);
  var view = { s: 1, tx: 0, ty: 0 }, dpr = window.devicePixelRatio || 1, cssW = 0, cssH = 0;
  var G = D.geo, MINM = D.min_marker_px || 2.5, MINC = D.min_circle_px || 4;

  function finite(v) { return v !== null && v !== undefined && isFinite(v); }
  function localized(i) { return R ? R[i] === "localized" : (E && finite(E[2 * i])); }

  // ---- extent and fit -------------------------------------------------------------------
  function extent() {
    var x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    function add(a) { for (var i = 0; i + 1 < a.length; i += 2) { if (!finite(a[i])) continue;
      if (a[i] < x0) x0 = a[i]; if (a[i] > x1) x1 = a[i]; if (a[i + 1] < y0) y0 = a[i + 1]; if (a[i + 1] > y1) y1 = a[i + 1]; } }
    add(P); add(W); if (N) add(N); if (E) add(E);
    if (D.area) add([0, 0, D.area[0], D.area[1]]);
    if (D.polygon) D.polygon.forEach(function (ring) { add([].concat.apply([], ring)); });
    if (!isFinite(x0)) { x0 = y0 = 0; x1 = y1 = 1; }
    return [x0, y0, x1, y1];
  }
  function fit() {
    var e = extent(), w = Math.max(e[2] - e[0], 1e-6), h = Math.max(e[3] - e[1], 1e-6);
    view.s = 0.94 * Math.min(cssW / w, cssH / h);
    view.tx = cssW / 2 - view.s * (e[0] + e[2]) / 2;
    view.ty = cssH / 2 + view.s * (e[1] + e[3]) / 2;
  }
  function sx(x) { return view.tx + view.s * x; }
  function sy(y) { return view.ty - view.s * y; }
  function wx(px) { return (px - view.tx) / view.s; }
  function wy(py) { return (view.ty - py) / view.s; }

  // ---- drawing ----------------------------------------------------------------------------
  var counts = {};
  function draw() {
    var t0 = performance.now();
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, cssW, cssH);
    var c = { waypoints: 0, nodes: 0, estimates: 0, circles: 0, notLocalized: 0 }, i, x, y;
    if (layers.area) {
      ctx.fillStyle = COLORS.area; ctx.strokeStyle = "#9aae8c"; ctx.lineWidth = 1;
      ctx.beginPath();
      if (D.polygon) D.polygon.forEach(function (ring) { ring.forEach(function (p, k) {
          if (k) ctx.lineTo(sx(p[0]), sy(p[1])); else ctx.moveTo(sx(p[0]), sy(p[1])); }); ctx.closePath(); });
      else if (D.area) ctx.rect(sx(0), sy(D.area[1]), D.area[0] * view.s, D.area[1] * view.s);
      ctx.fill("evenodd"); ctx.stroke();
    }
    if (layers.path && P.length >= 4) {
      ctx.strokeStyle = COLORS.path; ctx.lineWidth = 1; ctx.beginPath();
      ctx.moveTo(sx(P[0]), sy(P[1]));
      for (i = 2; i < P.length; i += 2) ctx.lineTo(sx(P[i]), sy(P[i + 1]));
      ctx.stroke();
      arrows();
      ctx.fillStyle = "#2e7d32"; ctx.beginPath(); ctx.arc(sx(P[0]), sy(P[1]), 5, 0, 2 * Math.PI); ctx.fill();
    }
    // markers never smaller than MINM px (half-size) on screen, circles never below MINC px radius
    var r = Math.max(MINM, Math.min(4, 0.5 * view.s)), rn = Math.max(MINM, Math.min(4, 0.75 * view.s));
    if (layers.waypoints) {
      ctx.fillStyle = COLORS.wp;
      for (i = 0; i < nW; i++) { x = sx(W[2 * i]); y = sy(W[2 * i + 1]);
        if (x < -5 || y < -5 || x > cssW + 5 || y > cssH + 5) continue; ctx.fillRect(x - r, y - r, 2 * r, 2 * r); c.waypoints++; }
    }
    if (layers.nodes && N) {
      ctx.fillStyle = COLORS.node;
      for (i = 0; i < nN; i++) { if (!finite(N[2 * i])) continue; x = sx(N[2 * i]); y = sy(N[2 * i + 1]);
        if (x < -5 || y < -5 || x > cssW + 5 || y > cssH + 5) continue; ctx.fillRect(x - rn, y - rn, 2 * rn, 2 * rn); c.nodes++; }
    }
    if (E) {
      if (layers.circles && B) {
        ctx.strokeStyle = COLORS.circle; ctx.lineWidth = 1.5; ctx.beginPath();
        // a circle below MINC px is drawn at MINC px; where several such fall in one 2 MINC px cell they
        // would cover it as one blot, so one is drawn and the others counted as merged (1e5 nodes stay fast)
        c.circlesEnlarged = 0; c.circlesMerged = 0;
        var taken = new Set(), cw = 2 * MINC;
        for (i = 0; i < nN; i++) { if (!finite(E[2 * i]) || !finite(B[i])) continue;
          x = sx(E[2 * i]); y = sy(E[2 * i + 1]); var rr = B[i] * view.s;
          if (x < -Math.max(rr, MINC) || y < -Math.max(rr, MINC) || x > cssW + Math.max(rr, MINC) ||
              y > cssH + Math.max(rr, MINC)) continue;
          if (rr < MINC) { var key = Math.floor(x / cw) * 100003 + Math.floor(y / cw);
            if (taken.has(key)) { c.circlesMerged++; continue; }
            taken.add(key); rr = MINC; c.circlesEnlarged++; }
          ctx.moveTo(x + rr, y); ctx.arc(x, y, rr, 0, 2 * Math.PI); c.circles++; }
        ctx.stroke();
      }
      if (layers.estimates) {
        ctx.fillStyle = COLORS.est;
        for (i = 0; i < nN; i++) { if (!finite(E[2 * i])) continue; x = sx(E[2 * i]); y = sy(E[2 * i + 1]);
          if (x < -5 || y < -5 || x > cssW + 5 || y > cssH + 5) continue; ctx.fillRect(x - rn, y - rn, 2 * rn, 2 * rn); c.estimates++; }
      }
    }
    if (layers.bad && R) {
      ctx.strokeStyle = COLORS.bad; ctx.lineWidth = 1.5; ctx.beginPath();
      for (i = 0; i < nN; i++) { if (localized(i)) continue;
        var px = N && finite(N[2 * i]) ? N[2 * i] : null, py = px !== null ? N[2 * i + 1] : null;
        if (px === null) { c.notLocalized++; continue; }  // listed in the panel only: no position known
        x = sx(px); y = sy(py);
        if (x < -5 || y < -5 || x > cssW + 5 || y > cssH + 5) continue;
        ctx.moveTo(x - 4, y - 4); ctx.lineTo(x + 4, y + 4); ctx.moveTo(x + 4, y - 4); ctx.lineTo(x - 4, y + 4); c.notLocalized++; }
      ctx.stroke();
    }
    var bar = scaleBar(), north = northArrow();
    counts = c;
    var b = document.body.dataset;
    b.waypoints = c.waypoints; b.nodes = c.nodes; b.estimates = c.estimates; b.circles = c.circles;
    b.circlesEnlarged = c.circlesEnlarged || 0; b.circlesMerged = c.circlesMerged || 0; b.markerPx = (2 * rn).toFixed(2); b.waypointPx = (2 * r).toFixed(2);
    b.viewS = view.s; b.viewTx = view.tx; b.viewTy = view.ty;  // world -> CSS px: (tx + s x, ty - s y)
    b.circleMinPx = MINC; b.scaleM = bar[0]; b.scalePx = bar[1].toFixed(2); b.northDeg = north;
    b.notLocalized = c.notLocalized; b.renderMs = (performance.now() - t0).toFixed(1); b.ready = "1";
  }
  // a bar of a round length (1, 2 or 5 x 10^k m) between 60 and 150 px, bottom left
  function scaleBar() {
    var target = 100 / view.s, k = Math.pow(10, Math.floor(Math.log10(target))), L = k;
    [1, 2, 5, 10].forEach(function (m) { if (Math.abs(Math.log(m * k / target)) < Math.abs(Math.log(L / target))) L = m * k; });
    var px = L * view.s, x0 = 12, y0 = cssH - 28;
    ctx.fillStyle = "rgba(255,255,255,0.8)"; ctx.fillRect(x0 - 4, y0 - 16, px + 8, 24);
    ctx.strokeStyle = "#222"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(x0, y0 - 5); ctx.lineTo(x0, y0); ctx.lineTo(x0 + px, y0); ctx.lineTo(x0 + px, y0 - 5); ctx.stroke();
    ctx.fillStyle = "#222"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center";
    ctx.fillText(L >= 1000 ? (L / 1000) + " km" : (L >= 1 ? L : L.toPrecision(1)) + " m", x0 + px / 2, y0 - 6);
    ctx.textAlign = "start";
    return [L, px];
  }
  // true north of the plan's frame (G.north: the unit vector in local x, y), top right; none without an origin
  function northArrow() {
    if (!G) return "unknown";
    var ux = G.north[0], uy = -G.north[1], cx = cssW - 30, cy = 40, L = 20;  // screen y points down
    ctx.fillStyle = "rgba(255,255,255,0.8)"; ctx.beginPath(); ctx.arc(cx, cy, 26, 0, 2 * Math.PI); ctx.fill();
    ctx.strokeStyle = "#222"; ctx.fillStyle = "#222"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(cx - ux * L * 0.7, cy - uy * L * 0.7); ctx.lineTo(cx + ux * L * 0.6, cy + uy * L * 0.6); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(cx + ux * L, cy + uy * L);
    ctx.lineTo(cx + ux * L * 0.45 - uy * 6, cy + uy * L * 0.45 + ux * 6);
    ctx.lineTo(cx + ux * L * 0.45 + uy * 6, cy + uy * L * 0.45 - ux * 6); ctx.closePath(); ctx.fill();
    ctx.font = "bold 12px system-ui, sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
    ctx.fillText("N", cx - ux * (L + 2) , cy - uy * (L + 2)); ctx.textAlign = "start"; ctx.textBaseline = "alphabetic";
    return (((Math.atan2(ux, -uy) * 180 / Math.PI) % 360 + 360) % 360).toFixed(2);  // clockwise from screen up
  }
  // lat, lon of local (x, y) from the plan's fitted polynomials (viewer.py _geo_fit)
  function latlon(x, y) {
    var u = (x - G.center[0]) / G.scale, v = (y - G.center[1]) / G.scale, la = 0, lo = 0;
    for (var k = 0; k < G.terms.length; k++) { var t = Math.pow(u, G.terms[k][0]) * Math.pow(v, G.terms[k][1]);
      la += G.lat[k] * t; lo += G.lon[k] * t; }
    return [la, lo];
  }
  function readout(px, py) {
    var x = wx(px), y = wy(py), el = document.getElementById("coords"), b = document.body.dataset;
    var s = "x " + x.toFixed(1) + " m, y " + y.toFixed(1) + " m";
    b.cursorX = x; b.cursorY = y;
    if (G) { var ll = latlon(x, y); b.cursorLat = ll[0].toFixed(7); b.cursorLon = ll[1].toFixed(7);
      s += " \u00b7 lat " + ll[0].toFixed(6) + ", lon " + ll[1].toFixed(6); }
    el.textContent = s;
  }
  function arrows() {
    var step = 140, acc = step / 2, n = 0, i;
    ctx.fillStyle = COLORS.path;
    for (i = 2; i < P.length && n < 600; i += 2) {
      var x0 = sx(P[i - 2]), y0 = sy(P[i - 1]), x1 = sx(P[i]), y1 = sy(P[i + 1]);
      var L = Math.hypot(x1 - x0, y1 - y0); if (L === 0) continue;
      var ux = (x1 - x0) / L, uy = (y1 - y0) / L;
      while (acc <= L) { var ax = x0 + ux * acc, ay = y0 + uy * acc;
        if (ax > -10 && ay > -10 && ax < cssW + 10 && ay < cssH + 10) {
          ctx.beginPath(); ctx.moveTo(ax + 6 * ux, ay + 6 * uy); ctx.lineTo(ax - 4 * ux - 4 * uy, ay - 4 * uy + 4 * ux);
          ctx.lineTo(ax - 4 * ux + 4 * uy, ay - 4 * uy - 4 * ux); ctx.closePath(); ctx.fill(); n++; }
        acc += step; }
      acc -= L;
    }
  }
  var pending = false;
  function redraw() { if (!pending) { pending = true; requestAnimationFrame(function () { pending = false; draw(); }); } }

  // ---- hover: a uniform grid over waypoints and nodes ------------------------------------
  var grid = null;
  function buildGrid() {
    var e = extent(), cell = Math.max((e[2] - e[0]) + (e[3] - e[1]), 1) / 200, g = new Map();
    function put(kind, i, x, y) { if (!finite(x)) return; var k = Math.floor(x / cell) + "," + Math.floor(y / cell);
      var a = g.get(k); if (!a) g.set(k, a = []); a.push(kind, i); }
    for (var i = 0; i < nW; i++) put(0, i, W[2 * i], W[2 * i + 1]);
    for (i = 0; i < nN; i++) { if (N) put(1, i, N[2 * i], N[2 * i + 1]); if (E) put(2, i, E[2 * i], E[2 * i + 1]); }
    grid = { g: g, cell: cell };
  }
  function pick(px, py) {
    var x = wx(px), y = wy(py), rad = 8 / view.s, cell = grid.cell, best = null, bd = Infinity;
    var c0 = Math.floor((x - rad) / cell), c1 = Math.floor((x + rad) / cell), r0 = Math.floor((y - rad) / cell), r1 = Math.floor((y + rad) / cell);
    if ((c1 - c0 + 1) * (r1 - r0 + 1) > 4000) return null;
    for (var a = c0; a <= c1; a++) for (var b = r0; b <= r1; b++) { var L = grid.g.get(a + "," + b); if (!L) continue;
      for (var k = 0; k < L.length; k += 2) { var kind = L[k], i = L[k + 1], arr = kind === 0 ? W : kind === 1 ? N : E;
        var d = Math.hypot(arr[2 * i] - x, arr[2 * i + 1] - y); if (d < bd && d <= rad) { bd = d; best = [kind, i]; } } }
    return best;
  }
  function fmt(v, d) { return finite(v) ? Number(v).toFixed(d === undefined ? 2 : d) : "n/a"; }
  function describe(h) {
    var i = h[1];
    if (h[0] === 0) {
      var hold = Array.isArray(D.hold) ? D.hold[i] : D.hold;
      return "waypoint " + i + "\nscan " + (D.scan ? D.scan[i] : "n/a") + ", number " + (D.number ? D.number[i] : "n/a") +
        "\nhold " + (finite(hold) ? fmt(hold, 1) + " s" : "n/a") + "\n(" + fmt(W[2 * i]) + ", " + fmt(W[2 * i + 1]) + ") m";
    }
    var s = "node " + (D.ids ? D.ids[i] : i);
    if (N && finite(N[2 * i])) s += "\ntrue (" + fmt(N[2 * i]) + ", " + fmt(N[2 * i + 1]) + ") m";
    if (E && finite(E[2 * i])) {
      s += "\nestimate (" + fmt(E[2 * i]) + ", " + fmt(E[2 * i + 1]) + ") m";
      if (B && finite(B[i])) s += "\ncertified bound " + fmt(B[i], 3) + " m";
      if (N && finite(N[2 * i])) s += "\nerror " + fmt(Math.hypot(E[2 * i] - N[2 * i], E[2 * i + 1] - N[2 * i + 1]), 3) + " m";
    }
    if (R) s += "\n" + R[i];
    return s;
  }

  // ---- panel ------------------------------------------------------------------------------
  function panel() {
    document.getElementById("title").textContent = D.title || "skyloc mission";
    var t = document.getElementById("summary");
    (D.summary_rows || []).forEach(function (row) { var tr = t.insertRow(); tr.insertCell().textContent = row[0]; tr.insertCell().textContent = row[1]; });
    var L = document.getElementById("layers");
    [["area", D.polygon ? "field polygon" : "area", COLORS.area], ["path", "path (start: green dot)", COLORS.path],
     ["waypoints", "waypoints (" + nW + ")", COLORS.wp], ["nodes", "nodes", COLORS.node], ["estimates", "estimates", COLORS.est],
     ["circles", "certified error circles (at least " + MINC + " px)", COLORS.circle], ["bad", "not localized", COLORS.bad]].forEach(function (l) {
      var lab = document.createElement("label"), cb = document.createElement("input");
      cb.type = "checkbox"; cb.checked = true; cb.onchange = function () { layers[l[0]] = cb.checked; redraw(); };
      var sw = document.createElement("span"); sw.className = "sw"; sw.style.background = l[2];
      lab.appendChild(cb); lab.appendChild(sw); lab.appendChild(document.createTextNode(l[1])); L.appendChild(lab);
    });
    var reasons = {}, list = document.getElementById("nl-list"), shown = 0;
    for (var i = 0; R && i < nN; i++) { if (localized(i)) continue; reasons[R[i]] = (reasons[R[i]] || 0) + 1;
      if (shown < 300) { var li = document.createElement("li"); li.textContent = (D.ids ? D.ids[i] : "node " + i) + ": " + R[i]; list.appendChild(li); shown++; } }
    var rs = Object.keys(reasons);
    document.getElementById("reasons").textContent = rs.length ? rs.map(function (k) { return k + ": " + reasons[k]; }).join(", ") : "none";
  }

  // ---- interaction ------------------------------------------------------------------------
  function resize() {
    var r = canvas.getBoundingClientRect(); cssW = r.width; cssH = r.height;
    canvas.width = Math.round(cssW * dpr); canvas.height = Math.round(cssH * dpr);
  }
  var drag = null;
  canvas.addEventListener("mousedown", function (e) { drag = [e.clientX, e.clientY, view.tx, view.ty]; canvas.classList.add("dragging"); });
  window.addEventListener("mouseup", function () { drag = null; canvas.classList.remove("dragging"); });
  canvas.addEventListener("mousemove", function (e) {
    var r = canvas.getBoundingClientRect(), px = e.clientX - r.left, py = e.clientY - r.top;
    readout(px, py);
    if (drag) { view.tx = drag[2] + e.clientX - drag[0]; view.ty = drag[3] + e.clientY - drag[1]; tip.hidden = true; redraw(); return; }
    var h = pick(px, py);
    if (!h) { tip.hidden = true; return; }
    tip.textContent = describe(h); tip.hidden = false;
    tip.style.left = Math.min(px + 14, cssW - 220) + "px"; tip.style.top = Math.min(py + 14, cssH - 110) + "px";
  });
  canvas.addEventListener("mouseleave", function () { tip.hidden = true; });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    var r = canvas.getBoundingClientRect(), px = e.clientX - r.left, py = e.clientY - r.top, f = Math.exp(-e.deltaY * 0.0015);
    var x = wx(px), y = wy(py); view.s *= f; view.tx = px - view.s * x; view.ty = py + view.s * y; redraw();
  }, { passive: false });
  canvas.addEventListener("dblclick", function () { fit(); redraw(); });
  window.addEventListener("resize", function () { resize(); fit(); redraw(); });

  resize(); fit(); panel(); buildGrid(); draw();
})();

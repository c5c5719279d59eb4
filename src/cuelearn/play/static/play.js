// cuelearn play: the page. It talks to the server only through the WebSocket /ws
// (messages: docs/play.md) and reads GET /api/opponents for the chooser.
// Coordinates: the physics frame in metres (x across the table, y along it); the
// canvas shows the table as the paper's top view: column along y, row along x.
"use strict";
(() => {
  const $ = (id) => document.getElementById(id);
  const el = {
    canvas: $("table"), power: $("power"), powerValue: $("power-value"), angle: $("angle"), shoot: $("shoot"),
    replay: $("replay"), speed: $("speed"), opponent: $("opponent"), newGame: $("new-game"), name: $("player-name"),
    scoreHuman: $("score-human"), scoreAi: $("score-ai"), turn: $("turn"), reds: $("reds-left"), shots: $("shots"),
    last: $("last-shot"), aiInfo: $("ai-info"), aiName: $("ai-name"), message: $("message"),
    angleDeg: $("angle-deg"), spin: $("spin"), spinDot: $("spin-dot"), elevation: $("elevation"),
    elevationValue: $("elevation-value"), skip: $("skip"), share: $("share"), download: $("download"),
    assist: $("assist"),
  };
  const RAD = 180 / Math.PI;
  const ctx = el.canvas.getContext("2d");
  const TWO_PI = 2 * Math.PI;

  const S = {
    ws: null, hello: null, table: null, bg: null, fps: 60,
    game: null, balls: null, turn: null, over: false, state: null,
    queue: [], anim: null, lastShot: null, pending: false, dropped: new Set(),
    opponents: null, started: false, dragging: false, seeded: false,
    record: null, replaying: null, retry: 0, pull: null, limits: { tip_offset: 1, theta: 90 },
  };
  // ?replay=RECORD (base64url JSON): the page replays that frame instead of playing
  const REPLAY = (() => {
    const r = new URLSearchParams(location.search).get("replay");
    if (!r) return null;
    try { return JSON.parse(new TextDecoder().decode(Uint8Array.from(atob(r.replace(/-/g, "+").replace(/_/g, "/")),
                                                                     (c) => c.charCodeAt(0)))); }
    catch (e) { return "bad"; }
  })();
  // playback statistics (read by tests and bench/bench_play.py): one entry per animation,
  // the requestAnimationFrame timestamps (ms) of the frames drawn
  window.cuelearnStats = { animations: [], shots: 0, states: 0, errors: [] };

  // ------------------------------------------------------------------ the connection
  function connect() {
    const proto = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${proto}://${location.host}/ws`);
    S.ws = ws;
    ws.onopen = () => { S.retry = 0; };
    ws.onmessage = (ev) => onMessage(JSON.parse(ev.data));
    ws.onclose = () => {
      S.ws = null;
      S.pending = false;
      setBody("disconnected");
      el.turn.dataset.turn = "";
      el.turn.textContent = "reconnecting…";
      // the server went away (a restart): try again, 0.5 s then doubling to 5 s, and resume the frame
      const wait = Math.min(5000, 500 * 2 ** S.retry);
      S.retry += 1;
      say(`The connection to the server closed; reconnecting in ${(wait / 1000).toFixed(1)} s.`);
      updateControls();
      setTimeout(connect, wait);
    };
  }

  function send(msg) {
    if (!S.ws || S.ws.readyState !== WebSocket.OPEN) { say("Not connected to the server."); return false; }
    S.ws.send(JSON.stringify(msg));
    return true;
  }

  function onMessage(m) {
    if (m.type === "hello") { onHello(m); return; }
    if (m.type === "no_frame") { newGame(true); return; }
    if (m.type === "error") {
      S.pending = false;
      window.cuelearnStats.errors.push(m.error);
      say(m.error);
      updateControls();
      return;
    }
    if (m.game && S.dropped.has(m.game)) return;  // a game left for a new one
    S.queue.push(m);
    pump();
  }

  function onHello(m) {
    S.hello = m;
    S.table = m.table;
    S.fps = m.fps || 60;
    if (m.limits) S.limits = m.limits;
    if (S.bg) { resumeOrStart(); return; }  // a reconnect: the picture is already drawn
    el.canvas.width = m.table.image_width;
    el.canvas.height = m.table.image_height;
    const img = new Image();
    img.onload = () => { S.bg = img; draw(); maybeStart(); };
    img.src = m.table.image;
  }

  function maybeStart() {
    if (S.started || !S.bg || !S.opponents || !S.ws) return;
    S.started = true;
    resumeOrStart();
  }

  // a frame belongs to the player's name: ask the server for it (a reload, a reconnect), or replay a link
  function resumeOrStart() {
    if (!S.started) return;
    S.queue = []; S.anim = null; S.pending = false;
    if (REPLAY === "bad") { say("The replay link is damaged."); return; }
    if (REPLAY) {
      S.replaying = REPLAY;
      el.turn.textContent = "replaying a shared frame";
      if (S.game) S.dropped.add(S.game);
      send({ type: "replay", record: REPLAY });
      return;
    }
    send({ type: "resume", player: el.name.value.trim() || "guest" });
  }

  async function loadOpponents() {
    try {
      const r = await fetch("/api/opponents");
      const data = await r.json();
      S.opponents = data.opponents;
      const saved = localStorage.getItem("cuelearn.opponent");
      for (const o of data.opponents) {
        const opt = document.createElement("option");
        opt.value = o.spec;
        opt.textContent = o.label;
        el.opponent.appendChild(opt);
      }
      const specs = data.opponents.map((o) => o.spec);
      el.opponent.value = specs.includes(saved) ? saved : (data.default || specs[0]);
      maybeStart();
    } catch (e) {
      say("Could not read the list of opponents from the server.");
    }
  }

  // ------------------------------------------------------------------ messages in order
  function pump() {
    while (!S.anim && S.queue.length) {
      const m = S.queue.shift();
      if (m.type === "shot") { onShot(m); return; }
      if (m.type === "state") applyState(m);
    }
    updateControls();
  }

  // an input's number, NaN when it is empty or not a number (Number("") would be 0)
  function num(input) { const v = input.value.trim(); return v === "" ? NaN : Number(v); }

  function fmt(p) { return String(Math.round(p * 100) / 100); }

  function applyState(m) {
    window.cuelearnStats.states += 1;
    S.state = m;
    S.game = m.game;
    S.balls = m.balls;
    S.turn = m.turn;
    S.over = m.over;
    if (m.record) S.record = m.record;
    if (m.over || (m.turn === "human" && !S.replaying)) S.skipVisit = false;
    if (m.assist && !S.replaying) el.assist.value = m.assist;
    if (m.resumed) say("Your frame in progress was resumed.");
    el.scoreHuman.textContent = fmt(m.score.human);
    el.scoreAi.textContent = fmt(m.score.ai);
    el.reds.textContent = String(m.reds_left);
    el.shots.textContent = `${m.shots} of ${m.max_shots}`;
    const label = (S.opponents || []).find((o) => o.spec === m.opponent);
    el.aiName.textContent = m.opponent;
    el.aiInfo.textContent = describeAi(m, label);
    if (m.over) {
      el.turn.dataset.turn = "over";
      const how = m.winner === "human" ? "you win" : m.winner === "ai" ? "the AI wins" : "a draw";
      el.turn.textContent = `Frame over: ${how} (${fmt(m.score.human)}–${fmt(m.score.ai)})`;
    } else {
      el.turn.dataset.turn = m.turn;
      el.turn.textContent = m.turn === "human" ? "Your shot" : "The AI's shot";
    }
    draw();
  }

  function describeAi(m, label) {
    const ai = m.ai || {};
    const parts = [label ? label.label : m.opponent];
    if (ai.playing) parts.push(`playing ${ai.playing}; your rating estimate ${ai.estimate} Elo after ${ai.frames} frames`);
    if (ai.shots !== undefined) parts.push(`learned from ${ai.shots} shots (${ai.learned_human} of yours), confidence ${ai.confidence}`);
    if (ai.form) parts.push(`pots ${(100 * ai.form.pot_rate).toFixed(1)}% of ${ai.form.layouts} held-out shots, ` +
                            `${(100 * ai.form.start_pot_rate).toFixed(1)}% at its start (${ai.form.kept} of ${ai.form.checks} updates kept)`);
    return parts.join(" — ");
  }

  function onShot(m) {
    window.cuelearnStats.shots += 1;
    if (m.by === "human") S.pending = false;
    S.lastShot = m;
    if (S.skipVisit && (m.by === "ai" || S.replaying)) m = { ...m, frames: m.frames.slice(-1) };
    el.last.textContent = "…";  // the result once the balls stop
    animate(m, false);
  }

  // ------------------------------------------------------------------ playback
  function animate(shot, replay) {
    S.anim = { shot, replay, start: null, stamps: [], skip: false };
    setBody("animating");
    updateControls();
    requestAnimationFrame(step);
  }

  function step(ts) {
    const a = S.anim;
    if (!a) return;
    if (a.start === null) a.start = ts;
    a.stamps.push(ts);
    const frames = a.shot.frames;
    const speed = Number(el.speed.value) || 1;
    const k = Math.floor(((ts - a.start) / 1000) * S.fps * speed);
    if (k >= frames.length - 1 || a.skip) {
      showResult(a.shot);
      draw(frames[frames.length - 1].balls, false);
      window.cuelearnStats.animations.push({ frames: frames.length, speed, replay: a.replay, stamps: a.stamps,
                                             by: a.shot.by });
      if (a.shot.by === "human" && !a.replay) window.cuelearnStats.lastHumanEnd = frames[frames.length - 1].balls.white;
      S.anim = null;
      if (a.replay) draw();
      pump();
      return;
    }
    draw(frames[k].balls, false);
    requestAnimationFrame(step);
  }

  function showResult(m) {
    const who = m.by === "human" ? "You" : "AI";
    const what = m.potted.length ? `potted ${m.potted.join(", ")}` : m.first_hit ? `hit ${m.first_hit}` : "hit nothing";
    const spin = m.a || m.b || m.theta ? ` with spin (${fmt(m.a || 0)}, ${fmt(m.b || 0)}, ${fmt(m.theta || 0)}°)` : "";
    el.last.textContent = `${who}: ${what}${m.white_potted ? ", white potted" : ""}${spin} (${m.reward >= 0 ? "+" : ""}${fmt(m.reward)})`;
  }

  // skip: the AI's visit (or a replay) to its end: the animation in flight and every queued shot
  function skip() {
    if (S.anim) S.anim.skip = true;
    S.skipVisit = true;  // and the rest of the AI's visit as it arrives
    for (const m of S.queue) if (m.type === "shot") m.frames = m.frames.slice(-1);
  }

  // ------------------------------------------------------------------ drawing
  function px(x, y) { const t = S.table; return [t.u0 + y * t.scale, t.v0 + x * t.scale]; }

  function canAim() { return canShoot() || (S.turn === "human" && !S.over && !S.anim && S.balls); }

  function draw(balls, aim = true) {
    if (!S.bg) return;
    balls = balls || S.balls;
    ctx.drawImage(S.bg, 0, 0);
    if (!balls) return;
    if (aim && canAim()) drawAim(balls);
    const t = S.table;
    const r = t.ball_radius * t.scale;
    for (const id in balls) {
      const b = balls[id];
      if (!b) continue;
      const [u, v] = px(b[0], b[1]);
      ctx.beginPath();
      ctx.arc(u, v, r, 0, TWO_PI);
      ctx.fillStyle = id === "white" ? t.colours.white : t.colours.red;
      ctx.fill();
      ctx.lineWidth = 1;
      ctx.strokeStyle = "rgba(0,0,0,0.45)";
      ctx.stroke();
    }
  }

  // where the white, sent along `angle`, first meets a red (centres 2R apart) or a cushion line
  function aimTarget(balls, angle) {
    const t = S.table, R = t.ball_radius, D = 2 * R;
    const [wx, wy] = balls.white;
    const dx = Math.cos(angle), dy = Math.sin(angle);
    let best = Infinity, hit = null;
    for (const id in balls) {
      const b = balls[id];
      if (id === "white" || !b) continue;
      const px_ = b[0] - wx, py_ = b[1] - wy;
      const proj = px_ * dx + py_ * dy;
      if (proj <= 0) continue;
      const perp2 = px_ * px_ + py_ * py_ - proj * proj;
      if (perp2 >= D * D) continue;
      const s = proj - Math.sqrt(D * D - perp2);
      if (s >= 0 && s < best) { best = s; hit = id; }
    }
    let wall = Infinity;
    if (dx > 1e-12) wall = Math.min(wall, (t.width - R - wx) / dx);
    if (dx < -1e-12) wall = Math.min(wall, (R - wx) / dx);
    if (dy > 1e-12) wall = Math.min(wall, (t.length - R - wy) / dy);
    if (dy < -1e-12) wall = Math.min(wall, (R - wy) / dy);
    wall = Math.max(wall, 0);
    return hit && best <= wall ? { s: best, ball: hit } : { s: wall, ball: null };
  }

  function drawAim(balls) {
    const angle = num(el.angle);
    if (!Number.isFinite(angle) || el.assist.value === "off" && S.pull === null && !S.dragging) {
      if (Number.isFinite(angle)) drawCueOnly(balls, angle);
      return;
    }
    const t = S.table, R = t.ball_radius;
    const [wx, wy] = balls.white;
    const dx = Math.cos(angle), dy = Math.sin(angle);
    const target = aimTarget(balls, angle);
    const gx = wx + dx * target.s, gy = wy + dy * target.s;
    const [u0, v0] = px(wx, wy), [u1, v1] = px(gx, gy);
    ctx.save();
    ctx.lineWidth = 2;
    ctx.strokeStyle = "rgba(255,255,255,0.75)";
    ctx.setLineDash([8, 6]);
    ctx.beginPath(); ctx.moveTo(u0, v0); ctx.lineTo(u1, v1); ctx.stroke();
    ctx.setLineDash([]);
    ctx.beginPath(); ctx.arc(u1, v1, R * t.scale, 0, TWO_PI); ctx.stroke();
    if (target.ball && el.assist.value === "full") {
      // the object ball leaves along the line of centres; for a centre-ball hit the white leaves along the
      // tangent line, at right angles to it (the 90-degree rule of an equal-mass stun shot)
      const b = balls[target.ball];
      let ox = b[0] - gx, oy = b[1] - gy;
      const n = Math.hypot(ox, oy) || 1;
      ox /= n; oy /= n;
      const [a0, b0] = px(b[0], b[1]), [a1, b1] = px(b[0] + ox * 0.25, b[1] + oy * 0.25);
      ctx.strokeStyle = "rgba(255,220,120,0.85)";
      ctx.beginPath(); ctx.moveTo(a0, b0); ctx.lineTo(a1, b1); ctx.stroke();
      const along = dx * ox + dy * oy;  // what of the white's direction goes into the object ball
      let tx = dx - along * ox, ty = dy - along * oy;
      const tn = Math.hypot(tx, ty);
      if (tn > 1e-6) {
        tx /= tn; ty /= tn;
        const len = 0.3 * tn;  // shorter for a fuller hit: the white keeps less of its speed
        const [e0, f0] = px(gx, gy), [e1, f1] = px(gx + tx * len, gy + ty * len);
        ctx.strokeStyle = "rgba(255,255,255,0.55)";
        ctx.setLineDash([3, 5]);
        ctx.beginPath(); ctx.moveTo(e0, f0); ctx.lineTo(e1, f1); ctx.stroke();
        ctx.setLineDash([]);
      }
    }
    // the cue behind the white, drawn back further for more power (at most 8 cm: a player's back swing)
    const power = S.pull !== null ? S.pull : Number(el.power.value);
    const gap = R * 1.3 + 0.005 + 0.08 * power;
    const [c0, d0] = px(wx - dx * gap, wy - dy * gap), [c1, d1] = px(wx - dx * (gap + 0.9), wy - dy * (gap + 0.9));
    ctx.lineCap = "round";
    ctx.lineWidth = 6;
    ctx.strokeStyle = "#c89a5a";
    ctx.beginPath(); ctx.moveTo(c0, d0); ctx.lineTo(c1, d1); ctx.stroke();
    ctx.restore();
  }

  function drawCueOnly(balls, angle) {
    const t = S.table, R = t.ball_radius, [wx, wy] = balls.white;
    const dx = Math.cos(angle), dy = Math.sin(angle);
    const power = S.pull !== null ? S.pull : Number(el.power.value);
    const gap = R * 1.3 + 0.005 + 0.08 * power;
    const [c0, d0] = px(wx - dx * gap, wy - dy * gap), [c1, d1] = px(wx - dx * (gap + 0.9), wy - dy * (gap + 0.9));
    ctx.save(); ctx.lineCap = "round"; ctx.lineWidth = 6; ctx.strokeStyle = "#c89a5a";
    ctx.beginPath(); ctx.moveTo(c0, d0); ctx.lineTo(c1, d1); ctx.stroke(); ctx.restore();
  }

  // ------------------------------------------------------------------ controls
  function canShoot() {
    return !!(S.ws && S.ws.readyState === WebSocket.OPEN && !S.replaying && S.turn === "human" && !S.over && !S.anim &&
              !S.queue.length && !S.pending && S.balls);
  }

  function setBody(state) { document.body.dataset.state = state; }

  function updateControls() {
    el.shoot.disabled = !canShoot();
    el.replay.disabled = !(S.lastShot && !S.anim);
    el.skip.disabled = !(S.anim && !S.anim.replay && (S.anim.shot.by === "ai" || S.replaying));
    el.share.disabled = !(S.record && S.record.shots.length);
    if (!S.ws) return;
    if (S.anim) setBody("animating");
    else if (S.over && !S.queue.length) setBody("over");
    else if (canShoot()) setBody("idle");
    else if (S.game) setBody("waiting");
  }

  function say(text) { el.message.textContent = text || ""; }

  function shoot() {
    if (!canShoot()) return;
    const power = num(el.power), angle = num(el.angle);
    if (!Number.isFinite(angle)) { say("The angle must be a number of radians."); return; }
    if (!(power >= 0 && power <= 1)) { say("The power must lie in [0, 1]."); return; }
    const a = Number(el.spin.dataset.a) || 0, b = Number(el.spin.dataset.b) || 0;
    const theta = Number(el.elevation.value) || 0;
    say("");
    if (send({ type: "shot", power, angle, a, b, theta })) { S.pending = true; updateControls(); }
  }

  function newGame(noAsk) {
    const inProgress = S.game && !S.over && S.state && S.state.shots > 0;
    if (noAsk !== true && inProgress && !window.confirm("Drop the frame in progress? It is recorded as abandoned.")) return;
    if (S.replaying) { location.href = "/"; return; }
    const name = el.name.value.trim() || "guest";
    localStorage.setItem("cuelearn.player", name);
    localStorage.setItem("cuelearn.opponent", el.opponent.value);
    if (S.game) S.dropped.add(S.game);
    S.queue = [];
    S.anim = null;
    S.pending = false;
    S.lastShot = null;
    S.game = null;
    S.turn = null;
    S.over = false;
    say("");
    el.last.textContent = "–";
    // ?seed=N seeds the first game (tests, replays); later games draw one
    const q = new URLSearchParams(location.search);
    const given = S.seeded ? null : q.get("seed");
    S.seeded = true;
    const seed = given !== null && /^[0-9]{1,15}$/.test(given) ? Number(given) : Math.floor(Math.random() * 2 ** 31);
    S.record = null;
    localStorage.setItem("cuelearn.assist", el.assist.value);
    send({ type: "new_game", opponent: el.opponent.value, seed, player: name, game: "paper", assist: el.assist.value });
    updateControls();
  }

  function setAngle(a) {
    a = ((a % TWO_PI) + TWO_PI) % TWO_PI;
    // rounded up to 6.2832 it would lie past 2 pi, the server's limit (one turn): that is 0
    el.angle.value = Number(a.toFixed(4)) > TWO_PI ? "0.0000" : a.toFixed(4);
    showAngle();
    draw();
  }

  function setPower(p) {
    el.power.value = String(Math.min(1, Math.max(0, p)));
    el.powerValue.textContent = Number(el.power.value).toFixed(2);
    draw();
  }

  function showAngle() {
    const a = num(el.angle);
    el.angleDeg.textContent = Number.isFinite(a) ? `${((((a * RAD) % 360) + 360) % 360).toFixed(1)}°` : "–";
  }

  function pointerTable(ev) {
    const rect = el.canvas.getBoundingClientRect();
    const col = ((ev.clientX - rect.left) * el.canvas.width) / rect.width;
    const row = ((ev.clientY - rect.top) * el.canvas.height) / rect.height;
    const t = S.table;
    return [(row - t.v0) / t.scale, (col - t.u0) / t.scale];
  }

  function pointerAngle(ev) {
    if (!S.table || !S.balls) return null;
    const rect = el.canvas.getBoundingClientRect();
    const col = ((ev.clientX - rect.left) * el.canvas.width) / rect.width;
    const row = ((ev.clientY - rect.top) * el.canvas.height) / rect.height;
    const t = S.table;
    const x = (row - t.v0) / t.scale, y = (col - t.u0) / t.scale;
    const [wx, wy] = S.balls.white;
    if (Math.hypot(x - wx, y - wy) < 1e-6) return null;
    return Math.atan2(y - wy, x - wx);
  }

  // press and drag: aim toward the pointer; press on the white and draw back: the cue's stroke (power by the
  // distance drawn, 0.3 m for full power), let go to shoot
  const PULL_FULL = 0.3;
  el.canvas.addEventListener("pointerdown", (ev) => {
    ev.preventDefault();
    if (!S.table || !S.balls || !canAim()) return;
    el.canvas.setPointerCapture(ev.pointerId);
    const [x, y] = pointerTable(ev), [wx, wy] = S.balls.white;
    if (Math.hypot(x - wx, y - wy) < 2.5 * S.table.ball_radius && canShoot()) {
      S.pull = 0; S.pullFrom = [x, y];
      draw();
      return;
    }
    const a = pointerAngle(ev);
    if (a === null) return;
    S.dragging = true;
    setAngle(a);
  });
  el.canvas.addEventListener("pointermove", (ev) => {
    if (S.pull !== null) {
      const [x, y] = pointerTable(ev), ang = num(el.angle);
      const back = -((x - S.pullFrom[0]) * Math.cos(ang) + (y - S.pullFrom[1]) * Math.sin(ang));
      S.pull = Math.min(1, Math.max(0, back / PULL_FULL));
      setPower(S.pull);
      return;
    }
    if (!S.dragging) return;
    const a = pointerAngle(ev);
    if (a !== null) setAngle(a);
  });
  const stopDrag = (ev) => {
    S.dragging = false;
    if (S.pull !== null) {
      const p = S.pull;
      S.pull = null;
      if (ev.type === "pointerup" && p > 0.01) { setPower(p); shoot(); } else draw();
    }
  };
  el.canvas.addEventListener("pointerup", stopDrag);
  el.canvas.addEventListener("pointercancel", stopDrag);
  el.canvas.addEventListener("touchstart", (ev) => ev.preventDefault(), { passive: false });

  // the tip-offset dial: a press puts the tip there (inside the miscue limit the server checks)
  function setSpin(a, b) {
    const lim = 0.95 * (S.limits.tip_offset || 1);  // strictly inside the physics' limit (hello's limits)
    const r = Math.hypot(a, b);
    if (r > lim) { a *= lim / r; b *= lim / r; }
    el.spin.dataset.a = a.toFixed(2);
    el.spin.dataset.b = b.toFixed(2);
    el.spinDot.style.left = `${50 + 50 * a}%`;
    el.spinDot.style.top = `${50 - 50 * b}%`;
  }
  function dialAt(ev) {
    const r = el.spin.getBoundingClientRect();
    setSpin((2 * (ev.clientX - r.left)) / r.width - 1, 1 - (2 * (ev.clientY - r.top)) / r.height);
  }
  el.spin.addEventListener("pointerdown", (ev) => { ev.preventDefault(); el.spin.setPointerCapture(ev.pointerId); dialAt(ev); S.dial = true; });
  el.spin.addEventListener("pointermove", (ev) => { if (S.dial) dialAt(ev); });
  el.spin.addEventListener("pointerup", () => { S.dial = false; });
  el.spin.addEventListener("dblclick", () => setSpin(0, 0));
  el.elevation.addEventListener("input", () => { el.elevationValue.textContent = `${el.elevation.value}°`; });

  // keys act on the aim whatever has the focus; the name box and the angle box keep their typing (Enter shoots)
  document.addEventListener("keydown", (ev) => {
    const t = ev.target;
    if (t && (t.id === "player-name" || t.tagName === "TEXTAREA") && ev.key !== "Enter") return;
    if (t && t.id === "angle" && !["Enter", "ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown"].includes(ev.key)) return;
    if (t && t.tagName === "SELECT" && !["Enter", " "].includes(ev.key)) return;
    if (t && t.tagName === "BUTTON" && (ev.key === "Enter" || ev.key === " ") && t.id !== "shoot") return;
    const deg = Math.PI / 180;
    const d = ev.shiftKey ? 0.05 * deg : ev.ctrlKey || ev.altKey ? 5 * deg : 0.5 * deg;
    const a = Number.isFinite(num(el.angle)) ? num(el.angle) : 0;
    if (ev.key === "ArrowLeft") setAngle(a + d);
    else if (ev.key === "ArrowRight") setAngle(a - d);
    else if (ev.key === "ArrowUp") setPower(Number(el.power.value) + 0.02);
    else if (ev.key === "ArrowDown") setPower(Number(el.power.value) - 0.02);
    else if (ev.key === " " || ev.key === "Enter") shoot();
    else if (ev.key === "r" || ev.key === "R") { if (!el.replay.disabled) animate(S.lastShot, true); }
    else if (ev.key === "s" || ev.key === "S") skip();
    else return;
    ev.preventDefault();
  });

  el.power.addEventListener("input", () => setPower(Number(el.power.value)));
  el.angle.addEventListener("input", () => { showAngle(); draw(); });
  el.shoot.addEventListener("click", (ev) => { if (ev.detail !== 0) shoot(); });  // keyboard presses: keydown
  el.skip.addEventListener("click", skip);
  el.assist.addEventListener("change", () => draw());
  el.speed.addEventListener("change", () => localStorage.setItem("cuelearn.speed", el.speed.value));
  el.share.addEventListener("click", share);
  el.replay.addEventListener("click", () => { if (S.lastShot && !S.anim) animate(S.lastShot, true); });
  el.newGame.addEventListener("click", newGame);

  // for tests: what the aiming line shows now (the first ball the white meets, or null: a cushion)
  window.cuelearnDebug = {
    aim: () => (S.balls ? aimTarget(S.balls, num(el.angle)).ball : undefined),
    white: () => (S.balls ? S.balls.white : null),
    balls: () => S.balls,
    record: () => S.record,
    shareLink: () => (S.record ? shareLink(S.record) : null),
    geometry: () => S.table && { image_width: S.table.image_width, image_height: S.table.image_height,
                                 u0: S.table.u0, v0: S.table.v0, scale: S.table.scale },
  };

  // the frame's record as a link that replays it, and as a JSON download
  function shareLink(record) {
    const bytes = new TextEncoder().encode(JSON.stringify(record));
    let bin = "";
    for (const x of bytes) bin += String.fromCharCode(x);
    return `${location.origin}/?replay=${btoa(bin).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, "")}`;
  }
  function share() {
    if (!S.record) return;
    const link = shareLink(S.record);
    el.download.href = URL.createObjectURL(new Blob([JSON.stringify(S.record, null, 1)], { type: "application/json" }));
    el.download.hidden = false;
    el.share.dataset.link = link;
    if (navigator.clipboard && window.isSecureContext) navigator.clipboard.writeText(link).catch(() => {});
    say(`Replay link (copied when the browser allows): ${link.length > 80 ? link.slice(0, 77) + "…" : link}`);
  }

  const savedSpeed = localStorage.getItem("cuelearn.speed");
  if (["1", "2", "4"].includes(savedSpeed)) el.speed.value = savedSpeed;
  const savedAssist = localStorage.getItem("cuelearn.assist");
  if (["full", "first", "off"].includes(savedAssist)) el.assist.value = savedAssist;
  showAngle();
  const savedName = localStorage.getItem("cuelearn.player");
  if (savedName) el.name.value = savedName;
  connect();
  loadOpponents();
})();

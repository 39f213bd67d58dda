// The scoring page: draws /api/state every second and sends answers. It keeps no state the
// server does not have: a refresh or a closed tab loses nothing.
"use strict";

const token = new URLSearchParams(location.search).get("token");
const $ = (id) => document.getElementById(id);
let state = null;
let reviseTarget = null; // trajectory id reopened by Undo: the next answer revises it
let busy = false; // one request at a time: a double click sends once
let shownId = null; // the episode drawn last: one asked again starts the slider at its first answer

// Scripted examples scored before training (--example-episodes) are stored as episodes -1, -2...
function episodeName(index) {
  return index < 0 ? `example ${-index}` : `episode ${index}`;
}

function withToken(url) {
  return token ? `${url}${url.includes("?") ? "&" : "?"}token=${encodeURIComponent(token)}` : url;
}

async function api(path, body) {
  const options = { headers: token ? { "X-Token": token } : {} };
  if (body !== undefined) {
    options.method = "POST";
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(path, options);
  let data = {};
  try { data = await response.json(); } catch (e) { data = { error: `HTTP ${response.status}` }; }
  return { ok: response.ok, status: response.status, data };
}

function say(text, ok) {
  const box = $("message");
  box.textContent = text;
  box.className = ok ? "ok" : "error";
}

function answerText(answer) {
  if (!answer) return "not yet";
  return answer.skip ? "skipped" : Number(answer.score).toFixed(1);
}

function setVideo(video, url) {
  const src = url ? withToken(url) : "";
  if (video.getAttribute("src") !== src) {
    if (src) video.setAttribute("src", src); else video.removeAttribute("src");
  }
}

function currentEpisode() {
  const round = state && state.round;
  if (reviseTarget !== null) {
    const inRound = round && round.episodes.find((e) => e.trajectory_id === reviseTarget);
    const scored = state.scored.find((s) => s.trajectory_id === reviseTarget);
    return inRound || (scored && { ...scored, references: [], revising: true });
  }
  if (!round || !round.waiting) return null;
  return round.episodes.find((e) => !e.answer) || null;
}

function drawRound() {
  const round = state.round;
  const episode = currentEpisode();
  const caption = $("current-caption");
  if (episode) {
    const n = round ? round.episodes.indexOf(episode) + 1 : 0;
    $("round-title").textContent = reviseTarget !== null
      ? `Revising ${episodeName(episode.episode_index)}`
      : `Round ${round.number}${round.again ? ", asked again" : ""}: episode ${n} of ${round.episodes.length}`;
    caption.textContent = episodeName(episode.episode_index) +
      (episode.video ? "" : episode.render_error ? ` (video failed: ${episode.render_error})` : " (video rendering...)");
    caption.dataset.trajectoryId = episode.trajectory_id;
  } else {
    $("round-title").textContent = round && !round.waiting
      ? `Round ${round.number} is scored: training goes on. Revise any score below.`
      : "No round is waiting: training runs. Revise any score below.";
    caption.textContent = "";
    delete caption.dataset.trajectoryId;
  }
  // Asked again (--recheck-scores): the first answer lay far from the person's other scores, or
  // (a third time) the first two disagreed.
  const earlier = episode && reviseTarget === null && round && round.again ? episode.earlier_answers : [];
  const given = earlier.map(answerText).join(", then ");
  $("again-note").textContent = !earlier.length ? ""
    : (earlier.length === 1
      ? `You gave this ${given}, far from what your other scores suggest for it. `
      : `You gave this ${given}: once more, to decide. `) +
      "Look again: Enter keeps the slider's score (it starts at your last), S leaves it as it is.";
  const shown = episode ? `${episode.trajectory_id}:${earlier.length}` : null; // each ask anew
  const last = earlier[earlier.length - 1];
  if (shown !== shownId) {
    shownId = shown;
    if (last && !last.skip) setScore(last.score);
  }
  setVideo($("current-video"), episode && episode.video);
  const refs = $("refs");
  refs.replaceChildren(...((episode && episode.references) || []).map((ref) => {
    const figure = document.createElement("figure");
    const video = document.createElement("video");
    Object.assign(video, { autoplay: true, loop: true, muted: true, playsInline: true });
    setVideo(video, ref.video);
    const why = ref.kind === "path" ? "nearest fingertip path (DTW)" : "nearest learned return";
    const label = document.createElement("figcaption");
    label.textContent = `scored ${ref.score.toFixed(1)}: ${why}`;
    figure.append(video, label);
    return figure;
  }));
  for (const id of ["submit", "skip"]) $(id).disabled = busy || !episode;
  $("undo").disabled = busy || state.last_answered === null;
  $("round-list").replaceChildren(...(round ? round.episodes : []).map((e) => {
    const item = document.createElement("li");
    item.textContent = `${episodeName(e.episode_index)}: ${answerText(e.answer)}`;
    item.className = e.answer ? "answered" : episode === e ? "current" : "";
    return item;
  }));
}

function drawProgress() {
  const p = state.progress;
  const budget = p.budget === null ? "?" : p.budget;
  $("progress-line").textContent =
    `feedback ${p.scores_used} of ${budget} used · stage ${p.stage} · ${p.env_steps} env steps`;
  $("stage2").disabled = p.stage === 2 || !state.round;
  $("stage2").textContent = p.stage === 2 ? "Slower stage (2) on" : "Switch to the slower stage";
  const rows = p.evaluations.map((e) => {
    const row = document.createElement("tr");
    for (const v of [e.env_steps, pct(e.success), pct(e.style_success), e.scores_used]) {
      const cell = document.createElement("td");
      cell.textContent = v;
      row.append(cell);
    }
    return row;
  });
  $("evals").tBodies[0].replaceChildren(...rows);
  drawCurve(p.evaluations);
  const waits = state.render_waits.map((w) =>
    `round ${w.round}${w.again ? " asked again" : ""}: first video after ${w.first_video_s ?? "-"} s, all after ${w.all_videos_s ?? "-"} s`);
  $("render-wait").textContent = waits.length ? `Rendering waits: ${waits.join("; ")}` : "";
}

function pct(x) { return x === null || x === undefined ? "-" : `${Math.round(100 * x)}%`; }

function drawCurve(evaluations) {
  const svg = $("curve");
  const W = 420, H = 180, L = 36, B = 20;
  const maxSteps = Math.max(1, ...evaluations.map((e) => e.env_steps));
  const x = (s) => L + (W - L - 8) * s / maxSteps;
  const y = (f) => H - B - (H - B - 8) * f;
  const line = (key) => evaluations.map((e) => `${x(e.env_steps).toFixed(1)},${y(e[key] || 0).toFixed(1)}`).join(" ");
  svg.innerHTML = `
    <line x1="${L}" y1="${y(0)}" x2="${W - 8}" y2="${y(0)}" stroke="#888"/>
    <line x1="${L}" y1="${y(0)}" x2="${L}" y2="${y(1)}" stroke="#888"/>
    <line x1="${L}" y1="${y(0.9)}" x2="${W - 8}" y2="${y(0.9)}" stroke="#ccc" stroke-dasharray="4"/>
    <text x="2" y="${y(1) + 4}" font-size="10">100%</text><text x="8" y="${y(0) + 4}" font-size="10">0%</text>
    <text x="${W - 8}" y="${H - 4}" font-size="10" text-anchor="end">${maxSteps} env steps</text>
    <polyline fill="none" stroke="#2980b9" stroke-width="2" points="${line("success")}"/>
    <polyline fill="none" stroke="#c0392b" stroke-width="2" points="${line("style_success")}"/>` +
    evaluations.map((e) => `<circle cx="${x(e.env_steps)}" cy="${y(e.success || 0)}" r="3" fill="#2980b9"/>` +
      `<circle cx="${x(e.env_steps)}" cy="${y(e.style_success || 0)}" r="3" fill="#c0392b"/>`).join("");
}

function drawScored() {
  const rows = state.scored.map((s) => {
    const row = document.createElement("tr");
    row.dataset.trajectoryId = s.trajectory_id;
    const value = document.createElement("input");
    Object.assign(value, { type: "number", min: 0, max: 10, step: 0.5, className: "revise-value" });
    const button = document.createElement("button");
    button.textContent = "Revise";
    button.className = "revise";
    button.onclick = () => send("/api/revise", { trajectory_id: s.trajectory_id, score: Number(value.value === "" ? NaN : value.value) });
    const cells = [episodeName(s.episode_index), answerText(s), value, button].map((c) => {
      const cell = document.createElement("td");
      cell.append(c);
      return cell;
    });
    row.append(...cells);
    return row;
  });
  const body = $("scored").tBodies[0];
  if (!body.contains(document.activeElement)) body.replaceChildren(...rows); // keep typing
}

function drawEvalVideos() {
  $("eval-videos").replaceChildren(...state.eval_videos.map((url) => {
    const video = document.createElement("video");
    Object.assign(video, { autoplay: true, loop: true, muted: true, playsInline: true });
    setVideo(video, url);
    return video;
  }));
  $("rerun-command").textContent = state.rerun.command;
  const viewer = state.rerun.url.replaceAll("127.0.0.1", location.hostname); // as you reach us
  $("rerun-link").href = viewer;
  $("rerun-link").textContent = viewer;
}

async function refresh() {
  const reply = await api("/api/state").catch(() => null);
  if (!reply) { $("progress-line").textContent = "the training process is not answering"; return; }
  if (!reply.ok) { say(reply.data.error, false); return; }
  state = reply.data;
  drawRound();
  drawProgress();
  drawScored();
  drawEvalVideos();
}

async function send(path, body) {
  if (busy) return;
  busy = true;
  drawRound();
  try {
    const reply = await api(path, body);
    if (reply.ok) {
      const what = body.skip ? "skipped" : `scored ${Number(body.score).toFixed(1)}`;
      say(reply.data.stored === false ? `already stored: ${reply.data.message}` : `episode ${what}`, true);
      if (path !== "/api/score" && reviseTarget === body.trajectory_id) reviseTarget = null;
    } else {
      say(`refused: ${reply.data.error}`, false);
    }
  } finally {
    busy = false;
    if ($("scored").contains(document.activeElement)) document.activeElement.blur(); // redraw it
    await refresh();
  }
}

function answer(skip) {
  const episode = currentEpisode();
  if (!episode) return;
  const body = skip ? { skip: true } : { score: Number($("slider").value) };
  body.trajectory_id = episode.trajectory_id;
  if (reviseTarget !== null) return send("/api/revise", body);
  body.round = state.round.number;
  return send("/api/score", body);
}

function setScore(value) {
  $("slider").value = Math.min(10, Math.max(0, value));
  $("value").textContent = Number($("slider").value).toFixed(1);
}

$("slider").addEventListener("input", () => setScore(Number($("slider").value)));
$("submit").onclick = () => answer(false);
$("skip").onclick = () => answer(true);
$("undo").onclick = () => {
  if (!state || state.last_answered === null) return;
  reviseTarget = state.last_answered;
  const last = state.scored.find((s) => s.trajectory_id === reviseTarget);
  if (last && !last.skip) setScore(last.score);
  say(`${last ? episodeName(last.episode_index) : "episode"} reopened: your next answer revises it`, true);
  drawRound();
};
$("stage2").onclick = () => send("/api/stage2", {});

document.addEventListener("keydown", (event) => {
  if (event.target.tagName === "INPUT" && event.target.id !== "slider") return;
  if (event.ctrlKey || event.metaKey || event.altKey) return;
  const key = event.key.toLowerCase();
  if (/^[0-9]$/.test(key)) setScore(Number(key));
  else if (key === "t") setScore(10);
  else if (key === "h") setScore(Math.floor(Number($("slider").value)) + 0.5);
  else if (key === "arrowleft" || key === "arrowright") {
    if (event.target.id === "slider") return; // the slider moves itself
    setScore(Number($("slider").value) + (key === "arrowright" ? 0.5 : -0.5));
  } else if (key === "enter") answer(false);
  else if (key === "s") answer(true);
  else if (key === "u") $("undo").onclick();
  else return;
  event.preventDefault();
});

refresh();
setInterval(refresh, 1000);

// The operator console: plain modern JavaScript over the public /v1 API, no dependencies.
// Everything it does is one documented HTTP call (see /docs), so a script can do it too.

const $ = (sel) => document.querySelector(sel);
const SVG = "http://www.w3.org/2000/svg";

const state = {
  problem: null, // the problem JSON being edited (the body of POST /v1/reference-paths)
  via: [], // the deployed cable's inner nodes (base first and robot last are added)
  reference: null, // the last reference-path answer
  job: null, // the job being watched
  watch: null, // AbortController of the job's event stream
  sseEvents: 0, // events received over Server-Sent Events
  sseLog: [], // [event, timesteps or status] of each, oldest first
  lastTrack: null, // the last tracked plan (evaluation), for "cable from previous leg"
  trace: null, // the trace played back
  planSeq: 0,
  mission: null, // the mission being driven, as GET /v1/missions/{id} returns it
  bounds: null, // [x0, y0, x1, y1]: the map's box in its own frame (what is drawn)
};
window.tcfppConsole = state;

// ---- HTTP --------------------------------------------------------------------------------

function headers(extra = {}) {
  const h = { Accept: "application/json", ...extra };
  const key = $("#api-key").value.trim();
  if (key) h.Authorization = `Bearer ${key}`;
  return h;
}

async function api(method, path, body) {
  const init = { method, headers: headers(body ? { "Content-Type": "application/json" } : {}) };
  if (body !== undefined) init.body = JSON.stringify(body);
  const r = await fetch(path, init);
  const text = await r.text();
  const data = text ? JSON.parse(text) : null;
  if (!r.ok) {
    const fields = (data?.errors || []).map((e) => `${e.field}: ${e.message}`).join("; ");
    const err = new Error(`${r.status} ${data?.title || r.statusText}: ${fields || data?.detail || ""}`);
    err.status = r.status;
    throw err;
  }
  return data;
}

function showError(err) {
  const msg = err ? String(err.message || err) : "";
  $("#error").textContent = err?.status === 401 ? `${msg} (enter an API key above)` : msg;
}

// ---- the problem ---------------------------------------------------------------------------

function problemBody() {
  const p = structuredClone(state.problem);
  p.cable.length = Number($("#cable-length").value) || p.cable.length;
  const clearance = $("#clearance").value;
  if (clearance !== "") p.robot = { ...(p.robot || {}), clearance: Number(clearance) };
  if (state.via.length) p.cable.nodes = [p.cable.base, ...state.via, [p.start.x, p.start.y]];
  else delete p.cable.nodes;
  return p;
}

function setProblem(p) {
  state.problem = structuredClone(p);
  const nodes = p.cable.nodes || [];
  state.via = nodes.length > 2 ? nodes.slice(1, -1) : [];
  delete state.problem.cable.nodes;
  $("#cable-length").value = p.cable.length;
  $("#clearance").value = p.robot?.clearance ?? "";
  // Everything is drawn in the map's frame, as the API takes and answers positions; the
  // map's geometry (grid frame) is placed in it by map.frame.origin [x, y, yaw].
  const { width, height } = p.map;
  const [ox, oy, yaw] = p.map.frame?.origin || [0, 0, 0];
  const c = Math.cos(yaw), s = Math.sin(yaw);
  // The view fits the free space's outer wall when the map has one (a SLAM map's free
  // space is often a small part of its grid), else the whole grid.
  const wall = p.map.boundary?.vertices || p.map.boundary;
  const outline = Array.isArray(wall) && wall.length > 2 ? wall : [[0, 0], [width, 0], [width, height], [0, height]];
  const corners = outline.map(([x, y]) => [ox + c * x - s * y, oy + s * x + c * y]);
  const xs = corners.map((q) => q[0]), ys = corners.map((q) => q[1]);
  state.bounds = [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
  const [x0, y0, x1, y1] = state.bounds;
  const pad = Math.max(x1 - x0, y1 - y0) * 0.02;
  $("#map").setAttribute("viewBox", `${x0 - pad} ${y0 - pad} ${x1 - x0 + 2 * pad} ${y1 - y0 + 2 * pad}`);
  $("#world").setAttribute("transform", `translate(0 ${y0 + y1}) scale(1 -1)`);
  $("#grid").setAttribute("transform", `translate(${ox} ${oy}) rotate(${(yaw * 180) / Math.PI})`);
  const bg = $("#world-bg");
  bg.setAttribute("width", width);
  bg.setAttribute("height", height);
  drawObstacles(p.map.obstacles || [], p.map.boundary?.vertices || p.map.boundary);
  clearPlans();
  drawProblem();
  plan();
}

function drawObstacles(obstacles, boundary) {
  const g = $("#obstacles");
  g.replaceChildren();
  if (Array.isArray(boundary) && boundary.length > 2) {
    const wall = document.createElementNS(SVG, "polygon");
    wall.setAttribute("points", pts(boundary));
    wall.setAttribute("class", "boundary");
    g.append(wall);
  }
  for (const o of obstacles) {
    let el;
    if (o.type === "rectangle") {
      el = document.createElementNS(SVG, "rect");
      el.setAttribute("x", o.min[0]);
      el.setAttribute("y", o.min[1]);
      el.setAttribute("width", o.max[0] - o.min[0]);
      el.setAttribute("height", o.max[1] - o.min[1]);
    } else if (Array.isArray(o.vertices)) {
      el = document.createElementNS(SVG, "polygon");
      el.setAttribute("points", pts(o.vertices));
    } else continue;
    g.append(el);
  }
}

const pts = (path) => (path || []).map(([x, y]) => `${x},${y}`).join(" ");

function drawProblem() {
  const p = state.problem;
  const r = p.robot?.radius ?? 0.5;
  place("#h-start", p.start.x, p.start.y, r);
  place("#h-goal", p.goal.x, p.goal.y, r);
  place("#h-base", p.cable.base[0], p.cable.base[1], Math.max(0.15, r * 0.4));
  const hd = $("#h-heading");
  if (p.goal.theta !== undefined && p.goal.theta !== null) {
    hd.setAttribute("x1", p.goal.x);
    hd.setAttribute("y1", p.goal.y);
    hd.setAttribute("x2", p.goal.x + 2 * r * Math.cos(p.goal.theta));
    hd.setAttribute("y2", p.goal.y + 2 * r * Math.sin(p.goal.theta));
  } else hd.setAttribute("x2", hd.getAttribute("x1") || 0);
  const body = problemBody();
  $("#deployed-cable").setAttribute("points", pts(body.cable.nodes));
  const th = p.goal.theta;
  $("#pose-readout").textContent =
    `start (${p.start.x.toFixed(2)}, ${p.start.y.toFixed(2)}) · goal (${p.goal.x.toFixed(2)}, ` +
    `${p.goal.y.toFixed(2)}${th === undefined || th === null ? "" : `, ${(th * 180 / Math.PI).toFixed(0)}°`}) · ` +
    `base (${p.cable.base[0].toFixed(2)}, ${p.cable.base[1].toFixed(2)}) · ` +
    `${state.via.length ? `deployed cable, ${state.via.length + 2} nodes` : "cable straight to the robot"}`;
}

function place(sel, x, y, r) {
  const c = $(sel);
  c.setAttribute("cx", x);
  c.setAttribute("cy", y);
  c.setAttribute("r", r);
}

// ---- the reference path (synchronous, on every change) ------------------------------------

let planTimer = null;
function plan(delay = 0) {
  clearTimeout(planTimer);
  planTimer = setTimeout(runPlan, delay);
}

async function runPlan() {
  const seq = ++state.planSeq;
  const banner = $("#feasibility");
  banner.className = "banner";
  banner.dataset.state = "planning";
  try {
    const ref = await api("POST", "/v1/reference-paths", problemBody());
    if (seq !== state.planSeq) return; // a newer edit is being planned
    showError(null);
    state.reference = ref;
    showReference(ref);
  } catch (err) {
    if (seq !== state.planSeq) return;
    state.reference = null;
    $("#ref-path").setAttribute("points", "");
    $("#guide-path").setAttribute("points", "");
    banner.className = "banner bad";
    banner.dataset.state = "error";
    banner.textContent = `Not planned: ${err.message}`;
  }
}

function guideOf(ref) {
  const g = ref.guide;
  if (Array.isArray(g)) return g;
  if (Array.isArray(g?.poses)) return g.poses.map((p) => [p.x, p.y]);
  return g?.path || null;
}

function showReference(ref) {
  const banner = $("#feasibility");
  const cable = ref.cable || {};
  if (ref.feasible) {
    banner.className = "banner ok";
    banner.dataset.state = "feasible";
    banner.textContent =
      `Feasible: class [${(ref.h_signature || []).join(", ")}], path ${ref.length.toFixed(2)} m; ` +
      `the cable needs ${cable.required_length.toFixed(2)} m of ${cable.length} m` +
      (ref.complete === false ? " (bounded search)" : "") + "." +
      (ref.clearance ? ` Clearance kept: ${ref.clearance.kept} m` +
        (ref.clearance.below_margin?.length ? `, below it at ${ref.clearance.below_margin.length} places.` : ".") : "");
  } else {
    banner.className = "banner bad";
    banner.dataset.state = "infeasible";
    banner.textContent = ref.message || "Infeasible: no class fits this cable. Redefine the goal.";
  }
  $("#ref-path").setAttribute("points", pts(ref.reference_path));
  $("#guide-path").setAttribute("points", pts(guideOf(ref)));
  const tbody = $("#candidate-table tbody");
  tbody.replaceChildren();
  for (const c of ref.candidates || []) {
    const need = c.required_cable_length ?? c.required_cable_length_at_least;
    const row = tr([
      `[${c.h_signature.join(", ")}]`,
      c.length?.toFixed(2) ?? "–",
      need === null || need === undefined ? "–" : `${c.required_cable_length === null ? "≥ " : ""}${need.toFixed(2)}`,
      c.feasible ? "yes" : "no",
    ]);
    if (JSON.stringify(c.h_signature) === JSON.stringify(ref.h_signature)) row.className = "selected";
    tbody.append(row);
  }
}

function tr(cells) {
  const row = document.createElement("tr");
  for (const c of cells) {
    const td = document.createElement("td");
    if (c instanceof Node) td.append(c);
    else td.textContent = c;
    row.append(td);
  }
  return row;
}

// ---- editing on the map ---------------------------------------------------------------------

function worldPoint(ev) {
  const pt = new DOMPoint(ev.clientX, ev.clientY).matrixTransform($("#world").getScreenCTM().inverse());
  const [x0, y0, x1, y1] = state.bounds; // the map in its own frame
  return [Math.min(Math.max(pt.x, x0), x1), Math.min(Math.max(pt.y, y0), y1)];
}

function applyTool(tool, [x, y], dragging) {
  const p = state.problem;
  if (tool === "start") Object.assign(p.start, { x, y });
  else if (tool === "goal") Object.assign(p.goal, { x, y });
  else if (tool === "heading") p.goal.theta = Math.atan2(y - p.goal.y, x - p.goal.x);
  else if (tool === "base") p.cable.base = [x, y];
  else if (tool === "cable") {
    const last = state.via.at(-1) || p.cable.base;
    if (!dragging || Math.hypot(x - last[0], y - last[1]) > 0.25) state.via.push([x, y]);
  }
  if (!dragging) clearPlans(); // the tracked plans were for the problem before this edit
  drawProblem();
}

function setupEditing() {
  const svg = $("#map");
  let drag = null;
  svg.addEventListener("pointerdown", (ev) => {
    if (!state.problem) return;
    const handle = { "h-start": "start", "h-goal": "goal", "h-base": "base" }[ev.target.id];
    drag = handle || document.querySelector("input[name=tool]:checked").value;
    svg.setPointerCapture(ev.pointerId);
    applyTool(drag, worldPoint(ev), false);
  });
  svg.addEventListener("pointermove", (ev) => {
    if (!drag) return;
    applyTool(drag, worldPoint(ev), true);
    plan(150);
  });
  const end = () => {
    if (drag) plan();
    drag = null;
  };
  svg.addEventListener("pointerup", end);
  svg.addEventListener("pointercancel", end);
}

// ---- maps -----------------------------------------------------------------------------------

async function loadMaps() {
  const maps = await api("GET", "/v1/maps");
  const sel = $("#map-select");
  sel.replaceChildren();
  for (const m of maps) {
    const o = document.createElement("option");
    // a bundled problem by name; a stored map (POST /v1/maps, say a SLAM map) by its id
    o.value = m.stored ? m.id : m.name;
    o.textContent = m.stored
      ? `${m.name || m.id} (stored map, ${m.obstacles} obstacles)`
      : `${m.name}${m.scenario ? ` (scenario ${m.scenario})` : ""}`;
    o.title = m.description || m.id || "";
    sel.append(o);
  }
  if (maps.length) await selectMap(sel.options[0].value);
}

async function selectMap(name) {
  const m = await api("GET", `/v1/maps/${encodeURIComponent(name)}`);
  if (m.problem) return setProblem(m.problem); // an answer that wraps its problem
  if (m.start) return setProblem(m); // a bundled problem
  setProblem(problemOn(m.map)); // a stored map: the robot, goal and base still to be placed
}

// A first problem on a stored map, for the operator to edit: start, goal and cable base on
// the middle row of the free space's outer wall (else of the grid), a small robot (0.15 m,
// a TurtleBot's size), and a cable as long as the map's diagonal; positions in the map's
// frame, as the API takes them.
function problemOn(map) {
  const [ox, oy, yaw] = map.frame?.origin || [0, 0, 0];
  const wall = map.boundary?.vertices || map.boundary;
  const box = Array.isArray(wall) && wall.length > 2 ? wall : [[0, 0], [map.width, map.height]];
  const [x0, x1] = [Math.min(...box.map((q) => q[0])), Math.max(...box.map((q) => q[0]))];
  const [y0, y1] = [Math.min(...box.map((q) => q[1])), Math.max(...box.map((q) => q[1]))];
  const at = (fx, fy) => {
    const x = x0 + fx * (x1 - x0), y = y0 + fy * (y1 - y0);
    return [ox + Math.cos(yaw) * x - Math.sin(yaw) * y, oy + Math.sin(yaw) * x + Math.cos(yaw) * y];
  };
  const [sx, sy] = at(0.35, 0.5), [gx, gy] = at(0.65, 0.5);
  return {
    map,
    robot: { radius: 0.15 },
    start: { x: sx, y: sy },
    goal: { x: gx, y: gy },
    cable: { base: at(0.3, 0.5), length: Math.round(Math.hypot(map.width, map.height)) },
  };
}

// ---- training jobs and their live progress ------------------------------------------------

async function submitJob() {
  showError(null);
  const training = {
    preset: $("#preset").value,
    total_timesteps: Number($("#timesteps").value),
    seed: Number($("#seed").value),
  };
  const starts = $("#learning-starts").value;
  if (starts !== "") training.learning_starts = Number(starts);
  try {
    const job = await api("POST", "/v1/training-jobs", { problem: problemBody(), training });
    watchJob(job);
    refreshJobs();
  } catch (err) {
    showError(err);
  }
}

function showJob(job) {
  state.job = job;
  $("#job-box").hidden = false;
  $("#job-id").textContent = `${job.id} · ${job.status}`;
  const p = job.progress || {};
  $("#job-bar").value = p.fraction || 0;
  const rate = p.goal_reached_rate === null || p.goal_reached_rate === undefined ? "–" : `${(100 * p.goal_reached_rate).toFixed(0)} %`;
  const eta = p.eta_s === null || p.eta_s === undefined ? "–" : `${Math.round(p.eta_s)} s`;
  $("#job-progress").textContent =
    `${job.status}${p.stage ? ` (${p.stage})` : ""}: steps ${p.timesteps ?? 0} / ${p.total_timesteps ?? "?"}, ` +
    `episodes ${p.episodes ?? 0}, goal rate ${rate}, ETA ${eta}`;
  $("#job-cancel").disabled = !["queued", "running"].includes(job.status);
}

// EventSource cannot send an Authorization header, so the stream is read with fetch().
async function watchJob(job) {
  state.watch?.abort();
  const ctl = new AbortController();
  state.watch = ctl;
  showJob(job);
  try {
    const r = await fetch(`/v1/training-jobs/${job.id}/events`, {
      headers: headers({ Accept: "text/event-stream" }),
      signal: ctl.signal,
    });
    if (!r.ok) throw new Error(`events: HTTP ${r.status}`);
    const reader = r.body.pipeThrough(new TextDecoderStream()).getReader();
    let buf = "";
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buf += value.replaceAll("\r\n", "\n");
      let i;
      while ((i = buf.indexOf("\n\n")) >= 0) {
        onEvent(buf.slice(0, i));
        buf = buf.slice(i + 2);
      }
    }
  } catch (err) {
    if (err.name !== "AbortError") showError(err);
  }
}

function onEvent(block) {
  let name = "message";
  const data = [];
  for (const line of block.split("\n")) {
    if (line.startsWith("event:")) name = line.slice(6).trim();
    else if (line.startsWith("data:")) data.push(line.slice(5).trimStart());
  }
  if (!data.length) return; // a keep-alive comment
  const d = JSON.parse(data.join("\n"));
  state.sseEvents += 1;
  state.sseLog.push([name, name === "progress" ? d.timesteps : d.status]);
  $("#job-box").dataset.sseEvents = state.sseEvents;
  if (name === "state") showJob({ ...state.job, status: d.status });
  else if (name === "progress") showJob({ ...state.job, progress: d });
  else if (name === "result") {
    showJob(d);
    showResult(d);
    refreshJobs();
  }
}

async function cancelJob() {
  if (!state.job) return;
  try {
    showJob(await api("DELETE", `/v1/training-jobs/${state.job.id}`));
  } catch (err) {
    showError(err);
  }
}

async function refreshJobs() {
  try {
    const page = await api("GET", "/v1/training-jobs?limit=20");
    const tbody = $("#jobs tbody");
    tbody.replaceChildren();
    for (const j of page.items) {
      const pol = j.result?.policy_id;
      const link = document.createElement("a");
      if (pol) {
        link.textContent = "download";
        link.href = `/v1/policies/${pol}/download`;
        link.addEventListener("click", (ev) => {
          ev.preventDefault();
          ev.stopPropagation();
          download(pol);
        });
      }
      const row = tr([j.id.slice(4, 12), j.status, `${j.progress?.timesteps ?? 0}`, pol ? link : "–"]);
      row.dataset.id = j.id;
      row.addEventListener("click", () => openJob(j.id));
      tbody.append(row);
    }
  } catch (err) {
    showError(err);
  }
}

async function openJob(id) {
  const job = await api("GET", `/v1/training-jobs/${id}`);
  if (job.problem) setProblem(job.problem);
  if (["queued", "running"].includes(job.status)) watchJob(job);
  else {
    showJob(job);
    showResult(job);
  }
}

// With an API key the download needs its header, so it goes through fetch and a blob URL.
async function download(policyId) {
  try {
    const r = await fetch(`/v1/policies/${policyId}/download`, { headers: headers({ Accept: "application/zip" }) });
    if (!r.ok) throw new Error(`download: HTTP ${r.status}`);
    const url = URL.createObjectURL(await r.blob());
    const a = Object.assign(document.createElement("a"), { href: url, download: `${policyId}.zip` });
    a.click();
    setTimeout(() => URL.revokeObjectURL(url), 10_000);
  } catch (err) {
    showError(err);
  }
}

// ---- plans, tracked: the policy's plan beside the reference path and the guide ----------

function clearPlans() {
  state.lastTrack = null;
  $("#compare").replaceChildren();
  $("#compare-table tbody").replaceChildren();
  setTrace(null);
}

async function showResult(job) {
  const res = job.result;
  if (!res) {
    if (job.error) showError(new Error(`job ${job.status}: ${job.error.message}`));
    return;
  }
  const problem = job.problem || problemBody();
  const plans = [["planned (policy)", res.planned_path, "planned"]];
  if (res.reference_path?.length) plans.push(["reference path", res.reference_path, "ref"]);
  if (res.guide_path?.length) plans.push(["guide", res.guide_path, "guide"]);
  if (res.fallback?.path?.length) plans.push(["fallback", res.fallback.path, "guide"]);
  await trackAll(problem, plans);
}

async function trackAll(problem, plans) {
  clearPlans();
  const g = $("#compare");
  const tbody = $("#compare-table tbody");
  for (const [label, path, cls] of plans) {
    if (!path || path.length < 2) continue;
    const line = document.createElementNS(SVG, "polyline");
    line.setAttribute("class", cls);
    line.setAttribute("points", pts(path));
    line.dataset.label = label;
    g.append(line);
    try {
      const ev = await api("POST", "/v1/evaluations", { problem, path, record_trace: true });
      const m = ev.metrics;
      const row = tr([label, m.path_length.toFixed(2), m.time_s.toFixed(1), (m.n_co_per_min + m.n_cr_per_min).toFixed(2), m.reached_goal ? "reached" : m.termination]);
      row.addEventListener("click", () => setTrace(ev.trace, ev));
      tbody.append(row);
      // Play back the first plan that reaches the goal (the policy's when it does).
      if (!state.trace || (m.reached_goal && !state.lastTrack?.metrics.reached_goal)) setTrace(ev.trace, ev);
    } catch (err) {
      tbody.append(tr([label, "–", "–", "–", err.message]));
    }
  }
}

function setTrace(trace, evaluation) {
  state.trace = trace;
  if (evaluation) state.lastTrack = evaluation;
  $("#cable-previous").disabled = !state.lastTrack;
  const slider = $("#pb-slider");
  const n = trace?.steps?.length || 0;
  slider.max = Math.max(0, n - 1);
  slider.value = 0;
  slider.disabled = $("#pb-play").disabled = n === 0;
  const contacts = $("#pb-contacts");
  contacts.replaceChildren();
  for (const s of trace?.steps || []) {
    if (s.cable_obstacle || s.cable_robot || s.robot_obstacle) {
      const c = document.createElementNS(SVG, "circle");
      c.setAttribute("cx", s.pose[0]);
      c.setAttribute("cy", s.pose[1]);
      c.setAttribute("r", (trace.robot_radius || 0.5) * 0.25);
      contacts.append(c);
    }
  }
  showStep(0);
}

function showStep(i) {
  const s = state.trace?.steps?.[i];
  const robot = $("#pb-robot");
  if (!s) {
    robot.setAttribute("r", 0);
    $("#pb-cable").setAttribute("points", "");
    $("#pb-heading").setAttribute("x2", $("#pb-heading").getAttribute("x1") || 0);
    $("#pb-label").textContent = "";
    return;
  }
  const [x, y, th] = s.pose;
  const r = state.trace.robot_radius || 0.5;
  place("#pb-robot", x, y, r);
  const hd = $("#pb-heading");
  hd.setAttribute("x1", x);
  hd.setAttribute("y1", y);
  hd.setAttribute("x2", x + r * Math.cos(th));
  hd.setAttribute("y2", y + r * Math.sin(th));
  $("#pb-cable").setAttribute("points", pts(s.cable));
  const flags = ["cable_obstacle", "cable_robot", "robot_obstacle", "tether_limit"].filter((f) => s[f]);
  $("#pb-label").textContent = `t = ${s.t.toFixed(1)} s${flags.length ? ` · ${flags.join(", ")}` : ""}`;
}

let playing = null;
function play() {
  if (playing) {
    clearInterval(playing);
    playing = null;
    $("#pb-play").textContent = "▶ play";
    return;
  }
  const slider = $("#pb-slider");
  if (Number(slider.value) >= Number(slider.max)) slider.value = 0;
  $("#pb-play").textContent = "❚❚ pause";
  const dt = 1000 * (state.trace.dt || 0.1) * (state.trace.stride || 1);
  playing = setInterval(() => {
    const i = Number(slider.value) + 1;
    if (i > Number(slider.max)) return play();
    slider.value = i;
    showStep(i);
  }, Math.max(16, dt / 2)); // twice real time
}

function cableFromPreviousLeg() {
  const ev = state.lastTrack;
  if (!ev) return;
  clearPlans();
  // The next leg starts where the tracked one ended, with the cable as it was left.
  const [x, y, theta] = ev.metrics.final_pose;
  Object.assign(state.problem.start, { x, y, theta });
  state.via = ev.final_cable.slice(1);
  drawProblem();
  plan();
}

// ---- missions: legs one after another, the cable state carried by the server ------------

function showMission(m, note = "") {
  state.mission = m;
  const c = m.state?.cable || {};
  $("#mission-state").textContent =
    `${m.id} · ${m.legs.length} leg(s) · cable class [${(c.h_signature || []).join(", ")}]` +
    (c.taut_length !== undefined ? `, taut ${c.taut_length.toFixed(2)} m` : "") +
    (c.remaining_length !== undefined ? `, ${c.remaining_length.toFixed(2)} m left` : "") + note;
  $("#mission-leg").disabled = false;
  $("#mission-drive").disabled = m.open_leg === null || m.open_leg === undefined;
}

async function startMission() {
  try {
    const p = problemBody();
    const body = { map: p.map, cable: p.cable, start: p.start };
    if (p.robot) body.robot = p.robot;
    showMission(await api("POST", "/v1/missions", body));
    showError(null);
  } catch (err) {
    showError(err);
  }
}

async function planLeg() {
  const m = state.mission;
  if (!m) return;
  try {
    const goal = { x: state.problem.goal.x, y: state.problem.goal.y };
    const leg = await api("POST", `/v1/missions/${m.id}/legs`, { goal });
    showReference(leg);
    if (!leg.feasible && leg.advice) {
      const a = leg.advice;
      $("#feasibility").textContent +=
        ` Advice: ${a.kind}${a.via_point ? ` via (${a.via_point.map((v) => v.toFixed(2)).join(", ")})` : ""}` +
        `${a.h_signature ? ` in class [${a.h_signature.join(", ")}]` : ""}.`;
    }
    showMission(await api("GET", `/v1/missions/${m.id}`));
  } catch (err) {
    showError(err);
  }
}

async function legDriven() {
  const m = state.mission;
  if (!m) return;
  try {
    const after = await api("POST", `/v1/missions/${m.id}/progress`, { planned: true });
    // The next leg starts where the robot is now, with the cable the server says it left.
    const st = after.state;
    const [x, y, theta] = st.pose;
    Object.assign(state.problem.start, { x, y, theta });
    state.via = (st.cable?.nodes || []).slice(1);
    clearPlans();
    drawProblem();
    showMission(after);
    plan();
  } catch (err) {
    showError(err);
  }
}

// ---- wiring ----------------------------------------------------------------------------------

function init() {
  const key = $("#api-key");
  key.value = sessionStorage.getItem("tcfpp-api-key") || "";
  key.addEventListener("change", () => {
    sessionStorage.setItem("tcfpp-api-key", key.value.trim());
    loadMaps().catch(showError);
    refreshJobs();
  });
  $("#map-select").addEventListener("change", (ev) => selectMap(ev.target.value).catch(showError));
  $("#map-file").addEventListener("change", async (ev) => {
    const file = ev.target.files[0];
    if (!file) return;
    try {
      const data = JSON.parse(await file.text());
      setProblem(data.problem || data);
    } catch (err) {
      showError(new Error(`${file.name}: ${err.message}`));
    }
  });
  $("#cable-length").addEventListener("input", () => plan(250));
  $("#clearance").addEventListener("input", () => plan(250));
  $("#cable-clear").addEventListener("click", () => {
    state.via = [];
    drawProblem();
    plan();
  });
  $("#cable-previous").addEventListener("click", cableFromPreviousLeg);
  $("#job-submit").addEventListener("click", submitJob);
  $("#job-cancel").addEventListener("click", cancelJob);
  $("#jobs-refresh").addEventListener("click", refreshJobs);
  $("#mission-start").addEventListener("click", startMission);
  $("#mission-leg").addEventListener("click", planLeg);
  $("#mission-drive").addEventListener("click", legDriven);
  $("#track-ref").addEventListener("click", () => {
    if (!state.reference?.feasible) return;
    const plans = [["reference path", state.reference.reference_path, "ref"]];
    const guide = guideOf(state.reference);
    if (guide) plans.push(["guide", guide, "guide"]);
    trackAll(problemBody(), plans);
  });
  $("#pb-slider").addEventListener("input", (ev) => showStep(Number(ev.target.value)));
  $("#pb-play").addEventListener("click", play);
  setupEditing();
  loadMaps().catch(showError);
  refreshJobs();
}

init();

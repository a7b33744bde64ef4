// hammr console: plain JavaScript, no build step. Every request carries the access token.
"use strict";
const token = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);
let plan = null;      // the plan shown: its digest is what an approval names
let grounded = null;  // the grounded view shown for it

async function api(path, body) {
  const options = body === undefined
    ? { headers: { "X-Hammr-Token": token } }
    : { method: "POST", headers: { "X-Hammr-Token": token, "Content-Type": "application/json" },
        body: JSON.stringify(body) };
  const response = await fetch(path, options);
  const data = await response.json();
  if (!response.ok) throw new Error(data.error || response.statusText);
  return data;
}

function showError(err) {
  $("error").hidden = !err;
  $("error").textContent = err ? String(err.message || err) : "";
}

function li(text, cls) {
  const item = document.createElement("li");
  item.textContent = text;
  if (cls) item.className = cls;
  return item;
}

function row(cells) {
  const tr = document.createElement("tr");
  for (const c of cells) { const td = document.createElement("td"); td.textContent = c; tr.append(td); }
  return tr;
}

function fmt(v) { return v.map((x) => x.toFixed(3)).join(", "); }
// A yaw (rad, about +z of the robot base frame) in whole degrees; a round object has none.
function deg(rad) { return rad === null || rad === undefined ? "round" : `${Math.round(rad * 180 / Math.PI)} deg`; }

function showPlan(p) {
  plan = p;
  $("plan").hidden = false;
  $("plan-version").textContent = "v" + p.version;
  $("plan-digest").textContent = p.digest.slice(0, 12);
  $("plan-digest").title = p.digest;
  $("plan-status").textContent = p.status.replace("_", " ");
  $("plan-risk").textContent = `${p.task}: risk ${p.risk} (${p.risk_reason})`;
  $("plan-steps").replaceChildren(...p.steps.map((s) =>
    li(`${s.primitive}${s.target ? " " + s.target : ""}: ${s.justification}`)));
  $("plan-params").tBodies[0].replaceChildren(...p.parameters.map((q) =>
    row([q.name, `${q.value} ${q.unit}`, q.range, q.description])));
  $("plan-history").replaceChildren(...p.history.map((h) =>
    li(`v${h.version} "${h.request}": ${h.changes.join("; ")}`)));
  const open = p.status === "awaiting_approval";
  $("approve-btn").disabled = !open;
  $("reject-btn").disabled = !open;
}

function showGrounded(g) {
  grounded = g;
  $("grounded").hidden = false;
  $("grounded-digest").textContent = g.digest.slice(0, 12);
  if (g.image) $("grounded-image").src = g.image;
  $("grounded-objects").tBodies[0].replaceChildren(...g.objects.map((o) =>
    row([o.key, fmt(o.position), deg(o.yaw), o.confidence.toFixed(2)])));
  $("grounded-steps").replaceChildren(...g.steps.map((s) => li(s.gripper
    ? `${s.primitive}: gripper ${s.gripper}`
    : `${s.primitive}${s.object ? " on " + s.object : ""}: tool to (${fmt(s.tool_goal)}) at ${s.speed.toFixed(2)} m/s`
      + (s.yaw === null || s.yaw === undefined ? "" : `, tool yaw ${deg(s.yaw)}`)
      + (s.stack_top === null || s.stack_top === undefined ? ""
        : `; onto the stack top at z ${s.stack_top.toFixed(3)} (${[s.object, ...s.stack_below].join(" + ")}, as measured)`))));
}

async function ground() {
  const digest = plan.digest;
  $("grounded").hidden = true;
  grounded = null;
  try {
    const g = await api("api/ground", { digest });
    if (plan && plan.digest === digest) showGrounded(g);
  } catch (err) { showError(err); }
  refreshAudit();
}

async function submitPlan(event) {
  event.preventDefault();
  showError(null);
  $("result").hidden = true;
  try {
    showPlan(await api("api/plan", { command: $("command").value }));
    ground();
  } catch (err) { showError(err); }
}

async function submitEdit(event) {
  event.preventDefault();
  showError(null);
  try {
    showPlan(await api("api/edit", { digest: plan.digest, text: $("edit").value }));
    $("edit").value = "";
    ground();
  } catch (err) { showError(err); }
}

async function approve() {
  showError(null);
  try {
    await api("api/approve", { digest: plan.digest, approver: $("approver").value,
                               grounded_digest: grounded ? grounded.digest : null });
    $("approve-btn").disabled = $("reject-btn").disabled = true;
    $("plan-status").textContent = "approved";
  } catch (err) { showError(err); }
  refreshAudit();
}

async function reject() {
  showError(null);
  try {
    showPlan(await api("api/reject", { digest: plan.digest, reason: $("reason").value,
                                       approver: $("approver").value }));
  } catch (err) { showError(err); }
  refreshAudit();
}

async function resetScene() {
  showError(null);
  try {
    await api("api/scene", {});
    $("scene-btn").dataset.loaded = Number($("scene-btn").dataset.loaded || 0) + 1;
  } catch (err) { showError(err); }
  refreshAudit();
}

async function stop() {
  try { await api("api/stop", { approver: $("approver").value }); } catch (err) { showError(err); }
  refreshAudit();
}

function showResult(r) {
  $("result").hidden = false;
  const verdict = r.success ? "success" : r.stopped_by ? "stopped" : "failed";
  $("result-text").textContent = verdict + (r.stopped_by ? ` by ${r.stopped_by}` : "")
    + (r.error ? ` (${r.error})` : "")
    + (r.solved === null || r.solved === undefined ? "" : `; task solved: ${r.solved}`) + (r.sim_time !== undefined ? `; ${r.sim_time} s of robot time` : "");
  $("result-text").dataset.verdict = verdict;
  $("result-actions").replaceChildren(...r.actions.map((a) =>
    li(`${a.primitive}${a.target ? " " + a.target : ""}: ${a.success ? "ok" : a.detail}`)));
}

// The plan's badge after its run: executed to the end, stopped (the operator's stop or an
// interruption), or halted (a step failed, a fault, the scene left the approved tolerance).
function outcomeBadge(r) {
  if (r.success) return "executed";
  return r.stopped_by || r.halted_by === "interrupted" ? "stopped" : "halted";
}

let lastFinished = null;
function showStatus(s) {
  $("holder").textContent = "robot held by: " + (s.holder || "nobody");
  $("task").textContent = s.task ? "scene: " + s.task : "no scene";
  if (!$("approver").value) $("approver").value = s.operator;
  const e = s.episode;
  const items = document.querySelectorAll("#plan-steps li");
  items.forEach((item, i) => item.classList.toggle("current", e.status === "running" && plan
    && plan.digest === e.digest && i + 1 === e.current_step));
  if (e.status === "running") {
    $("episode").textContent = `running: step ${e.current_step} of ${e.steps} (approved by ${e.approver})`;
  } else if (e.status === "finished") {
    $("episode").textContent = "finished";
    if (lastFinished !== e.started) {
      lastFinished = e.started;
      showResult(e.result);
      if (plan && plan.digest === e.digest) $("plan-status").textContent = outcomeBadge(e.result);
      refreshAudit();
    }
  } else {
    $("episode").textContent = "idle";
  }
}

async function refreshAudit() {
  try {
    const a = await api("api/audit");
    const kept = `${a.keyed ? "keyed" : "UNKEYED"}, ${a.anchored ? "anchored" : "not anchored"}`;
    $("audit-status").textContent = a.verified ? `verified (${a.records} records, ${kept})` : `BROKEN: ${a.problem}`;
    $("audit-status").title = `${a.path}\nhead ${a.head}${a.anchor ? `\nanchor ${a.anchor}` : ""}`;
    $("audit-status").className = "chip " + (a.verified ? "ok" : "bad");
    $("audit").replaceChildren(...a.session.map((r) => li(`#${r.seq} ${r.event} ${r.summary}`)));
    $("audit").scrollTop = $("audit").scrollHeight;
  } catch (err) { showError(err); }
}

let frames = 0;
let since = performance.now();
function connect() {
  const source = new EventSource("api/stream?token=" + encodeURIComponent(token));
  source.addEventListener("state", (event) => {
    const data = JSON.parse(event.data);
    showStatus(data.status);
    if (data.frame) {
      $("live").src = "data:image/jpeg;base64," + data.frame.jpeg;
      $("live").dataset.seq = data.frame.seq;
      frames += 1;
      const now = performance.now();
      if (now - since > 1000) {
        $("live-info").textContent = `${(frames * 1000 / (now - since)).toFixed(1)} frames/s, sim t=${data.frame.sim_time} s`;
        frames = 0; since = now;
      }
    }
  });
}

$("command-form").addEventListener("submit", submitPlan);
$("edit-form").addEventListener("submit", submitEdit);
$("approve-btn").addEventListener("click", approve);
$("reject-btn").addEventListener("click", reject);
$("stop").addEventListener("click", stop);
$("scene-btn").addEventListener("click", resetScene);
api("api/status").then(showStatus).catch(showError);
refreshAudit();
connect();

// The control interface: units with state and live parameters, logs, topics with their rates.
"use strict";

const $ = (id) => document.getElementById(id);
const LEVELS = { DEBUG: 10, INFO: 20, WARNING: 30, ERROR: 40, CRITICAL: 50 };
const records = [];
const editing = new Set();

function showLogs() {
  const min = LEVELS[$("level").value], needle = $("filter").value.toLowerCase();
  const box = $("logs");
  const atBottom = box.scrollHeight - box.scrollTop - box.clientHeight < 30;
  box.replaceChildren();
  for (const r of records) {
    if (LEVELS[r.level] < min) continue;
    const text = `${new Date(r.stamp * 1000).toLocaleTimeString()} ${r.level} ${r.logger}: ${r.text}`;
    if (needle && !text.toLowerCase().includes(needle)) continue;
    const div = document.createElement("div");
    div.className = r.level; div.textContent = text; box.appendChild(div);
  }
  if (atBottom) box.scrollTop = box.scrollHeight;
}

function addRecord(r) {
  records.push(r);
  if (records.length > 2000) records.shift();
}

function paramCell(ros, unit, p) {
  const span = document.createElement("div");
  span.className = "param";
  span.title = p.doc;
  const label = document.createElement("label");
  label.textContent = `${p.name} `;
  const input = document.createElement("input");
  input.dataset.unit = unit; input.dataset.name = p.name;
  if (p.kind === "bool") { input.type = "checkbox"; input.checked = p.value; }
  else { input.value = p.value; }
  const key = `${unit}.${p.name}`;
  input.addEventListener("focus", () => editing.add(key));
  input.addEventListener("blur", () => editing.delete(key));
  const apply = async () => {
    const value = p.kind === "bool" ? input.checked : input.value;
    try {
      const r = await ros.call("/apprentice/station/set_parameter", { unit, name: p.name, value });
      $("param-message").className = ""; $("param-message").textContent = r.message;
    } catch (err) {
      $("param-message").className = "error"; $("param-message").textContent = err.message;
    }
  };
  input.addEventListener(p.kind === "bool" ? "change" : "keydown", (e) => {
    if (p.kind === "bool" || e.key === "Enter") apply();
  });
  label.appendChild(input);
  const range = p.minimum != null ? ` [${p.minimum}, ${p.maximum}]` : "";
  label.appendChild(document.createTextNode(range));
  span.appendChild(label);
  return span;
}

(async () => {
  const { ros } = await Station.connect();
  ros.onconnection = (up) => {
    $("connection").className = `conn ${up ? "ok" : "down"}`;
    $("connection").textContent = up ? "connected" : "reconnecting";
  };
  $("stop").addEventListener("click", () => ros.call("/apprentice/stop").catch(() => {}));
  $("level").addEventListener("change", showLogs);
  $("filter").addEventListener("input", showLogs);

  ros.subscribe("/apprentice/station/log", (r) => { addRecord(r); showLogs(); });
  const history = await ros.call("/apprentice/station/logs");
  for (const r of history.records) addRecord(r);
  records.sort((a, b) => a.stamp - b.stamp);
  showLogs();

  ros.subscribe("/apprentice/station/status", (s) => {
    const body = $("units").tBodies[0];
    const focused = document.activeElement;
    if (focused && focused.dataset && focused.dataset.unit) return;  // do not redraw under the operator's typing
    body.replaceChildren();
    for (const u of s.units) {
      const row = body.insertRow();
      row.insertCell().textContent = u.name;
      const state = row.insertCell();
      state.textContent = u.state + (u.error ? ` (${u.error})` : "");
      state.className = `state-${u.state}`;
      const cell = row.insertCell();
      for (const p of u.parameters) cell.appendChild(paramCell(ros, u.name, p));
    }
    const topics = $("topics").tBodies[0];
    topics.replaceChildren();
    for (const [name, rate] of Object.entries(s.topics)) {
      const row = topics.insertRow();
      row.insertCell().textContent = `/apprentice/${name}`;
      row.insertCell().textContent = rate.toFixed(1);
    }
  });
})();

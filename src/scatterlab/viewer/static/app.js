// ScatterLab viewer page: sliders and camera drive the render worker; frames stream over a WebSocket.
const token = new URLSearchParams(location.search).get("token");
const withToken = (path) => token ? path + (path.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(token) : path;
const $ = (id) => document.getElementById(id);
const SLIDERS = {
  juice: [["concentration", "particles [g/l]", 0.01], ["storage_days", "storage [days]", 0.5],
          ["soluble_solids", "soluble solids [g/dl]", 0.25], ["glass_absorption_scale", "glass absorption ×", 0.5]],
  translucent: [["size_m", "object size [m]", 0.001], ["light_azimuth_deg", "light azimuth [°]", 1],
                ["light_elevation_deg", "light elevation [°]", 1]],
};
const TITLES = { juice: "cloudy apple juice", translucent: "translucent object (scattered-radiosity maps)" };
const SLIDER_MAX = { concentration: 5, soluble_solids: 30, glass_absorption_scale: 50, size_m: 0.5 };
let state = {}, ranges = {}, choices = {}, mode = "juice", distanceField = "distance_m", ws, patch = null, lastUrl = null;

function showError(message) { $("error").textContent = message || ""; }

function send(changes, moving = false) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify({ type: "state", changes, moving }));
}

function buildControls() {
  const box = $("controls");
  for (const [name, options] of Object.entries(choices)) {  // pickers (the material)
    const select = Object.assign(document.createElement("select"), { id: "choice-" + name });
    for (const option of options) select.append(Object.assign(document.createElement("option"), { value: option, textContent: option }));
    select.value = state[name];
    select.addEventListener("change", () => send({ [name]: select.value }));
    box.append(Object.assign(document.createElement("label"), { textContent: name }), select, document.createElement("span"));
  }
  for (const [name, label, step] of SLIDERS[mode]) {
    const [lo, hi] = ranges[name];
    const value = document.createElement("span");
    const input = Object.assign(document.createElement("input"), {
      type: "range", id: "slider-" + name, min: lo, max: Math.min(hi, SLIDER_MAX[name] ?? hi), step, value: state[name] });
    value.textContent = Number(state[name]).toFixed(2);
    input.addEventListener("input", () => { value.textContent = Number(input.value).toFixed(2); send({ [name]: Number(input.value) }); });
    box.append(Object.assign(document.createElement("label"), { textContent: label }), input, value);
  }
}

function connect() {
  ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + withToken("/ws"));
  ws.binaryType = "blob";
  let pending = null;
  ws.onmessage = (event) => {
    if (typeof event.data !== "string") {
      const url = URL.createObjectURL(event.data);
      $("render").src = url;
      if (lastUrl) URL.revokeObjectURL(lastUrl);
      lastUrl = url;
      if (pending && pending.map_frames !== undefined) $("stats").textContent =
        `${pending.spp} frames · maps of ${pending.map_frames} frames (kept: ${pending.kept}) · ` +
        `${pending.ms_per_frame.toFixed(0)} ms/frame · ${pending.elapsed_s.toFixed(1)} s · change #${pending.version}`;
      else if (pending) $("stats").textContent =
        `${pending.spp} spp${pending.preview ? " (preview)" : ""} · ${(pending.samples_per_second / 1e6).toFixed(2)} M samples/s · ` +
        `${pending.elapsed_s.toFixed(1)} s · change #${pending.version}`;
      return;
    }
    const message = JSON.parse(event.data);
    if (message.type === "frame") pending = message;
    else if (message.type === "state") { state = message.state; showError(""); }
    else if (message.type === "error") showError(message.message);
  };
  ws.onclose = () => { $("stats").textContent = "disconnected — reload the page"; };
}

// orbit with the mouse; in patch mode, drag a rectangle instead
let drag = null, idle = null;
$("render").addEventListener("mousedown", (e) => { drag = { x: e.offsetX, y: e.offsetY, az: state.azimuth_deg, el: state.elevation_deg }; });
window.addEventListener("mouseup", (e) => {
  if (drag && $("patchmode").checked) finishPatch(e);
  if (drag && !$("patchmode").checked) send({}, false);
  drag = null;
});
$("render").addEventListener("mousemove", (e) => {
  if (!drag) return;
  if ($("patchmode").checked) { drawPatch(drag.x, drag.y, e.offsetX, e.offsetY); return; }
  const az = drag.az - (e.offsetX - drag.x) * 0.4;
  const [elLo, elHi] = ranges.elevation_deg;
  const el = Math.max(elLo, Math.min(elHi, drag.el + (e.offsetY - drag.y) * 0.3));
  send({ azimuth_deg: Math.max(-360, Math.min(360, az)), elevation_deg: el }, true);
});
$("render").addEventListener("wheel", (e) => {
  e.preventDefault();
  const [lo, hi] = ranges[distanceField];
  const distance = Math.max(lo, Math.min(hi, state[distanceField] * (e.deltaY > 0 ? 1.05 : 1 / 1.05)));
  send({ [distanceField]: distance }, true);
  clearTimeout(idle);
  idle = setTimeout(() => send({}, false), 300);
}, { passive: false });

function drawPatch(x0, y0, x1, y1) {
  const box = $("patch");
  Object.assign(box.style, { display: "block", left: Math.min(x0, x1) + "px", top: Math.min(y0, y1) + "px",
    width: Math.abs(x1 - x0) + "px", height: Math.abs(y1 - y0) + "px" });
  patch = [Math.min(x0, x1), Math.min(y0, y1), Math.max(1, Math.abs(x1 - x0)), Math.max(1, Math.abs(y1 - y0))].map(Math.round);
}
function finishPatch() { updateMetrics(); }

async function api(path, options) {
  const response = await fetch(withToken(path), options);
  if (!response.ok) {
    let message = response.statusText;
    try { message = (await response.json()).error; } catch (_) {}
    throw new Error(message);
  }
  return response;
}

async function updateMetrics() {
  try {
    const query = patch ? "?patch=" + patch.join(",") : "";
    const result = await (await api("/api/compare" + query)).json();
    $("metrics").textContent = `RMSE ${result.rmse.toFixed(4)} · SSIM ${result.ssim.toFixed(4)} over ${result.pixels} px (${result.spp} spp)`;
    showError("");
  } catch (err) { showError(err.message); }
}

async function refreshReference() {
  const mode = $("mode").value;
  const path = mode === "side" ? "/api/photo.jpg" : "/api/view?mode=" + mode;
  try {
    const blob = await (await api(path + (path.includes("?") ? "&" : "?") + "t=" + Date.now())).blob();
    $("reference").src = URL.createObjectURL(blob);
    $("reference").style.display = "block";
  } catch (err) { showError(err.message); }
}

$("photo").addEventListener("change", async () => {
  const file = $("photo").files[0];
  if (!file) return;
  try {
    await api("/api/photo", { method: "POST", body: file });
    await refreshReference();
    await updateMetrics();
  } catch (err) { showError(err.message); }
});
$("mode").addEventListener("change", refreshReference);
setInterval(() => { if ($("reference").style.display === "block" && $("mode").value !== "side") refreshReference(); }, 3000);

for (const [id, name] of [["save-exr", "image.exr"], ["save-png", "image.png"], ["save-json", "scene.json"]])
  $(id).href = withToken("/api/save/" + name);

(async () => {
  try {
    const info = await (await api("/api/state")).json();
    state = info.state; ranges = info.ranges; choices = info.choices; mode = info.mode; distanceField = info.distance_field;
    $("title").textContent = "ScatterLab — " + TITLES[mode];
    buildControls();
    connect();
  } catch (err) { showError(err.message); }
})();

// Replays a stored trial: frames re-stepped by the server, with play/pause, speed, scrubber.
import { addMessage, showStart, showState, view } from "./panel.js";

const $ = id => document.getElementById(id);
let data = null, frame = 0, timer = null, shownGraph = -1, shownMessages = -1;

function api(path, token) {
  const sep = path.includes("?") ? "&" : "?";
  return fetch(`/api/${path}${token ? sep + "token=" + encodeURIComponent(token) : ""}`).then(r => r.json());
}

function graphAt(f) {
  let k = -1;
  data.graphs.forEach((g, i) => { if (g.frame <= f) k = i; });
  return k;
}

function show(f) {
  frame = Math.max(0, Math.min(f, data.frames.length - 1));
  const k = graphAt(frame);
  const msg = { state: data.frames[frame], paused: false };
  if (k !== shownGraph) { msg.graph = k >= 0 ? data.graphs[k].graph : null; shownGraph = k; }
  showState(msg);
  const upto = data.messages.filter(m => m.tick <= frame).length;
  if (upto !== shownMessages) {
    $("messages").replaceChildren(); view.messages = [];
    for (const m of data.messages.slice(0, upto)) addMessage(m);
    shownMessages = upto;
  }
  $("scrubber").value = frame;
  $("tick-label").textContent = `tick ${frame} / ${data.frames.length - 1}`;
  view.frame = frame;
}

function pause() { clearInterval(timer); timer = null; $("play-pause").textContent = "play"; view.playing = false; }

function play() {
  if (frame >= data.frames.length - 1) show(0);
  const every = data.layout.tick_seconds * 1000 / Number($("speed").value);
  timer = setInterval(() => { if (frame >= data.frames.length - 1) pause(); else show(frame + 1); }, every);
  $("play-pause").textContent = "pause"; view.playing = true;
}

async function load(trial, token) {
  pause();
  data = await api(`replay?trial=${trial}`, token);
  if (data.error) { $("status").textContent = data.error; return; }
  showStart({ layout: data.layout, mode: `${data.trial.mode} (trial ${data.trial.id}, ${data.trial.human}, ${data.trial.status})`,
              can_chat: false, trial_id: data.trial.id });
  $("chat-form").hidden = true; $("chat-off").hidden = true; $("help").hidden = true;
  $("scrubber").max = data.frames.length - 1;
  shownGraph = -1; shownMessages = -1; view.replay = data; show(0);
}

export async function start(config, token) {
  $("replay-controls").hidden = false;
  const trials = await api("trials", token);
  for (const t of trials) {
    const o = document.createElement("option"); o.value = t.id;
    o.textContent = `#${t.id} ${t.layout} ${t.mode} ${t.participant || t.human} (${t.status}, ${t.score})`;
    $("trial-select").append(o);
  }
  $("trial-select").value = config.trial;
  $("trial-select").onchange = () => load($("trial-select").value, token);
  $("play-pause").onclick = () => (timer ? pause() : play());
  $("speed").onchange = () => { if (timer) { pause(); play(); } };
  $("scrubber").oninput = () => { pause(); show(Number($("scrubber").value)); };
  document.addEventListener("keydown", ev => {
    if (ev.key === " ") { ev.preventDefault(); timer ? pause() : play(); }
    if (ev.key === "ArrowRight") show(frame + 1);
    if (ev.key === "ArrowLeft") show(frame - 1);
  });
  await load(config.trial, token);
}

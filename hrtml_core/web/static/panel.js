// The game view: kitchen, header, communication panel and graph, fed by server messages.
import { drawKitchen, fitCanvas } from "./kitchen.js";
import { drawGraph } from "./graph.js";

const $ = id => document.getElementById(id);
export const view = { layout: null, state: null, graph: null, messages: [], paused: false,
                      canChat: true, ended: null, mode: "" };
window.hrtml = view;  // for tests and for curious people at the console

function fmtOrder(o) { return o ? `${o.text} (${o.value})` : "-"; }

export function showStart(msg) {
  view.layout = msg.layout; view.mode = msg.mode; view.canChat = msg.can_chat;
  view.ended = null; view.messages = []; view.trialId = msg.trial_id;
  $("messages").replaceChildren(); $("end").hidden = true;
  $("mode").textContent = `${msg.layout.name} / ${msg.mode}`;
  fitCanvas($("kitchen"), msg.layout);
  $("chat-off").hidden = msg.can_chat;
  for (const id of ["chat-input", "send", "resume"]) $(id).disabled = !msg.can_chat;
  $("game").hidden = false;
}

export function showState(msg) {
  view.state = msg.state;
  if (msg.graph !== undefined) { view.graph = msg.graph; drawGraph($("graph"), msg.graph); }
  if (msg.paused !== undefined) view.paused = msg.paused;
  const s = msg.state;
  drawKitchen($("kitchen"), view.layout, s);
  $("score").textContent = s.score;
  $("time").textContent = `${Math.ceil(s.seconds_left)} s`;
  $("order").textContent = fmtOrder(s.orders.current);
  $("next-orders").textContent = s.orders.next.map(o => o.text).join(", ") || "-";
  $("status").textContent = view.paused ? "paused" : "";
  $("paused-note").hidden = !view.paused;
  const ins = $("instruction");
  if (msg.instruction !== undefined) { ins.hidden = !msg.instruction; ins.textContent = msg.instruction ? `Robot asks you: ${msg.instruction}` : ""; }
}

export function addMessage(msg, answer) {
  view.messages.push(msg);
  const box = $("messages");
  for (const old of box.querySelectorAll(".yesno")) old.remove();
  const div = document.createElement("div");
  const who = msg.sender || msg.type;
  div.className = `msg ${who} kind-${msg.kind || msg.type}`;
  const kind = document.createElement("span"); kind.className = "kind";
  kind.textContent = msg.sender === "human" ? "you" : (msg.kind || msg.type);
  div.append(kind, document.createTextNode(msg.text));  // text, never HTML
  if (msg.answered_by) {  // who answered: the backend, or the rules fallback instead
    const via = document.createElement("div"); via.className = "via";
    if (msg.answered_by.includes("fallback")) via.classList.add("fallback");
    via.textContent = `answered by ${msg.answered_by}`;
    div.append(via);
  }
  if (msg.awaiting && answer) {
    const yn = document.createElement("div"); yn.className = "yesno";
    for (const v of ["yes", "no"]) {
      const b = document.createElement("button"); b.type = "button"; b.textContent = v;
      b.className = `answer-${v}`;
      b.onclick = () => { yn.remove(); answer(v); };
      yn.append(b);
    }
    div.append(yn);
  }
  box.append(div); box.scrollTop = box.scrollHeight;
}

export function showEnd(msg, text) {
  view.ended = msg;
  const end = $("end");
  end.textContent = text || `Time is up. Score ${msg.score} (${msg.soups} soups).`;
  end.hidden = false;
}

const KEYS = { ArrowUp: "up", ArrowDown: "down", ArrowLeft: "left", ArrowRight: "right",
               w: "up", s: "down", a: "left", d: "right", W: "up", S: "down", A: "left",
               D: "right", " ": "interact" };

// Wires keys and the chat box to `send(obj)`; `active()` says whether a game is running.
export function wireControls(send, active) {
  const input = $("chat-input");
  const openChat = () => { if (view.canChat && active()) send({ type: "open_chat" }); };
  const resume = () => { if (active()) send({ type: "resume" }); input.blur(); $("kitchen").focus(); };
  input.addEventListener("focus", openChat);
  $("resume").onclick = resume;
  $("chat-form").onsubmit = ev => {
    ev.preventDefault();
    const text = input.value.trim();
    if (!text || !active()) return;
    send({ type: "chat", text }); input.value = ""; input.blur(); $("kitchen").focus();
  };
  document.addEventListener("keydown", ev => {
    if (!active()) return;
    if (ev.target === input) { if (ev.key === "Escape") { ev.preventDefault(); resume(); } return; }
    if (ev.target.closest && ev.target.closest("#study")) return;
    if (ev.key === "Escape") { ev.preventDefault(); resume(); return; }
    if (ev.key === "Enter" && view.canChat) { ev.preventDefault(); input.focus(); return; }
    const action = KEYS[ev.key];
    if (action) { ev.preventDefault(); send({ type: "key", action }); }
  });
}

export function connect(onMessage) {
  const token = new URLSearchParams(location.search).get("token");
  const proto = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${proto}://${location.host}/ws${token ? "?token=" + encodeURIComponent(token) : ""}`);
  ws.onmessage = ev => onMessage(JSON.parse(ev.data));
  ws.onclose = ev => { $("status").textContent = `disconnected${ev.reason ? ": " + ev.reason : ""}`; view.closed = true; };
  const send = obj => { if (ws.readyState === 1) ws.send(JSON.stringify(obj)); };
  return { ws, send };
}

// The common handling of game messages (play and study trials).
export function gameMessage(msg, answer) {
  switch (msg.type) {
    case "start": showStart(msg); return true;
    case "state": showState(msg); return true;
    case "message": addMessage(msg, answer); return true;
    case "notice": case "error": addMessage({ type: msg.type, text: msg.text }); return true;
    default: return false;
  }
}

// The study: questionnaire pages and trials, one step at a time, as the server sends them.
import { connect, gameMessage, showEnd, view, wireControls } from "./panel.js";

const box = document.getElementById("study");
const game = document.getElementById("game");
let send, current = null, playing = false;
const sent = {};

function el(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function answer(id, value) {
  if (sent[id] === value) return;
  sent[id] = value;
  send({ type: "survey", question: id, value });
}

function question(q, previous) {
  const div = el("div", { class: "q", id: `q-${q.id}` });
  div.append(el("p", {}, q.text + (q.required ? "" : " (optional)")));
  const name = `in-${q.id}`;
  if (q.type === "scale") {
    const row = el("div", { class: "scale" });
    if (q.labels[0]) row.append(el("span", {}, q.labels[0]));
    for (let v = q.min; v <= q.max; v++) {
      const label = el("label", { class: "opt" });
      const input = el("input", { type: "radio", name, value: v });
      if (previous === v) input.checked = true;
      input.onchange = () => answer(q.id, v);
      label.append(input, document.createTextNode(" " + v)); row.append(label);
    }
    if (q.labels[1]) row.append(el("span", {}, q.labels[1]));
    div.append(row);
  } else if (q.type === "choice") {
    q.options.forEach((opt, i) => {
      const label = el("label", { class: "opt" });
      const input = el("input", { type: "radio", name, value: opt });
      if (previous === opt) input.checked = true;
      input.onchange = () => answer(q.id, opt);
      label.append(input, document.createTextNode(" " + (q.labels.length === q.options.length ? q.labels[i] : opt)));
      div.append(label);
    });
  } else if (q.type === "consent") {
    const label = el("label", { class: "opt" });
    const input = el("input", { type: "checkbox", name });
    input.checked = previous === "yes";
    input.onchange = () => answer(q.id, input.checked ? "yes" : null);
    label.append(input, document.createTextNode(" I agree")); div.append(label);
  } else if (q.type === "number") {
    const input = el("input", { type: "number", name, min: q.min ?? "", max: q.max ?? "" });
    if (previous !== null && previous !== undefined) input.value = previous;
    input.onchange = () => answer(q.id, input.value === "" ? null : Number(input.value));
    div.append(input);
  } else {
    const input = el("textarea", { name, maxlength: 2000 });
    if (previous) input.value = previous;
    input.onchange = () => answer(q.id, input.value);
    div.append(input);
  }
  return div;
}

function showStep(msg) {
  const step = msg.step; current = step; playing = false;
  for (const k of Object.keys(sent)) delete sent[k];
  document.getElementById("end").hidden = true;
  box.replaceChildren(); box.hidden = false; game.hidden = true;
  box.append(el("p", { class: "progress" }, `Step ${msg.index + 1} of ${msg.total}`));
  box.append(el("h1", {}, step.title));
  for (const para of (step.text || "").split(/\n\s*\n/)) if (para.trim()) box.append(el("p", {}, para.trim()));
  for (const q of step.questions) {
    const prev = msg.answers ? msg.answers[q.id] : undefined;
    if (prev !== undefined && prev !== null) sent[q.id] = prev;
    box.append(question(q, prev));
  }
  const next = el("button", { type: "button", id: "next" }, step.kind === "trial" ? "Start" : "Next");
  next.onclick = () => {
    for (const t of box.querySelectorAll("textarea")) answer(t.name.slice(3), t.value);
    if (step.kind === "trial") { playing = true; box.hidden = true; }
    send({ type: "next" });
  };
  box.append(next, el("p", { id: "page-note", class: "missing" }));
}

export function start(config) {
  ({ send } = connect(msg => {
    if (gameMessage(msg, v => send({ type: "answer", value: v }))) {
      if (msg.type === "error" && !playing) document.getElementById("page-note").textContent = msg.text;
      return;
    }
    if (msg.type === "step") showStep(msg);
    else if (msg.type === "end") showEnd(msg, `Game over: score ${msg.score}. The questions follow.`);
    else if (msg.type === "missing") {
      document.getElementById("page-note").textContent = "Please answer every question marked in red.";
      for (const id of msg.questions) document.getElementById(`q-${id}`).classList.add("missing");
    } else if (msg.type === "finished") {
      current = null; game.hidden = true; box.hidden = false;
      box.replaceChildren(el("h1", { id: "finished" }, msg.text));
    }
  }));
  wireControls(send, () => playing && !view.ended);
  document.getElementById("title").textContent = `hrtml study: ${config.participant}`;
  document.getElementById("mode").hidden = true;  // participants do not see the mode names
}

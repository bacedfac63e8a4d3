// Entry point: asks the server which page this is (play, study or replay) and starts it.
import { connect, gameMessage, showEnd, view, wireControls } from "./panel.js";

const token = new URLSearchParams(location.search).get("token");
const config = await (await fetch(`/api/config${token ? "?token=" + encodeURIComponent(token) : ""}`)).json();
document.getElementById("title").textContent = `hrtml ${config.page}`;

if (config.page === "play") {
  const { send } = connect(msg => {
    if (!gameMessage(msg, v => send({ type: "answer", value: v })) && msg.type === "end") showEnd(msg);
  });
  wireControls(send, () => !view.ended);
  document.getElementById("kitchen").focus();
} else if (config.page === "study") {
  (await import("./study.js")).start(config);
} else if (config.page === "replay") {
  (await import("./replay.js")).start(config, token);
}

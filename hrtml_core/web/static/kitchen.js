// Draws the kitchen on a canvas from the server's layout and state JSON (see web/view.py).
const TILE = 64;
const COLOURS = { X: "#b08968", P: "#6c757d", O: "#f4d35e", T: "#e63946", D: "#f8f9fa",
                  S: "#52b788", " ": "#ede0d4" };
const HATS = { human: "#3a6ee8", robot: "#2a9d4b" };
const ITEM = { onion: "#f4c430", tomato: "#e63946", dish: "#ffffff" };

export function fitCanvas(canvas, layout) {
  canvas.width = layout.width * TILE;
  canvas.height = layout.height * TILE;
}

function tile(ctx, ch, x, y) {
  ctx.fillStyle = COLOURS[ch] || "#999";
  ctx.fillRect(x * TILE, y * TILE, TILE, TILE);
  ctx.strokeStyle = "rgba(0,0,0,.15)";
  ctx.strokeRect(x * TILE + .5, y * TILE + .5, TILE - 1, TILE - 1);
  const cx = x * TILE + TILE / 2, cy = y * TILE + TILE / 2;
  if (ch === "P") { ctx.fillStyle = "#343a40"; circle(ctx, cx, cy, TILE * .36); }
  if (ch === "O" || ch === "T") {
    ctx.fillStyle = ch === "O" ? ITEM.onion : ITEM.tomato; ctx.strokeStyle = "#333";
    for (const [dx, dy] of [[-10, -8], [10, -8], [0, 9]]) circle(ctx, cx + dx, cy + dy, 9, true);
  }
  if (ch === "D") { for (const d of [-6, 0, 6]) dish(ctx, cx + d, cy + d, 14); }
  if (ch === "S") { ctx.fillStyle = "#fff"; ctx.font = "bold 12px sans-serif";
    ctx.textAlign = "center"; ctx.fillText("SERVE", cx, cy + 4); }
}

function circle(ctx, x, y, r, stroke = false) {
  ctx.beginPath(); ctx.arc(x, y, r, 0, Math.PI * 2); ctx.fill(); if (stroke) ctx.stroke();
}

function dish(ctx, x, y, r) {
  ctx.fillStyle = ITEM.dish; ctx.strokeStyle = "#555"; circle(ctx, x, y, r, true);
}

export function drawItem(ctx, item, x, y, size = 1) {
  if (!item) return;
  ctx.strokeStyle = "#333";
  if (item.name === "soup") {
    dish(ctx, x, y, 13 * size);
    ctx.fillStyle = item.ingredients.includes("tomato") ? "#e76f51" : "#f4a261";
    circle(ctx, x, y, 9 * size);
    return;
  }
  if (item.name === "dish") { dish(ctx, x, y, 13 * size); return; }
  ctx.fillStyle = ITEM[item.name] || "#aaa"; circle(ctx, x, y, 10 * size, true);
}

function pot(ctx, cell) {
  const soup = cell.item, cx = cell.x * TILE + TILE / 2, cy = cell.y * TILE + TILE / 2;
  soup.ingredients.forEach((name, i) => {
    ctx.fillStyle = ITEM[name] || "#aaa"; ctx.strokeStyle = "#222";
    circle(ctx, cx - 14 + i * 14, cy - 4, 7, true);
  });
  if (soup.cooking_tick >= 0) {
    const done = soup.cook_time ? Math.min(1, soup.cooking_tick / soup.cook_time) : 1;
    ctx.fillStyle = "#222"; ctx.fillRect(cell.x * TILE + 8, cell.y * TILE + TILE - 14, TILE - 16, 8);
    ctx.fillStyle = soup.ready ? "#52b788" : "#ff9f1c";
    ctx.fillRect(cell.x * TILE + 9, cell.y * TILE + TILE - 13, (TILE - 18) * done, 6);
    if (soup.ready) { ctx.fillStyle = "#fff"; ctx.font = "bold 11px sans-serif";
      ctx.textAlign = "center"; ctx.fillText("READY", cx, cy + 14); }
  }
}

function chef(ctx, c) {
  const cx = c.x * TILE + TILE / 2, cy = c.y * TILE + TILE / 2;
  ctx.fillStyle = "#ffe8d6"; ctx.strokeStyle = "#333"; circle(ctx, cx, cy + 4, 17, true);
  ctx.fillStyle = HATS[c.role];  // the hat: blue for the human, green for the robot
  ctx.fillRect(cx - 15, cy - 22, 30, 10); circle(ctx, cx, cy - 24, 11);
  ctx.fillStyle = "#fff"; ctx.font = "bold 10px sans-serif"; ctx.textAlign = "center";
  ctx.fillText(c.role === "robot" ? "R" : "YOU", cx, cy - 20);
  const [fx, fy] = c.facing;  // nose toward the facing
  ctx.fillStyle = "#333"; circle(ctx, cx + fx * 14, cy + 4 + fy * 14, 4);
  if (c.held) drawItem(ctx, c.held, cx + fx * 22, cy + 4 + fy * 22, .8);
}

export function drawKitchen(canvas, layout, state) {
  const ctx = canvas.getContext("2d");
  layout.terrain.forEach((row, y) => [...row].forEach((ch, x) => tile(ctx, ch, x, y)));
  ctx.fillStyle = "rgba(0,0,0,.45)"; ctx.font = "9px sans-serif"; ctx.textAlign = "left";
  for (const p of layout.positions) ctx.fillText(p.id, p.x * TILE + 2, p.y * TILE + 10);
  if (!state) return;
  for (const o of state.objects) {
    if (o.in_pot) pot(ctx, o);
    else drawItem(ctx, o.item, o.x * TILE + TILE / 2, o.y * TILE + TILE / 2);
  }
  for (const c of state.chefs) chef(ctx, c);
}

// The render check behind scripts/render-check: serves Foxglove Studio (web build) and a wair log
// over HTTP (with Range requests, which the remote-file data source needs), opens the log in
// headless Chromium through puppeteer-core, and checks that
//   1. the player reports no problem for any topic (the data-source sidebar's Problems tab), and
//   2. each 3D panel shows the robot: enough pixels of the torso colour and of the hip colour
//      inside the panel (colours as drawn by crates/wair/src/recorder.rs, under Foxglove's
//      lighting).
// Writes a screenshot of the whole window. Exit code 0 = pass, 1 = fail, 2 = bad usage / set-up.
//
// node check.mjs --log LOG.mcap --out OUT.png --layout LAYOUT.json --modules NODE_MODULES
//                [--chromium PATH] [--time SECONDS] [--scene-off] [--timeout SECONDS]
// --scene-off: the same layout with the scene topics switched off (the negative control: must fail).

import fs from "node:fs";
import http from "node:http";
import path from "node:path";
import { createRequire } from "node:module";

const here = path.dirname(new URL(import.meta.url).pathname);

function usage(msg) {
  console.error(`render-check: ${msg}`);
  process.exit(2);
}

const args = { time: "5", timeout: "60", chromium: "/usr/bin/chromium", sceneOff: false };
for (let i = 2; i < process.argv.length; i++) {
  const a = process.argv[i];
  const value = () => process.argv[++i] ?? usage(`${a} needs a value`);
  if (a === "--log") args.log = value();
  else if (a === "--out") args.out = value();
  else if (a === "--layout") args.layout = value();
  else if (a === "--modules") args.modules = value();
  else if (a === "--chromium") args.chromium = value();
  else if (a === "--time") args.time = value();
  else if (a === "--timeout") args.timeout = value();
  else if (a === "--scene-off") args.sceneOff = true;
  else usage(`unknown argument ${a}`);
}
for (const k of ["log", "out", "layout", "modules"]) if (!args[k]) usage(`--${k} is required`);
for (const f of [args.log, args.layout]) if (!fs.existsSync(f)) usage(`${f}: no such file`);
const require = createRequire(path.join(args.modules, "noop.js"));
const puppeteer = require("puppeteer-core");

// The panels checked and what "shows the robot" means in each (pixel counts at 1600x1000).
const PANELS = [
  { id: "3D!follow", torso: 800, hip: 40 },
  { id: "3D!side", torso: 60, hip: 0 },
];

const layout = JSON.parse(fs.readFileSync(args.layout, "utf8"));
if (args.sceneOff) {
  for (const [id, cfg] of Object.entries(layout.configById)) {
    if (id.startsWith("3D!")) {
      for (const t of Object.keys(cfg.topics ?? {})) cfg.topics[t] = { visible: false };
    }
  }
}
const layoutJson = JSON.stringify(layout);

// ---- HTTP server (Range requests: the remote-file source reads the MCAP summary, then chunks).
const files = {
  "/": path.join(here, "index.html"),
  "/mount.js": path.join(here, "mount.js"),
  "/log.mcap": path.resolve(args.log),
  "/vendor/react.production.min.js": path.join(args.modules, "react/umd/react.production.min.js"),
  "/vendor/react-dom.production.min.js": path.join(args.modules, "react-dom/umd/react-dom.production.min.js"),
};
const studio = path.join(args.modules, "@foxglove/studio-base/assets");
const types = { ".js": "text/javascript", ".html": "text/html", ".json": "application/json", ".wasm": "application/wasm" };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, "http://localhost");
  if (url.pathname === "/layout.json") {
    res.writeHead(200, { "Content-Type": "application/json" });
    res.end(layoutJson);
    return;
  }
  let file = files[url.pathname];
  if (!file && url.pathname.startsWith("/studio/")) {
    file = path.join(studio, path.normalize(url.pathname.slice("/studio/".length)).replace(/^(\.\.[/\\])+/, ""));
  }
  if (!file || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
    res.writeHead(404);
    res.end();
    return;
  }
  const size = fs.statSync(file).size;
  const headers = { "Content-Type": types[path.extname(file)] ?? "application/octet-stream", "Accept-Ranges": "bytes" };
  const range = /^bytes=(\d*)-(\d*)$/.exec(req.headers.range ?? "");
  if (range && (range[1] !== "" || range[2] !== "")) {
    const start = range[1] === "" ? Math.max(0, size - Number(range[2])) : Number(range[1]);
    const end = range[1] === "" || range[2] === "" ? size - 1 : Math.min(Number(range[2]), size - 1);
    if (start > end) {
      res.writeHead(416, { "Content-Range": `bytes */${size}` });
      res.end();
      return;
    }
    res.writeHead(206, { ...headers, "Content-Length": end - start + 1, "Content-Range": `bytes ${start}-${end}/${size}` });
    fs.createReadStream(file, { start, end }).pipe(res);
  } else {
    res.writeHead(200, { ...headers, "Content-Length": size });
    if (req.method === "HEAD") res.end();
    else fs.createReadStream(file).pipe(res);
  }
});
await new Promise((resolve) => server.listen(0, "127.0.0.1", resolve));
const base = `http://127.0.0.1:${server.address().port}`;
const seconds = Number(args.time);
const time = new Date(seconds * 1000).toISOString().replace(/\.(\d{3})Z$/, ".$1000000Z"); // sim time 0 = epoch
const pageUrl = `${base}/?ds=remote-file&ds.url=${encodeURIComponent(`${base}/log.mcap`)}&layoutId=wair&time=${time}`;

// ---- Browser.
const started = Date.now();
const browser = await puppeteer.launch({
  executablePath: args.chromium,
  headless: true,
  args: ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox", "--window-size=1600,1000"],
});
const result = { log: args.log, sceneOff: args.sceneOff, time: seconds, panels: {}, problems: [], pageErrors: [], pass: false };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1600, height: 1000 });
  page.on("pageerror", (e) => result.pageErrors.push(e.message));
  await page.goto(pageUrl);
  const deadline = started + Number(args.timeout) * 1000;
  await page.waitForFunction(() => window.wairMounted || window.wairMountError, { timeout: 30000 });
  const mountError = await page.evaluate(() => window.wairMountError);
  if (mountError) throw new Error(`mount failed: ${mountError}`);

  // Pixel classes in HSV, from the recorder's colours: torso rgb(0.25, 0.30, 0.35), hips
  // rgb(0.65, 0.20, 0.75). Nothing else in the scene has these hues at these saturations.
  const countPixels = async (id) => {
    const el = await page.$(`[data-testid="panel-mouseenter-container ${id}"] canvas`);
    if (!el) return undefined;
    const box = await el.boundingBox();
    if (!box || box.width < 10 || box.height < 10) return undefined;
    const png = await page.screenshot({ clip: box, encoding: "base64" });
    return page.evaluate(async (b64) => {
      const img = new Image();
      img.src = `data:image/png;base64,${b64}`;
      await img.decode();
      const c = document.createElement("canvas");
      c.width = img.width;
      c.height = img.height;
      const ctx = c.getContext("2d");
      ctx.drawImage(img, 0, 0);
      const d = ctx.getImageData(0, 0, c.width, c.height).data;
      let torso = 0;
      let hip = 0;
      for (let i = 0; i < d.length; i += 4) {
        const r = d[i] / 255, g = d[i + 1] / 255, b = d[i + 2] / 255;
        const v = Math.max(r, g, b), m = Math.min(r, g, b), s = v > 0 ? (v - m) / v : 0;
        if (v - m < 1e-6) continue;
        let h = v === r ? (g - b) / (v - m) : v === g ? 2 + (b - r) / (v - m) : 4 + (r - g) / (v - m);
        h = ((h * 60) % 360 + 360) % 360;
        if (h >= 195 && h <= 230 && s >= 0.15 && s <= 0.55 && v >= 0.08 && v <= 0.65) torso++;
        if (h >= 270 && h <= 310 && s >= 0.45 && v >= 0.25) hip++;
      }
      return { torso, hip, pixels: d.length / 4 };
    }, png);
  };

  // Poll until every panel shows the robot (twice in a row), or the counts stop changing for
  // 4 s after a 10 s warm-up (nothing more will be drawn), or the deadline.
  let history = [];
  let passStreak = 0;
  for (;;) {
    const counts = {};
    for (const p of PANELS) counts[p.id] = await countPixels(p.id);
    const ok = PANELS.every((p) => counts[p.id] && counts[p.id].torso >= p.torso && counts[p.id].hip >= p.hip);
    passStreak = ok ? passStreak + 1 : 0;
    history.push(JSON.stringify(counts));
    result.panels = counts;
    if (passStreak >= 2) break;
    const stable = history.length >= 5 && history.slice(-5).every((h) => h === history[history.length - 1]);
    if ((stable && Date.now() - started > 10000) || Date.now() > deadline) break;
    await sleep(1000);
  }
  result.robotShown = passStreak >= 2;

  // Player problems: the Problems tab of the data-source sidebar lists them.
  const clickTab = async (label) => {
    const tabs = await page.$$('[role="tab"]');
    for (const t of tabs) {
      const text = await t.evaluate((e) => e.textContent ?? "");
      if (text.startsWith(label)) {
        await t.click();
        return true;
      }
    }
    return false;
  };
  if (!(await clickTab("Problems"))) throw new Error("no Problems tab in the data-source sidebar");
  await sleep(500);
  result.problems = await page.evaluate(() => {
    const panel = [...document.querySelectorAll("ul")].filter((u) => u.closest('[class*="tabContent"]'));
    const none = document.body.innerText.includes("No problems found");
    if (none) return [];
    return panel.flatMap((u) => [...u.querySelectorAll("li")].map((li) => li.innerText.trim())).filter(Boolean);
  });
  const noneShown = await page.evaluate(() => document.body.innerText.includes("No problems found"));
  if (!noneShown && result.problems.length === 0) result.problems = ["(the Problems tab lists problems that could not be read)"];
  await clickTab("Topics");
  await sleep(300);
  await page.screenshot({ path: args.out });
  result.pass = result.robotShown && result.problems.length === 0 && result.pageErrors.length === 0;
} catch (e) {
  result.error = String(e?.message ?? e);
} finally {
  await browser.close();
  server.close();
}
result.seconds = Math.round((Date.now() - started) / 100) / 10;
console.log(JSON.stringify(result, null, 2));
process.exit(result.pass ? 0 : 1);

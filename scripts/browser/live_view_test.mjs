// The live view in a real browser: Playwright drives Debian's Chromium
// against the pages that `vigil replay --view` and `vigil view` serve, as a
// user would: it waits for what the page draws, clicks the replay controls
// and checks that the replay follows them. Every wait has a deadline, so a
// page that never gets there fails with what it showed instead of hanging.
//
//   node live_view_test.mjs VIGIL_BINARY OUT.png
import { chromium } from "playwright-core";
import { spawn, spawnSync } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const [vigil, screenshot] = process.argv.slice(2);
if (!vigil || !screenshot) {
  console.error("usage: node live_view_test.mjs VIGIL_BINARY OUT.png");
  process.exit(2);
}
const work = mkdtempSync(join(tmpdir(), "vigil-browser-"));
const children = [];
let failures = 0;

function ok(what) { console.log(`ok: ${what}`); }
function fail(what, detail) { console.log(`FAILED: ${what}${detail ? `: ${detail}` : ""}`); ++failures; }
function check(cond, what, detail) { cond ? ok(what) : fail(what, detail); }

/// A vigil command in the background; its output is kept for the checks.
function start(args) {
  const child = spawn(vigil, args, { stdio: ["ignore", "pipe", "pipe"] });
  child.output = "";
  child.stdout.on("data", d => { child.output += d; });
  child.stderr.on("data", d => { child.output += d; });
  child.exited = new Promise(resolve => child.on("exit", (code, signal) => resolve(code ?? signal)));
  children.push(child);
  return child;
}

async function until(what, test, ms) {
  const deadline = Date.now() + ms;
  for (;;) {
    const r = await test();
    if (r) return r;
    if (Date.now() > deadline) throw new Error(`${what}: not within ${ms} ms`);
    await new Promise(resolve => setTimeout(resolve, 50));
  }
}

async function pageUrl(child) {
  return until("the live view's URL", () => {
    const m = child.output.match(/http:\/\/127\.0\.0\.1:[0-9]+\//);
    return m && m[0];
  }, 10000).catch(e => { throw new Error(`${e.message}; it printed:\n${child.output}`); });
}

function simulate(kind, seed, seconds, out) {
  const r = spawnSync(vigil, ["sim", kind, "--seed", String(seed), "--duration", String(seconds), "--out", out, "--quiet"],
                      { encoding: "utf8" });
  if (r.status !== 0) throw new Error(`vigil sim ${kind} failed: ${r.stdout}${r.stderr}`);
}

const text = (page, id) => page.locator(`#${id}`).textContent();
const time = async page => Number(await text(page, "t"));

async function replayPage(browser) {
  const log = join(work, "match.log");
  simulate("match", 7, 20, log);
  const replay = start(["replay", log, "--view", "--http", "127.0.0.1:0"]);
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  await page.goto(await pageUrl(replay));

  await until("connected", async () => (await text(page, "conn")) === "connected", 10000);
  ok("the page connected to the stream");
  await until("replay x1", async () => (await text(page, "mode")) === "replay x1", 10000);
  ok("the page shows the replay at real time");
  const tStart = await time(page);  // the capture's clock: within a moment of its first frame
  check(await page.locator("#replay").isVisible(), "the replay controls are shown");
  await until("a ball row", async () => (await page.locator("#balls tbody tr").count()) > 0, 10000);
  const first = await page.locator("#balls tbody tr").first().locator("td").allTextContents();
  check(first[0] === "1" && Number(first[1]) > 0.5, "the primary ball is in the hypotheses table", first.join(" "));
  const robots = await text(page, "robots");
  check(/^[1-9][0-9]* yellow, [1-9][0-9]* blue$/.test(robots), "the robots are counted", robots);
  const cameras = await page.locator("#cameras input").count();
  check(cameras >= 2, "a checkbox per camera", `${cameras}`);
  const cameraRows = await page.locator("#camera_stats tbody tr").count();
  check(cameraRows === cameras, "each camera's frames, rate and latency", `${cameraRows} rows`);
  const step = await text(page, "step_time");
  check(/^tracker [0-9.]+ us\/packet$/.test(step), "the tracker's time per packet", step);
  const path = await page.evaluate(() => state.tracker.path.length);
  check(path > 0, "the primary ball's predicted path", `${path} points`);
  const penalty = await page.evaluate(() => state.field.penalty_depth);
  check(penalty > 0, "the penalty areas from the geometry", `${penalty} mm`);

  // Real time: two seconds of wall clock play about two seconds of capture.
  const t0 = await time(page), w0 = Date.now();
  await page.waitForTimeout(2000);
  const rate = (await time(page) - t0) / ((Date.now() - w0) / 1000);
  check(rate > 0.8 && rate < 1.2, "the replay plays at real time", `${rate.toFixed(2)} s of capture per second`);

  await page.screenshot({ path: screenshot });
  ok(`screenshot ${screenshot}`);

  await page.click("#pause");
  await until("paused", async () => (await text(page, "mode")) === "replay (paused)", 5000);
  await page.waitForTimeout(300);  // what was on its way has arrived
  const tp = await time(page);
  await page.waitForTimeout(700);
  check(await time(page) === tp, "pause holds the replay still", `${tp} then ${await time(page)}`);
  check((await text(page, "pause")) === "play", "the pause button becomes play");

  await page.click("#step");
  const ts = await until("a step", async () => { const t = await time(page); return t !== tp && t; }, 5000);
  check(ts > tp && ts - tp < 0.05, "step advances one camera frame", `${tp} -> ${ts}`);

  // Seek to the middle of the capture, as dragging the slider does.
  await page.locator("#seek").evaluate(e => { e.value = "500"; e.dispatchEvent(new Event("change")); });
  const tm = await until("the seek", async () => { const t = await time(page); return Math.abs(t - ts) > 1 && t; }, 5000);
  check(Math.abs(tm - tStart - 10) < 1.0, "seek jumps to the middle of the capture",
        `${(tm - tStart).toFixed(2)} s into 20`);

  await page.locator("#speed").selectOption("4");
  await page.click("#pause");  // play
  await until("x4", async () => (await text(page, "mode")) === "replay x4", 5000);
  const t4 = await time(page), w4 = Date.now();
  await page.waitForTimeout(1500);
  const rate4 = (await time(page) - t4) / ((Date.now() - w4) / 1000);
  check(rate4 > 3 && rate4 < 5, "speed 4 plays four times real time", `${rate4.toFixed(2)}`);
  await page.close();

  replay.kill("SIGINT");
  check(await replay.exited === 0, "replay --view ends cleanly at SIGINT", replay.output);
  check(/live view: [1-9]/.test(replay.output), "the server counted its viewers", replay.output);
}

async function viewPage(browser) {
  const log = join(work, "passes.log");
  simulate("passes", 5, 6, log);
  const group = `239.255.${(process.pid >> 8) & 255}.${process.pid & 255}`;
  const vision = `${group}:39491`, tracked = `${group}:39492`;
  const serve = start(["serve", "--vision", vision, "--tracked", tracked, "--iface", "lo", "--rate", "50",
                       "--duration", "12"]);
  const view = start(["view", "--vision", vision, "--tracked", tracked, "--iface", "lo", "--http", "127.0.0.1:0",
                      "--duration", "12"]);
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  await page.goto(await pageUrl(view));
  await until("connected", async () => (await text(page, "conn")) === "connected", 10000);
  await until("serve listening", () => serve.output.includes("vigil serve: vision"), 5000);
  start(["play", log, "--to", vision, "--iface", "lo"]);
  await until("the tracker named", async () => (await text(page, "mode")) === "viewing tracker vigil", 10000);
  ok("vigil view shows the tracker by name");
  check(!(await page.locator("#replay").isVisible()), "a viewer has no replay controls");
  check(!(await page.locator("#camera_stats").isVisible()), "nor the tracker's own figures (it runs none)");
  await until("a ball row", async () => (await page.locator("#balls tbody tr").count()) > 0, 5000);
  ok("the tracked ball is in the table");
  const robots = await text(page, "robots");
  check(/^[1-9][0-9]* yellow, [1-9][0-9]* blue$/.test(robots), "the tracked robots are counted", robots);
  const cameras = await page.locator("#cameras input").count();
  check(cameras >= 2, "the vision it hears, a checkbox per camera", `${cameras}`);
  await page.close();
}

let browser;
try {
  browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: ["--no-sandbox", "--disable-gpu"] });
  await replayPage(browser);
  await viewPage(browser);
} catch (e) {
  fail("the browser test ran to its end", e.message);
} finally {
  if (browser) await browser.close();
  for (const c of children) if (c.exitCode === null && c.signalCode === null) c.kill("SIGTERM");
  rmSync(work, { recursive: true, force: true });
}
process.exit(failures ? 1 : 0);

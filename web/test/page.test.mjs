// The page in a real browser: Debian's Chromium driven by playwright-core. Loads the page from
// `rsmc serve`, checks the metrics equal the CLI's for the same parameters, moves a slider with
// the keyboard and checks that the plot and the metrics changed (and equal the CLI's again),
// that a saved baseline stays beside them in the table and the plot, that the downloaded
// scenario runs in the CLI to the page's numbers and the downloaded trace is the CLI's,
// uploads a bad scenario and checks the message and that the page keeps working, and saves
// screenshots under web/test-output/. Prints the slider-to-redraw time (not asserted).
// Usage: node test/page.test.mjs RSMC_BIN
import { spawn, execFileSync } from "node:child_process";
import { mkdirSync, readFileSync, writeFileSync, mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, "../..");
const bin = process.argv[2] || join(root, "target/debug/rsmc");
const out = join(here, "../test-output");
mkdirSync(out, { recursive: true });
// the CLI's runs and the downloads go under one scratch directory, removed when the test exits
// (kept when it fails, for a look)
const scratch = mkdtempSync(join(tmpdir(), "rsmc-page-test-"));
process.on("exit", (code) => {
  if (code === 0 && !process.exitCode) rmSync(scratch, { recursive: true, force: true });
  else console.error("kept for inspection: " + scratch);
});

function check(cond, what) {
  if (!cond) { console.error("FAIL: " + what); process.exitCode = 1; throw new Error(what); }
  console.log("ok: " + what);
}

// the CLI's metrics for the paper's step case with `sets`
function cli(sets) {
  const dir = mkdtempSync(join(scratch, "run-"));
  const args = ["run", join(root, "scenarios/paper-step.toml"), "--out", dir, "--no-plots", "--force"];
  for (const [k, v] of Object.entries(sets)) args.push("--set", `${k}=${v}`);
  execFileSync(bin, args, { stdio: "ignore" });
  return JSON.parse(readFileSync(join(dir, "metrics.json"), "utf8"));
}

// WebAssembly's maths (Rust's libm port) and the native build's (glibc) differ in last bits,
// which the closed loop carries to ~1e-12 relative; 1e-9 says "the same numbers"
const close = (a, b) => a === b || Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(a), Math.abs(b));

const server = spawn(bin, ["serve", "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
const url = await new Promise((resolve, reject) => {
  server.stdout.on("data", (d) => { const m = String(d).match(/http:\/\/127\.0\.0\.1:\d+\//); if (m) resolve(m[0]); });
  server.on("exit", (c) => reject(new Error("rsmc serve exited " + c)));
  setTimeout(() => reject(new Error("rsmc serve did not start")), 10000);
});
const browser = await chromium.launch({
  executablePath: "/usr/bin/chromium",
  headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1366, height: 900 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  // the page marks its first drawn run on <body> (issue 19: a DOM dump before the wasm module
  // had run showed no metrics): wait for that mark, as any automation can
  await page.waitForSelector('body[data-ready="true"]', { timeout: 30000 });
  check(Number(await page.getAttribute("body", "data-runs")) === (await page.evaluate(() => window.__runs)),
    "data-runs on <body> counts the runs drawn");
  check((await page.textContent('#metrics td[data-metric="iae"]')).trim() !== "",
    "once data-ready is set the metrics are in the DOM");
  const metrics = () => page.evaluate(() => ({ runs: window.__runs, ms: window.__lastRedrawMs }));
  const iaeText = () => page.textContent('#metrics td[data-metric="iae"]');
  const lastIae = () => page.evaluate(() => Number(document.querySelector("#timing") && window.__lastIae));
  await page.screenshot({ path: join(out, "1-loaded.png"), fullPage: true });
  const first = await page.evaluate(() => window.__lastMetrics);
  const ref = cli({});
  check(close(first.iae, ref.iae) && close(first.settling_time_s, ref.settling_time_s),
    `the page's IAE ${first.iae} and settling ${first.settling_time_s} equal the CLI's ${ref.iae}, ${ref.settling_time_s}`);
  const plotBefore = await page.evaluate(() => document.querySelector("#plot-0 canvas").toDataURL());

  // the paper's gains as the baseline
  await page.click("#baseline");
  check((await iaeText()) === (await page.textContent('#metrics td[data-metric="iae"]:nth-of-type(2)')),
    "the saved baseline shows the current IAE beside it");

  // move the λ slider with the keyboard
  const before = await metrics();
  await page.focus("#slider-lambda");
  for (let i = 0; i < 40; i++) await page.keyboard.press("ArrowRight");
  await page.waitForFunction((n) => Number(document.body.dataset.runs) > n, before.runs);
  await page.waitForTimeout(300);
  const after = await page.evaluate(() => window.__lastMetrics);
  const lambda = Number(await page.inputValue("#num-lambda"));
  check(lambda !== 28, `the slider moved λ to ${lambda}`);
  check(after.iae !== first.iae, `the IAE changed (${first.iae} → ${after.iae})`);
  const plotAfter = await page.evaluate(() => document.querySelector("#plot-0 canvas").toDataURL());
  check(plotAfter !== plotBefore, "the plot of q redrew");
  const ref2 = cli({ "controller.lambda": lambda });
  check(close(after.iae, ref2.iae) && close(after.rise_time_s, ref2.rise_time_s),
    `at λ = ${lambda} the page's IAE ${after.iae} equals the CLI's ${ref2.iae}`);
  check(page.url().includes("lambda=" + lambda), "the URL holds the setting: " + page.url());
  const cells = await page.$$eval('#metrics td[data-metric="iae"]', (tds) => tds.map((td) => td.textContent));
  check(cells[1] !== cells[0] && Math.abs(Number(cells[1]) - first.iae) <= 5e-4 * first.iae,
    `the baseline column keeps the paper gains' IAE (${cells[1]}) beside the new one (${cells[0]})`);
  const legend = await page.textContent("#plot-0");
  check(legend.includes("(baseline)"), "the q plot overlays the baseline");
  await page.screenshot({ path: join(out, "2-slider-moved.png"), fullPage: true });

  // the downloads: the scenario runs in the CLI to the page's numbers; the trace is the CLI's
  const fetchDownload = async (button) => {
    const [dl] = await Promise.all([page.waitForEvent("download"), page.click(button)]);
    const p = join(mkdtempSync(join(scratch, "dl-")), dl.suggestedFilename());
    await dl.saveAs(p);
    return p;
  };
  const tomlPath = await fetchDownload("#download-toml");
  const dlDir = mkdtempSync(join(scratch, "dl-run-"));
  execFileSync(bin, ["run", tomlPath, "--out", dlDir, "--force", "--no-plots"], { stdio: "ignore" });
  const fromToml = JSON.parse(readFileSync(join(dlDir, "metrics.json"), "utf8"));
  check(close(fromToml.iae, after.iae) && close(fromToml.settling_time_s, after.settling_time_s),
    `the downloaded scenario.toml runs in the CLI to the page's IAE (${fromToml.iae} vs ${after.iae})`);
  const csvPath = await fetchDownload("#download-csv");
  const pageCsv = readFileSync(csvPath, "utf8").trim().split("\n");
  const cliCsv = readFileSync(join(dlDir, "trace.csv"), "utf8").trim().split("\n");
  check(pageCsv[0] === cliCsv[0] && pageCsv.length === cliCsv.length,
    `the downloaded trace.csv has the CLI's columns and ${cliCsv.length - 1} rows`);
  const col = (lines, name, row) => Number(lines[row].split(",")[lines[0].split(",").indexOf(name)]);
  const rows = [1, 500, cliCsv.length - 1];
  check(rows.every((r) => ["q", "u", "f_hat"].every((c) => Math.abs(col(pageCsv, c, r) - col(cliCsv, c, r)) <= 1e-8 * Math.max(1, Math.abs(col(cliCsv, c, r))))),
    "its q, u and f̂ equal the CLI's trace (first, middle and last rows)");

  // the redraw time for the 10-s paper case: a few slider steps, median
  const times = [];
  await page.focus("#slider-lambda");
  for (let i = 0; i < 7; i++) {
    const n = (await metrics()).runs;
    await page.keyboard.press("ArrowLeft");
    await page.waitForFunction((k) => Number(document.body.dataset.runs) > k, n);
    times.push((await metrics()).ms);
  }
  times.sort((a, b) => a - b);
  console.log(`slider to redrawn plot (10-s paper case, median of 7): ${times[3].toFixed(1)} ms`);
  writeFileSync(join(out, "redraw-ms.txt"), times.map((t) => t.toFixed(2)).join("\n") + "\n");

  // a bad scenario: the field's message, and the page keeps working
  const bad = readFileSync(join(root, "scenarios/paper-step.toml"), "utf8").replace("\nm = 1.0", "\nm = -2.0");
  await page.setInputFiles("#upload", { name: "bad.toml", mimeType: "text/plain", buffer: Buffer.from(bad) });
  await page.waitForSelector("#error:not([hidden])");
  const msg = await page.textContent("#error");
  check(msg.includes("plant.m") && msg.includes("-2") && msg.includes("> 0"), "a bad upload shows the field's message: " + msg.trim());
  await page.screenshot({ path: join(out, "3-bad-upload.png"), fullPage: true });
  const n = (await metrics()).runs;
  await page.focus("#slider-m");
  await page.keyboard.press("ArrowRight");
  await page.waitForFunction((k) => Number(document.body.dataset.runs) > k, n);
  check(await page.isHidden("#error"), "after it the page still runs and the message is gone");

  // a named choice (the robust options): the smooth projection of ĝ onto [g_min, g_max] runs
  const runsBefore = (await metrics()).runs;
  await page.selectOption("#num-proj", "smooth");
  await page.waitForFunction((k) => Number(document.body.dataset.runs) > k, runsBefore);
  check(await page.isHidden("#error"), "projection = smooth runs without an error");
  check(page.url().includes("proj=smooth"), "the choice is kept in the address: " + page.url());
  check(errors.length === 0, "no script errors: " + errors.join("; "));


} finally {
  await browser.close().catch(() => {});
  server.kill("SIGINT");
}

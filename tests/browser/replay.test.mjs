// Loads a replay page in Debian's headless Chromium and checks that it shows
// the trace: agent counts and positions at given times (from the test hook),
// that play advances the clock, and that the canvas is not blank.
// Usage: node replay.test.mjs PAGE.html EXPECTED.json SCREENSHOT.png
import { chromium } from "playwright-core";
import { mkdtempSync } from "node:fs";
import { readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";

const [page_path, expected_path, shot_path] = process.argv.slice(2);
const expected = JSON.parse(readFileSync(expected_path, "utf8"));
let passed = 0, failed = 0;
function check(ok, what) {
  if (ok) passed++; else { failed++; console.error("FAIL: " + what); }
}

const context = await chromium.launchPersistentContext(mkdtempSync(join(tmpdir(), "marcopolo-chromium-")), {
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  viewport: { width: 1200, height: 800 },
});
try {
  const page = context.pages()[0] ?? await context.newPage();
  const errors = [];
  page.on("pageerror", e => errors.push(String(e)));
  await page.goto("file://" + resolve(page_path));
  await page.waitForFunction(() => window.marcopolo !== undefined);
  check(errors.length === 0, "page errors: " + errors.join("; "));
  const sensors = await page.evaluate(() => window.marcopolo.sensorsCount);
  check(sensors === expected.sensors, `sensor count ${sensors} vs ${expected.sensors}`);
  for (const at of expected.times) {
    const shown = await page.evaluate(t => window.marcopolo.stateAt(t), at.t);
    check(shown.sensors.length === at.sensors.length, `t=${at.t}: ${shown.sensors.length} sensors vs ${at.sensors.length}`);
    check(shown.targets.length === at.targets.length, `t=${at.t}: ${shown.targets.length} targets vs ${at.targets.length}`);
    for (const want of at.sensors.concat(at.targets)) {
      const list = want.kind === "target" ? shown.targets : shown.sensors;
      const got = list.find(o => o.id === want.id);
      check(got && Math.abs(got.x - want.x) < 1e-3 && Math.abs(got.y - want.y) < 1e-3 && got.mode === want.mode,
            `t=${at.t}: ${want.kind} ${want.id} shown as ${JSON.stringify(got)}, trace says ${JSON.stringify(want)}`);
    }
    check(shown.detections === at.detections, `t=${at.t}: ${shown.detections} detections vs ${at.detections}`);
  }
  for (const at of expected.cones) {
    const shown = await page.evaluate(t => window.marcopolo.conesAt(t).map(c => c.target).sort((a, b) => a - b), at.t);
    check(JSON.stringify(shown) === JSON.stringify(at.targets), `t=${at.t}: C-targets of ${JSON.stringify(shown)}, trace says ${JSON.stringify(at.targets)}`);
  }
  const before = await page.evaluate(() => window.marcopolo.clock());
  await page.click("#play");
  await page.waitForTimeout(1500);
  const after = await page.evaluate(() => window.marcopolo.clock());
  check(after > before, `clock did not advance after play (${before} → ${after})`);
  check(await page.evaluate(() => window.marcopolo.isPlaying()), "not playing after pressing play");
  await page.click("#play");
  const canvas = await page.$("#view");
  await canvas.screenshot({ path: shot_path });
  const inked = await page.evaluate(() => {
    const c = document.getElementById("view"), d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) n++;
    return n;
  });
  check(inked > 2000, `canvas looks blank (${inked} non-white pixels)`);
} finally {
  await context.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);

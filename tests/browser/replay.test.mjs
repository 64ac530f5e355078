// Loads a replay page in Debian's headless Chromium and checks that it shows
// the trace: agent counts and positions at given times (from the test hook),
// the heat map of the fields in force (or why there is none), that play
// advances the clock, and that the canvas is not blank.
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
  // The legend lists each sensor kind of the table the page was given.
  const legend = await page.evaluate(() => {
    const table = JSON.parse(document.getElementById("kinds").textContent);
    const swatches = [...document.querySelectorAll("#kindLegend .swatch")].map(s => s.style.background);
    return { labels: table.map(k => k.label), text: document.getElementById("kindLegend").textContent,
             colours: table.map(k => k.colour), swatches };
  });
  check(legend.labels.length >= 2 && legend.labels.every(l => legend.text.includes(l)),
        `the legend lacks a kind: ${JSON.stringify(legend)}`);
  check(JSON.stringify(legend.swatches) === JSON.stringify(legend.colours),
        `the legend's swatches are not the kinds' colours: ${JSON.stringify(legend)}`);
  // The page names the scenario in its title and its side panel.
  const named = await page.evaluate(() => ({ title: document.title, side: document.getElementById("name").textContent }));
  check(named.side === expected.scenario && named.title.includes(expected.scenario),
        `the page does not name scenario ${expected.scenario}: ${JSON.stringify(named)}`);
  // Hovering the area shows the cursor's coordinates in metres, inside it.
  const box = await (await page.$("#view")).boundingBox();
  await page.mouse.move(box.x + box.width / 3, box.y + box.height / 2);
  const cursor = await page.evaluate(() => document.getElementById("cursor").textContent);
  const xy = /^x = (-?\d+) m, y = (-?\d+) m$/.exec(cursor);
  check(xy !== null, `no cursor coordinates on hover: ${JSON.stringify(cursor)}`);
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
  const heatReady = await page.evaluate(() => window.marcopolo.heatReady);
  const heatWhy = await page.evaluate(() => document.getElementById("heatWhy").textContent);
  const heatDisabled = await page.evaluate(() => document.getElementById("heat").disabled);
  if (expected.heat === null) {
    check(heatDisabled && heatReady === false, "heat map switch enabled for a trace without fields");
    check(heatWhy.includes("--trace-fields"), `the disabled heat map does not say why: ${JSON.stringify(heatWhy)}`);
  } else {
    check(heatReady === true && !heatDisabled, `heat map not ready (${heatWhy})`);
    const [a, b] = expected.heat;
    for (const at of expected.heat) {
      const shown = await page.evaluate(t => window.marcopolo.fieldAt(t), at.t + 1);
      // The gain's colours diverge about 0: its bar runs from -m to m.
      const m = Math.max(Math.abs(at.lo), Math.abs(at.hi));
      check(Math.abs(shown.barHi - m) < 1e-9 && Math.abs(shown.barLo + m) < 1e-9,
            `t=${at.t}: the gain's bar runs ${shown.barLo}..${shown.barHi}, not ±${m}`);
      check(shown && shown.t === at.t && shown.lo === at.lo && shown.hi === at.hi,
            `t=${at.t}: heat map of ${JSON.stringify(shown)}, trace says ${JSON.stringify(at)}`);
    }
    // Pixels that change when the heat map is switched on at each refresh,
    // and between the two refreshes with and without it: the fields must
    // colour the canvas, and differently at the two refreshes (beyond what
    // the agents' motion changes).
    const diff = await page.evaluate(([t1, t2]) => {
      for (const id of ["trails", "circles", "cones"]) document.getElementById(id).checked = false;
      const c = document.getElementById("view"), g = c.getContext("2d"), heat = document.getElementById("heat");
      const grab = (t, on) => { heat.checked = on; window.marcopolo.seek(t); return g.getImageData(0, 0, c.width, c.height).data; };
      const count = (p, q) => { let n = 0; for (let i = 0; i < p.length; i += 4) if (p[i] !== q[i] || p[i + 1] !== q[i + 1] || p[i + 2] !== q[i + 2]) n++; return n; };
      const on1 = grab(t1, true), on2 = grab(t2, true), off1 = grab(t1, false), off2 = grab(t2, false);
      const scale = (heat.checked = true, window.marcopolo.seek(t2), !document.getElementById("heatScale").hidden);
      return { heat1: count(on1, off1), heat2: count(on2, off2), on: count(on1, on2), off: count(off1, off2), scale,
               lo: document.getElementById("heatLo").textContent };
    }, [a.t + 1, b.t + 1]);
    console.log("heat map pixels: " + JSON.stringify(diff));
    check(diff.heat1 > 20000 && diff.heat2 > 20000, `the heat map barely colours the canvas: ${JSON.stringify(diff)}`);
    check(diff.on > diff.off + 2000, `two refreshes' fields look alike: ${JSON.stringify(diff)}`);
    check(diff.scale && diff.lo !== "", `no colour scale beside the heat map: ${JSON.stringify(diff)}`);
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

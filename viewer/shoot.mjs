// The browser side of scripts/view.sh (hippo_viewer.view starts it; docs/viewer.md): serves a
// directory with http-server (HTTP range requests, which Studio's remote-file reader needs and
// Python's http.server does not answer), opens the host page in Debian's Chromium through
// playwright-core (software WebGL: SwiftShader), waits until the layout's panels are drawn, and
// takes the screenshots. One argument: a JSON file with the job (see hippo_viewer.view.browser_job).
// Prints one JSON line on stdout: timings (s after page.goto), the console, the screenshots and the
// panels' boxes. Exit status 0, 1 when the page failed (an error is in the JSON), 2 for a bad job.
import { createRequire } from "module";
import fs from "fs";
import path from "path";

const require = createRequire(import.meta.url);
const { chromium } = require("playwright-core");
const httpServer = require("http-server");

// Chromium flags: software WebGL (SwiftShader; --disable-gpu would turn WebGL off), and nothing
// that reaches for the network (this machine has none but its package registries)
const BROWSER_ARGS = [
  "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader",
  "--no-sandbox",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--disable-default-apps",
  "--disable-features=Translate,MediaRouter,OptimizationHints",
];

function fail(code, message) {
  process.stdout.write(JSON.stringify({ ok: false, error: message }) + "\n");
  process.exit(code);
}

const LIVE_FRAMES = 200;   // the live source's messages before it counts as sending (at 100 Hz: well under a second)
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function main() {
  if (process.argv.length !== 3) {
    fail(2, "usage: node shoot.mjs JOB.json");
  }
  const job = JSON.parse(fs.readFileSync(process.argv[2], "utf8"));
  const t0 = Date.now();
  const now = () => (Date.now() - t0) / 1000;
  const timings = {};
  const consoleLog = [];

  // ---- the static server: the host page, the bundle, the bag and the layout, on loopback ----
  const server = httpServer.createServer({
    root: job.root,
    cache: -1,
    showDir: "false",
    before: [
      (req, res) => {
        if (timings.bag_requested === undefined && req.url.startsWith("/bag.mcap")) {
          timings.bag_requested = now();
        }
        res.emit("next");
      },
    ],
  });
  await new Promise((resolve) => server.listen(0, "127.0.0.1", resolve));
  const origin = `http://127.0.0.1:${server.server.address().port}`;
  const query = job.query.replaceAll("{origin}", encodeURIComponent(origin));

  const browser = await chromium.launch({ executablePath: job.browser, args: BROWSER_ARGS });
  const result = { ok: false, url: `${origin}/index.html?${query}`, timings, console: consoleLog, screenshots: [] };
  try {
    const context = await browser.newContext({ viewport: { width: job.viewport[0], height: job.viewport[1] } });
    // the sidebars closed and the onboarding tooltips marked as shown, before the app reads them
    await context.addInitScript((storage) => {
      for (const [k, v] of Object.entries(storage)) {
        window.localStorage.setItem(k, JSON.stringify(v));
      }
    }, job.local_storage);
    const page = await context.newPage();
    // the live source's messages: binary frames over a websocket of the page or of one of its workers
    let liveFrames = 0;
    const countFrames = (ws) => ws.on("framereceived", (f) => {
      if (typeof f.payload !== "string") {
        liveFrames += 1;
      }
    });
    page.on("websocket", countFrames);
    page.on("worker", (w) => w.on && w.on("websocket", countFrames));
    page.on("console", (m) => consoleLog.push({ t: now(), type: m.type(), text: m.text() }));
    page.on("pageerror", (e) => consoleLog.push({ t: now(), type: "pageerror", text: String(e && e.stack ? e.stack : e) }));
    const deadline = Date.now() + job.timeout_s * 1000;
    // (a screenshot waits for a frame of the compositor: on two busy cores with SwiftShader that took more
    // than Playwright's default 30 s once; the job's deadline bounds it instead)
    const shotTimeout = job.timeout_s * 1000;
    const waitFor = async (what, probe) => {
      for (;;) {
        const v = await probe();
        if (v) {
          return v;
        }
        const problem = await page.evaluate(() => window.hippoViewer && window.hippoViewer.error);
        if (problem) {
          throw new Error(`the host page failed: ${problem}`);
        }
        if (Date.now() > deadline) {
          throw new Error(`${what} not reached within ${job.timeout_s} s`);
        }
        await sleep(250);
      }
    };

    await page.goto(result.url, { waitUntil: "load", timeout: job.timeout_s * 1000 });
    timings.page_loaded = now();
    await waitFor("the app's first render", () => page.evaluate(() => window.hippoViewer && window.hippoViewer.rendered));
    timings.app_rendered = now();
    const panelBox = async (id) => {
      const el = page.locator(`[data-testid="panel-mouseenter-container ${id}"]`);
      return (await el.count()) === 1 ? await el.boundingBox() : null;
    };
    await waitFor("every panel of the layout", async () => {
      for (const id of job.panels) {
        if (!(await panelBox(id))) {
          return false;
        }
      }
      return true;
    });
    timings.panels_mounted = now();
    // a bag's player has data once the playback time shows a time other than the first one shown
    const clock = () => page.locator('[data-testid="PlaybackTime-text"] input').inputValue({ timeout: 1000 }).catch(() => "");
    if (job.mode === "bag") {
      const first = await clock();
      await waitFor("data from the bag (the playback time)", async () => {
        const v = await clock();
        return v && v !== first;
      });
    } else {
      // a live source has no playback controls: it has data once its messages come (LIVE_FRAMES binary
      // frames over the websocket) and the page keeps changing with them (3 screenshots in a row, 0.5 s
      // apart, each unlike the one before: the 3D panel drawing; one changed pair was not enough under load)
      await waitFor("messages from the live source", async () => liveFrames >= LIVE_FRAMES);
      let prev = await page.screenshot({ timeout: shotTimeout });
      let changes = 0;
      await waitFor("data from the live source (a changing page)", async () => {
        await sleep(500);
        const png = await page.screenshot({ timeout: shotTimeout });
        changes = png.equals(prev) ? 0 : changes + 1;
        prev = png;
        return changes >= 3;
      });
      timings.live_frames = liveFrames;
    }
    timings.data = now();

    const shots = [];
    if (job.mode === "bag") {
      // drawn: the page no longer changes (job.settle consecutive identical screenshots, 0.5 s apart)
      let last = null;
      let same = 0;
      let since = null;
      await waitFor("a still page (everything drawn)", async () => {
        const png = await page.screenshot({ timeout: shotTimeout });
        if (last && png.equals(last)) {
          same += 1;
        } else {
          same = 0;
          since = now();
        }
        last = png;
        if (same + 1 >= job.settle) {
          return true;
        }
        await sleep(500);
        return false;
      });
      timings.drawn = since;
      fs.writeFileSync(job.out, last);
      shots.push({ file: job.out, t: since });
    } else {
      for (let i = 0; i < job.captures; i += 1) {
        await sleep(job.interval_s * 1000);
        const file = job.captures === 1 ? job.out : job.out.replace(/\.png$/, `-${i + 1}.png`);
        await page.screenshot({ path: file, timeout: shotTimeout });
        shots.push({ file, t: now() });
      }
    }
    result.screenshots = shots;
    result.panels = {};
    for (const id of job.panels) {
      result.panels[id] = { box: await panelBox(id) };
      if (job.panels_dir) {
        const file = path.join(job.panels_dir, `${id.replace(/[^A-Za-z0-9_-]+/g, "_")}.png`);
        await page.screenshot({ path: file, clip: result.panels[id].box, timeout: shotTimeout });
        result.panels[id].file = file;
      }
    }
    result.viewport = job.viewport;
    result.ok = true;
  } catch (error) {
    result.error = String(error && error.message ? error.message : error);
  } finally {
    await browser.close();
    server.close();
  }
  process.stdout.write(JSON.stringify(result) + "\n");
  process.exit(result.ok ? 0 : 1);
}

main().catch((error) => fail(1, String(error && error.stack ? error.stack : error)));

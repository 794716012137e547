// Screenshot of a Rerun web viewer page in headless Chromium.
//
// How to run (Debian's chromium and playwright-core from npm, in a scratch folder,
// not in this repo):
//
//   apt-get install -y chromium
//   mkdir -p /tmp/shot && (cd /tmp/shot && npm install playwright-core)
//   .venv/bin/python launch/evaluate.py policy=pid episodes=3 out=/tmp/run/rollouts/demo.rrd
//   .venv/bin/python launch/view.py /tmp/run --web --port 9090 &      # prints the URL
//   NODE_PATH=/tmp/shot/node_modules node benchmarks/web_screenshot.mjs \
//       "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy" \
//       benchmarks/results/rerun_web_drone2d.png [wait_seconds=40] [1600x900]
//   kill %1                                                            # the viewer server
//
// The viewer is a wasm app rendered with WebGL on SwiftShader (no GPU): it needs tens of
// seconds to load and draw, so the script waits (default 40 s) before the screenshot.
import { createRequire } from "node:module";

// require() (unlike import) looks in NODE_PATH, so playwright-core can live outside the repo
const { chromium } = createRequire(import.meta.url)("playwright-core");

const [url, out = "rerun_web.png", waitArg = "40", sizeArg = "1600x900"] = process.argv.slice(2);
if (!url) {
  console.error("usage: node web_screenshot.mjs URL OUT.png [wait_seconds] [WIDTHxHEIGHT]");
  process.exit(2);
}
const [width, height] = sizeArg.split("x").map(Number);

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: true,
  args: [
    "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
  ],
});
try {
  const page = await browser.newPage({ viewport: { width, height } });
  page.on("pageerror", (err) => console.error("page error:", err.message));
  await page.goto(url, { waitUntil: "domcontentloaded", timeout: 60_000 });
  await page.waitForTimeout(Number(waitArg) * 1000);
  await page.screenshot({ path: out });
  console.log(`wrote ${out}`);
} finally {
  await browser.close();
}

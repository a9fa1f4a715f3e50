// The dashboard on a server that requires keys, driven like a user would
// (playwright-core over Debian's chromium): the fleet page asks for a key
// once, the key opens the fleet table and then the gyro page without being
// asked again, the key never appears in a URL, and the console stays clean.
//
//   node scripts/ci/dashboard_keyed.mjs BASE_URL KEY OUT_DIR
import { chromium } from "playwright-core";

const [base, key, out] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox"],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 1000 } });
const problems = [];
const urls = [];
page.on("console", (m) => { if (m.type() === "error" || m.type() === "warning") problems.push(`console ${m.type()}: ${m.text()}`); });
page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
page.on("request", (r) => urls.push(r.url()));
let failed = false;
const check = (ok, what) => { console.log(`${ok ? "ok" : "FAILED"}: ${what}`); if (!ok) failed = true; };

await page.goto(base + "/#/");
const dialog = page.locator("#keydialog");
await dialog.waitFor({ state: "visible", timeout: 10000 });
check(true, "the fleet page asks for a key");
await page.fill("#keyinput", key);
await page.click("#keyform button");
await page.waitForSelector("body[data-ready=yes] #fleet tbody tr", { timeout: 20000 });
const serials = await page.$$eval("#fleet tbody tr", (rows) => rows.map((r) => r.dataset.serial));
check(serials.length > 0, `the fleet table lists ${serials.length} rows after the key`);
await page.screenshot({ path: `${out}/keyed-fleet.png`, fullPage: true });

// Another page of the same session: no second prompt.
await page.click(`#fleet tbody tr a`);
await page.waitForSelector("body[data-page=gyro][data-ready=yes] svg", { timeout: 20000 });
check(!(await dialog.isVisible()), "the gyro page opens without asking again");
const charts = await page.locator("figure.chart svg").count();
check(charts > 0, `the gyro page shows ${charts} charts`);
await page.screenshot({ path: `${out}/keyed-gyro.png`, fullPage: true });

check(!urls.some((u) => u.includes(key)), "the key is in no URL");
const stored = await page.evaluate(() => sessionStorage.getItem("gyrocast-key"));
check(stored === key, "the key is kept in sessionStorage");
const local = await page.evaluate(() => Object.keys(localStorage).length);
check(local === 0, "nothing in localStorage");
// 401s before the key is entered are expected; anything else is not.
const unexpected = problems.filter((p) => !p.includes("401"));
check(unexpected.length === 0, "no console errors" + (unexpected.length ? `: ${unexpected.join("; ")}` : ""));
await browser.close();
process.exit(failed ? 1 : 0);

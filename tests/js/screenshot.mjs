// Loads a page in headless Chromium, lets it run for WAIT_MS of real time, then saves a PNG
// screenshot and prints what the page's script reports (window.convoyView: ticks received,
// last t_s) as JSON. Drives Chromium over its DevTools protocol (with the ws package), since
// `chromium --screenshot` does not wait for a live page.
//
//   node screenshot.mjs URL OUT.png WAIT_MS
// Exit status: 0 saved, 1 Chromium failed, 2 bad usage.
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import WebSocket from "ws";

const [url, out, waitText] = process.argv.slice(2);
const wait_ms = Number(waitText);
if (!url || !out || !(wait_ms >= 0)) {
  console.error("usage: node screenshot.mjs URL OUT.png WAIT_MS");
  process.exit(2);
}
const profile = mkdtempSync(join(tmpdir(), "convoy-chromium-"));
const chromium = spawn("chromium", [
  "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
  `--user-data-dir=${profile}`, "--window-size=1100,700", "--remote-debugging-port=0",
  "about:blank",
], { stdio: ["ignore", "ignore", "pipe"], detached: true }); // its own process group
const exited = new Promise((resolve) => chromium.once("exit", resolve));
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
// Chromium and its helper processes gone (their profile writes end with them), then the
// profile removed.
const cleanup = async () => {
  const gone = await Promise.race([exited.then(() => true), sleep(5000).then(() => false)]);
  try {
    process.kill(-chromium.pid, "SIGKILL"); // the helpers too, even after a clean exit
  } catch {}
  if (!gone) await exited;
  for (let attempt = 0; ; ++attempt) {
    try {
      rmSync(profile, { recursive: true, force: true });
      return;
    } catch (error) {
      if (attempt === 20) {
        console.error(`warning: cannot remove ${profile}: ${error.message}`);
        return;
      }
      await sleep(100);
    }
  }
};
const fail = async (message) => {
  console.error(message);
  try {
    process.kill(-chromium.pid, "SIGKILL");
  } catch {}
  await cleanup();
  process.exit(1);
};
const timer = setTimeout(() => fail("chromium: no answer within 60 s"), 60000 + wait_ms);

try {
  const endpoint = await new Promise((resolve, reject) => {
    let text = "";
    chromium.stderr.on("data", (chunk) => {
      text += chunk;
      const match = text.match(/DevTools listening on (ws:\/\/\S+)/);
      if (match) resolve(match[1]);
    });
    chromium.on("exit", (code) => reject(new Error(`chromium exited ${code}: ${text.slice(-2000)}`)));
  });
  const ws = new WebSocket(endpoint);
  await new Promise((resolve, reject) => { ws.on("open", resolve); ws.on("error", reject); });
  let nextId = 1;
  const pending = new Map();
  ws.on("message", (data) => {
    const message = JSON.parse(data);
    if (message.id && pending.has(message.id)) {
      const { resolve, reject } = pending.get(message.id);
      pending.delete(message.id);
      message.error ? reject(new Error(JSON.stringify(message.error))) : resolve(message.result);
    }
  });
  const send = (method, params = {}, sessionId = undefined) => new Promise((resolve, reject) => {
    const id = nextId++;
    pending.set(id, { resolve, reject });
    ws.send(JSON.stringify({ id, method, params, sessionId }));
  });
  const { targetId } = await send("Target.createTarget", { url });
  const { sessionId } = await send("Target.attachToTarget", { targetId, flatten: true });
  await new Promise((r) => setTimeout(r, wait_ms));
  const seen = await send("Runtime.evaluate", {
    expression: "JSON.stringify({ticks: window.convoyView ? window.convoyView.ticks : -1, " +
                "t_s: window.convoyView ? window.convoyView.t_s : -1, " +
                "events: document.getElementById('events').textContent})",
    returnByValue: true,
  }, sessionId);
  const shot = await send("Page.captureScreenshot", { format: "png" }, sessionId);
  writeFileSync(out, Buffer.from(shot.data, "base64"));
  process.stdout.write(seen.result.value);
  await send("Browser.close").catch(() => {});
} catch (error) {
  await fail(`chromium: ${error.message}`);
}
clearTimeout(timer);
await cleanup();
process.exit(0);

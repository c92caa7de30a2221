// A minimal Chrome DevTools Protocol client for the dashboard's browser test: starts
// headless Chromium, opens a page and drives it (evaluate, wait, click, screenshot,
// downloads). Dependency-free: Node 20's WebSocket (run node --experimental-websocket).
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

export async function launchChromium({ executable = process.env.CHROMIUM || "/usr/bin/chromium", width = 1366, height = 900 } = {}) {
  const profile = mkdtempSync(join(tmpdir(), "gwrl-e2e-chromium-"));
  const args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--disable-extensions", "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
                `--window-size=${width},${height}`, `--user-data-dir=${profile}`,
                "--remote-debugging-port=0", "about:blank"];
  // In a process group of its own, so that kill() stops its helper processes too (they write
  // into the profile while they end).
  const child = spawn(executable, args, { stdio: ["ignore", "ignore", "pipe"], detached: true });
  const kill = () => { try { process.kill(-child.pid, "SIGKILL"); } catch { /* gone */ } };
  // Chromium that never came up is killed and its profile removed.
  const url = await new Promise((resolve, reject) => {
    let text = "";
    const timer = setTimeout(() => reject(new Error(`chromium did not start:\n${text}`)), 30000);
    child.stderr.on("data", (chunk) => {
      text += chunk;
      const m = text.match(/DevTools listening on (ws:\/\/\S+)/);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    child.on("exit", (code) => { clearTimeout(timer); reject(new Error(`chromium exited (${code}):\n${text}`)); });
  }).catch((error) => {
    kill();
    rmSync(profile, { recursive: true, force: true, maxRetries: 10 });
    throw error;
  });
  child.stderr.resume();
  const browser = await Connection.open(url);
  const close = async () => {
    try { await browser.send("Browser.close", {}, null, 3000); } catch { /* already gone */ }
    browser.close();
    await new Promise((r) => { if (child.exitCode !== null) r(); else { child.once("exit", r); setTimeout(() => { kill(); r(); }, 5000); } });
    rmSync(profile, { recursive: true, force: true, maxRetries: 10 });
  };
  return { browser, close, child, kill };
}

export class Connection {
  static open(url) {
    return new Promise((resolve, reject) => {
      const ws = new WebSocket(url);
      ws.onopen = () => resolve(new Connection(ws));
      ws.onerror = (e) => reject(new Error(`cannot connect to ${url}: ${e.message || e}`));
    });
  }
  constructor(ws) {
    this.ws = ws;
    this.next = 1;
    this.pending = new Map();
    this.handlers = new Set();
    ws.onmessage = (event) => {
      const msg = JSON.parse(event.data);
      if (msg.id && this.pending.has(msg.id)) {
        const { resolve, reject, timer } = this.pending.get(msg.id);
        clearTimeout(timer);
        this.pending.delete(msg.id);
        if (msg.error) reject(new Error(`${msg.error.message} ${msg.error.data || ""}`));
        else resolve(msg.result);
      } else if (msg.method) {
        for (const h of [...this.handlers]) h(msg);
      }
    };
  }
  send(method, params = {}, sessionId = null, timeout = 30000) {
    const id = this.next++;
    const msg = { id, method, params };
    if (sessionId) msg.sessionId = sessionId;
    return new Promise((resolve, reject) => {
      const timer = setTimeout(() => { this.pending.delete(id); reject(new Error(`CDP ${method} timed out`)); }, timeout);
      this.pending.set(id, { resolve, reject, timer });
      this.ws.send(JSON.stringify(msg));
    });
  }
  on(handler) { this.handlers.add(handler); return () => this.handlers.delete(handler); }
  close() { try { this.ws.close(); } catch { /* closed */ } }
}

export class Page {
  static async open(browser, url) {
    const { targetId } = await browser.send("Target.createTarget", { url: "about:blank" });
    const { sessionId } = await browser.send("Target.attachToTarget", { targetId, flatten: true });
    const page = new Page(browser, sessionId);
    page.errors = [];
    browser.on((msg) => {
      if (msg.sessionId !== sessionId) return;
      if (msg.method === "Runtime.exceptionThrown") page.errors.push(msg.params.exceptionDetails.exception?.description || msg.params.exceptionDetails.text);
      if (msg.method === "Runtime.consoleAPICalled" && msg.params.type === "error")
        page.errors.push(msg.params.args.map((a) => a.value ?? a.description).join(" "));
      // What the Content-Security-Policy blocks (an inline style, a script) is logged here.
      if (msg.method === "Log.entryAdded" && /Content.Security.Policy/i.test(msg.params.entry.text))
        page.errors.push(msg.params.entry.text);
    });
    await page.send("Page.enable");
    await page.send("Runtime.enable");
    await page.send("Log.enable");
    await page.goto(url);
    return page;
  }
  constructor(browser, sessionId) { this.browser = browser; this.sessionId = sessionId; }
  send(method, params = {}) { return this.browser.send(method, params, this.sessionId); }

  async goto(url) {
    const loaded = new Promise((resolve) => {
      const off = this.browser.on((msg) => {
        if (msg.sessionId === this.sessionId && msg.method === "Page.loadEventFired") { off(); resolve(); }
      });
    });
    await this.send("Page.navigate", { url });
    await loaded;
  }
  // Evaluates an expression (may return a promise) and returns its JSON value.
  async eval(expression) {
    const r = await this.send("Runtime.evaluate", { expression, awaitPromise: true, returnByValue: true });
    if (r.exceptionDetails) throw new Error(`page error in ${expression}: ${r.exceptionDetails.exception?.description || r.exceptionDetails.text}`);
    return r.result.value;
  }
  // Polls `expression` until it is truthy; returns its value.
  async waitFor(expression, { timeout = 30000, interval = 100, what = expression } = {}) {
    const end = Date.now() + timeout;
    let last;
    while (Date.now() < end) {
      try { last = await this.eval(expression); if (last) return last; } catch (e) { last = e.message; }
      await new Promise((r) => setTimeout(r, interval));
    }
    throw new Error(`timed out after ${timeout} ms waiting for: ${what} (last: ${JSON.stringify(last)})`);
  }
  async click(selector) {
    const ok = await this.eval(`(() => { const n = document.querySelector(${JSON.stringify(selector)}); if (!n) return false; n.scrollIntoView(); n.click(); return true; })()`);
    if (!ok) throw new Error(`nothing to click at ${selector}`);
  }
  async screenshot(path, { fullPage = true, selector = null } = {}) {
    let clip;
    if (selector) {
      const r = await this.eval(`(() => { const b = document.querySelector(${JSON.stringify(selector)}).getBoundingClientRect();
        return { x: b.x + scrollX, y: b.y + scrollY, width: b.width, height: b.height }; })()`);
      clip = { ...r, scale: 1 };
      fullPage = true;
    } else if (fullPage) {
      const { cssContentSize } = await this.send("Page.getLayoutMetrics");
      clip = { x: 0, y: 0, width: Math.ceil(cssContentSize.width), height: Math.min(Math.ceil(cssContentSize.height), 4000), scale: 1 };
    }
    const { data } = await this.send("Page.captureScreenshot", { format: "png", captureBeyondViewport: fullPage, ...(clip ? { clip } : {}) });
    writeFileSync(path, Buffer.from(data, "base64"));
  }
}

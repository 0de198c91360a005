// Takes the book's screenshot of `sdfc preview` from headless Chromium through the DevTools
// protocol: waits until the page shows its still image, then captures the page.
// Usage (book/preview-screenshot.sh runs it): node --experimental-websocket book/preview-screenshot.mjs DEBUG_PORT OUT.png
import { writeFileSync } from 'node:fs';

const [port, out] = process.argv.slice(2);
const targets = await (await fetch(`http://127.0.0.1:${port}/json`)).json();
const page = targets.find((t) => t.type === 'page' && t.url.includes('still=1'));
const ws = new WebSocket(page.webSocketDebuggerUrl);
let id = 0;
const pending = new Map();
ws.onmessage = (m) => {
  const msg = JSON.parse(m.data);
  if (msg.id && pending.has(msg.id)) pending.get(msg.id)(msg.result);
};
await new Promise((r) => (ws.onopen = r));
const call = (method, params = {}) => new Promise((r) => { pending.set(++id, r); ws.send(JSON.stringify({ id, method, params })); });
for (let i = 0; i < 600; i++) {
  const r = await call('Runtime.evaluate', { expression: "document.getElementById('frame-time').textContent" });
  if (r.result.value === 'still image') break;
  await new Promise((r) => setTimeout(r, 100));
}
const shot = await call('Page.captureScreenshot', { format: 'png' });
writeFileSync(out, Buffer.from(shot.data, 'base64'));
ws.close();

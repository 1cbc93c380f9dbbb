// A Foxglove WebSocket client (the npm package @foxglove/ws-protocol, over the ws package) that
// watches a convoy live view until the server closes or the time limit passes: it connects
// (retrying until the server is up), subscribes to every advertised channel, decodes each
// message by its channel's encoding (json), and prints what it saw as JSON on stdout:
//   {serverInfo, channels: [{id, topic, encoding, schemaName, schemaEncoding, schemaValid}],
//    messages: {topic: [{timestamp, value}]}, statuses, closed}
//
//   node view_client.mjs ws://127.0.0.1:PORT LIMIT_S
// Exit status: 0 watched, 1 never connected, 2 bad usage.
import wsProtocol from "@foxglove/ws-protocol"; // CommonJS: no named exports
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const [url, limitText] = process.argv.slice(2);
const limit_s = Number(limitText);
if (!url || !(limit_s > 0)) {
  console.error("usage: node view_client.mjs ws://HOST:PORT LIMIT_S");
  process.exit(2);
}
const deadline = Date.now() + limit_s * 1000;
const out = { serverInfo: null, channels: [], messages: {}, statuses: [], closed: false };
const topicOf = new Map(); // subscription id -> topic

function watch() {
  return new Promise((resolve) => {
    const client = new FoxgloveClient({
      ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
    });
    let opened = false;
    client.on("open", () => { opened = true; });
    client.on("serverInfo", (info) => { out.serverInfo = info; });
    client.on("status", (status) => out.statuses.push(status));
    client.on("advertise", (channels) => {
      for (const channel of channels) {
        let schemaValid = false;
        try { schemaValid = typeof JSON.parse(channel.schema) === "object"; } catch {}
        out.channels.push({
          id: channel.id, topic: channel.topic, encoding: channel.encoding,
          schemaName: channel.schemaName, schemaEncoding: channel.schemaEncoding, schemaValid,
        });
        topicOf.set(client.subscribe(channel.id), channel.topic);
        out.messages[channel.topic] = [];
      }
    });
    client.on("message", ({ subscriptionId, timestamp, data }) => {
      const topic = topicOf.get(subscriptionId);
      const text = new TextDecoder().decode(
        new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
      out.messages[topic].push({ timestamp: timestamp.toString(), value: JSON.parse(text) });
    });
    const timer = setTimeout(() => { client.close(); resolve(opened); }, deadline - Date.now());
    client.on("close", () => {
      clearTimeout(timer);
      if (opened) out.closed = true;
      resolve(opened);
    });
    client.on("error", () => {}); // a refused connection: close follows, and we retry
  });
}

while (Date.now() < deadline) {
  if (await watch()) break;
  await new Promise((r) => setTimeout(r, 100));
}
if (!out.serverInfo) {
  console.error(`never connected to ${url} within ${limit_s} s`);
  process.exit(1);
}
process.stdout.write(JSON.stringify(out));

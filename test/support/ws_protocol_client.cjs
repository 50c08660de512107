// A viewer as older Lichtblick releases connect: @foxglove/ws-protocol 0.8's FoxgloveClient, out of the box,
// over the `ws` package, offering only FoxgloveClient.SUPPORTED_SUBPROTOCOL ("foxglove.websocket.v1").
//
//   node ws_protocol_client.cjs ws://127.0.0.1:PORT TOPIC COUNT TIMEOUT_S
//
// One JSON object per line on stdout: {"event":"open","protocol":...}, {"event":"serverInfo",...},
// {"event":"channel",...} for TOPIC, then COUNT {"event":"message","timestamp":"<ns>","data":"<base64>"};
// any "error" event of the client is printed and ends the run with exit 1, as does the timeout.
// Modules are resolved from NODE_PATH (the test installs them under build/).
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const [url, topic, countText, timeoutText] = process.argv.slice(2);
const count = Number(countText);
const say = (obj) => process.stdout.write(JSON.stringify(obj) + "\n");
const fail = (why) => { say({ event: "error", message: String(why) }); process.exit(1); };
setTimeout(() => fail(`timed out after ${timeoutText} s`), Number(timeoutText) * 1000);

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
ws.on("unexpected-response", (_req, res) => fail(`handshake refused: HTTP ${res.statusCode}`));
const client = new FoxgloveClient({ ws });
let received = 0;
let subscription = null;
client.on("error", (error) => fail(error && error.message ? error.message : error));
client.on("open", () => say({ event: "open", protocol: ws.protocol }));
client.on("serverInfo", (info) => say({ event: "serverInfo", name: info.name, capabilities: info.capabilities }));
client.on("advertise", (channels) => {
  for (const channel of channels) {
    if (channel.topic === topic && subscription === null) {
      say({ event: "channel", topic: channel.topic, encoding: channel.encoding, schemaName: channel.schemaName,
            schemaEncoding: channel.schemaEncoding });
      subscription = client.subscribe(channel.id);
    }
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  if (subscriptionId !== subscription) return;
  const bytes = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
  say({ event: "message", timestamp: timestamp.toString(), data: bytes.toString("base64") });
  if (++received >= count) {
    client.close();
    process.exit(0);
  }
});

// `floornav serve --foxglove-port 0` checked with @foxglove/ws-protocol, the official client:
// serverInfo and advertise, subscriptions to every channel with messages that match the
// official @foxglove/schemas JSON Schemas, the camera rate, and a /goal published by the
// client that the navigator takes (seen in the web API's /api/state).
import { test, before, after } from "node:test";
import fs from "node:fs";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import readline from "node:readline";
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
import * as official from "@foxglove/schemas/jsonschema.js";
import { schemaFaults } from "./schema_check.mjs";

const exe = process.env.FLOORNAV_EXE;
const webDir = process.env.FLOORNAV_WEB_DIR;
assert.ok(exe && webDir, "FLOORNAV_EXE and FLOORNAV_WEB_DIR must be set");

let serve;
let started;

before(async () => {
  serve = spawn(exe, ["--json", "serve", "--port", "0", "--foxglove-port", "0", "--bind",
    "127.0.0.1", "--web-dir", webDir, "--duration", "120"], { stdio: ["ignore", "pipe", "inherit"] });
  const lines = readline.createInterface({ input: serve.stdout });
  started = await new Promise((resolve, reject) => {
    serve.on("exit", (code) => reject(new Error(`floornav serve exited with ${code}`)));
    lines.once("line", (line) => resolve(JSON.parse(line)));
  });
});

after(() => {
  serve?.kill("SIGINT");
});

function connect() {
  return new FoxgloveClient({
    ws: new WebSocket(started.foxglove_url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
  });
}

function once(client, event) {
  return new Promise((resolve) => client.on(event, resolve));
}

const officialByName = (name) => official[name.replace("foxglove.", "")];

test("serverInfo, advertise, subscribe: every channel's messages match the official schemas", async () => {
  const client = connect();
  const [info, channels] = await Promise.all([once(client, "serverInfo"), once(client, "advertise")]);
  assert.ok(info.capabilities.includes("clientPublish"));
  assert.deepEqual(info.supportedEncodings, ["json"]);
  const topics = channels.map((c) => c.topic);
  for (const t of ["/map", "/tf", "/camera/image", "/camera/floor_mask", "/camera/calibration",
    "/sonar", "/plan", "/trajectory", "/planner/grown", "/planner/graph", "/status", "/explore"]) {
    assert.ok(topics.includes(t), `${t} not advertised`);
  }
  // The layout floornav ships names only advertised topics.
  const layout = JSON.parse(fs.readFileSync(new URL("../floornav-layout.json", import.meta.url)));
  for (const t of Object.keys(layout.configById["3D!floornav"].topics)) {
    assert.ok(topics.includes(t), `the layout names ${t}, which is not advertised`);
  }
  const byId = new Map(channels.map((c) => [c.id, c]));
  for (const c of channels) {
    assert.equal(c.encoding, "json");
    assert.equal(c.schemaEncoding, "jsonschema");
    assert.ok(officialByName(c.schemaName), `${c.schemaName} is not a Foxglove schema`);
    JSON.parse(c.schema);
  }
  const subscriptions = new Map();
  for (const c of channels) subscriptions.set(client.subscribe(c.id), c);
  const received = new Map();
  const frames = new Set();
  const faults = [];
  const imageTimes = [];
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const channel = subscriptions.get(subscriptionId);
    assert.ok(channel, "message on an unknown subscription");
    const message = JSON.parse(new TextDecoder().decode(data));
    faults.push(...schemaFaults(message, officialByName(channel.schemaName)));
    received.set(channel.topic, (received.get(channel.topic) ?? 0) + 1);
    if (channel.topic === "/tf") frames.add(`${message.parent_frame_id}->${message.child_frame_id}`);
    if (channel.topic === "/camera/image") {
      assert.equal(message.format, "jpeg");
      imageTimes.push(performance.now());
      assert.ok(timestamp > 0n);
    }
  });
  await new Promise((r) => setTimeout(r, 4000));
  client.close();
  assert.deepEqual(faults.slice(0, 5), []);
  for (const t of ["/map", "/tf", "/camera/image", "/camera/floor_mask", "/camera/calibration",
    "/sonar", "/plan", "/trajectory", "/status"]) {
    assert.ok((received.get(t) ?? 0) > 0, `no message on ${t}`);
  }
  for (const f of ["map->odom", "odom->base_link", "base_link->camera", "map->base_link_truth"]) {
    assert.ok(frames.has(f), `no transform ${f}`);
  }
  const hz = (imageTimes.length - 1) / ((imageTimes.at(-1) - imageTimes[0]) / 1000);
  console.log(`camera: ${imageTimes.length} JPEG frames at ${hz.toFixed(2)} Hz`);
  assert.ok(hz >= 4.5, `camera at ${hz.toFixed(2)} Hz`);
  byId.clear();
});

test("a goal published on /goal reaches the navigator", async () => {
  const state = async () => (await fetch(`${started.url}api/state`)).json();
  const before = await state();
  const client = connect();
  await once(client, "serverInfo");
  const channel = client.advertise({ topic: "/goal", encoding: "json", schemaName: "foxglove.PoseInFrame" });
  const goal = { x: before.pose.x + 0.6 * Math.cos(before.pose.yaw_rad),
    y: before.pose.y + 0.6 * Math.sin(before.pose.yaw_rad) };
  const message = {
    timestamp: { sec: 0, nsec: 0 },
    frame_id: "map",
    pose: { position: { x: goal.x, y: goal.y, z: 0 }, orientation: { x: 0, y: 0, z: 0, w: 1 } },
  };
  assert.deepEqual(schemaFaults(message, official.PoseInFrame), []);
  client.sendMessage(channel, new TextEncoder().encode(JSON.stringify(message)));
  let after;
  for (let i = 0; i < 50; ++i) {
    await new Promise((r) => setTimeout(r, 100));
    after = await state();
    if (after.goal && Math.hypot(after.goal[0] - goal.x, after.goal[1] - goal.y) < 2e-3) break;
  }
  client.close();
  assert.ok(after.goal, `the navigator has no goal (mode ${after.mode}: ${after.status})`);
  // The web API rounds to millimetres.
  assert.ok(Math.hypot(after.goal[0] - goal.x, after.goal[1] - goal.y) < 2e-3,
    `goal ${after.goal} (before: ${JSON.stringify(before.goal)}), mode ${after.mode}: ${after.status}`);
});

test("a client without the foxglove.websocket.v1 subprotocol is refused", async () => {
  const ws = new WebSocket(started.foxglove_url, ["not-foxglove"]);
  const outcome = await new Promise((resolve) => {
    ws.on("open", () => resolve("open"));
    ws.on("error", () => resolve("refused"));
    ws.on("unexpected-response", () => resolve("refused"));
  });
  ws.terminate();
  assert.equal(outcome, "refused");
});

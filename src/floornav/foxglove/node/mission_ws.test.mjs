// `floornav mission --foxglove-port 0` watched and steered with @foxglove/ws-protocol, the
// official client: the channels arrive while the mission drives, and a goal published on /goal
// is queued by the server and driven to by the mission loop (the run ends there).
import { test } from "node:test";
import assert from "node:assert/strict";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { spawn } from "node:child_process";
import readline from "node:readline";
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const exe = process.env.FLOORNAV_EXE;
assert.ok(exe, "FLOORNAV_EXE must be set");

test("a live mission: channels arrive, a /goal from Foxglove is driven to", async () => {
  const out = fs.mkdtempSync(path.join(os.tmpdir(), "floornav-mission-ws-"));
  const mission = spawn(exe, ["mission", "--world", "office", "--goal", "6,7.5", "--no-kidnap",
    "--no-progress", "--timeout", "60", "--foxglove-port", "0", "--foxglove-time-scale", "2",
    "--out", out], { stdio: ["ignore", "ignore", "pipe"] });
  const exited = new Promise((resolve) => mission.on("exit", resolve));
  const lines = readline.createInterface({ input: mission.stderr });
  const stderr = [];
  const url = await new Promise((resolve, reject) => {
    lines.on("line", (line) => {
      stderr.push(line);
      const m = /Foxglove at (ws:\/\/\S+)/.exec(line);
      if (m) resolve(m[1]);
    });
    mission.on("exit", (code) => reject(new Error(`mission exited with ${code}: ${stderr.join("\n")}`)));
  });
  assert.match(url, /^ws:\/\/127\.0\.0\.1:\d+$/, "the server binds the loopback by default");

  const client = new FoxgloveClient({
    ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
  });
  const channels = await new Promise((resolve) => client.on("advertise", resolve));
  const subscriptions = new Map();
  for (const c of channels) subscriptions.set(client.subscribe(c.id), c.topic);
  const received = new Map();
  let truth;
  const firstTruth = new Promise((resolve) => {
    client.on("message", ({ subscriptionId, data }) => {
      const topic = subscriptions.get(subscriptionId);
      received.set(topic, (received.get(topic) ?? 0) + 1);
      if (topic !== "/tf") return;
      const m = JSON.parse(new TextDecoder().decode(data));
      if (m.child_frame_id === "base_link_truth") {
        truth = m.translation;
        resolve();
      }
    });
  });
  await firstTruth;  // the mission's cycles are running

  // A goal 1.5 m east of the robot, short of the mission's own goal (6, 7.5).
  const goal = { x: truth.x + 1.5, y: truth.y };
  const goalChannel = client.advertise({ topic: "/goal", encoding: "json", schemaName: "foxglove.PoseInFrame" });
  client.sendMessage(goalChannel, new TextEncoder().encode(JSON.stringify({
    timestamp: { sec: 0, nsec: 0 },
    frame_id: "map",
    pose: { position: { x: goal.x, y: goal.y, z: 0 }, orientation: { x: 0, y: 0, z: 0, w: 1 } },
  })));
  const code = await exited;
  client.close();
  assert.equal(code, 0, stderr.join("\n"));
  for (const t of ["/tf", "/camera/image", "/camera/floor_mask", "/map", "/sonar", "/plan", "/status"]) {
    assert.ok((received.get(t) ?? 0) > 0, `no message on ${t}`);
  }
  const report = JSON.parse(fs.readFileSync(path.join(out, "report.json")));
  assert.ok(report.notes.some((n) => /1 goals received, 1 applied/.test(n)), report.notes.join("; "));
  // The robot stopped at the Foxglove goal, not at the mission's.
  const rows = fs.readFileSync(path.join(out, "trajectory.csv"), "utf8").trim().split("\n");
  const header = rows[0].split(",");
  const last = rows.at(-1).split(",");
  const x = Number(last[header.indexOf("true_x")]);
  const y = Number(last[header.indexOf("true_y")]);
  assert.ok(Math.hypot(x - goal.x, y - goal.y) < 0.5,
    `the robot ended at (${x}, ${y}), the Foxglove goal was (${goal.x}, ${goal.y})`);
  fs.rmSync(out, { recursive: true, force: true });
});

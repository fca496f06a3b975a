// Every MCAP file the C++ tests wrote (FLOORNAV_MCAP_DIR) read with @mcap/core, the official
// TypeScript reader: the summary CRC and the chunk CRCs validated, every message read through
// the chunk indexes and again by a linear stream read, the data section CRC recomputed, and
// no warning printed by the library.
import { test } from "node:test";
import assert from "node:assert/strict";
import fs from "node:fs";
import path from "node:path";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { crc32 } from "@foxglove/crc";
import * as zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";

const dir = process.env.FLOORNAV_MCAP_DIR;
assert.ok(dir, "FLOORNAV_MCAP_DIR must name the folder of MCAP files to check");
const files = fs.existsSync(dir)
  ? fs.readdirSync(dir).filter((f) => f.endsWith(".mcap")).sort()
  : [];

await zstd.isLoaded;
await lz4.isLoaded;
const decompressHandlers = {
  zstd: (data, size) => zstd.decompress(data, Number(size)),
  lz4: (data, size) => lz4(data, Number(size)),
};

function readableOf(bytes) {
  return {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
}

// Fails the test on any console.warn/console.error the libraries print while `fn` runs.
async function withoutWarnings(fn) {
  const said = [];
  const { warn, error } = console;
  console.warn = (...args) => said.push(args.join(" "));
  console.error = (...args) => said.push(args.join(" "));
  try {
    await fn();
  } finally {
    console.warn = warn;
    console.error = error;
  }
  assert.deepEqual(said, [], "the MCAP library printed warnings");
}

test("the C++ tests left MCAP files to check", () => {
  assert.ok(files.length >= 4, `only ${files.length} MCAP files in ${dir}`);
});

for (const name of files) {
  test(`@mcap/core reads ${name} without a fault`, async () => {
    const bytes = new Uint8Array(fs.readFileSync(path.join(dir, name)));
    await withoutWarnings(async () => {
      const reader = await McapIndexedReader.Initialize({
        readable: readableOf(bytes),
        decompressHandlers,
      });
      assert.equal(reader.header.library, "floornav");
      assert.ok(reader.statistics, "no statistics record");
      const stats = reader.statistics;
      assert.equal(reader.chunkIndexes.length, stats.chunkCount);
      assert.equal(reader.channelsById.size, stats.channelCount);
      assert.equal(reader.schemasById.size, stats.schemaCount);
      for (const channel of reader.channelsById.values()) {
        assert.ok(reader.schemasById.has(channel.schemaId), `${channel.topic}: no schema`);
      }

      // Through the indexes, in log time order, CRCs validated.
      let indexed = 0n;
      let last = 0n;
      const perChannel = new Map();
      for await (const m of reader.readMessages({ validateCrcs: true })) {
        assert.ok(m.logTime >= last, "messages out of log time order");
        last = m.logTime;
        assert.ok(reader.channelsById.has(m.channelId));
        if (reader.channelsById.get(m.channelId).messageEncoding === "json") {
          JSON.parse(new TextDecoder().decode(m.data));
        }
        perChannel.set(m.channelId, (perChannel.get(m.channelId) ?? 0n) + 1n);
        ++indexed;
      }
      assert.equal(indexed, stats.messageCount);
      for (const [id, count] of stats.channelMessageCounts) {
        assert.equal(perChannel.get(id) ?? 0n, count, `channel ${id} message count`);
      }
      if (stats.messageCount > 0n) {
        const starts = reader.chunkIndexes.map((c) => c.messageStartTime);
        const ends = reader.chunkIndexes.map((c) => c.messageEndTime);
        assert.equal(starts.reduce((a, b) => (b < a ? b : a)), stats.messageStartTime);
        assert.equal(ends.reduce((a, b) => (b > a ? b : a)), stats.messageEndTime);
      }

      // The whole file as a stream: every record parses, chunk CRCs validated.
      const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
      stream.append(bytes);
      let streamed = 0n;
      let dataEnd;
      let footer = false;
      for (let record; (record = stream.nextRecord()); ) {
        if (record.type === "Message") ++streamed;
        if (record.type === "DataEnd") dataEnd = record;
        if (record.type === "Footer") footer = true;
      }
      assert.ok(stream.done(), "the stream reader did not reach the end");
      assert.ok(footer, "no footer");
      assert.equal(streamed, stats.messageCount);

      // The data section CRC: every byte before the DataEnd record (13 bytes before the summary).
      assert.ok(dataEnd && dataEnd.dataSectionCrc !== 0, "no data section CRC");
      const dataEndOffset = Number(reader.footer.summaryStart) - 13;
      assert.equal(crc32(bytes.subarray(0, dataEndOffset)), dataEnd.dataSectionCrc);
    });
  });
}

// Reads files written by the C++ MCAP writer (record_sample_writer, the recorder's own code path),
// one with zstd and one with lz4 chunk compression, with the reference reader @mcap/core (chunks
// decompressed by fzstd / lz4js), both indexed (summary, chunk indexes, CRCs) and streamed,
// decodes every message with protobufjs from the schema embedded in the file only, checks counts
// and values against what record_sample_writer wrote (see its header comment), and that the
// attachment is the cell file and the metadata record is there.
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawnSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { open } from "node:fs/promises";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const require = createRequire(import.meta.url);
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");
const fzstd = require("fzstd");
const lz4js = require("lz4js");

const here = dirname(fileURLToPath(import.meta.url));
const cellFile = join(here, "..", "..", "..", "deploy", "cells", "romp.textproto");
const cellText = readFileSync(cellFile);

const decompressHandlers = {
  zstd: (buffer, size) => {
    const out = fzstd.decompress(buffer);
    assert.equal(BigInt(out.length), size);
    return out;
  },
  lz4: (buffer, size) => {
    const out = lz4js.decompress(buffer, Number(size));
    assert.equal(BigInt(out.length), size);
    return Uint8Array.from(out);
  },
};

const dir = mkdtempSync(join(tmpdir(), "cdpr-record-node-"));
const files = {};
for (const compression of ["zstd", "lz4"]) {
  files[compression] = join(dir, `sample-${compression}.mcap`);
  const written = spawnSync(process.env.CDPR_RECORD_SAMPLE_WRITER, [files[compression], compression, cellFile], {
    encoding: "utf8",
  });
  assert.equal(written.status, 0, `record_sample_writer ${compression} failed: ${written.stderr}`);
}

function typeOf(schema) {
  assert.equal(schema.encoding, "protobuf");
  const root = protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(schema.data));
  return root.lookupType(schema.name);
}

class FileReadable {
  constructor(handle, size) {
    this.handle = handle;
    this.sizeBytes = size;
  }
  async size() {
    return BigInt(this.sizeBytes);
  }
  async read(offset, length) {
    const buffer = new Uint8Array(Number(length));
    await this.handle.read(buffer, 0, Number(length), Number(offset));
    return buffer;
  }
}

function checkMessages(messages, channels, schemas) {
  const types = new Map();
  for (const [id, schema] of schemas) types.set(id, typeOf(schema));
  const byTopic = new Map();
  for (const message of messages) {
    const channel = channels.get(message.channelId);
    assert.ok(channel, `message on unknown channel ${message.channelId}`);
    assert.equal(channel.messageEncoding, "protobuf");
    const decoded = types.get(channel.schemaId).decode(message.data);
    if (!byTopic.has(channel.topic)) byTopic.set(channel.topic, []);
    byTopic.get(channel.topic).push({ message, decoded });
  }
  const drive = byTopic.get("/DriveState");
  assert.equal(drive.length, 1000);
  drive.forEach(({ message, decoded }, k) => {
    assert.equal(Number(decoded.cycle), k);
    assert.equal(Number(decoded.stamp_ns), k * 2_000_000);
    assert.equal(decoded.q.length, 8);
    for (let i = 0; i < 8; i++) assert.ok(Math.abs(decoded.q[i] - (0.001 * k + i)) < 1e-12);
    assert.equal(Boolean(decoded.sto), k >= 900);
    assert.equal(message.publishTime, BigInt(k) * 2_000_000n);
    assert.equal(message.logTime, 1_700_000_000_000_000_000n + BigInt(k) * 2_000_000n);
    assert.equal(message.sequence, k);
  });
  const control = byTopic.get("/ControlStatus");
  assert.equal(control.length, 1000);
  control.forEach(({ decoded }, k) => {
    assert.equal(decoded.e_q.length, 8);
    assert.ok(Math.abs(decoded.e_q[3] - 3e-4 * (k % 10)) < 1e-15);
    assert.equal(decoded.alpha[7], 0.5);
    assert.equal(decoded.tda_polygon_area ?? 0, k);
  });
  const safety = byTopic.get("/SafetyState");
  assert.equal(safety.length, 3);
  const last = safety[2].decoded;
  assert.equal(Number(last.seq), 3);
  assert.equal(last.state, 2); // SAFETY_STOPPED
  assert.equal(last.stop_category, 1); // STOP_CATEGORY_STO
  assert.equal(last.causes.length, 1);
  assert.equal(last.causes[0].text, "tension 12.5 N below 20 N");
  assert.equal(last.causes[0].code ?? 0, 3); // SAFETY_CAUSE_TENSION_LOW
  return byTopic;
}

for (const compression of ["zstd", "lz4"]) {
  const file = files[compression];

  test(`${compression}: indexed reader: summary, statistics, chunk indexes, attachment, metadata, every message`, async () => {
    const handle = await open(file, "r");
    try {
      const { size } = await handle.stat();
      const reader = await McapIndexedReader.Initialize({ readable: new FileReadable(handle, size), decompressHandlers });
      assert.equal(reader.header.library, "cdpr-mcap"); // WriterOptions default
      assert.equal(reader.statistics.messageCount, 2003n);
      assert.equal(reader.statistics.channelCount, 3);
      assert.equal(reader.statistics.schemaCount, 3);
      assert.equal(reader.statistics.attachmentCount, 1);
      assert.equal(reader.statistics.metadataCount, 1);
      assert.ok(reader.chunkIndexes.length >= 2, `expected several chunks, got ${reader.chunkIndexes.length}`);
      assert.equal(reader.statistics.chunkCount, reader.chunkIndexes.length);
      for (const chunk of reader.chunkIndexes) {
        assert.equal(chunk.compression, compression);
        assert.ok(chunk.compressedSize < chunk.uncompressedSize);
      }
      assert.equal(reader.statistics.messageStartTime, 1_700_000_000_000_000_000n);
      const topics = [...reader.channelsById.values()].map((c) => c.topic).sort();
      assert.deepEqual(topics, ["/ControlStatus", "/DriveState", "/SafetyState"]);
      const driveChannel = [...reader.channelsById.values()].find((c) => c.topic === "/DriveState");
      assert.equal(driveChannel.metadata.get("cell"), "romp");
      assert.equal(driveChannel.metadata.get("tension_max"), "2000");
      assert.equal(reader.schemasById.get(driveChannel.schemaId).name, "cdpr.recording.DriveState");

      assert.equal(reader.attachmentIndexes.length, 1);
      const attachments = [];
      for await (const a of reader.readAttachments({ validateCrcs: true })) attachments.push(a);
      assert.equal(attachments.length, 1);
      assert.equal(attachments[0].name, "romp.textproto");
      assert.equal(attachments[0].mediaType, "text/plain");
      assert.deepEqual(Buffer.from(attachments[0].data), cellText);
      const metadata = [];
      for await (const m of reader.readMetadata()) metadata.push(m);
      assert.equal(metadata.length, 1);
      assert.equal(metadata[0].name, "cdpr.run");
      assert.equal(metadata[0].metadata.get("compression"), compression);

      const messages = [];
      for await (const message of reader.readMessages({ validateCrcs: true })) messages.push(message);
      // readMessages yields in log-time order: the per-topic order is the writing order.
      checkMessages(messages, reader.channelsById, reader.schemasById);
    } finally {
      await handle.close();
    }
  });

  test(`${compression}: stream reader: every record parses with CRC validation`, () => {
    const reader = new McapStreamReader({ validateCrcs: true, decompressHandlers });
    reader.append(readFileSync(file));
    const channels = new Map();
    const schemas = new Map();
    const messages = [];
    const attachments = [];
    let footer = false;
    let dataEnd = false;
    for (let record; (record = reader.nextRecord()); ) {
      if (record.type === "Schema") schemas.set(record.id, record);
      else if (record.type === "Channel") channels.set(record.id, record);
      else if (record.type === "Message") messages.push(record);
      else if (record.type === "Attachment") attachments.push(record);
      else if (record.type === "DataEnd") dataEnd = true;
      else if (record.type === "Footer") footer = true;
    }
    assert.ok(reader.done(), "stream reader did not reach the end magic");
    assert.ok(dataEnd && footer);
    assert.equal(attachments.length, 1);
    assert.deepEqual(Buffer.from(attachments[0].data), cellText);
    checkMessages(messages, channels, schemas);
  });
}

test.after(() => rmSync(dir, { recursive: true, force: true }));

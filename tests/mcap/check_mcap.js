#!/usr/bin/env node
// Independent reader for the recorder tests: reads every recording the tests wrote with npm's
// @mcap/core (indexed reader and stream reader, CRCs validated), decodes each message with the
// protobuf schema stored in the file (FileDescriptorSet, via protobufjs), and compares channels,
// schemas, message counts and contents with the expected JSON the test wrote from what it published.
//
// Usage: node check_mcap.js ROOT
//   ROOT/expected/*.json: {"dir": "<relative dir of .mcap files>", "min_files": n,
//                          "channels": [{topic, schemaName, schemaEncoding, messageEncoding, metadata}],
//                          "messages": [{topic, logTime, fields}]}
// Exit status: 0 all match; 1 a mismatch or a read error; 2 the npm packages are not installed.
"use strict";
const fs = require("fs");
const path = require("path");

let core, support, crc;
try {
  core = require("@mcap/core");
  support = require("@mcap/support");
  crc = require("@foxglove/crc");
} catch (e) {
  console.error(
    "check_mcap: @mcap/core is not installed in tests/mcap/node_modules " +
      "(run deploy/setup.sh, or `npm install` in tests/mcap): " + e.message);
  process.exit(2);
}

const problems = [];
function problem(msg) {
  problems.push(msg);
  if (problems.length <= 20) console.error("MISMATCH: " + msg);
}

// Canonical JSON: sorted keys, so field order does not matter.
function canon(v) {
  if (Array.isArray(v)) return "[" + v.map(canon).join(",") + "]";
  if (v && typeof v === "object") {
    return "{" + Object.keys(v).sort().map((k) => JSON.stringify(k) + ":" + canon(v[k])).join(",") + "}";
  }
  return JSON.stringify(v);
}

async function readFile(file, decompressHandlers) {
  const buf = fs.readFileSync(file);
  const bytes = new Uint8Array(buf.buffer, buf.byteOffset, buf.byteLength);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const reader = await core.McapIndexedReader.Initialize({ readable, decompressHandlers });
  const rel = path.basename(file);
  if (reader.header.profile !== "protobuf") problem(`${rel}: profile "${reader.header.profile}"`);

  // Data section CRC: the readers do not check it, so check it here.
  if (reader.dataSectionCrc === undefined) {
    problem(`${rel}: no data section CRC`);
  } else {
    const computed = crc.crc32(bytes.subarray(0, Number(reader.dataEndOffset)));
    if (computed !== reader.dataSectionCrc) problem(`${rel}: data section CRC ${computed} != ${reader.dataSectionCrc}`);
  }

  const types = new Map();
  const channels = [];
  for (const [id, ch] of reader.channelsById) {
    const schema = reader.schemasById.get(ch.schemaId);
    if (!schema) {
      problem(`${rel}: channel ${ch.topic} has no schema`);
      continue;
    }
    const root = support.protobufFromBinaryDescriptor(schema.data);
    types.set(id, root.lookupType(schema.name));
    channels.push({
      topic: ch.topic,
      schemaName: schema.name,
      schemaEncoding: schema.encoding,
      messageEncoding: ch.messageEncoding,
      metadata: Object.fromEntries(ch.metadata),
    });
  }

  const messages = [];
  const counts = new Map();
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const type = types.get(m.channelId);
    const decoded = type.decode(m.data);
    const fields = type.toObject(decoded, { longs: String, enums: String, defaults: true, arrays: true });
    messages.push({ topic: reader.channelsById.get(m.channelId).topic, logTime: m.logTime.toString(), fields });
    counts.set(m.channelId, (counts.get(m.channelId) || 0) + 1);
  }

  // Summary statistics against what was read.
  const st = reader.statistics;
  if (!st) {
    problem(`${rel}: no Statistics record`);
  } else {
    if (Number(st.messageCount) !== messages.length) problem(`${rel}: Statistics.messageCount ${st.messageCount} != ${messages.length} read`);
    for (const [id, n] of st.channelMessageCounts) {
      if (Number(n) !== (counts.get(id) || 0)) problem(`${rel}: channel ${id} count ${n} != ${counts.get(id) || 0} read`);
    }
    if (st.chunkCount !== reader.chunkIndexes.length) problem(`${rel}: chunkCount ${st.chunkCount} != ${reader.chunkIndexes.length} chunk indexes`);
  }

  // The stream reader parses the file linearly: same records, CRCs checked again.
  const stream = new core.McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  let streamed = 0;
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Message") streamed++;
  }
  if (!stream.done()) problem(`${rel}: stream reader did not reach the footer`);
  if (streamed !== messages.length) problem(`${rel}: stream reader saw ${streamed} messages, indexed reader ${messages.length}`);
  return { channels, messages };
}

async function main() {
  const root = process.argv[2];
  if (!root) {
    console.error("usage: node check_mcap.js ROOT");
    process.exit(1);
  }
  const decompressHandlers = await support.loadDecompressHandlers();
  const expDir = path.join(root, "expected");
  const expFiles = fs.readdirSync(expDir).filter((f) => f.endsWith(".json")).sort();
  if (expFiles.length === 0) {
    console.error(`check_mcap: nothing to check in ${expDir}`);
    process.exit(1);
  }
  let totalFiles = 0;
  let totalMessages = 0;
  for (const ef of expFiles) {
    const exp = JSON.parse(fs.readFileSync(path.join(expDir, ef), "utf8"));
    const dir = path.join(root, exp.dir);
    const files = fs.readdirSync(dir).filter((f) => f.endsWith(".mcap")).sort();
    if (files.length < exp.min_files) problem(`${exp.dir}: ${files.length} files, expected at least ${exp.min_files}`);
    const got = [];
    for (const f of files) {
      let r;
      try {
        r = await readFile(path.join(dir, f), decompressHandlers);
      } catch (e) {
        problem(`${exp.dir}/${f}: @mcap/core failed: ${e.message}`);
        continue;
      }
      const want = canon([...exp.channels].sort((a, b) => a.topic.localeCompare(b.topic)));
      const have = canon([...r.channels].sort((a, b) => a.topic.localeCompare(b.topic)));
      if (want !== have) problem(`${exp.dir}/${f}: channels differ\n  want ${want}\n  have ${have}`);
      got.push(...r.messages);
      totalFiles++;
    }
    const key = (m) => m.topic + "\u0000" + m.logTime.padStart(20, "0");
    const sortBy = (a, b) => (key(a) < key(b) ? -1 : key(a) > key(b) ? 1 : 0);
    const want = [...exp.messages].sort(sortBy);
    got.sort(sortBy);
    const byTopic = (list) => list.reduce((m, x) => m.set(x.topic, (m.get(x.topic) || 0) + 1), new Map());
    const wc = byTopic(want), gc = byTopic(got);
    for (const t of new Set([...wc.keys(), ...gc.keys()])) {
      if ((wc.get(t) || 0) !== (gc.get(t) || 0)) problem(`${exp.dir}: ${t}: ${gc.get(t) || 0} messages, expected ${wc.get(t) || 0}`);
    }
    const n = Math.min(want.length, got.length);
    let diffs = 0;
    for (let i = 0; i < n; i++) {
      const a = canon(want[i]), b = canon(got[i]);
      if (a !== b && diffs++ < 3) problem(`${exp.dir}: message ${i} differs\n  want ${a}\n  have ${b}`);
    }
    if (diffs > 0) problem(`${exp.dir}: ${diffs} messages differ`);
    totalMessages += got.length;
    console.log(`${exp.dir}: ${files.length} file(s), ${got.length} messages ${diffs === 0 && wc.size === gc.size ? "match" : "DIFFER"}`);
  }
  if (problems.length > 0) {
    console.error(`check_mcap: ${problems.length} problem(s)`);
    process.exit(1);
  }
  console.log(`check_mcap: OK, ${totalFiles} files, ${totalMessages} messages read by @mcap/core ${JSON.parse(fs.readFileSync(path.join(__dirname, "node_modules/@mcap/core/package.json"), "utf8")).version}`);
}

main().catch((e) => {
  console.error("check_mcap: " + (e && e.stack ? e.stack : e));
  process.exit(1);
});

#!/usr/bin/env node
// Independent check of a hil-monitor record folder (docs/monitor-record.md), with readers the
// project did not write: @mcap/core (Foxglove's MCAP library) and Foxglove's OMG IDL parser and CDR
// decoder, as Foxglove itself opens the file.
//   node check.js RUN_DIR [--require-steps N] [--json OUT]
// Checks: the file opens with the indexed reader (footer, summary, chunk and message indexes) and
// streams with every CRC checked; every schema is omgidl named hil::Type and parses, every channel
// is cdr with its schema; every message decodes with its schema; the statistics match what was
// read; PlantState, ActuatorOutput and ControllerDiagnostics of every row of timeseries.csv equal
// the row's values exactly (bit for bit); with --require-steps N, steps 0..N-1 of the run are there
// on every per-step topic. Exit 0 and one JSON line on success; 1 and the reasons otherwise.
"use strict";
const fs = require("fs");
const path = require("path");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");

const PER_STEP = {
  "hil/clock/tick": "hil::ClockTick",
  "hil/plant/state": "hil::PlantState",
  "hil/actuator/command": "hil::ActuatorCommand",
  "hil/actuator/output": "hil::ActuatorOutput",
  "hil/controller/reference": "hil::Reference",
  "hil/controller/diagnostics": "hil::ControllerDiagnostics",
};
const TOPICS = {
  ...PER_STEP,
  "hil/clock/control": "hil::ClockTick",
  "hil/clock/ack": "hil::StepAck",
  "hil/run/config": "hil::RunConfig",
  "hil/participant/status": "hil::ParticipantStatus",
};
// timeseries.csv column -> [topic, field]: the recorder's sources, from the one table of recorded
// quantities (recorder/include/hil/recorder/record_fields.hpp), which hil-record-fields writes out as
// monitor/web/record_fields.json. Columns without a topic (step, t_s) are the step itself.
const FIELDS = JSON.parse(
  fs.readFileSync(path.join(__dirname, "..", "..", "..", "monitor", "web", "record_fields.json"), "utf8"));
const COLUMNS = Object.fromEntries(
  FIELDS.columns.filter((c) => c.topic !== "").map((c) => [c.column, [c.topic, c.field]]));
for (const [column, [topic]] of Object.entries(COLUMNS)) {
  if (!PER_STEP[topic]) throw new Error(`record_fields.json: ${column} from ${topic}, not a per-step topic`);
}

const errors = [];
function fail(message) {
  if (errors.length < 20) errors.push(message);
}

function args() {
  const argv = process.argv.slice(2);
  const out = { dir: null, requireSteps: null, json: null };
  for (let i = 0; i < argv.length; ++i) {
    if (argv[i] === "--require-steps") out.requireSteps = Number(argv[++i]);
    else if (argv[i] === "--json") out.json = argv[++i];
    else out.dir = argv[i];
  }
  if (!out.dir) {
    console.error("usage: node check.js RUN_DIR [--require-steps N] [--json OUT]");
    process.exit(2);
  }
  return out;
}

// An IReadable over a file descriptor: the indexed reader reads only what it needs.
function fileReadable(file) {
  const fd = fs.openSync(file, "r");
  const size = BigInt(fs.fstatSync(fd).size);
  return {
    fd,
    size: async () => size,
    read: async (offset, length) => {
      const buffer = Buffer.alloc(Number(length));
      const n = fs.readSync(fd, buffer, 0, Number(length), Number(offset));
      if (BigInt(n) !== length) throw new Error(`short read at ${offset}`);
      return new Uint8Array(buffer.buffer, buffer.byteOffset, n);
    },
  };
}

// A whole-file pass with the stream reader, every CRC checked (chunks, data section).
function streamCount(file) {
  const reader = new McapStreamReader({ validateCrcs: true });
  const fd = fs.openSync(file, "r");
  const buffer = Buffer.alloc(1 << 20);
  const counts = { messages: 0, chunks: 0, dataEnd: 0, footer: 0 };
  let n;
  while ((n = fs.readSync(fd, buffer, 0, buffer.length, null)) > 0) {
    reader.append(new Uint8Array(buffer.buffer, 0, n).slice());
    let record;
    while ((record = reader.nextRecord())) {
      if (record.type === "Message") counts.messages++;
      else if (record.type === "DataEnd") counts.dataEnd++;
      else if (record.type === "Footer") counts.footer++;
    }
  }
  fs.closeSync(fd);
  if (!reader.done()) fail("stream reader: the file does not end with a complete footer and magic");
  return counts;
}

function readCsv(file) {
  const lines = fs.readFileSync(file, "utf8").split("\n").filter((l) => l.length > 0);
  const header = lines[0].split(",");
  return lines.slice(1).map((line) => {
    const cells = line.split(",");
    const row = {};
    header.forEach((name, i) => (row[name] = cells[i]));
    return row;
  });
}

async function main() {
  const opt = args();
  const mcapFile = path.join(opt.dir, "recording.mcap");
  const metrics = JSON.parse(fs.readFileSync(path.join(opt.dir, "metrics.json"), "utf8"));
  if (metrics.mcap_file !== "recording.mcap") fail(`metrics.json mcap_file ${metrics.mcap_file}`);
  const runId = BigInt("0x" + metrics.run_id);

  const readable = fileReadable(mcapFile);
  const reader = await McapIndexedReader.Initialize({ readable });
  if (reader.chunkIndexes.length === 0) fail("no chunk index in the summary");
  if (!reader.statistics) fail("no statistics in the summary");
  if (reader.summaryOffsetsByOpcode.size === 0) fail("no summary offsets");
  if (reader.header.library !== "hil-monitor record") fail(`header library ${reader.header.library}`);

  // Schemas: omgidl, the scoped type name, parsable IDL with the type in it.
  const decoders = new Map();  // schema id -> MessageReader
  for (const schema of reader.schemasById.values()) {
    if (schema.encoding !== "omgidl") fail(`schema ${schema.name}: encoding ${schema.encoding}`);
    if (!/^hil::[A-Za-z]+$/.test(schema.name)) fail(`schema name ${schema.name}`);
    const text = new TextDecoder().decode(schema.data);
    try {
      decoders.set(schema.id, new MessageReader(schema.name, parseIDL(text)));
    } catch (e) {
      fail(`schema ${schema.name}: ${e.message}`);
    }
  }
  // Channels: every topic of the contract once, cdr, the right schema.
  const channels = new Map();  // id -> topic
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (channel.messageEncoding !== "cdr") fail(`${channel.topic}: encoding ${channel.messageEncoding}`);
    if (!schema || schema.name !== TOPICS[channel.topic]) {
      fail(`${channel.topic}: schema ${schema && schema.name}, expected ${TOPICS[channel.topic]}`);
    }
    channels.set(channel.id, channel.topic);
  }
  for (const topic of Object.keys(TOPICS)) {
    if (![...channels.values()].includes(topic)) fail(`no channel for ${topic}`);
  }

  // Every message, decoded; the run's per-step samples kept by step.
  const counts = {};
  const byStep = {};  // topic -> Map(step -> decoded), this run's samples only
  for (const topic of Object.keys(PER_STEP)) byStep[topic] = new Map();
  let total = 0;
  let lastLogTime = -1n;
  for await (const message of reader.readMessages({ validateCrcs: true })) {
    total++;
    const topic = channels.get(message.channelId);
    counts[topic] = (counts[topic] || 0) + 1;
    if (message.logTime < lastLogTime) fail(`${topic}: log times out of order`);
    lastLogTime = message.logTime;
    const channel = reader.channelsById.get(message.channelId);
    let decoded;
    try {
      decoded = decoders.get(channel.schemaId).readMessage(message.data);
    } catch (e) {
      fail(`${topic} message ${total}: cannot decode: ${e.message}`);
      continue;
    }
    if (byStep[topic] && decoded.stamp.run_id === runId) {
      const step = Number(decoded.stamp.step);
      if (byStep[topic].has(step) && topic !== "hil/clock/tick") {
        fail(`${topic}: two samples of step ${step}`);
      }
      byStep[topic].set(step, decoded);
    }
    if (topic === "hil/run/config" && decoded.run_id !== runId) {
      fail(`run config of run ${decoded.run_id.toString(16)}, metrics say ${metrics.run_id}`);
    }
  }
  const stats = reader.statistics;
  if (stats && BigInt(total) !== stats.messageCount) {
    fail(`read ${total} messages, statistics say ${stats.messageCount}`);
  }
  if (stats) {
    for (const [id, n] of stats.channelMessageCounts) {
      if (Number(n) !== (counts[channels.get(id)] || 0)) fail(`${channels.get(id)}: statistics ${n}`);
    }
  }
  for (const [topic, n] of Object.entries(metrics.samples_per_topic || {})) {
    if (n !== (counts[topic] || 0)) fail(`${topic}: metrics.json says ${n}, the file has ${counts[topic] || 0}`);
  }
  const streamed = streamCount(mcapFile);
  if (streamed.messages !== total) fail(`stream reader: ${streamed.messages} messages, indexed ${total}`);
  if (streamed.dataEnd !== 1 || streamed.footer !== 1) fail("stream reader: DataEnd/Footer missing");

  // Every step required.
  if (opt.requireSteps !== null) {
    for (const topic of Object.keys(PER_STEP)) {
      const missing = [];
      if (topic === "hil/clock/tick") {
        // Grants (docs/lockstep.md): TICK_STEP k grants every step up to k, so not every step has
        // its own tick; the grants start at 0, rise, and reach the last step.
        const grants = [...byStep[topic].keys()];
        if (!byStep[topic].has(0)) fail(`${topic}: no tick 0`);
        if (!byStep[topic].has(opt.requireSteps - 1)) fail(`${topic}: no grant of the last step ${opt.requireSteps - 1}`);
        if (grants.some((k) => k >= opt.requireSteps)) fail(`${topic}: a grant beyond the last step`);
        continue;
      }
      for (let k = 0; k < opt.requireSteps; ++k) if (!byStep[topic].has(k)) missing.push(k);
      if (missing.length > 0) {
        fail(`${topic}: ${missing.length} of steps 0..${opt.requireSteps - 1} missing (first ${missing.slice(0, 5)})`);
      }
    }
  }

  // timeseries.csv against the decoded messages, exactly.
  const rows = readCsv(path.join(opt.dir, "timeseries.csv"));
  let compared = 0;
  for (const row of rows) {
    const step = Number(row.step);
    for (const [column, [topic, field]] of Object.entries(COLUMNS)) {
      const sample = byStep[topic].get(step);
      if (!sample) {
        fail(`row ${step}: no ${topic} sample of step ${step} in the MCAP`);
        break;
      }
      const want = Number(row[column]);
      const got = Number(sample[field]);
      if (!(Object.is(want, got) || (Number.isNaN(want) && Number.isNaN(got)))) {
        fail(`row ${step} ${column}: csv ${row[column]}, mcap ${topic}.${field} ${sample[field]}`);
      }
    }
    compared++;
  }
  fs.closeSync(readable.fd);
  const summary = {
    file: mcapFile,
    messages: total,
    chunks: reader.chunkIndexes.length,
    schemas: reader.schemasById.size,
    channels: reader.channelsById.size,
    rows_compared: compared,
    per_topic: counts,
  };
  if (opt.json) fs.writeFileSync(opt.json, JSON.stringify(summary, null, 2) + "\n");
  if (errors.length > 0) {
    console.error("mcap-check: FAILED\n  " + errors.join("\n  "));
    process.exit(1);
  }
  console.log(JSON.stringify(summary));
}

main().catch((e) => {
  console.error(`mcap-check: ${e.stack || e}`);
  process.exit(1);
});

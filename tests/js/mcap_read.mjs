// Reads a convoy run.mcap with the MCAP reference libraries (@mcap/core, @mcap/nodejs) and
// decodes every message with protobufjs from the schema stored in the file (no .proto of ours
// is used), then prints what it read as JSON on stdout:
//   {library, schemas: [{id, name, encoding}], channels: [{id, topic, schema, messageEncoding}],
//    statistics, messages: [{topic, sequence, logTime, value}], chunks, end, dataSectionCrcOk}
// chunks: --indexed [{offset, chunkEnd, end}] (end: past its message indexes), --stream [{messages}].
//
//   node mcap_read.mjs FILE --indexed   through the summary: footer, summary CRC, chunk indexes,
//                                       message indexes, statistics (a complete file only)
//   node mcap_read.mjs FILE --stream    front to back, every chunk CRC checked; end is "clean",
//                                       "cut-off after N bytes" or "error: ..."
// Exit status: 0 read (end may be a cut-off), 1 the file is invalid, 2 bad usage.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { crc32 } from "@foxglove/crc";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import { open, readFile } from "node:fs/promises";

const [file, mode] = process.argv.slice(2);
if (!file || !["--indexed", "--stream"].includes(mode)) {
  console.error("usage: node mcap_read.mjs FILE --indexed|--stream");
  process.exit(2);
}

const decoders = new Map(); // schema id -> protobufjs Type
function addSchema(schema, out) {
  out.schemas.push({ id: schema.id, name: schema.name, encoding: schema.encoding });
  if (schema.encoding !== "protobuf") throw new Error(`schema ${schema.name}: ${schema.encoding}`);
  const set = descriptor.FileDescriptorSet.decode(schema.data);
  decoders.set(schema.id, protobuf.Root.fromDescriptor(set).lookupType(schema.name));
}
const channels = new Map(); // channel id -> Channel record
function addChannel(channel, out) {
  channels.set(channel.id, channel);
  out.channels.push({
    id: channel.id,
    topic: channel.topic,
    schema: out.schemas.find((s) => s.id === channel.schemaId)?.name,
    messageEncoding: channel.messageEncoding,
  });
}
function addMessage(message, out) {
  const channel = channels.get(message.channelId);
  if (!channel) throw new Error(`message on unknown channel ${message.channelId}`);
  const type = decoders.get(channel.schemaId);
  const value = type.toObject(type.decode(message.data), {
    longs: String,
    enums: String,
    defaults: true,
  });
  out.messages.push({
    topic: channel.topic,
    sequence: message.sequence,
    logTime: message.logTime.toString(),
    value,
  });
}

const out = { schemas: [], channels: [], messages: [], statistics: null, end: "" };
try {
  if (mode === "--indexed") {
    const handle = await open(file, "r");
    try {
      const reader = await McapIndexedReader.Initialize({
        readable: new FileHandleReadable(handle),
      });
      out.library = reader.header.library;
      for (const schema of reader.schemasById.values()) addSchema(schema, out);
      for (const channel of reader.channelsById.values()) addChannel(channel, out);
      const s = reader.statistics;
      out.statistics = s && {
        messageCount: s.messageCount.toString(),
        chunkCount: s.chunkCount,
        channelMessageCounts: Object.fromEntries(
          [...s.channelMessageCounts].map(([id, n]) => [channels.get(id).topic, n.toString()]),
        ),
        messageStartTime: s.messageStartTime.toString(),
        messageEndTime: s.messageEndTime.toString(),
      };
      out.chunks = reader.chunkIndexes.map((c) => ({
        offset: Number(c.chunkStartOffset),
        chunkEnd: Number(c.chunkStartOffset + c.chunkLength),
        end: Number(c.chunkStartOffset + c.chunkLength + c.messageIndexLength),
      }));
      for await (const message of reader.readMessages({ validateCrcs: true })) {
        addMessage(message, out);
      }
      // The Data End record's CRC: every byte before it (it sits right before the summary).
      const bytes = await readFile(file);
      const dataEnd = Number(reader.footer.summaryStart) - 13;
      out.dataSectionCrcOk = crc32(bytes.subarray(0, dataEnd)) === reader.dataSectionCrc;
      out.end = "clean";
    } finally {
      await handle.close();
    }
  } else {
    const bytes = await readFile(file);
    const reader = new McapStreamReader({ validateCrcs: true, includeChunks: true });
    out.chunks = []; // the messages of each chunk, in file order
    reader.append(bytes);
    try {
      for (let record; (record = reader.nextRecord()); ) {
        if (record.type === "Header") out.library = record.library;
        else if (record.type === "Schema" && !decoders.has(record.id)) addSchema(record, out);
        else if (record.type === "Channel" && !channels.has(record.id)) addChannel(record, out);
        else if (record.type === "Chunk") out.chunks.push({ messages: 0 });
        else if (record.type === "Message") {
          addMessage(record, out);
          out.chunks[out.chunks.length - 1].messages += 1;
        }
        else if (record.type === "Statistics") out.statistics = { messageCount: record.messageCount.toString() };
      }
      out.end = reader.done() ? "clean" : `cut-off after ${bytes.length - reader.bytesRemaining()} bytes`;
    } catch (error) {
      out.end = `error: ${error.message}`;
    }
  }
} catch (error) {
  console.error(`${file}: ${error.message}`);
  process.exit(1);
}
// NaN and the infinities as Python's json_format writes them (JSON has no such numbers).
process.stdout.write(
  JSON.stringify(out, (key, value) =>
    typeof value === "number" && !Number.isFinite(value) ? String(value) : value,
  ),
);

// Independent reader of an .auv (MCAP) file, used by auvkit's tests to check what auvkit writes with
// code auvkit did not write: @mcap/core's streamed reader (CRCs validated) and indexed reader, fzstd and
// lz4js for chunk decompression, protobufjs for decoding every message from its embedded
// FileDescriptorSet. Prints one JSON object on standard output.
//
// usage: node mcap_check.mjs FILE [--dump TOPIC_REGEX]
//   --dump  also print the decoded messages of matching topics (protobufjs toObject, longs as strings)
//
// Per topic: count, bytes, sha256 of the concatenated message bytes in file order, first/last log time,
// schema, decode errors and re-encode mismatches (protobufjs decode + encode must give back the exact
// bytes auvkit wrote: every field was understood). Exit code 0 even when the file is bad: the JSON says so.
import crypto from 'node:crypto';
import fs from 'node:fs';
import { McapIndexedReader, McapStreamReader } from '@mcap/core';
import { decompress as zstdDecompress } from 'fzstd';
import lz4 from 'lz4js';
import protobuf from 'protobufjs';
import descriptor from 'protobufjs/ext/descriptor/index.js';

const args = process.argv.slice(2);
const file = args[0];
const dumpAt = args.indexOf('--dump');
const dumpRe = dumpAt >= 0 ? new RegExp(args[dumpAt + 1]) : null;
if (!file) {
  console.error('usage: node mcap_check.mjs FILE [--dump TOPIC_REGEX]');
  process.exit(2);
}

// MCAP's lz4 chunks are LZ4 frames; lz4js.decompress reads the frame format.
const decompressHandlers = {
  zstd: (data, size) => zstdDecompress(data, new Uint8Array(Number(size))),
  lz4: (data, size) => {
    const out = lz4.decompress(data, Number(size));
    return out instanceof Uint8Array ? out : Uint8Array.from(out);
  },
};

const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; n++) {
    let c = n;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[n] = c >>> 0;
  }
  return t;
})();
function crc32(bytes) {
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}
const sha256 = (bytes) => crypto.createHash('sha256').update(bytes).digest('hex');

const out = {
  file,
  valid: false,
  errors: [],
  header: null,
  schemas: [],
  channels: [],
  topics: {},
  messages: 0,
  decodeErrors: 0,
  reencodeMismatches: 0,
  chunks: 0,
  metadata: [],
  attachments: [],
  statistics: null,
  dataSectionCrc: null,
  indexed: null,
  dumped: [],
};
const error = (text) => { if (out.errors.length < 20) out.errors.push(text); };

const types = new Map(); // schema id -> protobufjs Type, or null when the schema cannot be loaded
function typeFor(schema) {
  if (types.has(schema.id)) return types.get(schema.id);
  let type = null;
  if (schema.encoding !== 'protobuf') {
    error(`schema ${schema.name}: encoding ${schema.encoding}, not protobuf`);
  } else {
    try {
      const root = protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(schema.data));
      type = root.lookupType(schema.name);
    } catch (e) {
      error(`schema ${schema.name}: ${e.message}`);
    }
  }
  types.set(schema.id, type);
  return type;
}

const bytes = fs.readFileSync(file);
const schemas = new Map();
const channels = new Map();
const hashes = new Map();

try {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true, includeChunks: true });
  // Fed in slices, as a pipe delivers it, so the incremental parser is what gets checked.
  for (let at = 0; at < bytes.length; at += 65536) reader.append(bytes.subarray(at, at + 65536));
  for (let rec; (rec = reader.nextRecord()); ) {
    switch (rec.type) {
      case 'Header':
        out.header = { profile: rec.profile, library: rec.library };
        break;
      // The summary section repeats schemas and channels: list each id once, flag a changed repeat.
      case 'Schema':
        if (schemas.has(rec.id)) {
          const was = schemas.get(rec.id);
          if (was.name !== rec.name || Buffer.compare(Buffer.from(was.data), Buffer.from(rec.data)) !== 0) error(`schema ${rec.id} redefined`);
          break;
        }
        schemas.set(rec.id, rec);
        out.schemas.push({ id: rec.id, name: rec.name, encoding: rec.encoding, bytes: rec.data.length });
        break;
      case 'Channel':
        if (channels.has(rec.id)) {
          const was = channels.get(rec.id);
          if (was.topic !== rec.topic || was.schemaId !== rec.schemaId) error(`channel ${rec.id} redefined`);
          break;
        }
        channels.set(rec.id, rec);
        out.channels.push({
          id: rec.id, topic: rec.topic, schemaId: rec.schemaId, messageEncoding: rec.messageEncoding,
          metadata: Object.fromEntries(rec.metadata),
        });
        break;
      case 'Chunk':
        out.chunks++;
        break;
      case 'Metadata':
        out.metadata.push({ name: rec.name, metadata: Object.fromEntries(rec.metadata) });
        break;
      case 'Attachment':
        out.attachments.push({ name: rec.name, mediaType: rec.mediaType, bytes: rec.data.length, sha256: sha256(rec.data) });
        break;
      case 'Statistics':
        out.statistics = { messageCount: rec.messageCount.toString(), chunkCount: rec.chunkCount, channelCount: rec.channelCount };
        break;
      case 'Message': {
        out.messages++;
        const ch = channels.get(rec.channelId);
        if (!ch) { error(`message on unknown channel ${rec.channelId}`); break; }
        const schema = schemas.get(ch.schemaId);
        const t = out.topics[ch.topic] ??= {
          count: 0, bytes: 0, sha256: '', first: null, last: null,
          schema: schema ? schema.name : null, encoding: ch.messageEncoding, decodeErrors: 0, reencodeMismatches: 0,
        };
        t.count++;
        t.bytes += rec.data.length;
        if (!hashes.has(ch.topic)) hashes.set(ch.topic, crypto.createHash('sha256'));
        hashes.get(ch.topic).update(rec.data);
        const logTime = rec.logTime.toString();
        if (t.first === null || rec.logTime < BigInt(t.first)) t.first = logTime;
        if (t.last === null || rec.logTime > BigInt(t.last)) t.last = logTime;
        const type = schema ? typeFor(schema) : null;
        if (!type) { t.decodeErrors++; out.decodeErrors++; break; }
        try {
          const msg = type.decode(rec.data);
          const again = type.encode(msg).finish();
          if (Buffer.compare(Buffer.from(again), Buffer.from(rec.data)) !== 0) { t.reencodeMismatches++; out.reencodeMismatches++; }
          if (dumpRe && dumpRe.test(ch.topic) && out.dumped.length < 10000) {
            out.dumped.push({ topic: ch.topic, logTime, msg: type.toObject(msg, { longs: String, enums: String, bytes: String }) });
          }
        } catch (e) {
          t.decodeErrors++;
          out.decodeErrors++;
          error(`decode ${ch.topic} at ${logTime}: ${e.message}`);
        }
        break;
      }
      default:
        break;
    }
  }
  out.valid = reader.done();
  if (!out.valid) error(`stream did not end with a footer and magic (${reader.bytesRemaining()} bytes left over)`);
} catch (e) {
  error(`stream: ${e.message}`);
}
for (const [topic, h] of hashes) out.topics[topic].sha256 = h.digest('hex');

try {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const ir = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const topics = {};
  let messages = 0;
  for await (const m of ir.readMessages({ validateCrcs: true })) {
    messages++;
    const topic = ir.channelsById.get(m.channelId)?.topic ?? `#${m.channelId}`;
    topics[topic] = (topics[topic] ?? 0) + 1;
  }
  out.indexed = {
    chunkIndexes: ir.chunkIndexes.length,
    attachmentIndexes: ir.attachmentIndexes.length,
    metadataIndexes: ir.metadataIndexes.length,
    messages,
    topics,
  };
  if (ir.dataSectionCrc !== undefined) {
    const actual = crc32(bytes.subarray(0, Number(ir.dataEndOffset)));
    out.dataSectionCrc = { expected: ir.dataSectionCrc, actual, ok: actual === ir.dataSectionCrc };
    if (actual !== ir.dataSectionCrc) error(`data section CRC ${actual} != recorded ${ir.dataSectionCrc}`);
  }
} catch (e) {
  out.indexed = { error: e.message };
}

console.log(JSON.stringify(out));

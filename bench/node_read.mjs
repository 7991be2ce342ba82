// The peer reader for scripts/bench.sh: @mcap/core (the MCAP project's own TypeScript library) reading
// the same .auv file auvkit's read_log reads, with fzstd / lz4js for the chunks. Prints one JSON line.
//
//   node node_read.mjs stream FILE [--no-crc]      McapStreamReader fed 1 MiB reads, every record parsed
//   node node_read.mjs window FILE START_NS END_NS McapIndexedReader, messages with START <= t < END
//
// Each message's first and last bytes are read (a full pass over every byte in JavaScript would time the
// loop, not the library); auvkit's read_log reads every byte, so this favours the peer.
// The packages come from tests/node/node_modules (installed by scripts/setup.sh); AUVKIT_NODE_DIR
// overrides where to find them.
import fs from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const nodeDir = process.env.AUVKIT_NODE_DIR ?? path.join(here, '..', 'tests', 'node');
const require = createRequire(path.join(nodeDir, 'package.json'));
const { McapIndexedReader, McapStreamReader } = require('@mcap/core');
const { decompress: zstdDecompress } = require('fzstd');
const lz4 = require('lz4js');

const [mode, file, ...rest] = process.argv.slice(2);
if (!['stream', 'window'].includes(mode) || !file || (mode === 'window' && rest.length < 2)) {
  console.error('usage: node node_read.mjs stream FILE [--no-crc] | window FILE START_NS END_NS');
  process.exit(2);
}

// MCAP's lz4 chunks are LZ4 frames, which lz4js.decompress reads.
const decompressHandlers = {
  zstd: (data, size) => zstdDecompress(data, new Uint8Array(Number(size))),
  lz4: (data, size) => {
    const out = lz4.decompress(data, Number(size));
    return out instanceof Uint8Array ? out : Uint8Array.from(out);
  },
};

const started = process.hrtime.bigint();
const seconds = () => Number(process.hrtime.bigint() - started) * 1e-9;
const result = { program: 'node_read', reader: '@mcap/core', mode, file, messages: 0, payload_bytes: 0 };
let touch = 0;

if (mode === 'stream') {
  const validateCrcs = !rest.includes('--no-crc');
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs });
  const fd = fs.openSync(file, 'r');
  const block = Buffer.allocUnsafe(1 << 20);
  let fileBytes = 0;
  for (;;) {
    const got = fs.readSync(fd, block, 0, block.length, null);
    if (got === 0) break;
    fileBytes += got;
    reader.append(block.subarray(0, got));  // append copies: the block can be reused
    for (let rec; (rec = reader.nextRecord()); ) {
      if (rec.type !== 'Message') continue;
      const d = rec.data;
      result.messages++;
      result.payload_bytes += d.length;
      if (d.length > 0) touch ^= d[0] ^ d[d.length - 1];
    }
  }
  fs.closeSync(fd);
  result.validate_crcs = validateCrcs;
  result.file_bytes = fileBytes;
  result.complete = reader.done();
} else {
  const startTime = BigInt(rest[0]);
  const endTime = BigInt(rest[1]) - 1n;  // @mcap/core's endTime is inclusive; ours is half-open
  const handle = await fs.promises.open(file, 'r');
  const size = (await handle.stat()).size;
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buf = Buffer.allocUnsafe(Number(length));
      const { bytesRead } = await handle.read(buf, 0, buf.length, Number(offset));
      return buf.subarray(0, bytesRead);
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  for await (const m of reader.readMessages({ startTime, endTime, validateCrcs: true })) {
    const d = m.data;
    result.messages++;
    result.payload_bytes += d.length;
    if (d.length > 0) touch ^= d[0] ^ d[d.length - 1];
  }
  await handle.close();
  result.file_bytes = size;
  result.complete = true;
}
result.seconds = seconds();
result.touch = touch;
console.log(JSON.stringify(result));

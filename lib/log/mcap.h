// auvkit's .auv format: MCAP (https://mcap.dev/spec), implemented from its specification.
//
//   records.h         record structs, Compression, MessageView, Damage
//   writer.h          McapWriter, WriterOptions: chunked, zstd/lz4/none, indexes, summary; never seeks
//   stream_reader.h   StreamReader, ReaderOptions: front to back, pipes, damage reporting
//   indexed_reader.h  IndexedReader, ReadFilter, MessageCursor: summary, seek by time, filter by topic
//   recover.h         recover(): the intact part of a damaged file as a new valid file
//   crc32.h           the CRC-32 MCAP uses
#pragma once

#include "log/crc32.h"
#include "log/indexed_reader.h"
#include "log/records.h"
#include "log/recover.h"
#include "log/stream_reader.h"
#include "log/writer.h"

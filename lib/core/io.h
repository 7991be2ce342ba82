// Byte streams every tool reads and writes through: files, standard input/output, memory.
//
// Sinks: a FileSink writes to "<path>.tmp.<pid>" and renames onto <path> only on commit(), so a killed
// run never leaves a half file under the final name. StdoutSink refuses a terminal unless allowed.
// Sources: sequential read(); random access (read_at/size) where the source is seekable (a regular file).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace auvkit::core {

class ByteSink {
 public:
  virtual ~ByteSink() = default;
  // Writes all bytes or throws OutputError (BrokenPipe when the reader went away).
  virtual void write(const void* data, size_t size) = 0;
  void write(std::span<const std::byte> bytes) { write(bytes.data(), bytes.size()); }
  virtual void flush() {}
  // Makes the output final (rename for files). Without commit, a FileSink removes its temporary file.
  virtual void commit() { flush(); }
  // Bytes written so far: the offset of the next byte in the output.
  virtual uint64_t position() const = 0;
  // Name for messages ("-" for standard output).
  virtual std::string name() const = 0;
};

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  // Reads up to size bytes at the current position; returns 0 only at end of input.
  virtual size_t read(void* data, size_t size) = 0;
  // Offset of the next byte read() returns.
  virtual uint64_t position() const = 0;
  virtual std::string name() const = 0;
  // Random access, available when seekable() (regular files and memory).
  virtual bool seekable() const { return false; }
  virtual uint64_t size() const;
  // Reads exactly size bytes at offset, fewer only at end of input; does not move position().
  virtual size_t read_at(uint64_t offset, void* data, size_t size) const;
  virtual void seek(uint64_t offset);
};

// Reads until `size` bytes or end of input; returns the count read.
size_t read_fully(ByteSource& src, void* data, size_t size);

std::unique_ptr<ByteSink> open_file_sink(const std::string& path);
// Standard output; throws UsageError when it is a terminal and !allow_terminal (binary output).
std::unique_ptr<ByteSink> open_stdout_sink(bool allow_terminal = false);
// "-" or "" = standard output, else an atomic file.
std::unique_ptr<ByteSink> open_sink(const std::string& path, bool allow_terminal = false);

// Throws InputError naming the file when it cannot be opened.
std::unique_ptr<ByteSource> open_file_source(const std::string& path);
std::unique_ptr<ByteSource> open_stdin_source();
// "-" or "" = standard input.
std::unique_ptr<ByteSource> open_source(const std::string& path);

// In-memory sink and source, for tests and for building records.
class MemorySink final : public ByteSink {
 public:
  explicit MemorySink(std::string name = "<memory>") : name_(std::move(name)) {}
  void write(const void* data, size_t size) override;
  uint64_t position() const override { return bytes_.size(); }
  std::string name() const override { return name_; }
  const std::vector<std::byte>& bytes() const { return bytes_; }
  std::vector<std::byte> take() { return std::move(bytes_); }

 private:
  std::vector<std::byte> bytes_;
  std::string name_;
};

class MemorySource final : public ByteSource {
 public:
  // Does not copy: `bytes` must outlive the source. `seekable` false emulates a pipe.
  explicit MemorySource(std::span<const std::byte> bytes, std::string name = "<memory>",
                        bool seekable = true)
      : bytes_(bytes), name_(std::move(name)), seekable_(seekable) {}
  size_t read(void* data, size_t size) override;
  uint64_t position() const override { return pos_; }
  std::string name() const override { return name_; }
  bool seekable() const override { return seekable_; }
  uint64_t size() const override { return bytes_.size(); }
  size_t read_at(uint64_t offset, void* data, size_t size) const override;
  void seek(uint64_t offset) override;

 private:
  std::span<const std::byte> bytes_;
  std::string name_;
  bool seekable_;
  uint64_t pos_ = 0;
};

// Whole-file helpers for small files (configs, tests). Throw InputError / OutputError.
std::vector<std::byte> read_file(const std::string& path);
void write_file_atomic(const std::string& path, std::span<const std::byte> bytes);

}  // namespace auvkit::core

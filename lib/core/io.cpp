#include "core/io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/error.h"

namespace auvkit::core {

uint64_t ByteSource::size() const { throw InputError(name(), std::nullopt, "input is not seekable"); }

size_t ByteSource::read_at(uint64_t, void*, size_t) const {
  throw InputError(name(), std::nullopt, "input is not seekable (random access needs a file)");
}

void ByteSource::seek(uint64_t) { throw InputError(name(), std::nullopt, "input is not seekable"); }

size_t read_fully(ByteSource& src, void* data, size_t size) {
  auto* p = static_cast<char*>(data);
  size_t done = 0;
  while (done < size) {
    size_t n = src.read(p + done, size - done);
    if (n == 0) break;
    done += n;
  }
  return done;
}

namespace {

// Writes through a file descriptor. For files, the descriptor is a temporary that commit() renames.
class FdSink final : public ByteSink {
 public:
  FdSink(int fd, std::string name, std::string final_path, std::string temp_path)
      : fd_(fd), name_(std::move(name)), final_path_(std::move(final_path)), temp_path_(std::move(temp_path)) {
    buffer_.reserve(kBufferSize);
  }
  ~FdSink() override {
    if (!temp_path_.empty() && !committed_) {
      ::close(fd_);
      ::unlink(temp_path_.c_str());
    } else if (!temp_path_.empty()) {
      // already closed in commit()
    } else {
      try {
        flush();
      } catch (...) {
      }
    }
  }

  void write(const void* data, size_t size) override {
    if (size >= kBufferSize) {
      flush();
      write_raw(data, size);
    } else {
      if (buffer_.size() + size > kBufferSize) flush();
      const auto* p = static_cast<const char*>(data);
      buffer_.insert(buffer_.end(), p, p + size);
    }
    position_ += size;
  }

  void flush() override {
    if (!buffer_.empty()) {
      write_raw(buffer_.data(), buffer_.size());
      buffer_.clear();
    }
  }

  void commit() override {
    flush();
    if (temp_path_.empty() || committed_) return;
    if (::fsync(fd_) != 0 && errno != EINVAL) fail("fsync");
    if (::close(fd_) != 0) fail("close");
    if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0) fail("rename onto " + final_path_);
    committed_ = true;
  }

  uint64_t position() const override { return position_; }
  std::string name() const override { return name_; }

 private:
  static constexpr size_t kBufferSize = 1 << 20;

  void write_raw(const void* data, size_t size) {
    const auto* p = static_cast<const char*>(data);
    while (size > 0) {
      ssize_t n = ::write(fd_, p, size);
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno == EPIPE) throw BrokenPipe();
        fail("write");
      }
      p += n;
      size -= static_cast<size_t>(n);
    }
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw OutputError(name_ + ": " + what + " failed: " + std::strerror(errno));
  }

  int fd_;
  std::string name_, final_path_, temp_path_;
  std::vector<char> buffer_;
  uint64_t position_ = 0;
  bool committed_ = false;
};

class FdSource final : public ByteSource {
 public:
  FdSource(int fd, std::string name, bool owned) : fd_(fd), name_(std::move(name)), owned_(owned) {
    struct stat st{};
    if (::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode)) {
      seekable_ = true;
      size_ = static_cast<uint64_t>(st.st_size);
    }
  }
  ~FdSource() override {
    if (owned_) ::close(fd_);
  }

  size_t read(void* data, size_t size) override {
    for (;;) {
      ssize_t n = seekable_ ? ::pread(fd_, data, size, static_cast<off_t>(position_)) : ::read(fd_, data, size);
      if (n < 0) {
        if (errno == EINTR) continue;
        throw InputError(name_, position_, std::string("read failed: ") + std::strerror(errno));
      }
      position_ += static_cast<uint64_t>(n);
      return static_cast<size_t>(n);
    }
  }
  uint64_t position() const override { return position_; }
  std::string name() const override { return name_; }
  bool seekable() const override { return seekable_; }
  uint64_t size() const override {
    if (!seekable_) return ByteSource::size();
    return size_;
  }
  size_t read_at(uint64_t offset, void* data, size_t size) const override {
    if (!seekable_) return ByteSource::read_at(offset, data, size);
    auto* p = static_cast<char*>(data);
    size_t done = 0;
    while (done < size) {
      ssize_t n = ::pread(fd_, p + done, size - done, static_cast<off_t>(offset + done));
      if (n < 0) {
        if (errno == EINTR) continue;
        throw InputError(name_, offset + done, std::string("read failed: ") + std::strerror(errno));
      }
      if (n == 0) break;
      done += static_cast<size_t>(n);
    }
    return done;
  }
  void seek(uint64_t offset) override {
    if (!seekable_) ByteSource::seek(offset);
    position_ = offset;
  }

 private:
  int fd_;
  std::string name_;
  bool owned_;
  bool seekable_ = false;
  uint64_t size_ = 0;
  uint64_t position_ = 0;
};

}  // namespace

std::unique_ptr<ByteSink> open_file_sink(const std::string& path) {
  std::string temp = path + ".tmp." + std::to_string(::getpid());
  int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError(path + ": cannot create: " + std::strerror(errno));
  return std::make_unique<FdSink>(fd, path, path, temp);
}

std::unique_ptr<ByteSink> open_stdout_sink(bool allow_terminal) {
  if (!allow_terminal && ::isatty(STDOUT_FILENO)) {
    throw UsageError("refusing to write binary output to a terminal: use -o FILE or a pipe");
  }
  return std::make_unique<FdSink>(STDOUT_FILENO, "-", "", "");
}

std::unique_ptr<ByteSink> open_sink(const std::string& path, bool allow_terminal) {
  if (path.empty() || path == "-") return open_stdout_sink(allow_terminal);
  return open_file_sink(path);
}

std::unique_ptr<ByteSource> open_file_source(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path, std::nullopt, std::string("cannot open: ") + std::strerror(errno));
  struct stat st{};
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw InputError(path, std::nullopt, "is a directory");
  }
  return std::make_unique<FdSource>(fd, path, true);
}

std::unique_ptr<ByteSource> open_stdin_source() { return std::make_unique<FdSource>(STDIN_FILENO, "-", false); }

std::unique_ptr<ByteSource> open_source(const std::string& path) {
  if (path.empty() || path == "-") return open_stdin_source();
  return open_file_source(path);
}

void MemorySink::write(const void* data, size_t size) {
  if (size == 0) return;
  const auto* p = static_cast<const std::byte*>(data);
  bytes_.insert(bytes_.end(), p, p + size);
}

size_t MemorySource::read(void* data, size_t size) {
  size_t n = std::min<uint64_t>(size, bytes_.size() - pos_);
  if (n == 0) return 0;  // an empty span's data() may be null: memcpy must not see it
  std::memcpy(data, bytes_.data() + pos_, n);
  pos_ += n;
  return n;
}

size_t MemorySource::read_at(uint64_t offset, void* data, size_t size) const {
  if (!seekable_) return ByteSource::read_at(offset, data, size);
  if (offset >= bytes_.size()) return 0;
  size_t n = std::min<uint64_t>(size, bytes_.size() - offset);
  if (n == 0) return 0;
  std::memcpy(data, bytes_.data() + offset, n);
  return n;
}

void MemorySource::seek(uint64_t offset) {
  if (!seekable_) ByteSource::seek(offset);
  pos_ = std::min<uint64_t>(offset, bytes_.size());
}

std::vector<std::byte> read_file(const std::string& path) {
  auto src = open_file_source(path);
  std::vector<std::byte> out;
  std::byte buf[1 << 16];
  for (size_t n; (n = src->read(buf, sizeof buf)) > 0;) out.insert(out.end(), buf, buf + n);
  return out;
}

void write_file_atomic(const std::string& path, std::span<const std::byte> bytes) {
  auto sink = open_file_sink(path);
  sink->write(bytes);
  sink->commit();
}

}  // namespace auvkit::core

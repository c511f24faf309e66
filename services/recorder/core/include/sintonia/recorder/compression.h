// Chunk compression for MCAP: "" (none), "zstd" (zstd frame), "lz4" (LZ4 frame format, as the
// specification requires; not the raw LZ4 block format).
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "sintonia/recorder/mcap_format.h"

namespace sintonia::recorder::mcap {

enum class Compression { kNone, kZstd, kLz4 };

/// The specification's name of a compression: "", "zstd", "lz4".
std::string compression_name(Compression c);

/// Parses "none" / "" / "zstd" / "lz4". Throws std::invalid_argument naming `field` otherwise.
Compression parse_compression(std::string_view name, std::string_view field = "compression");

/// A reusable compressor (keeps its context between chunks, so no per-chunk context allocation).
class Compressor {
 public:
  /// zstd_level: 1..19 (zstd only). Throws std::invalid_argument when out of range.
  explicit Compressor(Compression c, int zstd_level = 3);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;

  /// Compresses `in` into `out` (replacing its content). For kNone copies. Throws
  /// std::runtime_error if the library fails (it does not for valid inputs).
  void compress(ByteView in, Bytes& out);
  Compression kind() const { return kind_; }

 private:
  struct Impl;
  Compression kind_;
  int zstd_level_;
  std::unique_ptr<Impl> impl_;
};

/// Decompresses chunk records. `compression` is the chunk's compression string; the result must
/// be exactly `uncompressed_size` bytes. Throws FormatError on unknown compression or corrupt data.
void decompress(std::string_view compression, ByteView in, std::uint64_t uncompressed_size,
                Bytes& out);

}  // namespace sintonia::recorder::mcap

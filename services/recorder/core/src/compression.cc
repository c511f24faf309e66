#include "sintonia/recorder/compression.h"

#include <lz4frame.h>
#include <zstd.h>

#include <stdexcept>

namespace sintonia::recorder::mcap {

std::string compression_name(Compression c) {
  switch (c) {
    case Compression::kNone:
      return "";
    case Compression::kZstd:
      return "zstd";
    case Compression::kLz4:
      return "lz4";
  }
  return "";
}

Compression parse_compression(std::string_view name, std::string_view field) {
  if (name.empty() || name == "none") return Compression::kNone;
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  throw std::invalid_argument(std::string(field) + " must be one of none, zstd, lz4 (got \"" +
                              std::string(name) + "\")");
}

struct Compressor::Impl {
  ZSTD_CCtx* zstd = nullptr;
  LZ4F_cctx* lz4 = nullptr;
};

Compressor::Compressor(Compression c, int zstd_level)
    : kind_(c), zstd_level_(zstd_level), impl_(std::make_unique<Impl>()) {
  if (c == Compression::kZstd) {
    if (zstd_level < 1 || zstd_level > 19) {
      throw std::invalid_argument("zstd_level must be in [1, 19] (got " +
                                  std::to_string(zstd_level) + ")");
    }
    impl_->zstd = ZSTD_createCCtx();
  } else if (c == Compression::kLz4) {
    if (LZ4F_isError(LZ4F_createCompressionContext(&impl_->lz4, LZ4F_VERSION))) {
      throw std::runtime_error("lz4: cannot create a compression context");
    }
  }
}

Compressor::~Compressor() {
  if (impl_->zstd != nullptr) ZSTD_freeCCtx(impl_->zstd);
  if (impl_->lz4 != nullptr) LZ4F_freeCompressionContext(impl_->lz4);
}

void Compressor::compress(ByteView in, Bytes& out) {
  switch (kind_) {
    case Compression::kNone:
      out.assign(in.begin(), in.end());
      return;
    case Compression::kZstd: {
      out.resize(ZSTD_compressBound(in.size()));
      const std::size_t n =
          ZSTD_compressCCtx(impl_->zstd, out.data(), out.size(), in.data(), in.size(), zstd_level_);
      if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
      out.resize(n);
      return;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = in.size();  // lets readers size their buffer
      out.resize(LZ4F_compressBound(in.size(), &prefs) + LZ4F_HEADER_SIZE_MAX + 8);
      std::size_t n = LZ4F_compressBegin(impl_->lz4, out.data(), out.size(), &prefs);
      if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
      std::size_t pos = n;
      n = LZ4F_compressUpdate(impl_->lz4, out.data() + pos, out.size() - pos, in.data(), in.size(),
                              nullptr);
      if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
      pos += n;
      n = LZ4F_compressEnd(impl_->lz4, out.data() + pos, out.size() - pos, nullptr);
      if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4: ") + LZ4F_getErrorName(n));
      n += pos;
      out.resize(n);
      return;
    }
  }
}

void decompress(std::string_view compression, ByteView in, std::uint64_t uncompressed_size,
                Bytes& out) {
  // A corrupt size must not turn into a huge allocation.
  constexpr std::uint64_t kMaxChunkBytes = 1ULL << 30;
  if (uncompressed_size > kMaxChunkBytes) {
    throw FormatError("chunk claims " + std::to_string(uncompressed_size) +
                      " uncompressed bytes (more than 1 GiB): corrupt");
  }
  if (compression.empty()) {
    if (in.size() != uncompressed_size) {
      throw FormatError("uncompressed chunk holds " + std::to_string(in.size()) +
                        " bytes, header says " + std::to_string(uncompressed_size));
    }
    out.assign(in.begin(), in.end());
    return;
  }
  out.resize(uncompressed_size);
  if (compression == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) throw FormatError(std::string("zstd chunk: ") + ZSTD_getErrorName(n));
    if (n != uncompressed_size) throw FormatError("zstd chunk: decompressed size mismatch");
    return;
  }
  if (compression == "lz4") {
    LZ4F_dctx* d = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&d, LZ4F_VERSION))) {
      throw FormatError("lz4: cannot create a decompression context");
    }
    std::size_t produced = 0;
    std::size_t consumed = 0;
    std::size_t hint = 1;
    while (hint != 0 && consumed < in.size()) {
      std::size_t dst = out.size() - produced;
      std::size_t src = in.size() - consumed;
      hint = LZ4F_decompress(d, out.data() + produced, &dst, in.data() + consumed, &src, nullptr);
      if (LZ4F_isError(hint)) {
        const std::string e = LZ4F_getErrorName(hint);
        LZ4F_freeDecompressionContext(d);
        throw FormatError("lz4 chunk: " + e);
      }
      produced += dst;
      consumed += src;
      if (dst == 0 && src == 0) break;
    }
    LZ4F_freeDecompressionContext(d);
    if (hint != 0 || produced != uncompressed_size) {
      throw FormatError("lz4 chunk: incomplete frame or size mismatch");
    }
    return;
  }
  throw FormatError("unsupported chunk compression \"" + std::string(compression) + "\"");
}

}  // namespace sintonia::recorder::mcap

// zstd framing and byte-plane shuffling for .lodh payloads.
//
// Every compressed payload is exactly one zstd frame whose decompressed size the
// container states beforehand; the decoder allocates that size only after checking it
// against the caller's limit and zstd's maximum expansion (kMaxZstdRatio), and refuses a
// frame that yields more or fewer bytes. Contexts are thread-local so repeated chunks do
// not reallocate zstd's tables (and the API stays reentrant).
#include <memory>
#include <zstd.h>

#include "internal.h"

namespace semisimp::format::detail {
namespace {

struct CctxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DctxDeleter {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

}  // namespace

void shuffle_bytes(const uint8_t* in, size_t count, size_t width, uint8_t* out) {
  for (size_t b = 0; b < width; ++b)
    for (size_t i = 0; i < count; ++i) out[b * count + i] = in[i * width + b];
}

void unshuffle_bytes(const uint8_t* in, size_t count, size_t width, uint8_t* out) {
  // Element by element, reading every plane sequentially and writing sequentially.
  if (width == 4) {
    const uint8_t *p0 = in, *p1 = in + count, *p2 = in + 2 * count, *p3 = in + 3 * count;
    for (size_t i = 0; i < count; ++i) {
      const uint32_t v = uint32_t(p0[i]) | uint32_t(p1[i]) << 8 | uint32_t(p2[i]) << 16 | uint32_t(p3[i]) << 24;
      std::memcpy(out + 4 * i, &v, 4);
    }
    return;
  }
  for (size_t i = 0; i < count; ++i)
    for (size_t b = 0; b < width; ++b) out[i * width + b] = in[b * count + i];
}

Status zstd_compress(std::span<const uint8_t> raw, int level, std::vector<uint8_t>* out) {
  thread_local std::unique_ptr<ZSTD_CCtx, CctxDeleter> cctx(ZSTD_createCCtx());
  if (!cctx) return make_error(StatusCode::kLimitExceeded, "zstd: cannot create a compression context");
  size_t bound = ZSTD_compressBound(raw.size());
  size_t base = out->size();
  out->resize(base + bound);
  size_t n = ZSTD_compressCCtx(cctx.get(), out->data() + base, bound, raw.data(), raw.size(), level);
  if (ZSTD_isError(n)) {
    out->resize(base);
    return make_error(StatusCode::kInvalidArgument, "zstd compression failed: %s", ZSTD_getErrorName(n));
  }
  out->resize(base + n);
  return Status::Ok();
}

Status zstd_decompress(std::span<const uint8_t> frame, uint64_t raw_size, std::vector<uint8_t>* out) {
  thread_local std::unique_ptr<ZSTD_DCtx, DctxDeleter> dctx(ZSTD_createDCtx());
  if (!dctx) return make_error(StatusCode::kLimitExceeded, "zstd: cannot create a decompression context");
  out->resize(size_t(raw_size));
  size_t n = ZSTD_decompressDCtx(dctx.get(), out->data(), out->size(), frame.data(), frame.size());
  if (ZSTD_isError(n))
    return make_error(StatusCode::kMalformed, "zstd frame of %zu bytes does not decode to the declared %llu bytes (%s)",
                      frame.size(), (unsigned long long)raw_size, ZSTD_getErrorName(n));
  if (n != raw_size)
    return make_error(StatusCode::kMalformed, "zstd frame decodes to %zu bytes, the declared size is %llu", n,
                      (unsigned long long)raw_size);
  return Status::Ok();
}

}  // namespace semisimp::format::detail

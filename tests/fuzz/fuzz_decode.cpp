// libFuzzer target for the .lodh decoders (built by tests/fuzz/CMakeLists.txt with
// -fsanitize=fuzzer,address,undefined; run by scripts/fuzz.sh).
//
// Each input is decoded as is (checksums on: the header/table gate), and a second time
// "resealed" — its header and table checksums recomputed and section checksums ignored —
// so mutations reach the section decoders instead of stopping at a CRC. Whatever decodes
// must pass validate() and survive a re-encode/decode in every layout (and in the 2.0
// streaming-ids coding, as its renumbering, children first; and in the 3.x compact coding (writes 3.2),
// as exactly what 2.0 quantized gives); anything else
// (crash, sanitizer report, broken invariant) is a bug.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "semisimp/format.h"

using namespace semisimp::format;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

/// Recomputes the table and header CRCs so that header/table mutations are not all
/// rejected at the first checksum (offsets per docs/format.md).
std::vector<uint8_t> reseal(const uint8_t* data, size_t size) {
  std::vector<uint8_t> f(data, data + size);
  if (size < 64) return f;
  uint32_t count;
  std::memcpy(&count, f.data() + 20, 4);
  const uint64_t table = 64 + 32 * uint64_t(count);
  if (table <= size) {
    const uint32_t crc = crc32c(f.data() + 64, size_t(table - 64));
    std::memcpy(f.data() + 40, &crc, 4);
  }
  const uint32_t crc = crc32c(f.data(), 60);
  std::memcpy(f.data() + 60, &crc, 4);
  return f;
}

void exercise(const uint8_t* data, size_t size, const DecodeOptions& o) {
  (void)read_info(data, size);
  StatusOr<Asset> asset = decode(data, size, o);
  if (asset.ok()) {
    check(validate(*asset).ok());
    EncodeOptions e;
    for (int mode = 0; mode < 3; ++mode) {
      e.layout = mode == 2 ? Layout::kFlat : Layout::kPacked;
      e.quantize = mode == 0;
      std::vector<uint8_t> again;
      Status s = encode(*asset, e, &again);
      // Quantizing may refuse values too close to the float range's end; nothing else.
      if (mode == 0 && s.code() == StatusCode::kInvalidArgument) continue;
      check(s.ok());
      StatusOr<Asset> back = decode(again.data(), again.size());
      check(back.ok());
      if (mode != 0) check(*back == *asset);  // the exact layouts are exact
    }
    // The 2.0 streaming-ids coding of the same asset decodes to its renumbering exactly
    // (renumbering refuses an asset with an edit journal).
    if (asset->journal.empty()) {
      e.layout = Layout::kPacked;
      e.quantize = false;
      e.renumber = true;
      std::vector<uint8_t> again;
      check(encode(*asset, e, &again).ok());
      Asset renumbered;
      check(renumber_for_streaming(*asset, &renumbered).ok());
      StatusOr<Asset> back = decode(again.data(), again.size());
      check(back.ok() && *back == renumbered);
      // ... numbered children first, as engines expect: the order list is L, L + 1, ...
      const Hierarchy& h = back->hierarchy;
      for (uint32_t i = 0; i < h.order.size(); ++i) check(h.order[i] == h.leaf_count + i);
      for (uint32_t w = 0; w < h.wedge_count(); ++w) check(h.wedge_parent[w] == kNone || h.wedge_parent[w] > w);
      // The 3.2 compact coding decodes to exactly what the 2.0 quantized coding gives.
      EncodeOptions q2, q3;
      q2.renumber = true;
      q3.compact = true;
      std::vector<uint8_t> f2, f3;
      const Status s2 = encode(*asset, q2, &f2), s3 = encode(*asset, q3, &f3);
      check(s2.ok() == s3.ok());  // both refuse only values too close to the float range's end
      if (s2.ok()) {
        StatusOr<Asset> d2 = decode(f2.data(), f2.size()), d3 = decode(f3.data(), f3.size());
        check(d2.ok() && d3.ok() && *d2 == *d3);
      }
    }
  } else {
    check(!asset.status().message().empty());
  }
  for (size_t n : {size, size / 2, size / 3 * 2}) {
    StatusOr<Prefix> p = decode_prefix(data, n, o);
    if (p.ok() && p->complete) check(validate(p->asset).ok());
  }
  // View needs an 8-aligned buffer: copy into one.
  std::vector<uint64_t> aligned((size + 7) / 8);
  if (size) std::memcpy(aligned.data(), data, size);
  (void)View::open(reinterpret_cast<const uint8_t*>(aligned.data()), size, o);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  DecodeOptions o;
  o.max_decoded_bytes = 64 << 20;  // stay far below the fuzzer's memory limit
  exercise(data, size, o);
  const std::vector<uint8_t> resealed = reseal(data, size);
  o.verify_checksums = false;
  exercise(resealed.data(), resealed.size(), o);
  return 0;
}

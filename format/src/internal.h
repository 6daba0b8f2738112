// Machinery shared by the .lodh encoders, decoders and validators (not installed).
//
// Byte order: every multi-byte value is little-endian on disk. The flat layout and the
// View rely on the host being little-endian too (checked at compile time below): the
// arrays are copied or used in place without swapping.
#pragma once

#include <bit>
#include <cstdarg>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "semisimp/format.h"

static_assert(std::endian::native == std::endian::little,
              "the .lodh codec reads arrays in place and supports little-endian hosts only");

namespace semisimp::format::detail {

// ---- errors ---------------------------------------------------------------------------

[[gnu::format(printf, 2, 3)]] Status make_error(StatusCode code, const char* fmt, ...);
/// Prefixes an error's message ("section SKEL: " + message); ok passes through.
Status with_context(const Status& status, const std::string& context);

#define SEMISIMP_RETURN_IF_ERROR(expr)      \
  do {                                      \
    ::semisimp::format::Status _s = (expr); \
    if (!_s.ok()) return _s;                \
  } while (0)

// ---- section types and flags (docs/format.md, "Sections") ------------------------------

constexpr uint32_t fourcc(const char (&s)[5]) {
  return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
         uint32_t(uint8_t(s[3])) << 24;
}
/// "INFO" etc. from a type code, for messages (non-printable bytes shown as '?').
std::string type_name(uint32_t type);

// Both layouts.
inline constexpr uint32_t kSecInfo = fourcc("INFO");
inline constexpr uint32_t kSecMeta = fourcc("META");
inline constexpr uint32_t kSecMaterials = fourcc("MATL");
inline constexpr uint32_t kSecTextures = fourcc("TEXS");
inline constexpr uint32_t kSecPartitions = fourcc("PART");
inline constexpr uint32_t kSecJournal = fourcc("JOUR");
inline constexpr uint32_t kSecQuadrics = fourcc("QUAD");
/// The build order (Hierarchy::build_order), when it is not what a reader assumes without it.
/// Added without a version change: readers that do not know it skip it (docs/format.md).
inline constexpr uint32_t kSecBuildOrder = fourcc("BORD");
// Packed layout.
inline constexpr uint32_t kSecQuant = fourcc("QUAN");
inline constexpr uint32_t kSecSkeleton = fourcc("SKEL");
inline constexpr uint32_t kSecStream = fourcc("STRM");
// Flat layout: one raw array each.
inline constexpr uint32_t kSecPositions = fourcc("NPOS");
inline constexpr uint32_t kSecChildren = fourcc("NCHL");
inline constexpr uint32_t kSecParent = fourcc("NPAR");
inline constexpr uint32_t kSecErrorBound = fourcc("NERR");
inline constexpr uint32_t kSecQslim = fourcc("NQSE");
inline constexpr uint32_t kSecSpheres = fourcc("NSPH");
inline constexpr uint32_t kSecCones = fourcc("NCON");
inline constexpr uint32_t kSecOrder = fourcc("ORDR");
inline constexpr uint32_t kSecWedgeNode = fourcc("WNOD");
inline constexpr uint32_t kSecWedgeParent = fourcc("WPAR");
inline constexpr uint32_t kSecNormals = fourcc("WNRM");
inline constexpr uint32_t kSecUV0 = fourcc("WUV0");
inline constexpr uint32_t kSecUV1 = fourcc("WUV1");
inline constexpr uint32_t kSecColors = fourcc("WCOL");
inline constexpr uint32_t kSecJoints = fourcc("WJNT");
inline constexpr uint32_t kSecWeights = fourcc("WWGT");
inline constexpr uint32_t kSecCorners = fourcc("FCOR");
inline constexpr uint32_t kSecFaceMaterial = fourcc("FMAT");
inline constexpr uint32_t kSecFaceDeath = fourcc("FDTH");

inline constexpr uint32_t kSectionCompressed = 1u << 0;  ///< u64 raw size + one zstd frame
inline constexpr uint32_t kFileFlat = 1u << 0;
inline constexpr uint32_t kFileQuantized = 1u << 1;
/// 2.0: packed file with streaming ids (ids implied by the streaming order, not stored).
inline constexpr uint32_t kFileStreamIds = 1u << 2;
/// 3.0: packed, quantized, streaming ids, and the core values range-coded (docs/format.md
/// "Compact").
inline constexpr uint32_t kFileCompact = 1u << 3;

inline constexpr uint32_t kHeaderSize = 64;
inline constexpr uint32_t kTableEntrySize = 32;
inline constexpr uint32_t kMaxSections = 1024;
inline constexpr uint32_t kFlatAlignment = 64;
inline constexpr uint32_t kPackedAlignment = 8;
inline constexpr uint8_t kMagic[8] = {0x89, 'L', 'O', 'D', 'H', 0x0D, 0x0A, 0x1A};
/// zstd cannot expand more than this (an RLE block: 4 bytes for 128 KiB); a section that
/// claims more is refused before anything is allocated.
inline constexpr uint64_t kMaxZstdRatio = 32768;

// ---- byte writer / reader ------------------------------------------------------------

class ByteWriter {
 public:
  std::vector<uint8_t> bytes;
  void u8(uint8_t v) { bytes.push_back(v); }
  void u16(uint16_t v) { raw(&v, 2); }
  void u32(uint32_t v) { raw(&v, 4); }
  void u64(uint64_t v) { raw(&v, 8); }
  void f32(float v) { raw(&v, 4); }
  void raw(const void* p, size_t n) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    bytes.insert(bytes.end(), b, b + n);
  }
  void varint(uint64_t v) {
    while (v >= 0x80) {
      bytes.push_back(uint8_t(v) | 0x80);
      v >>= 7;
    }
    bytes.push_back(uint8_t(v));
  }
  void svarint(int64_t v) { varint((uint64_t(v) << 1) ^ uint64_t(v >> 63)); }  // zigzag
  void string(const std::string& s) {
    u32(uint32_t(s.size()));
    raw(s.data(), s.size());
  }
};

/// Bounds-checked reader over a byte range. A read past the end returns 0 and sets
/// failed(); callers check failed() once per element and report the element, so hot loops
/// carry a single predictable branch.
class ByteReader {
 public:
  ByteReader() = default;
  ByteReader(const uint8_t* data, size_t size) : p_(data), end_(data + size), begin_(data) {}
  size_t offset() const { return size_t(p_ - begin_); }
  size_t remaining() const { return size_t(end_ - p_); }
  bool failed() const { return failed_; }
  bool at_end() const { return p_ == end_; }
  void fail() { failed_ = true; p_ = end_; }
  uint8_t u8() { uint8_t v = 0; get(&v, 1); return v; }
  uint16_t u16() { uint16_t v = 0; get(&v, 2); return v; }
  uint32_t u32() { uint32_t v = 0; get(&v, 4); return v; }
  uint64_t u64() { uint64_t v = 0; get(&v, 8); return v; }
  float f32() { float v = 0; get(&v, 4); return v; }
  const uint8_t* take(size_t n) {
    if (n > remaining()) { fail(); return nullptr; }
    const uint8_t* r = p_;
    p_ += n;
    return r;
  }
  void get(void* out, size_t n) {
    if (n > remaining()) { fail(); std::memset(out, 0, n); return; }
    std::memcpy(out, p_, n);
    p_ += n;
  }
  uint64_t varint() {
    if (p_ != end_ && *p_ < 0x80) return *p_++;  // one byte: most values of a predicted stream
    return varint_long();
  }
  uint64_t varint_long() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ == end_) { fail(); return 0; }
      uint8_t b = *p_++;
      v |= uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) {
        if (shift == 63 && b > 1) { fail(); return 0; }  // more than 64 bits
        return v;
      }
    }
    fail();
    return 0;
  }
  int64_t svarint() {
    uint64_t u = varint();
    return int64_t(u >> 1) ^ -int64_t(u & 1);
  }
  /// A u32 length then that many bytes; fails if the length exceeds what is left.
  bool string(std::string* out) {
    uint32_t n = u32();
    const uint8_t* s = take(n);
    if (!s) return false;
    out->assign(reinterpret_cast<const char*>(s), n);
    return true;
  }

 private:
  const uint8_t* p_ = nullptr;
  const uint8_t* end_ = nullptr;
  const uint8_t* begin_ = nullptr;
  bool failed_ = false;
};

/// Byte-plane transposition of `count` elements of `width` bytes (all first bytes, then all
/// second bytes, ...): float and integer arrays compress far better under zstd this way.
void shuffle_bytes(const uint8_t* in, size_t count, size_t width, uint8_t* out);
void unshuffle_bytes(const uint8_t* in, size_t count, size_t width, uint8_t* out);

// ---- zstd ---------------------------------------------------------------------------

/// Appends one zstd frame of `raw` to *out.
Status zstd_compress(std::span<const uint8_t> raw, int level, std::vector<uint8_t>* out);
/// Decompresses exactly `raw_size` bytes from one frame; anything else is kMalformed.
Status zstd_decompress(std::span<const uint8_t> frame, uint64_t raw_size, std::vector<uint8_t>* out);

// ---- container (container.cpp) -------------------------------------------------------

struct SectionOut {
  uint32_t type = 0;
  uint32_t flags = 0;
  std::vector<uint8_t> bytes;  ///< the section's bytes as stored (already compressed)
};

struct SectionRef {
  uint32_t type = 0, flags = 0;
  uint64_t offset = 0, size = 0;
  uint32_t crc = 0;
  const uint8_t* data = nullptr;  ///< data + offset
  uint64_t available = 0;         ///< bytes of it present (== size unless a prefix)
  bool complete() const { return available == size; }
};

struct Container {
  uint16_t major = 0, minor = 0;
  uint32_t file_flags = 0;
  uint64_t file_size = 0;
  uint64_t table_end = 0;
  std::vector<SectionRef> sections;  ///< in file order
  const SectionRef* find(uint32_t type) const {
    for (const SectionRef& s : sections)
      if (s.type == type) return &s;
    return nullptr;
  }
};

/// Lays out header, table and sections (each aligned to `alignment`, zero padding). The
/// version is the oldest that holds the flags: 2.0 with kFileStreamIds, else 1.0.
/// `minor`: the minor version to stamp (compact files: the compact coding's, kCompactMinor).
void write_container(uint32_t file_flags, const std::vector<SectionOut>& sections, uint32_t alignment,
                     std::vector<uint8_t>* out, uint16_t minor = 0);
/// The minor version of the compact coding this build writes (3.2); it reads 3.0, 3.1 and 3.2.
inline constexpr uint16_t kCompactMinor = 2;

/// Parses and checks the header and table. With `allow_prefix`, `size` may be shorter than
/// the declared file (sections then report how much of them is available); otherwise the
/// size must be exact. Section checksums are not verified here (see verify_section).
Status parse_container(const uint8_t* data, size_t size, bool allow_prefix, Container* out);
/// Verifies a complete section's CRC.
Status verify_section(const SectionRef& section);
/// The payload of a complete section: its bytes, or decompressed when kSectionCompressed.
/// `scratch` holds decompressed bytes. Enforces `max_raw` before allocating.
Status section_payload(const SectionRef& section, uint64_t max_raw, std::vector<uint8_t>* scratch,
                       std::span<const uint8_t>* payload);
/// Stores `raw` as a section payload, compressed (u64 size + frame) when `compress`.
Status make_section(uint32_t type, std::span<const uint8_t> raw, bool compress, int level, SectionOut* out);

// ---- shared small sections (sections.cpp) ----------------------------------------------

/// Checks the section types of a file against its layout: required sections present,
/// known sections of the other layout absent, flags allowed for each. Unknown types pass
/// (they are skipped). `quantized` is the file flag.
Status check_sections(const Container& container, bool flat, bool quantized, uint32_t attributes);
bool is_known_section(uint32_t type);

/// INFO: the counts both layouts declare first.
struct Info {
  uint32_t leaf_count = 0, node_count = 0, mesh_wedge_count = 0, wedge_count = 0;
  uint32_t face_count = 0, material_count = 0, attributes = 0;
  uint64_t decoded_bytes() const;  ///< what an Asset of these counts takes (for limits)
};
Info info_of(const Asset& asset);
std::vector<uint8_t> write_info(const Info& info);
Status read_info_section(std::span<const uint8_t> bytes, Info* info);

std::vector<uint8_t> write_meta(const Metadata& meta);
Status read_meta(std::span<const uint8_t> bytes, Metadata* meta);
/// MATL holds everything but the texture bytes; TEXS holds those, concatenated.
std::vector<uint8_t> write_materials(const std::vector<Material>& materials);
Status read_materials(std::span<const uint8_t> bytes, uint32_t expected_count, std::vector<Material>* out,
                      std::vector<uint64_t>* texture_sizes);
std::vector<uint8_t> write_textures(const std::vector<Material>& materials);
Status read_textures(std::span<const uint8_t> bytes, const std::vector<uint64_t>& sizes,
                     std::vector<Material>* materials);
std::vector<uint8_t> write_partitions(const std::vector<Partition>& partitions);
Status read_partitions(std::span<const uint8_t> bytes, std::vector<Partition>* out);
bool has_textures(const std::vector<Material>& materials);
/// BORD: the build order as build-order places of the order list's entries (numbering-
/// independent; docs/format.md). Empty when the
/// reader's assumption holds: the interior id order, or, in a file with streaming ids
/// (`stream_ids`: its reader numbers interior nodes by order-list place), the order list.
/// `h.order` and `h.build_order` must be in one numbering and valid (validate()).
std::vector<uint8_t> write_build_order(const Hierarchy& h, bool stream_ids);
/// Appends the BORD section of `h` to *sections when one is needed (write_build_order),
/// compressed at `level` when that makes it smaller.
Status add_build_order_section(const Hierarchy& h, bool stream_ids, int level, std::vector<SectionOut>* sections);
/// Reads a BORD payload against `order` (the decoded order list, in any numbering; its values
/// are only copied) into *build_order, in the order's numbering, not normalized.
/// kMalformed/kTruncated/kInvalidData naming the entry on a payload that is not a
/// permutation of the order list's places.
Status read_build_order(std::span<const uint8_t> bytes, std::span<const uint32_t> order,
                        std::vector<uint32_t>* build_order);
/// Clears a build order that equals the interior id order (the canonical form).
void normalize_build_order(Hierarchy* h);
/// META, MATL, TEXS, PART, JOUR of a complete file into *a (META and MATL are required).
Status read_common_sections(const Container& c, const DecodeOptions& o, uint32_t material_count, Asset* a);

/// Components of attribute `bit` (3, 2, 2, 4, 4, 4), and the bit order used everywhere.
inline constexpr uint32_t kAttributeBits[6] = {kAttrNormal, kAttrUV0, kAttrUV1, kAttrColor, kAttrJoints, kAttrWeights};
inline constexpr uint32_t kAttributeComponents[6] = {3, 2, 2, 4, 4, 4};
inline constexpr const char* kAttributeNames[6] = {"normals", "uv0", "uv1", "colors", "joints", "weights"};

// ---- flat layout (flat_encoder.cpp, flat_decoder.cpp) ---------------------------------

Status encode_flat(const Asset& asset, std::vector<uint8_t>* out);
Status decode_flat(const uint8_t* data, size_t size, const DecodeOptions& options, Asset* asset);

// ---- validation over spans (validate.cpp) ----------------------------------------------

/// The arrays of an asset as spans, so that an Asset, a decoded stream and a View share
/// one validator. Wedge attribute spans cover all wedges (mesh wedges, then interior).
struct Core {
  uint32_t leaf_count = 0, node_count = 0, mesh_wedge_count = 0, wedge_count = 0;
  uint32_t face_count = 0, material_count = 0, attributes = 0;
  std::span<const uint32_t> children, parent, order, wedge_node, wedge_parent;
  std::span<const uint32_t> corners, face_material, face_death;
  std::span<const float> positions, error_bound, qslim_error, spheres, cones;
  std::span<const double> quadrics;
  // Wedge attributes; `split` is the wedge where the second span of each pair starts
  // (mesh wedges then interior wedges may live in two arrays, as in Asset).
  std::span<const float> attr_f[6][2];
  std::span<const uint16_t> joints[2];
};
/// Ids and topology: sizes, ranges, children/parent, acyclicity via the order list, the
/// wedge hierarchy, faces. Needs only the id arrays (positions etc. may be empty).
/// `parent` may be empty (then it is not compared).
Status validate_structure(const Core& core);
/// Values: sizes of the float arrays, finiteness, bounds, monotone error.
Status validate_values(const Core& core);
Status validate_utf8(const std::string& text, const char* what);
Status validate_partitions(const std::vector<Partition>& partitions, uint32_t face_count, uint32_t node_count);
/// An optional build order (Hierarchy::build_order): empty, or every interior node of
/// [leaf_count, node_count) once with both children (validated `children`) before it.
Status validate_build_order(uint32_t leaf_count, uint32_t node_count, std::span<const uint32_t> children,
                            std::span<const uint32_t> build_order);
Status validate_materials(const std::vector<Material>& materials);
Core core_of(const Asset& asset);
/// Parents from children (kNone for roots); children must already be validated.
std::vector<uint32_t> parents_from_children(uint32_t node_count, std::span<const uint32_t> children);

// ---- quantization (quantize.cpp) ----------------------------------------------------

/// A uniform grid on a box: value = float(double(min) + double(q) * double(step)).
struct Grid {
  float min = 0, step = 0;
  uint32_t max_q = 0;  ///< 2^bits - 1
  uint32_t quantize(float v) const;
  float dequantize(uint32_t q) const { return float(double(min) + double(q) * double(step)); }
};
Grid make_grid(float lo, float hi, uint32_t bits);
/// Values of one grid axis: count values at data[0], data[stride], ...
struct StridedValues {
  const float* data = nullptr;
  size_t count = 0, stride = 1;
};
/// make_grid(lo, hi, bits), unless every value already lies exactly on a grid with min
/// `lo` and a step within a few ulps of make_grid's (the values of a decoded quantized
/// file, whose box top moved by the rounding of dequantize): then that grid, so that
/// re-quantizing decoded values gives them back bit for bit (quantize ∘ dequantize ∘
/// quantize = quantize). Costs one comparison per candidate step on values not on a grid.
Grid fit_grid(float lo, float hi, uint32_t bits, std::span<const StridedValues> values);

/// Rounds |v| up to `mantissa_bits` mantissa bits, returns the shortened bit pattern
/// (sign kept). decode_scalar(encode_scalar(v)) has the same sign and |.| >= |v|.
/// Fails (returns false) if the rounded value would not be finite.
bool encode_scalar(float v, uint32_t mantissa_bits, uint32_t* code);
/// Returns false if the code decodes to a non-finite value or has bits above the pattern.
/// Inline: the packed decoder calls it three times per node.
inline bool decode_scalar(uint32_t code, uint32_t mantissa_bits, float* v) {
  const uint32_t shift = 23 - mantissa_bits;
  const uint64_t mag = uint64_t(code >> 1) << shift;
  if (mag >= 0x7F800000u) return false;
  *v = std::bit_cast<float>(uint32_t(mag) | (code & 1u) << 31);
  return true;
}

/// Octahedral map of a unit vector to two `bits`-bit codes, and back (normalized).
void oct_encode(const float n[3], uint32_t bits, uint32_t* u, uint32_t* v);
void oct_decode(uint32_t u, uint32_t v, uint32_t bits, float n[3]);
/// Cone cosine as a 16-bit code of sin(θ/2), rounded so the cone only widens; the code
/// kConeCodeMax decodes to exactly -1 (no culling), 0 to exactly 1.
inline constexpr uint32_t kConeCodeMax = 65535;
uint32_t encode_cone_cos(double c);
float decode_cone_cos(uint32_t q);
/// The widened cosine that covers the original cone around the decoded axis.
double widen_cone(const float axis[3], float cos_half, const float decoded_axis[3]);
/// The code c with decode_cone_cos(c) == cos_half exactly, if there is one (a cone read
/// from a quantized file), else kConeCodeMax + 1.
uint32_t exact_cone_cos_code(float cos_half);

}  // namespace semisimp::format::detail

// The .lodh container: a 64-byte header, a section table, and aligned sections.
//
// Parsing checks every byte it does not checksum: the magic, then the version (at a fixed
// offset for every major version, so a newer major is reported as such even if its header
// differs), then the header CRC over bytes [0, 60), every header field, the table CRC, and
// every table entry: sections sorted by offset, 8-aligned, inside the file, not
// overlapping, separated only by zero padding shorter than 64 bytes, the last one ending
// exactly at the declared file size, each type at most once. So a single changed byte in
// the header or table is always refused, and no byte of a file is left unchecked (section
// bytes carry their own CRC, verified by verify_section).
#include <algorithm>

#include "internal.h"

namespace semisimp::format::detail {
namespace {

uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

template <class T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

void write_container(uint32_t file_flags, const std::vector<SectionOut>& sections, uint32_t alignment,
                     std::vector<uint8_t>* out, uint16_t minor) {
  const uint64_t table_end = kHeaderSize + uint64_t(kTableEntrySize) * sections.size();
  std::vector<uint64_t> offsets(sections.size());
  uint64_t end = table_end;
  for (size_t i = 0; i < sections.size(); ++i) {
    offsets[i] = align_up(end, alignment);
    end = offsets[i] + sections[i].bytes.size();
  }
  out->assign(size_t(end), 0);
  uint8_t* f = out->data();
  ByteWriter table;
  for (size_t i = 0; i < sections.size(); ++i) {
    const SectionOut& s = sections[i];
    if (!s.bytes.empty()) std::memcpy(f + offsets[i], s.bytes.data(), s.bytes.size());
    table.u32(s.type);
    table.u32(s.flags);
    table.u64(offsets[i]);
    table.u64(s.bytes.size());
    table.u32(crc32c(s.bytes.data(), s.bytes.size()));
    table.u32(0);
  }
  if (!table.bytes.empty()) std::memcpy(f + kHeaderSize, table.bytes.data(), table.bytes.size());
  ByteWriter h;
  h.raw(kMagic, 8);
  h.u16((file_flags & kFileCompact) ? 3 : (file_flags & kFileStreamIds) ? 2 : 1);
  h.u16(minor);
  h.u32(kHeaderSize);
  h.u32(file_flags);
  h.u32(uint32_t(sections.size()));
  h.u64(kHeaderSize);
  h.u64(end);
  h.u32(crc32c(table.bytes.data(), table.bytes.size()));
  h.bytes.resize(60, 0);
  h.u32(crc32c(h.bytes.data(), 60));
  std::memcpy(f, h.bytes.data(), kHeaderSize);
}

Status parse_container(const uint8_t* data, size_t size, bool allow_prefix, Container* out) {
  *out = Container();
  if (size < 8) {
    if (size == 0) return make_error(StatusCode::kTruncated, "header: the file is empty");
    if (std::memcmp(data, kMagic, size) == 0)
      return make_error(StatusCode::kTruncated, "header: file of %zu bytes ends inside the 8-byte magic", size);
    return make_error(StatusCode::kNotLodh, "header: not a .lodh file (%zu bytes, no magic)", size);
  }
  if (std::memcmp(data, kMagic, 8) != 0)
    return make_error(StatusCode::kNotLodh, "header: bytes 0-7 are not the .lodh magic 89 4C 4F 44 48 0D 0A 1A");
  if (size < 12) return make_error(StatusCode::kTruncated, "header: file of %zu bytes ends before the version", size);
  const uint16_t major = load<uint16_t>(data + 8), minor = load<uint16_t>(data + 10);
  if (major < kOldestReadableMajor || major > kVersionMajor)
    return make_error(StatusCode::kUnsupportedVersion,
                      "header: file is .lodh version %u.%u; this reader (%u.%u) reads major versions %u to %u only%s", major,
                      minor, kVersionMajor, kVersionMinor, kOldestReadableMajor, kVersionMajor,
                      major > kVersionMajor ? " (a newer semisimp is needed)" : "");
  if (size < kHeaderSize)
    return make_error(StatusCode::kTruncated, "header: file of %zu bytes ends inside the %u-byte header", size,
                      kHeaderSize);
  const uint32_t header_crc = load<uint32_t>(data + 60), actual_header_crc = crc32c(data, 60);
  if (header_crc != actual_header_crc)
    return make_error(StatusCode::kChecksumMismatch, "header: checksum at byte 60 is %08X, bytes 0-59 give %08X",
                      header_crc, actual_header_crc);
  const uint32_t header_size = load<uint32_t>(data + 12), flags = load<uint32_t>(data + 16);
  const uint32_t count = load<uint32_t>(data + 20);
  const uint64_t table_offset = load<uint64_t>(data + 24), file_size = load<uint64_t>(data + 32);
  const uint32_t table_crc = load<uint32_t>(data + 40);
  if (header_size != kHeaderSize)
    return make_error(StatusCode::kMalformed, "header: header size (byte 12) is %u, expected %u", header_size, kHeaderSize);
  const uint32_t known_flags =
      kFileFlat | kFileQuantized | (major >= 2 ? kFileStreamIds : 0) | (major >= 3 ? kFileCompact : 0);
  if (flags & ~known_flags)
    return make_error(StatusCode::kMalformed, "header: unknown file flags %08X (byte 16) for version %u", flags, major);
  if ((flags & kFileFlat) && (flags & kFileStreamIds))
    return make_error(StatusCode::kMalformed, "header: file flags (byte 16) say flat and streaming ids; flat files store ids");
  if ((flags & kFileCompact) && (flags & (kFileStreamIds | kFileQuantized)) != (kFileStreamIds | kFileQuantized))
    return make_error(StatusCode::kMalformed, "header: file flags (byte 16) say compact without quantized and streaming ids");
  if ((flags & kFileFlat) && (flags & kFileQuantized))
    return make_error(StatusCode::kMalformed, "header: file flags (byte 16) say flat and quantized; flat files are exact");
  if (count > kMaxSections)
    return make_error(StatusCode::kMalformed, "header: %u sections (byte 20), at most %u allowed", count, kMaxSections);
  if (table_offset != kHeaderSize)
    return make_error(StatusCode::kMalformed, "header: section table offset (byte 24) is %llu, expected %u",
                      (unsigned long long)table_offset, kHeaderSize);
  for (size_t i = 44; i < 60; ++i)
    if (data[i] != 0) return make_error(StatusCode::kMalformed, "header: reserved byte %zu is %u, expected 0", i, data[i]);
  if (size > file_size)
    return make_error(StatusCode::kMalformed, "file has %llu trailing bytes after the declared end at byte %llu",
                      (unsigned long long)(size - file_size), (unsigned long long)file_size);
  if (size < file_size && !allow_prefix)
    return make_error(StatusCode::kTruncated, "file truncated: %zu of the declared %llu bytes", size,
                      (unsigned long long)file_size);
  const uint64_t table_end = kHeaderSize + uint64_t(kTableEntrySize) * count;
  if (file_size < table_end)
    return make_error(StatusCode::kMalformed, "header: declared file size %llu is smaller than header + table (%llu)",
                      (unsigned long long)file_size, (unsigned long long)table_end);
  if (size < table_end)
    return make_error(StatusCode::kTruncated, "section table: file of %zu bytes ends inside the table (ends at %llu)",
                      size, (unsigned long long)table_end);
  const uint32_t actual_table_crc = crc32c(data + kHeaderSize, size_t(table_end - kHeaderSize));
  if (table_crc != actual_table_crc)
    return make_error(StatusCode::kChecksumMismatch, "section table: checksum (header byte 40) is %08X, the table gives %08X",
                      table_crc, actual_table_crc);

  out->major = major;
  out->minor = minor;
  out->file_flags = flags;
  out->file_size = file_size;
  out->table_end = table_end;
  out->sections.reserve(count);
  uint64_t prev_end = table_end;
  for (uint32_t i = 0; i < count; ++i) {
    const uint8_t* e = data + kHeaderSize + uint64_t(kTableEntrySize) * i;
    SectionRef s;
    s.type = load<uint32_t>(e);
    s.flags = load<uint32_t>(e + 4);
    s.offset = load<uint64_t>(e + 8);
    s.size = load<uint64_t>(e + 16);
    s.crc = load<uint32_t>(e + 24);
    const uint32_t reserved = load<uint32_t>(e + 28);
    const std::string name = type_name(s.type);
    if (reserved != 0)
      return make_error(StatusCode::kMalformed, "section table entry %u (%s): reserved field is %u, expected 0", i,
                        name.c_str(), reserved);
    if (s.offset % kPackedAlignment != 0)
      return make_error(StatusCode::kMalformed, "section table entry %u (%s): offset %llu is not a multiple of %u", i,
                        name.c_str(), (unsigned long long)s.offset, kPackedAlignment);
    if (s.offset < prev_end)
      return make_error(StatusCode::kMalformed,
                        "section table entry %u (%s): offset %llu overlaps what precedes it (ends at %llu); sections "
                        "must be in file order",
                        i, name.c_str(), (unsigned long long)s.offset, (unsigned long long)prev_end);
    if (s.offset - prev_end >= kFlatAlignment)
      return make_error(StatusCode::kMalformed,
                        "section table entry %u (%s): gap of %llu bytes before offset %llu, padding is below %u bytes", i,
                        name.c_str(), (unsigned long long)(s.offset - prev_end), (unsigned long long)s.offset,
                        kFlatAlignment);
    if (s.offset > file_size || s.size > file_size - s.offset)
      return make_error(StatusCode::kMalformed,
                        "section table entry %u (%s): bytes %llu..%llu+%llu extend past the file end at %llu", i,
                        name.c_str(), (unsigned long long)s.offset, (unsigned long long)s.offset,
                        (unsigned long long)s.size, (unsigned long long)file_size);
    for (const SectionRef& other : out->sections)
      if (other.type == s.type)
        return make_error(StatusCode::kMalformed, "section table entry %u: section %s appears twice", i, name.c_str());
    for (uint64_t b = prev_end; b < s.offset && b < size; ++b)
      if (data[b] != 0)
        return make_error(StatusCode::kMalformed, "padding byte %llu before section %s is %u, expected 0",
                          (unsigned long long)b, name.c_str(), data[b]);
    s.data = data + s.offset;
    s.available = s.offset >= size ? 0 : std::min<uint64_t>(s.size, size - s.offset);
    prev_end = s.offset + s.size;
    out->sections.push_back(s);
  }
  if (prev_end != file_size)
    return make_error(StatusCode::kMalformed, "the last section ends at byte %llu but the declared file size is %llu",
                      (unsigned long long)prev_end, (unsigned long long)file_size);
  return Status::Ok();
}

Status verify_section(const SectionRef& s) {
  uint32_t actual = crc32c(s.data, size_t(s.size));
  if (actual != s.crc)
    return make_error(StatusCode::kChecksumMismatch, "section %s at byte %llu: checksum is %08X, its %llu bytes give %08X",
                      type_name(s.type).c_str(), (unsigned long long)s.offset, s.crc, (unsigned long long)s.size, actual);
  return Status::Ok();
}

Status section_payload(const SectionRef& s, uint64_t max_raw, std::vector<uint8_t>* scratch,
                       std::span<const uint8_t>* payload) {
  if (!(s.flags & kSectionCompressed)) {
    *payload = std::span<const uint8_t>(s.data, size_t(s.size));
    return Status::Ok();
  }
  const std::string name = type_name(s.type);
  if (s.size < 8)
    return make_error(StatusCode::kMalformed, "section %s at byte %llu: compressed but only %llu bytes (no size)",
                      name.c_str(), (unsigned long long)s.offset, (unsigned long long)s.size);
  uint64_t raw_size = load<uint64_t>(s.data);
  if (raw_size > max_raw)
    return make_error(StatusCode::kLimitExceeded, "section %s at byte %llu: decompresses to %llu bytes, the limit is %llu",
                      name.c_str(), (unsigned long long)s.offset, (unsigned long long)raw_size,
                      (unsigned long long)max_raw);
  if (raw_size > (s.size - 8) * kMaxZstdRatio + 1024)
    return make_error(StatusCode::kMalformed,
                      "section %s at byte %llu: claims %llu bytes from a %llu-byte frame, more than zstd can expand",
                      name.c_str(), (unsigned long long)s.offset, (unsigned long long)raw_size,
                      (unsigned long long)(s.size - 8));
  Status st = zstd_decompress(std::span<const uint8_t>(s.data + 8, size_t(s.size - 8)), raw_size, scratch);
  if (!st.ok()) return with_context(st, "section " + name);
  *payload = std::span<const uint8_t>(scratch->data(), scratch->size());
  return Status::Ok();
}

Status make_section(uint32_t type, std::span<const uint8_t> raw, bool compress, int level, SectionOut* out) {
  out->type = type;
  out->flags = compress ? kSectionCompressed : 0;
  out->bytes.clear();
  if (!compress) {
    out->bytes.assign(raw.begin(), raw.end());
    return Status::Ok();
  }
  ByteWriter w;
  w.u64(raw.size());
  out->bytes = std::move(w.bytes);
  return zstd_compress(raw, level, &out->bytes);
}

}  // namespace semisimp::format::detail

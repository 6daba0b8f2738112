// Spec-side container reader/writer for tests (see lodh_file.h).
#include "lodh_file.h"

#include <cstring>
#include <fstream>
#include <stdexcept>
#include <zstd.h>

#include "semisimp/format.h"

namespace semisimp::format::test {
namespace {

template <class T>
T load(const std::vector<uint8_t>& b, size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}
template <class T>
void store(std::vector<uint8_t>& b, size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

}  // namespace

uint32_t fourcc(const char* s) {
  return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
         uint32_t(uint8_t(s[3])) << 24;
}

void put_u32(std::vector<uint8_t>& b, size_t at, uint32_t v) { store(b, at, v); }
uint32_t get_u32(const std::vector<uint8_t>& b, size_t at) { return load<uint32_t>(b, at); }

size_t table_end(const std::vector<uint8_t>& file) { return 64 + 32 * size_t(load<uint32_t>(file, 20)); }

RawFile split_file(const std::vector<uint8_t>& f) {
  RawFile r;
  r.major = load<uint16_t>(f, 8);
  r.minor = load<uint16_t>(f, 10);
  r.flags = load<uint32_t>(f, 16);
  const uint32_t count = load<uint32_t>(f, 20);
  for (uint32_t i = 0; i < count; ++i) {
    const size_t e = 64 + 32 * size_t(i);
    RawSection s;
    s.type = load<uint32_t>(f, e);
    s.flags = load<uint32_t>(f, e + 4);
    const uint64_t off = load<uint64_t>(f, e + 8), size = load<uint64_t>(f, e + 16);
    s.bytes.assign(f.begin() + long(off), f.begin() + long(off + size));
    r.sections.push_back(std::move(s));
  }
  return r;
}

std::vector<uint8_t> join_file(const RawFile& r) {
  const uint64_t align = (r.flags & 1) ? 64 : 8;
  const size_t n = r.sections.size();
  std::vector<uint64_t> offsets(n);
  uint64_t end = 64 + 32 * n;
  for (size_t i = 0; i < n; ++i) {
    offsets[i] = (end + align - 1) / align * align;
    end = offsets[i] + r.sections[i].bytes.size();
  }
  std::vector<uint8_t> f(end, 0);
  for (size_t i = 0; i < n; ++i) {
    const RawSection& s = r.sections[i];
    const size_t e = 64 + 32 * i;
    store<uint32_t>(f, e, s.type);
    store<uint32_t>(f, e + 4, s.flags);
    store<uint64_t>(f, e + 8, offsets[i]);
    store<uint64_t>(f, e + 16, s.bytes.size());
    store<uint32_t>(f, e + 24, crc32c(s.bytes.data(), s.bytes.size()));
    if (!s.bytes.empty()) std::memcpy(f.data() + offsets[i], s.bytes.data(), s.bytes.size());
  }
  static const uint8_t magic[8] = {0x89, 'L', 'O', 'D', 'H', 0x0D, 0x0A, 0x1A};
  std::memcpy(f.data(), magic, 8);
  store<uint16_t>(f, 8, r.major);
  store<uint16_t>(f, 10, r.minor);
  store<uint32_t>(f, 12, 64);
  store<uint32_t>(f, 16, r.flags);
  store<uint32_t>(f, 20, uint32_t(n));
  store<uint64_t>(f, 24, 64);
  store<uint64_t>(f, 32, end);
  store<uint32_t>(f, 40, crc32c(f.data() + 64, 32 * n));
  reseal_header(f);
  return f;
}

void reseal_header(std::vector<uint8_t>& f) { store<uint32_t>(f, 60, crc32c(f.data(), 60)); }

RawSection* find_section(RawFile& r, const char* type) {
  for (RawSection& s : r.sections)
    if (s.type == fourcc(type)) return &s;
  return nullptr;
}

std::vector<uint8_t> payload(const RawSection& s) {
  if (!(s.flags & 1)) return s.bytes;
  const uint64_t raw = load<uint64_t>(s.bytes, 0);
  std::vector<uint8_t> out(raw);
  const size_t n = ZSTD_decompress(out.data(), out.size(), s.bytes.data() + 8, s.bytes.size() - 8);
  if (ZSTD_isError(n) || n != raw) throw std::runtime_error("test payload: bad zstd frame");
  return out;
}

void set_payload(RawSection& s, const std::vector<uint8_t>& raw) {
  if (!(s.flags & 1)) {
    s.bytes = raw;
    return;
  }
  s.bytes.assign(8, 0);
  store<uint64_t>(s.bytes, 0, raw.size());
  std::vector<uint8_t> frame(ZSTD_compressBound(raw.size()));
  const size_t n = ZSTD_compress(frame.data(), frame.size(), raw.data(), raw.size(), 3);
  s.bytes.insert(s.bytes.end(), frame.begin(), frame.begin() + long(n));
}

void put_varint(std::vector<uint8_t>& b, uint64_t v) {
  while (v >= 0x80) {
    b.push_back(uint8_t(v) | 0x80);
    v >>= 7;
  }
  b.push_back(uint8_t(v));
}
void put_svarint(std::vector<uint8_t>& b, int64_t v) { put_varint(b, (uint64_t(v) << 1) ^ uint64_t(v >> 63)); }
uint64_t get_varint(const std::vector<uint8_t>& b, size_t* at) {
  uint64_t v = 0;
  for (int shift = 0;; shift += 7) {
    const uint8_t x = b.at((*at)++);
    v |= uint64_t(x & 0x7f) << shift;
    if (!(x & 0x80)) return v;
  }
}
int64_t get_svarint(const std::vector<uint8_t>& b, size_t* at) {
  const uint64_t u = get_varint(b, at);
  return int64_t(u >> 1) ^ -int64_t(u & 1);
}

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace semisimp::format::test

// Test-side reading and writing of the .lodh container, written from docs/format.md and
// not from the library's code, so the tests that rebuild files with it (bad versions,
// unknown sections, crafted counts) also check that the implementation follows the spec.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace semisimp::format::test {

struct RawSection {
  uint32_t type = 0, flags = 0;
  std::vector<uint8_t> bytes;  // as stored
};

struct RawFile {
  uint16_t major = 1, minor = 0;
  uint32_t flags = 0;
  std::vector<RawSection> sections;
};

uint32_t fourcc(const char* s);
RawFile split_file(const std::vector<uint8_t>& file);
/// Lays the file out as the spec says (sections 64-aligned when `flat`, else 8-aligned).
std::vector<uint8_t> join_file(const RawFile& file);
RawSection* find_section(RawFile& file, const char* type);
/// End of the section table (header + 32 bytes per section).
size_t table_end(const std::vector<uint8_t>& file);
/// Recomputes the header CRC after editing header bytes in place.
void reseal_header(std::vector<uint8_t>& file);

/// Payload of a section (decompressed when its compressed flag is set) and back.
std::vector<uint8_t> payload(const RawSection& s);
void set_payload(RawSection& s, const std::vector<uint8_t>& raw);

void put_u32(std::vector<uint8_t>& b, size_t at, uint32_t v);
uint32_t get_u32(const std::vector<uint8_t>& b, size_t at);
void put_varint(std::vector<uint8_t>& b, uint64_t v);
void put_svarint(std::vector<uint8_t>& b, int64_t v);
uint64_t get_varint(const std::vector<uint8_t>& b, size_t* at);
int64_t get_svarint(const std::vector<uint8_t>& b, size_t* at);

std::vector<uint8_t> read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes);

}  // namespace semisimp::format::test

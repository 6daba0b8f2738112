// mesh_builder.h — internal to the authoring library: the one place where importers turn
// what a file lists (positions, polygons of corners with optional attributes, materials)
// into a semisimp::Mesh, plus the small text and binary reading helpers the importers
// share. Nothing here is part of the public API.
//
// Every importer follows the same shape: read the whole file into memory, parse it with
// bounds-checked cursors, hand positions and polygons to a MeshBuilder, and let
// MeshBuilder::finish() weld, deduplicate wedges, drop degenerate and duplicate faces and
// fill the ImportReport. Errors go through MeshBuilder::fail() so that every message has
// the form "FILE: problem (line N)" or "FILE: problem (face N)".
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "semisimp/authoring.h"

namespace semisimp::detail {

/// Where an element came from, for error messages: {"line", 12} prints "(line 12)".
struct Where {
  const char* kind = nullptr;  ///< nullptr: no location is printed
  uint64_t index = 0;
};

/// Corner attribute values. Absent attributes keep these defaults (colour white), so a
/// corner that lacks an attribute merges with one that carries the default value.
struct CornerValues {
  float normal[3] = {0, 0, 0};
  float uv0[2] = {0, 0};
  float uv1[2] = {0, 0};
  float color[4] = {1, 1, 1, 1};
  float weights[4] = {0, 0, 0, 0};
  uint16_t joints[4] = {0, 0, 0, 0};
};

/// One corner of a polygon as the file gives it.
struct Corner {
  VertexId vertex;          ///< from MeshBuilder::add_position
  uint32_t attributes = 0;  ///< Attribute bits whose values below are meaningful
  CornerValues values;
};

/// Open-addressing hash index over items stored elsewhere: the table keeps (hash, item)
/// pairs and the caller's predicate compares items. No allocation per insertion.
class FlatIndex {
 public:
  void reserve(size_t items);
  /// Returns the item for which `equal(item)` holds under `hash`, or inserts and returns
  /// `new_item` when there is none.
  template <class Equal>
  uint32_t find_or_insert(uint32_t hash, uint32_t new_item, Equal&& equal) {
    if ((size_ + 1) * 2 > slots_.size()) grow();
    size_t mask = slots_.size() - 1;
    for (size_t i = hash & mask;; i = (i + 1) & mask) {
      Slot& s = slots_[i];
      if (s.item == ~0u) {
        s = {hash, new_item};
        ++size_;
        return new_item;
      }
      if (s.hash == hash && equal(s.item)) return s.item;
    }
  }

 private:
  struct Slot {
    uint32_t hash = 0, item = ~0u;
  };
  void grow();
  std::vector<Slot> slots_;
  size_t size_ = 0;
};

/// 32-bit hash of `n` 32-bit words (murmur3-style mixing; deterministic across runs).
uint32_t hash_words(const uint32_t* words, size_t n);

class MeshBuilder {
 public:
  MeshBuilder(std::string file, const ImportOptions& options);

  const std::string& file() const { return file_; }

  /// Throws Error{code, "FILE: problem (kind index)"}.
  [[noreturn]] void fail(ErrorCode code, const std::string& problem, Where where = {}) const;
  void warn(const std::string& line);
  /// Reports progress in [0,1] (throttled); throws Error{kAborted} when the callback says so.
  void progress(float fraction);

  void reserve(size_t positions, size_t faces);
  /// Welds a position with every earlier bit-equal one (-0.0 counts as 0.0) and returns its
  /// vertex. Non-finite coordinates throw Error{kInvalidData} naming `where`.
  VertexId add_position(float x, float y, float z, Where where);
  uint32_t position_count() const { return uint32_t(positions_.size() / 3); }

  MaterialId add_material(Material material);
  uint32_t material_count() const { return uint32_t(materials_.size()); }

  /// Adds a polygon (fan-triangulated from its first corner when it has more than three).
  /// Fewer than three corners is Error{kMalformed}; non-finite attribute values are
  /// Error{kInvalidData}. Degenerate and duplicate triangles are counted and (by the
  /// options) dropped.
  void add_polygon(const Corner* corners, uint32_t count, MaterialId material, Where where);

  /// Produces the mesh: unreferenced vertices are removed (order kept), attribute arrays
  /// are written for every attribute any kept corner carried. Throws Error{kInvalidData,
  /// "FILE: no triangles"} when no face is left.
  Mesh finish(ImportReport* report);

 private:
  struct WedgeRecord {
    VertexId vertex;
    uint32_t material;
    CornerValues values;
  };
  uint32_t wedge_for(const Corner& corner, MaterialId material, Where where);

  std::string file_;
  ImportOptions options_;
  float last_progress_ = -1.0f;

  std::vector<float> positions_;
  FlatIndex position_index_;
  std::vector<uint32_t> vertex_last_wedge_;  // per vertex: its most recent wedge, or ~0u
  std::vector<WedgeRecord> wedges_;
  FlatIndex wedge_index_;
  uint32_t wedge_attributes_ = 0;
  std::vector<WedgeId> corners_;
  std::vector<MaterialId> face_material_;
  std::vector<uint32_t> face_keys_;  // 3 sorted vertex ids per face, for duplicate search
  FlatIndex face_index_;
  std::vector<Material> materials_;
  std::vector<uint32_t> polygon_wedges_;  // scratch: wedge of each corner of one polygon

  uint32_t input_vertices_ = 0, input_faces_ = 0, triangulated_ = 0;
  uint32_t degenerate_found_ = 0, degenerate_dropped_ = 0;
  uint32_t duplicate_found_ = 0, duplicate_dropped_ = 0;
  std::vector<std::string> warnings_;
};

// ---------------------------------------------------------------------------------------
// The per-format readers (import_*.cpp). Each parses `bytes` (the whole file) into the
// builder; builder.file() is the path, used for messages and sibling files.
// ---------------------------------------------------------------------------------------
void read_obj(const std::vector<uint8_t>& bytes, MeshBuilder& builder);
void read_ply(const std::vector<uint8_t>& bytes, MeshBuilder& builder);
void read_off(const std::vector<uint8_t>& bytes, MeshBuilder& builder);
void read_stl(const std::vector<uint8_t>& bytes, MeshBuilder& builder);
void read_gltf(const std::vector<uint8_t>& bytes, bool binary, MeshBuilder& builder);

// ---------------------------------------------------------------------------------------
// Text helpers
// ---------------------------------------------------------------------------------------

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// Parses a whole token as a float (a leading '+' is accepted). Values beyond the float
/// range become ±inf or 0 like strtof, so the finiteness checks report them. Returns
/// false when the token is not a number.
bool parse_float(std::string_view token, float& out);
/// Parses a whole token as a decimal integer with optional sign. False on garbage or
/// overflow of int64.
bool parse_int(std::string_view token, int64_t& out);

/// Whitespace-separated tokens of a text buffer with line numbers; `comment` (0 for none)
/// starts a comment that runs to the end of the line.
class TextCursor {
 public:
  TextCursor(const char* begin, const char* end, char comment = 0)
      : p_(begin), end_(end), comment_(comment) {}
  /// Next token, crossing line breaks; empty at the end of the buffer.
  std::string_view token();
  /// Next token on the current line; empty at its end (the line break is not consumed).
  std::string_view token_in_line();
  /// Skips the rest of the current line including its line break.
  void skip_line();
  /// The rest of the current line without leading/trailing blanks; consumes the break.
  std::string_view rest_of_line();
  /// Line number (1-based) of the last token returned.
  uint64_t line() const { return token_line_; }
  const char* position() const { return p_; }
  bool at_end() const { return p_ >= end_; }

 private:
  void skip_blanks_and_comments(bool cross_lines);
  const char* p_;
  const char* end_;
  char comment_;
  uint64_t line_ = 1, token_line_ = 1;
};

// ---------------------------------------------------------------------------------------
// Binary helpers
// ---------------------------------------------------------------------------------------

/// Reads an unaligned little- or big-endian value. The caller has checked the bounds.
template <class T>
inline T load_le(const uint8_t* p) {
  uint8_t b[sizeof(T)];
  for (size_t i = 0; i < sizeof(T); ++i) b[i] = p[i];
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}
template <class T>
inline T load_be(const uint8_t* p) {
  uint8_t b[sizeof(T)];
  for (size_t i = 0; i < sizeof(T); ++i) b[i] = p[sizeof(T) - 1 - i];
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "load_le/load_be assume a little-endian host");

/// Lower-cased copy of an ASCII string.
std::string lower_ascii(std::string_view s);
/// Directory part of a path including the trailing '/', or "" when there is none.
std::string directory_of(const std::string& path);

}  // namespace semisimp::detail

// Machinery shared by the exporters (export.cpp implements it): output paths, where a
// material's texture comes from and how the output refers to it, and writing a set of
// files so that a failure leaves none of them behind.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "semisimp/authoring.h"

namespace semisimp::export_detail {

// ---- the per-format writers (export_obj.cpp, export_ply.cpp, export_gltf.cpp) ----
void export_obj(const Mesh& mesh, const std::string& path, const ExportOptions& options);
void export_ply(const Mesh& mesh, const std::string& path, const ExportOptions& options);
void export_gltf(const Mesh& mesh, const std::string& path, const ExportOptions& options);

// ---- paths ----
std::string lower_extension(const std::string& path);  ///< ".obj", "" when none
std::string file_stem(const std::string& path);        ///< "a/b/cow.obj" -> "cow"
std::string sibling_path(const std::string& path, const std::string& name);  ///< same directory
/// Percent-encodes a relative path for a glTF URI (RFC 3986 unreserved characters and '/'
/// stay as they are).
std::string uri_encode(const std::string& relative_path);

// ---- textures ----
/// Where the texture of one material comes from and how an output file refers to it.
struct TextureSource {
  enum class Kind { kNone, kFile, kData } kind = Kind::kNone;
  std::string file;            ///< kFile: absolute path of the image on disk
  std::string relative;        ///< kFile: path from the output's directory ("" if impossible)
  const std::vector<uint8_t>* data = nullptr;  ///< kData: the embedded bytes
  std::string mime;            ///< "image/png", "image/jpeg" or "" when unknown
  bool verbatim = false;       ///< kFile: a URL, written as given and never read
};
/// Resolves material `m` of `mesh` for an output written to `output_path`: texture_data
/// wins over texture_uri; a relative texture_uri is relative to Mesh::source_path's
/// directory (the working directory when source_path is empty).
TextureSource resolve_texture(const Mesh& mesh, uint32_t m, const std::string& output_path);
/// "image/png" or "image/jpeg" from the first bytes, "" when neither.
std::string sniff_image_mime(const std::vector<uint8_t>& bytes);
/// "png"/"jpg" for a MIME type (or sniffed from the bytes), "bin" when unknown.
std::string image_extension(const std::string& mime, const std::vector<uint8_t>& bytes);
/// Name of the image file an exporter writes for an embedded texture: NAME_texM.EXT.
std::string embedded_texture_name(const std::string& output_path, uint32_t material,
                                  const std::string& extension);

// ---- writing ----
struct OutputFile {
  std::string path;
  std::vector<uint8_t> bytes;
};
/// Writes every file with write_file_atomic, in order (put the main output last so it
/// appears only when its sidecars exist). If one write fails, the files this call already
/// wrote are removed again and the Error is rethrown.
void write_outputs(const std::vector<OutputFile>& files);

/// Checks the mesh before any exporter touches its arrays: throws Error{kInvalidData}
/// naming `path` when the structure is broken (sizes, ids, non-finite values) or there
/// are no faces.
void check_exportable(const Mesh& mesh, const std::string& path);

}  // namespace semisimp::export_detail

// import_mesh: picks the reader by the lower-cased file extension, reads the whole file
// into memory (every reader parses from a buffer with bounds-checked cursors) and lets the
// shared MeshBuilder produce the Mesh and the ImportReport. The extension is checked before
// the file is opened, so an unknown extension is kUnsupported even for a missing file.
#include "mesh_builder.h"

namespace semisimp {

Mesh import_mesh(const std::string& path, const ImportOptions& options, ImportReport* report) {
  size_t slash = path.find_last_of('/');
  size_t dot = path.find_last_of('.');
  std::string ext;
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ext = detail::lower_ascii(path.substr(dot));
  const char* expected = "(expected .obj, .ply, .off, .stl, .gltf or .glb)";
  if (ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".stl" && ext != ".gltf" && ext != ".glb") {
    if (ext.empty()) throw Error(ErrorCode::kUnsupported, path + ": no file extension " + expected);
    throw Error(ErrorCode::kUnsupported, path + ": unknown extension '" + ext + "' " + expected);
  }

  std::vector<uint8_t> bytes = read_file(path);
  detail::MeshBuilder builder(path, options);
  builder.progress(0.0f);
  if (ext == ".obj") detail::read_obj(bytes, builder);
  else if (ext == ".ply") detail::read_ply(bytes, builder);
  else if (ext == ".off") detail::read_off(bytes, builder);
  else if (ext == ".stl") detail::read_stl(bytes, builder);
  else detail::read_gltf(bytes, ext == ".glb", builder);
  return builder.finish(report);
}

}  // namespace semisimp

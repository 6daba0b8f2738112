// The public entry points of the format library: argument checks, layout dispatch, and
// the exception barrier (std::bad_alloc and any other exception become a Status, so no
// exception crosses into an engine).
#include "packed.h"

namespace semisimp::format {
namespace {

using detail::make_error;

template <class F>
Status guarded(const char* what, F&& f) {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    return make_error(StatusCode::kLimitExceeded, "%s: out of memory", what);
  } catch (const std::exception& e) {
    return make_error(StatusCode::kInvalidArgument, "%s: internal error: %s", what, e.what());
  }
}

Status check_options(const EncodeOptions& o) {
  if (o.layout != Layout::kPacked && o.layout != Layout::kFlat)
    return make_error(StatusCode::kInvalidArgument, "EncodeOptions::layout %u is not a Layout", unsigned(o.layout));
  Status bits = detail::check_quant_bits(o.position_bits, o.normal_bits, o.cone_bits, o.uv_bits, o.scalar_mantissa_bits);
  if (!bits.ok()) return Status(bits.code(), "EncodeOptions: " + bits.message());
  if (o.zstd_level < 1 || o.zstd_level > 19)
    return make_error(StatusCode::kInvalidArgument, "EncodeOptions::zstd_level %d outside [1, 19]", o.zstd_level);
  if (o.first_chunk_collapses < 1 || o.first_chunk_collapses > detail::kMaxChunkCollapses)
    return make_error(StatusCode::kInvalidArgument, "EncodeOptions::first_chunk_collapses %u outside [1, %u]",
                      o.first_chunk_collapses, detail::kMaxChunkCollapses);
  if (o.compact && (o.layout != Layout::kPacked || !o.quantize))
    return make_error(StatusCode::kInvalidArgument, "EncodeOptions::compact needs the packed layout with quantize on");
  return Status::Ok();
}

}  // namespace

Status encode(const Asset& asset, const EncodeOptions& options, std::vector<uint8_t>* out) {
  if (!out) return make_error(StatusCode::kInvalidArgument, "encode: out is null");
  return guarded("encode", [&]() -> Status {
    SEMISIMP_RETURN_IF_ERROR(check_options(options));
    Status valid = validate(asset);
    if (!valid.ok()) return Status(StatusCode::kInvalidArgument, "encode: invalid asset: " + valid.message());
    out->clear();
    if (options.renumber || options.compact) {
      // The packed writer relies on the ids being in streaming order (it stores none), the
      // file's numbering; its decoder gives back renumber_for_streaming's. A flat file
      // stores every id, so it gets the caller's numbering directly.
      Asset renumbered;
      Status r = options.layout == Layout::kFlat ? renumber_for_streaming(asset, &renumbered)
                                                 : detail::renumber_intro(asset, &renumbered, nullptr);
      if (!r.ok()) return Status(r.code(), "encode: " + r.message());
      if (options.layout == Layout::kFlat) return detail::encode_flat(renumbered, out);
      return detail::encode_packed(renumbered, options, out);
    }
    if (options.layout == Layout::kFlat) return detail::encode_flat(asset, out);
    return detail::encode_packed(asset, options, out);
  });
}

StatusOr<Asset> decode(const uint8_t* data, size_t size, const DecodeOptions& options) {
  Asset asset;
  Status s = guarded("decode", [&]() -> Status {
    detail::Container c;
    SEMISIMP_RETURN_IF_ERROR(detail::parse_container(data, size, false, &c));
    if (c.file_flags & detail::kFileFlat) return detail::decode_flat(data, size, options, &asset);
    return detail::decode_packed(data, size, options, &asset, nullptr);
  });
  if (!s.ok()) return s;
  return asset;
}

Status validate_file(const uint8_t* data, size_t size, const DecodeOptions& options) {
  return decode(data, size, options).status();
}

StatusOr<FileInfo> read_info(const uint8_t* data, size_t size) {
  FileInfo info;
  Status s = guarded("read_info", [&]() -> Status {
    detail::Container c;
    SEMISIMP_RETURN_IF_ERROR(detail::parse_container(data, size, true, &c));
    info.version_major = c.major;
    info.version_minor = c.minor;
    info.layout = (c.file_flags & detail::kFileFlat) ? Layout::kFlat : Layout::kPacked;
    info.quantized = (c.file_flags & detail::kFileQuantized) != 0;
    info.file_size = c.file_size;
    info.section_count = uint32_t(c.sections.size());
    info.header_bytes = c.table_end;
    return Status::Ok();
  });
  if (!s.ok()) return s;
  return info;
}

StatusOr<Prefix> decode_prefix(const uint8_t* data, size_t available, const DecodeOptions& options) {
  Prefix prefix;
  Status s = guarded("decode_prefix", [&]() -> Status {
    detail::Container c;
    SEMISIMP_RETURN_IF_ERROR(detail::parse_container(data, available, true, &c));
    if (c.file_flags & detail::kFileFlat) {
      if (available < c.file_size)
        return make_error(StatusCode::kTruncated, "flat file is not streamable: %zu of %llu bytes have arrived", available,
                          (unsigned long long)c.file_size);
      SEMISIMP_RETURN_IF_ERROR(detail::decode_flat(data, available, options, &prefix.asset));
      prefix.collapses_loaded = prefix.asset.hierarchy.interior_count();
      prefix.nodes_loaded = prefix.asset.hierarchy.node_count;
      prefix.faces_loaded = prefix.asset.mesh.face_count();
      prefix.complete = true;
      return Status::Ok();
    }
    return detail::decode_packed(data, available, options, &prefix.asset, &prefix);
  });
  if (!s.ok()) return s;
  return prefix;
}

}  // namespace semisimp::format

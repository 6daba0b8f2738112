// Edit scripts and the journal (docs/edit-script.md): the JSON form of a session's edits.
//
// A script is {"format": "semisimp-edit-script", "version": 1, "edits": [...]}. Each edit
// names its op, where it happens ("at", a LOD position or a face count), what it acts on
// (explicit "nodes", or a "select" of vertices, edges, a sphere, a box or a material,
// resolved against the cut at "at") and, for preservation and elimination, where it goes
// ("to"). The journal a session writes is a script of the same form in which every
// selection is resolved to node ids, every "at" to a position and every "to" to a face
// count, so replaying it on the same hierarchy and starting order repeats each edit exactly.
#include <cmath>

#include "edit_internal.h"

namespace semisimp {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "semisimp-edit-script";

struct ScriptError {
  std::string message;
};

[[noreturn]] void fail(const std::string& message) { throw ScriptError{message}; }

uint32_t as_u32(const json& v, const std::string& what) {
  if (!v.is_number_integer() && !v.is_number_unsigned()) fail(what + " must be a non-negative integer");
  if (v.is_number_integer() && v.get<int64_t>() < 0) fail(what + " must be a non-negative integer");
  uint64_t x = v.get<uint64_t>();
  if (x >= 0xffffffffull) fail(what + " is out of range");
  return uint32_t(x);
}

float as_float(const json& v, const std::string& what) {
  if (!v.is_number()) fail(what + " must be a number");
  double x = v.get<double>();
  if (!std::isfinite(x) || std::fabs(x) > 3.0e38) fail(what + " must be a finite number");
  return float(x);
}

const json& member(const json& e, const char* key) {
  auto it = e.find(key);
  if (it == e.end()) fail(std::string("missing \"") + key + "\"");
  return *it;
}

LodTarget as_target(const json& v, const std::string& what) {
  if (!v.is_object() || v.size() != 1) fail(what + " must be {\"position\": K} or {\"faces\": N}");
  if (v.contains("position")) return LodTarget::position(as_u32(v["position"], what + ".position"));
  if (v.contains("faces")) return LodTarget::faces(as_u32(v["faces"], what + ".faces"));
  fail(what + " must be {\"position\": K} or {\"faces\": N}");
}

std::vector<NodeId> as_nodes(const json& v, const std::string& what) {
  if (!v.is_array()) fail(what + " must be an array of node ids");
  std::vector<NodeId> out;
  out.reserve(v.size());
  for (size_t i = 0; i < v.size(); ++i) out.push_back(NodeId(as_u32(v[i], what + "[" + std::to_string(i) + "]")));
  return out;
}

SelectMode as_mode(const json& sel) {
  auto it = sel.find("mode");
  if (it == sel.end()) return SelectMode::kPatches;
  if (*it == "vertices") return SelectMode::kVertices;
  if (*it == "edges") return SelectMode::kEdges;
  if (*it == "patches") return SelectMode::kPatches;
  fail("select.mode must be \"vertices\", \"edges\" or \"patches\"");
}

// Resolves a selection against the session's cut at its current position.
std::vector<NodeId> resolve_selection(const EditSession& s, const json& e) {
  if (e.contains("nodes")) return s.select_nodes(as_nodes(e["nodes"], "nodes"));
  const json& sel = member(e, "select");
  if (!sel.is_object()) fail("select must be an object");
  SelectMode mode = as_mode(sel);
  if (sel.contains("nodes")) return s.select_nodes(as_nodes(sel["nodes"], "select.nodes"));
  if (sel.contains("vertices")) {
    std::vector<VertexId> v;
    for (NodeId n : as_nodes(sel["vertices"], "select.vertices")) v.push_back(VertexId(n.value));
    return s.select_vertices(v);
  }
  if (sel.contains("edges")) {
    const json& a = sel["edges"];
    if (!a.is_array()) fail("select.edges must be an array of [a, b] pairs");
    std::vector<std::pair<NodeId, NodeId>> edges;
    for (size_t i = 0; i < a.size(); ++i) {
      std::string w = "select.edges[" + std::to_string(i) + "]";
      if (!a[i].is_array() || a[i].size() != 2) fail(w + " must be a pair of node ids");
      edges.emplace_back(NodeId(as_u32(a[i][0], w)), NodeId(as_u32(a[i][1], w)));
    }
    return s.select_edges(edges);
  }
  if (sel.contains("sphere")) {
    const json& a = sel["sphere"];
    if (!a.is_array() || a.size() != 4) fail("select.sphere must be [x, y, z, radius]");
    float c[3] = {as_float(a[0], "select.sphere"), as_float(a[1], "select.sphere"), as_float(a[2], "select.sphere")};
    return s.select_sphere(c, as_float(a[3], "select.sphere"), mode);
  }
  if (sel.contains("box")) {
    const json& a = sel["box"];
    if (!a.is_array() || a.size() != 6) fail("select.box must be [xmin, ymin, zmin, xmax, ymax, zmax]");
    float v[6];
    for (int k = 0; k < 6; ++k) v[k] = as_float(a[k], "select.box");
    return s.select_box(v, v + 3, mode);
  }
  if (sel.contains("material")) {
    const json& m = sel["material"];
    if (m.is_string()) {
      const std::vector<Material>& mats = s.mesh().materials;
      for (uint32_t i = 0; i < mats.size(); ++i)
        if (mats[i].name == m.get<std::string>()) return s.select_material(MaterialId(i), mode);
      fail("select.material: no material named \"" + m.get<std::string>() + "\"");
    }
    return s.select_material(MaterialId(as_u32(m, "select.material")), mode);
  }
  fail("select needs one of \"nodes\", \"vertices\", \"edges\", \"sphere\", \"box\", \"material\"");
}

}  // namespace

void EditSession::apply_script(const std::string& text, const std::string& what) {
  json script = json::parse(text, nullptr, false);
  if (script.is_discarded()) throw Error(ErrorCode::kMalformed, what + ": not valid JSON");
  if (!script.is_object() || !script.contains("edits") || !script["edits"].is_array())
    throw Error(ErrorCode::kInvalidData, what + ": an edit script is an object with an \"edits\" array");
  if (script.contains("format") && script["format"] != kFormat)
    throw Error(ErrorCode::kInvalidData, what + ": \"format\" is not \"" + std::string(kFormat) + "\"");
  if (script.contains("version")) {
    const json& v = script["version"];
    if (!v.is_number_integer() || v.get<int64_t>() < 1)
      throw Error(ErrorCode::kInvalidData, what + ": \"version\" must be a positive integer");
    if (v.get<int64_t>() > 1)
      throw Error(ErrorCode::kUnsupported, what + ": edit script version " + v.dump() +
                                               " is newer than this tool (it reads version 1)");
  }
  const json& edits = script["edits"];
  for (size_t i = 0; i < edits.size(); ++i) {
    const std::string where = what + ": edits[" + std::to_string(i) + "]: ";
    const json& e = edits[i];
    try {
      if (!e.is_object()) fail("an edit must be an object");
      const json& opj = member(e, "op");
      if (!opj.is_string()) fail("\"op\" must be a string");
      const std::string op = opj.get<std::string>();
      if (e.contains("at")) set_position(resolve(as_target(e["at"], "at")));
      const size_t depth = undo_depth();
      if (op == "position") {
        // navigation only: not an edit, not journaled
      } else if (op == "reorder") {
        reorder(NodeId(as_u32(member(e, "node"), "node")), as_u32(member(e, "index"), "index"));
      } else if (op == "refine") {
        refine_locally(resolve_selection(*this, e));
      } else if (op == "simplify") {
        simplify_locally(resolve_selection(*this, e));
      } else if (op == "preserve" || op == "eliminate") {
        LodTarget to = as_target(member(e, "to"), "to");
        std::vector<NodeId> sel = resolve_selection(*this, e);
        if (op == "preserve")
          preserve(sel, position(), to);
        else
          eliminate(sel, position(), to);
      } else if (op == "segment") {
        segment(resolve_selection(*this, e));
      } else if (op == "partition") {
        const json& by = member(e, "by");
        if (by == "material") partition(PartitionBy::kMaterial);
        else if (by == "uv-chart") partition(PartitionBy::kUVChart);
        else if (by == "skin") partition(PartitionBy::kSkin);
        else fail("by must be \"material\", \"uv-chart\" or \"skin\"");
      } else if (op == "move") {
        NodeId node;
        if (e.contains("node"))
          node = NodeId(as_u32(e["node"], "node"));
        else
          node = select_vertices({VertexId(as_u32(member(e, "vertex"), "vertex"))})[0];
        const json& d = member(e, "delta");
        if (!d.is_array() || d.size() != 3) fail("delta must be [dx, dy, dz]");
        float delta[3] = {as_float(d[0], "delta"), as_float(d[1], "delta"), as_float(d[2], "delta")};
        MoveOptions mo;
        if (e.contains("radius")) mo.radius = as_u32(e["radius"], "radius");
        if (e.contains("falloff")) {
          const json& f = e["falloff"];
          if (!f.is_array() || f.size() != 2) fail("falloff must be [c1, c2]");
          mo.falloff[0] = as_float(f[0], "falloff"), mo.falloff[1] = as_float(f[1], "falloff");
        }
        if (e.contains("ancestors")) {
          if (!e["ancestors"].is_boolean()) fail("ancestors must be true or false");
          mo.ancestors = e["ancestors"].get<bool>();
        }
        if (e.contains("descendants")) {
          const json& dd = e["descendants"];
          if (dd == "none") mo.descendants = MoveOptions::Descendants::kNone;
          else if (dd == "direct") mo.descendants = MoveOptions::Descendants::kDirect;
          else if (dd == "attenuated") mo.descendants = MoveOptions::Descendants::kAttenuated;
          else fail("descendants must be \"none\", \"direct\" or \"attenuated\"");
        }
        move(node, delta, mo);
      } else {
        fail("unknown op \"" + op + "\" (this version knows position, reorder, refine, simplify, preserve, "
             "eliminate, move, segment, partition)");
      }
      if (undo_depth() > depth) {  // keep the script's own description beside the resolved nodes
        json& rec = impl_->undo.back().record;
        if (e.contains("select")) rec["selected_by"] = e["select"];
        if (e.contains("selected_by")) rec["selected_by"] = e["selected_by"];
        if (e.contains("comment")) rec["comment"] = e["comment"];
      }
    } catch (const ScriptError& err) {
      throw Error(ErrorCode::kInvalidData, where + err.message);
    } catch (const Error& err) {
      // An argument the script gives is the script's (the input's) fault, not the caller's.
      ErrorCode code = err.code() == ErrorCode::kInvalidArgument ? ErrorCode::kInvalidData : err.code();
      throw Error(code, where + err.what());
    }
  }
}

std::string EditSession::journal_json() const {
  const Impl& s = *impl_;
  json edits = s.prior, obsolete = s.prior_obsolete;
  std::vector<uint32_t> journal_index(s.undo.size(), ~0u);
  for (size_t i = 0; i < s.undo.size(); ++i)
    if (s.undo[i].obsolete_reason.empty()) {
      journal_index[i] = uint32_t(edits.size());
      edits.push_back(s.undo[i].record);
    }
  for (const EditChange& c : s.undo)
    if (!c.obsolete_reason.empty())
      obsolete.push_back({{"edit", c.record}, {"reason", c.obsolete_reason}, {"by", journal_index[c.obsolete_by]}});
  json j = {{"format", kFormat}, {"version", 1}, {"edits", std::move(edits)}};
  if (!obsolete.empty()) j["obsolete"] = std::move(obsolete);
  return j.dump();
}

std::vector<ObsoleteEdit> EditSession::obsolete_edits() const {
  const Impl& s = *impl_;
  std::vector<ObsoleteEdit> out;
  for (const json& o : s.prior_obsolete) {
    const bool ok = o.is_object() && o.contains("edit");
    out.push_back({ok ? o["edit"].dump() : o.dump(),
                   ok && o.contains("reason") && o["reason"].is_string() ? o["reason"].get<std::string>() : ""});
  }
  for (const EditChange& c : s.undo)
    if (!c.obsolete_reason.empty()) out.push_back({c.record.dump(), c.obsolete_reason});
  return out;
}

}  // namespace semisimp
